//! The LuGre bristle model (Canudas de Wit, Olsson, Åström, Lischinsky 1995).

use crate::common::{
    MEDIUM_ARGUMENT, SMALL_ARGUMENT, coefficient_accessors, default_stribeck_exponent,
    exp_relax_increments, limit, sliding_steady_state, stribeck_decay, stribeck_level,
    validate_common, validate_stribeck,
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
/// Cost: none transcendental in slow sliding (|v| < v_s/8 and σ0|v|h/g < 2⁻¹³, the servo
/// step's usual case: a polynomial for 1/g, a cubic below 0.011 v_s, and one division by the
/// load, `slow_step`);
/// otherwise two (the Stribeck `exp`, skipped where it underflows, and one `exp_m1`); none
/// at `v = 0`. Table I of Canudas de Wit 1995 is in
/// `stages/friction/lugre-canudas.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
        stribeck_level!(self, speed_m_s, normal_load_n)
    }

    /// The constants of [`Self::slow_step`] for substep `h_s` [s]; where it does not apply
    /// (δ ≠ 2, μs = 0, or v_s so small that v_s⁻⁶ overflows) `w_max` is −1, which no `v²`
    /// is below. Functions of the parameters and `h` only, so a substep loop computes them
    /// once and a step pays one comparison for the whole test.
    #[inline(always)]
    fn slow_constants(&self, h_s: Real) -> SlowConstants {
        let mu_s = self.mu_static;
        let vs = self.stribeck_velocity_m_s;
        // F_s/g = 1/(1 − β u), β = (μs − μd)/μs, u = 1 − e^{−x} = x − x²/2 + x³/6 − …,
        // x = (v/v_s)²: 1 + βx + (β² − β/2)x² + (β/6 − β² + β³)x³ + c4 x⁴, |c4| < 0.05 for
        // β ∈ [0, 1], so below x = 2⁻¹³ the omitted term is under 2⁻⁵⁶ (an eighth of an ulp).
        let beta = (mu_s - self.mu_dynamic) / mu_s;
        let q = 1.0 / (vs * vs); // the coefficients in w = v² rather than x: one product less
        let c3 = (beta * (1.0 / 6.0) - beta * beta + beta * beta * beta) * (q * q * q);
        let applies = self.stribeck_exponent == 2.0 && mu_s > 0.0 && c3.is_finite();
        // Up to x = 2⁻⁶ the same series to x⁷ (`mid_level_excess`). Its coefficients b_k(β)
        // (the reciprocal of 1 − βu term by term, in Horner's form; b1–b3 as above). For
        // β ∈ [0, 1] the series converges for |x| < π (1 − βu has no zero nearer) and
        // max|b8| = 1.6e-4, max|b9| = 4.9e-5, so below x = 2⁻⁶ the omitted terms are under
        // 5.7e-19 together, a twelfth of 2⁻⁵⁷.
        let b4 = beta * (beta * (beta * (beta - 1.5) + 7.0 / 12.0) - 1.0 / 24.0);
        let b5 = beta * (beta * (beta * (beta * (beta - 2.0) + 1.25) - 0.25) + 1.0 / 120.0);
        let b6 = beta
            * (beta * (beta * (beta * (beta * (beta - 2.5) + 13.0 / 6.0) - 0.75) + 31.0 / 360.0)
                - 1.0 / 720.0);
        let b7 = beta
            * (beta
                * (beta
                    * (beta * (beta * (beta * (beta - 3.0) + 10.0 / 3.0) - 5.0 / 3.0)
                        + 43.0 / 120.0)
                    - 1.0 / 40.0)
                + 1.0 / 5040.0);
        let (q2, q4) = (q * q, q * q * (q * q));
        let series = [
            beta * q,
            (beta * beta - 0.5 * beta) * q2,
            c3,
            b4 * q4,
            b5 * (q4 * q),
            b6 * (q4 * q2),
            b7 * (q4 * q2 * q),
        ];
        let mid_applies = applies && (0.0..=1.0).contains(&beta) && series[6].is_finite();
        let w_max = if applies {
            SMALL_ARGUMENT * (vs * vs)
        } else {
            -1.0
        };
        SlowConstants {
            w_max,
            series,
            w_mid: if mid_applies {
                MEDIUM_ARGUMENT * (vs * vs)
            } else {
                w_max
            },
            rate_per_n: self.sigma0_n_per_m * h_s / mu_s,
        }
    }

    /// `F_s/g(v) − 1` for `w = v² <` [`SlowConstants::w_max`] (the Stribeck level's inverse
    /// as a cubic in `w`: no division, no `exp`).
    #[inline(always)]
    fn slow_level_excess(slow: &SlowConstants, w: Real) -> Real {
        let [c1, c2, c3, ..] = slow.series;
        (w * w).mul_add(c3.mul_add(w, c2), c1 * w)
    }

    /// `F_s/g(v) − 1` for [`SlowConstants::w_max`] `≤ w = v² <` [`SlowConstants::w_mid`]: the
    /// series to `w⁷` in Estrin's form (four dependent products after `w` instead of seven).
    #[inline(always)]
    fn mid_level_excess(slow: &SlowConstants, w: Real) -> Real {
        let [m1, m2, m3, m4, m5, m6, m7] = slow.series;
        let w2 = w * w;
        let w4 = w2 * w2;
        let low = w2.mul_add(m4.mul_add(w, m3), m2.mul_add(w, m1));
        let high = w2.mul_add(m7, m6.mul_add(w, m5));
        w * w4.mul_add(high, low)
    }

    /// One slow-sliding step: `a = σ0|v|h/g < 2⁻¹³` (`None` otherwise), from `z` (already
    /// limited) at velocity `v` (`speed = |v|`, `w = v²`), `rate = σ0 h/F_s`. Returns
    /// `(z_end, step-mean force)` given `excess = F_s/g − 1` ([`Self::slow_level_excess`],
    /// [`Self::mid_level_excess`]), the exact frozen-`v` solution written without `z_ss` so
    /// the velocity → force chain is short: `(z_ss − z)·a = h v − z a`,
    /// `z_end = z + (h v − z a) φ(a)`, `z_mean = z + (h v − z a) ψ(a)`, and the force
    /// `σ0 z_mean + σ1 (z_end − z)/h + σ2 v = σ0 z + σ2 v + (h v − z a) K(a)` with
    /// `K = σ0 ψ + (σ1/h) φ` as one cubic in `a` (φ, ψ: `relax_phi_small`,
    /// `relax_psi_small`). `a` itself is `σ0 h |v|/F_s · F_s/g`, the second factor from
    /// `excess`: the division by the load waits for the load only.
    #[inline(always)]
    fn slow_step(
        &self,
        z: Real,
        v: Real,
        speed: Real,
        excess: Real,
        rate: Real,
        h: Real,
    ) -> Option<(Real, Real)> {
        let base = rate * speed; // a at F_s: known early
        let a = base.mul_add(excess, base);
        if !(a < SMALL_ARGUMENT) {
            return None;
        }
        let z_base = z * base;
        // d = h v − z_base(1 + excess), the excess last (it is the latest input).
        let d = (-z_base).mul_add(excess, h.mul_add(v, -z_base));
        let sigma0 = self.sigma0_n_per_m;
        let (s0, s1) = (sigma0, self.sigma1_n_s_per_m / h);
        let k0 = 0.5 * s0 + s1;
        let k1 = s0 * (1.0 / 6.0) + 0.5 * s1;
        let k2 = s0 * (1.0 / 24.0) + s1 * (1.0 / 6.0);
        let k3 = s0 * (1.0 / 120.0) + s1 * (1.0 / 24.0);
        // K(a) = k0 − k1 a + k2 a² − k3 a³ in Estrin's form: two levels after a.
        let k = (a * a).mul_add((-k3).mul_add(a, k2), (-k1).mul_add(a, k0));
        let phi = (a * a).mul_add(
            (-a).mul_add(1.0 / 24.0, 1.0 / 6.0),
            (-0.5f64).mul_add(a, 1.0),
        );
        let s = sigma0.mul_add(z, self.sigma2_n_s_per_m * v);
        Some((d.mul_add(phi, z), d.mul_add(k, s)))
    }

    /// One step of the law in the textbook form of MODEL.md §4, what [`FrictionLaw::step`]
    /// (with its slow-sliding polynomials, hoisted reciprocals and fused products) is held to
    /// (`step_matches_the_textbook_form`): with `v` frozen over the step,
    ///
    /// ```text
    /// g     = F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)         F_s = μs N, F_c = μd N
    /// z_ss  = sgn(v) g/σ0,   a = σ0 |v| h/g                (ż = σ0|v|/g · (z_ss − z))
    /// z⁺    = z_ss + (z − z_ss) e^{−a}                     exact end of the step
    /// z̄     = z + (z_ss − z) a ψ(a)                       exact mean over it,
    ///         ψ(a) = (a − 1 + e^{−a})/a² = Σ_k (−a)^k/(k + 2)!
    /// F     = σ0 z̄ + σ1 (z⁺ − z)/h + σ2 v                  the step-mean force
    /// ```
    ///
    /// with the same bounds on the state: `N ≤ 0` lifts the contact off (`F = 0`, `z = 0`),
    /// a falling load limits `|z| ≤ F_s/σ0`, `v = 0` leaves `z` alone. The increments
    /// `z⁺ − z` and `z̄ − z` are formed from `z_ss − z` (not by subtracting `z`), so the
    /// damping term σ1(z⁺ − z)/h, ~1e6 times σ0 z at a substep of 0.2 µs, does not round at
    /// ulp(z). Never stuck.
    pub fn step_textbook(&mut self, input: &ContactInput) -> ContactOutput {
        let (v, n, h) = (input.velocity_m_s, input.normal_load_n, input.dt_s);
        if !(n > 0.0) {
            self.z = 0.0;
            return ContactOutput::default();
        }
        let (f_s, f_c) = (self.mu_static * n, self.mu_dynamic * n);
        let (sigma0, sigma1, sigma2) = (
            self.sigma0_n_per_m,
            self.sigma1_n_s_per_m,
            self.sigma2_n_s_per_m,
        );
        let z = self.z.clamp(-f_s / sigma0, f_s / sigma0);
        if v == 0.0 {
            self.z = z;
            return ContactOutput::unstuck(sigma0 * z);
        }
        let stribeck = (v.abs() / self.stribeck_velocity_m_s).powf(self.stribeck_exponent);
        let g = f_c + (f_s - f_c) * (-stribeck).exp();
        let z_ss = v.signum() * g / sigma0;
        let a = sigma0 * v.abs() * h / g;
        let psi = if a < 1.0 {
            // The series (its terms fall by a/(k + 3) each: 24 terms reach 1/26! < 3e-27).
            let (mut sum, mut term) = (0.0, 0.5);
            for k in 0..24 {
                sum += term;
                term *= -a / (k + 3) as Real;
            }
            sum
        } else {
            (a + (-a).exp_m1()) / (a * a)
        };
        let to_end = -(z_ss - z) * (-a).exp_m1(); // z⁺ − z = (z_ss − z)(1 − e^{−a})
        let to_mean = (z_ss - z) * a * psi; // z̄ − z
        self.z = z + to_end;
        ContactOutput::unstuck(sigma0 * (z + to_mean) + sigma1 * to_end / h + sigma2 * v)
    }

    /// Sets the bristle deflection z [m] (e.g. to start a test from a loaded state).
    pub fn set_deflection(&mut self, z_m: Real) {
        self.z = z_m;
    }
}

/// Constants of [`LuGre::slow_step`] (functions of the parameters and the substep).
#[derive(Clone, Copy, Debug)]
struct SlowConstants {
    /// Coefficients of `F_s/g − 1 = Σ c_k w^k`, k = 1..7, `w = v²` [(s²/m²)^k]: the cubic
    /// below `w_max` takes the first three, the series to `w⁷` all seven.
    series: [Real; 7],
    /// `w` below which the cubic holds: `2⁻¹³ v_s²` [m²/s²]; −1 where the slow step does not
    /// apply.
    w_max: Real,
    /// `w` below which the series to `w⁷` holds: `2⁻⁶ v_s²` [m²/s²]; `w_max` where it does
    /// not apply.
    w_mid: Real,
    /// `σ0 h/μs` [N s/m]: `σ0 h/F_s = rate_per_n/N` [s/m] at load `N`.
    rate_per_n: Real,
}

resodrive_core::register_plugin_schema!("friction", "lugre", LuGre);

#[typetag::serde(name = "lugre")]
impl FrictionLaw for LuGre {
    // Always inlined into a monomorphized substep loop (docs/performance.md): the constant divisions
    // (1/σ0, σ1/h, 1/v_s) then leave the loop.
    #[inline(always)]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let n = input.normal_load_n;
        if !(n > 0.0) {
            self.z = 0.0;
            return ContactOutput::default();
        }
        let sigma0 = self.sigma0_n_per_m;
        // |z| ≤ F_s/σ0, with μs/σ0 a constant of the run.
        let z = limit(self.z, n * (self.mu_static / sigma0));
        let v = input.velocity_m_s;
        if v == 0.0 {
            self.z = z;
            return ContactOutput::unstuck(sigma0 * z);
        }
        let h = input.dt_s;
        let speed = v.abs();
        let w = v * v;
        // Slow sliding, the servo step's usual case (|v| ≪ v_s and σ0|v|h/g ≪ 1): a short
        // velocity → force chain without a division (`slow_step`).
        let slow = self.slow_constants(h);
        if w < slow.w_mid {
            let rate = slow.rate_per_n / n; // σ0 h/F_s [s/m]: waits for the load, not for v
            let excess = if w < slow.w_max {
                Self::slow_level_excess(&slow, w)
            } else {
                Self::mid_level_excess(&slow, w)
            };
            if let Some(out) = self.slow_step(z, v, speed, excess, rate, h) {
                self.z = out.0;
                return ContactOutput::unstuck(out.1);
            }
        }
        let g = self.level(speed, n);
        // The relaxation ż = λ(z_ss − z), λ = σ0|v|/g, over the step: a = λh.
        let a = sigma0 * h * speed / g;
        // Divisions by constants of the run (σ0, h) written as reciprocals, which a substep
        // loop hoists: within an ulp each.
        let z_ss = g.copysign(v) * (1.0 / sigma0);
        // The damping term from the increment itself: z_end − z would round at ulp(z).
        let (to_end, to_mean) = exp_relax_increments(z, z_ss, a);
        let force = sigma0 * (z + to_mean)
            + (self.sigma1_n_s_per_m / h) * to_end
            + self.sigma2_n_s_per_m * v;
        self.z = z + to_end;
        ContactOutput::unstuck(force)
    }

    coefficient_accessors!();

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        let level = |speed| self.level(speed, normal_load_n);
        sliding_steady_state(velocity_m_s, normal_load_n, self.sigma2_n_s_per_m, level)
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::testing::{ulps, uniform};

    fn law(mu_static: Real, mu_dynamic: Real, stribeck_velocity_m_s: Real) -> LuGre {
        LuGre {
            mu_static,
            mu_dynamic,
            sigma0_n_per_m: 1e7,
            sigma1_n_s_per_m: 3.5e3,
            sigma2_n_s_per_m: 20.0,
            stribeck_velocity_m_s,
            stribeck_exponent: 2.0,
            z: 0.0,
        }
    }

    /// The cubic for F_s/g against libm's exponential, over the whole slow range
    /// (log-uniform w from 1e-30 w_max, and the edges), and the series to w⁷ over the
    /// middle range (uniform w from w_max to w_mid, and its edges), for β from 0 to 1 and v_s
    /// over four decades: the cubic within 4 ulp (without its x³ term 1365 ulp at the top),
    /// the series within 2 (1 as measured; without its w⁶ and w⁷ terms 92 ulp, with b4 off
    /// by 0.1 % 11 185 ulp, with b6 off by 1 % 2 ulp; the w⁷ term itself stays under an ulp
    /// here and is there to bound the tail for every β).
    #[test]
    fn slow_level_matches_the_exponential() {
        let mut seed = 0x9e37_79b9_7f4a_7c15;
        let (mut worst, mut worst_mid): (Real, Real) = (0.0, 0.0);
        for (mu_s, mu_d) in [(0.3, 0.3), (0.3, 0.2), (1.5, 1.0), (0.4, 0.1), (0.3, 0.0)] {
            for vs in [1e-5, 1e-3, 3e-2, 0.1] {
                let lugre = law(mu_s, mu_d, vs);
                let slow = lugre.slow_constants(1e-7);
                assert!(slow.w_max > 0.0, "δ = 2, μs > 0");
                assert!(slow.w_mid > slow.w_max, "β ∈ [0, 1]");
                let off = |w: Real, excess: Real| {
                    let x = w / (vs * vs);
                    let n = 10.0;
                    let g = mu_d * n + (mu_s - mu_d) * n * (-x).exp();
                    ulps(1.0 + excess, mu_s * n / g)
                };
                let mut ws: Vec<Real> = (0..20_000)
                    .map(|_| slow.w_max * 10.0_f64.powf(-30.0 * uniform(&mut seed)))
                    .collect();
                ws.extend([0.0, Real::from_bits(slow.w_max.to_bits() - 1)]);
                for w in ws {
                    worst = worst.max(off(w, LuGre::slow_level_excess(&slow, w)));
                }
                let mut ws: Vec<Real> = (0..20_000)
                    .map(|_| slow.w_max + (slow.w_mid - slow.w_max) * uniform(&mut seed))
                    .collect();
                ws.extend([slow.w_max, Real::from_bits(slow.w_mid.to_bits() - 1)]);
                for w in ws {
                    worst_mid = worst_mid.max(off(w, LuGre::mid_level_excess(&slow, w)));
                }
            }
        }
        assert!(worst <= 4.0, "F_s/g off by {worst} ulp");
        assert!(
            worst_mid <= 2.0,
            "F_s/g off by {worst_mid} ulp in the middle range"
        );
    }

    /// No slow path where its constants do not exist.
    #[test]
    fn slow_path_declines_other_shapes() {
        let mut lugre = law(0.3, 0.2, 1e-3);
        lugre.stribeck_exponent = 1.0;
        assert!(lugre.slow_constants(1e-7).w_max < 0.0);
        let frictionless = law(0.0, 0.0, 1e-3);
        assert!(frictionless.slow_constants(1e-7).w_max < 0.0);
        let tiny = law(0.3, 0.2, 1e-60); // v_s⁻⁶ overflows
        assert!(tiny.slow_constants(1e-7).w_max < 0.0);
        assert!(tiny.slow_constants(1e-7).w_mid < 0.0);
        let large = law(0.3, 0.2, 1e-30); // v_s⁻⁶ finite, v_s⁻¹⁴ not: the cubic only
        let slow = large.slow_constants(1e-7);
        assert!(slow.w_max > 0.0 && slow.w_mid == slow.w_max);
    }

    /// The law's step (slow-sliding polynomials, general path) against its textbook form
    /// [`LuGre::step_textbook`] (z_ss, e^{−a} from libm, ψ's series), over random slow
    /// velocities (a third in the cubic's range, a third in the series' middle range), fast
    /// ones (v_s/8–10 v_s, above the series' range: the general path), deflections around z_ss, loads and both
    /// directions: force and end deflection within 1e-13 of the terms that make them up.
    /// Middle-range samples where `a` reaches 2⁻¹³ take the general path and are held to the
    /// same bound: the two paths agree across the switch. (The general path's damping term
    /// taken from `z_end − z`, which rounds at ulp(z), fails it by 1e-13 N on 0.98 N.)
    #[test]
    fn step_matches_the_textbook_form() {
        let mut seed = 0x2545_f491_4f6c_dd1d;
        let h = 1.0 / (20_000.0 * 256.0);
        let (mut slow_mid, mut general) = (0, 0);
        for k in 0..30_000 {
            let mut lugre = law(0.3, 0.2, 1e-3);
            let n = 2.0 + 18.0 * uniform(&mut seed);
            let slow = lugre.slow_constants(h);
            let speed = match k % 3 {
                0 => slow.w_max.sqrt() * 10.0_f64.powf(-6.0 * uniform(&mut seed)),
                1 => (slow.w_max + (slow.w_mid - slow.w_max) * uniform(&mut seed)).sqrt(),
                // v_s·10^(−0.9…1): from just above the series' range (v_s/8) to 10 v_s.
                _ => 1e-3 * 10.0_f64.powf(-0.9 + 1.9 * uniform(&mut seed)),
            };
            let v = if uniform(&mut seed) < 0.5 {
                -speed
            } else {
                speed
            };
            let x = (v / 1e-3) * (v / 1e-3);
            let g = 0.2 * n + 0.1 * n * (-x).exp();
            let z_ss = g.copysign(v) / 1e7;
            let z = z_ss * (0.5 + uniform(&mut seed));
            lugre.z = z;
            let mut textbook = lugre.clone();
            let z = limit(z, n * (0.3 / 1e7)); // as the law: |z| ≤ F_s/σ0
            let input = ContactInput {
                velocity_m_s: v,
                normal_load_n: n,
                applied_force_n: 0.0,
                mass_kg: 0.3,
                dt_s: h,
            };
            let out = lugre.step(&input);
            let want = textbook.step_textbook(&input);
            let a = 1e7 * speed * h / g;
            if a >= SMALL_ARGUMENT || speed * speed >= slow.w_mid {
                general += 1;
            } else {
                slow_mid += usize::from(speed * speed >= slow.w_max);
            }
            let gap = z_ss - z;
            let scale = 1e7 * z.abs() + (3.5e3 / h) * (gap * a).abs().min(gap.abs()) + 20.0 * speed;
            assert!(
                (out.friction_force_n - want.friction_force_n).abs() <= 1e-13 * scale,
                "v = {v}, z = {z}: {} vs {}",
                out.friction_force_n,
                want.friction_force_n
            );
            let z_scale = z.abs() + (gap * a).abs().min(gap.abs());
            assert!((lugre.z - textbook.z).abs() <= 1e-13 * z_scale);
        }
        // Most of the middle range is slow (a < 2⁻¹³ there for these loads), the rest and
        // every fast sample take the general path.
        assert!(
            slow_mid >= 5_000 && general >= 10_000,
            "{slow_mid} slow, {general} general in the middle and fast ranges"
        );
    }
}
