//! The LuGre bristle model (Canudas de Wit, Olsson, Åström, Lischinsky 1995).

use crate::common::{
    SMALL_ARGUMENT, default_stribeck_exponent, exp_relax, limit, relax_phi_small, sgn,
    stribeck_decay, validate_common, validate_stribeck,
};
use crate::{ContactInput, ContactOutput, FrictionLaw};
use resodrive_core::{ParamError, Real};
use serde::{Deserialize, Serialize};

/// LuGre friction (MODEL.md §4), registered as `type = "lugre"`:
///
/// ```text
/// ż = v − σ0 |v| z / g(v)      g(v) = F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)
/// F = σ0 z + σ1 ż + σ2 v       F_s = μs N, F_c = μd N
/// ```
///
/// **Update.** With `v` frozen over the step the bristle equation is linear in `z` and is
/// solved exactly: `z⁺ = z_ss + (z − z_ss) exp(−σ0|v|h/g)`, `z_ss = sgn(v) g/σ0`, so it is
/// unconditionally stable; `v = 0` leaves `z` alone (stick holds through presliding).
///
/// **Returned force: the step mean.** The law returns the mean of `F` over the step of the
/// exact frozen-`v` solution: `σ0 z̄ + σ1 (z⁺ − z)/h + σ2 v`, with `z̄` the exact mean of `z`
/// over the step. That is the impulse the body needs for `v⁺ = v + (F_applied − F)h/m`.
/// [`FrictionLaw::state`] gives `z⁺` (end of step).
///
/// **Never stuck.** LuGre lets presliding happen, so it always returns `stuck = false`; the
/// integrator applies the force.
///
/// **Varying load.** σ0 and σ1 are absolute; `g` scales with the load. A falling load limits
/// the deflection to `|z| ≤ F_s/σ0` (what the junctions can hold at the new load; a no-op at
/// constant load, where `|z| ≤ g/σ0 ≤ F_s/σ0` always holds). `N = 0` (lifted off): no friction
/// and `z = 0`, the junctions separate and reform relaxed at the next contact.
///
/// Cost: two transcendental calls per sliding step (the Stribeck `exp`, skipped where it
/// underflows, and one `exp_m1`); none at `v = 0`. Table I of Canudas de Wit 1995 is in
/// `stages/friction/lugre-canudas.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LuGre {
    /// Static friction coefficient μs (`F_s = μs N`); typical 0.1–0.5.
    pub mu_static: Real,
    /// Dynamic friction coefficient μd (`F_c = μd N`); ≤ μs.
    pub mu_dynamic: Real,
    /// Bristle stiffness σ0 [N/m], absolute; typical 1e4–1e8 (Table I: 1e5).
    pub sigma0_n_per_m: Real,
    /// Bristle (micro-)damping σ1 [N s/m], absolute; typical ≈ √(σ0 m) (Table I: √1e5 ≈ 316).
    pub sigma1_n_s_per_m: Real,
    /// Viscous coefficient σ2 [N s/m], absolute; default 0 (Table I: 0.4).
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Stribeck velocity v_s [m/s]; typical 1e-4–1e-2 (Table I: 1e-3).
    pub stribeck_velocity_m_s: Real,
    /// Stribeck exponent δ, default 2 (the Gaussian shape of Canudas de Wit 1995).
    #[serde(default = "default_stribeck_exponent")]
    pub stribeck_exponent: Real,
    /// Bristle deflection z [m].
    #[serde(skip)]
    z: Real,
}

impl LuGre {
    /// The Table I set of Canudas de Wit et al. 1995 with `N = 1` (so `F_c = 1 N`,
    /// `F_s = 1.5 N`): σ0 = 1e5 N/m, σ1 = √1e5 N s/m, σ2 = 0.4 N s/m, v_s = 1e-3 m/s.
    pub fn canudas_de_wit_1995() -> Self {
        Self {
            mu_static: 1.5,                   // F_s = 1.5 N at N = 1 (Table I)
            mu_dynamic: 1.0,                  // F_c = 1 N at N = 1 (Table I)
            sigma0_n_per_m: 1e5,              // Table I
            sigma1_n_s_per_m: 1e5_f64.sqrt(), // Table I
            sigma2_n_s_per_m: 0.4,            // Table I
            stribeck_velocity_m_s: 1e-3,      // Table I
            stribeck_exponent: 2.0,           // eq. (4): exp(−(v/v_s)²)
            z: 0.0,
        }
    }

    /// The Stribeck level g(|v|) [N] at normal load `normal_load_n`.
    #[inline(always)]
    pub fn level(&self, speed_m_s: Real, normal_load_n: Real) -> Real {
        let f_coulomb = self.mu_dynamic * normal_load_n;
        let f_static = self.mu_static * normal_load_n;
        f_coulomb
            + (f_static - f_coulomb)
                * stribeck_decay(
                    speed_m_s,
                    self.stribeck_velocity_m_s,
                    self.stribeck_exponent,
                )
    }

    /// Sets the bristle deflection z [m] (e.g. to start a test from a loaded state).
    pub fn set_deflection(&mut self, z_m: Real) {
        self.z = z_m;
    }
}

#[typetag::serde(name = "lugre")]
impl FrictionLaw for LuGre {
    // Always inlined into a monomorphized substep loop (issue 7): the constant divisions
    // (1/σ0, σ1/h, 1/v_s) then leave the loop.
    #[inline(always)]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let n = input.normal_load_n;
        if !(n > 0.0) {
            self.z = 0.0;
            return ContactOutput::default();
        }
        let sigma0 = self.sigma0_n_per_m;
        let z = limit(self.z, self.mu_static * n * (1.0 / sigma0));
        let v = input.velocity_m_s;
        if v == 0.0 {
            self.z = z;
            return ContactOutput {
                friction_force_n: sigma0 * z,
                stuck: false,
            };
        }
        let h = input.dt_s;
        let speed = v.abs();
        let r = speed * (1.0 / self.stribeck_velocity_m_s);
        let g = if self.stribeck_exponent == 2.0 && r * r < SMALL_ARGUMENT {
            // Slow sliding: g = F_c + (F_s − F_c) e^{−x}, x = (v/v_s)², with e^{−x} as the
            // cubic of `exp_neg` and F_s folded in, (F_s − ΔF x) + ΔF x² (1/2 − x/6): two
            // dependent levels less on the velocity → force chain (issue 7).
            let x = r * r;
            let f_static = self.mu_static * n;
            let span = f_static - self.mu_dynamic * n;
            (f_static - span * x) + (span * (x * x)) * (0.5 - x * (1.0 / 6.0))
        } else {
            self.level(speed, n)
        };
        // The relaxation ż = λ(z_ss − z), λ = σ0|v|/g, over the step: a = λh.
        let a = sigma0 * h * speed / g;
        let (z_end, force) = if a < SMALL_ARGUMENT {
            // Slow sliding (|v| ≪ g/(σ0 h), always the case at µm/s): the same exact solution
            // written without z_ss, so the velocity → force chain is short (issue 7):
            // (z_ss − z)·a = h v − z a, z_end = z + (h v − z a) φ(a),
            // z_mean = z + (h v − z a) ψ(a), and the force
            // σ0 z_mean + σ1 (z_end − z)/h + σ2 v = σ0 z + σ2 v + (h v − z a) K(a) with
            // K = σ0 ψ + (σ1/h) φ as one cubic in a (φ, ψ: `relax_phi_small`, `relax_psi_small`).
            let d = h * v - z * a;
            let (s0, s1) = (sigma0, self.sigma1_n_s_per_m / h);
            let k0 = 0.5 * s0 + s1;
            let k1 = s0 * (1.0 / 6.0) + 0.5 * s1;
            let k2 = s0 * (1.0 / 24.0) + s1 * (1.0 / 6.0);
            let k3 = s0 * (1.0 / 120.0) + s1 * (1.0 / 24.0);
            // d·K as d·k0 − (d·a)(k1 − k2 a + k3 a²): the large term does not wait for the
            // polynomial.
            let tail = k1 - a * (k2 - k3 * a);
            (
                z + d * relax_phi_small(a),
                ((sigma0 * z + self.sigma2_n_s_per_m * v) + d * k0) - (d * a) * tail,
            )
        } else {
            // Divisions by constants of the run (σ0, h) written as reciprocals, which a
            // substep loop hoists: within an ulp each.
            let z_ss = g.copysign(v) * (1.0 / sigma0);
            let (z_end, z_mean) = exp_relax(z, z_ss, a);
            (
                z_end,
                sigma0 * z_mean
                    + (self.sigma1_n_s_per_m / h) * (z_end - z)
                    + self.sigma2_n_s_per_m * v,
            )
        };
        self.z = z_end;
        ContactOutput {
            friction_force_n: force,
            stuck: false,
        }
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        if !(normal_load_n > 0.0) {
            return 0.0;
        }
        sgn(velocity_m_s) * self.level(velocity_m_s.abs(), normal_load_n)
            + self.sigma2_n_s_per_m * velocity_m_s
    }

    fn mu_static(&self) -> Real {
        self.mu_static
    }

    fn mu_dynamic(&self) -> Real {
        self.mu_dynamic
    }

    fn validate(&self) -> Result<(), ParamError> {
        validate_common(self.mu_static, self.mu_dynamic, self.sigma2_n_s_per_m)?;
        ParamError::positive("sigma0_n_per_m", self.sigma0_n_per_m)?;
        ParamError::non_negative("sigma1_n_s_per_m", self.sigma1_n_s_per_m)?;
        validate_stribeck(self.stribeck_velocity_m_s, self.stribeck_exponent)
    }

    fn reset(&mut self) {
        self.z = 0.0;
    }

    fn state(&self) -> Real {
        self.z
    }

    fn clone_box(&self) -> Box<dyn FrictionLaw> {
        Box::new(self.clone())
    }
}
