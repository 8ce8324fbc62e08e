//! The Dahl model (Dahl 1968/1976): rate-independent presliding hysteresis.

use crate::common::{exp_relax, limit, sgn, sliding_steady_state};
use crate::{ContactInput, ContactOutput, FrictionLaw};
use resodrive_core::{ParamError, Real};
use serde::{Deserialize, Serialize};

/// Dahl friction, registered as `type = "dahl"`:
///
/// ```text
/// dF/dx = σ0 |1 − (F/F_c) sgn(v)|^α · sgn(1 − (F/F_c) sgn(v)),     F_c = μd N
/// ```
///
/// plus an optional viscous term `σ2 v`. The state is kept as an equivalent deflection
/// `z = F/σ0` [m] (so that [`FrictionLaw::state`] reads like LuGre's).
///
/// **Update.** The model is rate independent: over a step it depends only on the travel
/// `s = |v| h`. For `α = 1` it is LuGre with `g = F_c` and σ1 = 0, solved exactly:
/// `z⁺ = z_ss + (z − z_ss) exp(−σ0 s/F_c)`, and the returned force is the exact step mean.
/// For other α the closed form in the travel is used: with `u = 1 − (F/F_c) sgn(v) ≥ 0`,
/// `u⁺ = (u^{1−α} + (α−1) σ0 s/F_c)^{−1/(α−1)}` (α > 1), or
/// `u⁺ = max(0, u^{1−α} − (1−α) σ0 s/F_c)^{1/(1−α)}` (α < 1, which reaches F_c in a finite
/// travel); the returned force is then the trapezoidal step mean (second order). Both are
/// unconditionally stable. `v = 0` leaves the state alone.
///
/// **No stiction.** The force approaches `F_c` and never exceeds it: there is no static
/// level, so `mu_static` may be omitted and, if given, must equal `mu_dynamic`
/// ([`FrictionLaw::mu_static`] returns μd). The law never reports `stuck`.
///
/// **Varying load.** A falling load limits `|F| ≤ F_c`; `N = 0`: no friction and `z = 0`.
///
/// ```toml
/// type = "dahl"
/// mu_dynamic = 1.0           # μd: F_c = μd N
/// sigma0_n_per_m = 1e5       # rest stiffness dF/dx at F = 0 [N/m] (typical 1e4–1e8)
/// dahl_exponent = 1.0        # α (default 1; typical 0.5–2)
/// sigma2_n_s_per_m = 0.0     # viscous σ2 [N s/m] (default 0)
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Dahl {
    /// Dynamic friction coefficient μd (`F_c = μd N`, the level the force approaches); typical 0.1–0.5.
    pub mu_dynamic: Real,
    /// Optional static coefficient; Dahl has no stiction, so if given it must equal `mu_dynamic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_static: Option<Real>,
    /// Rest stiffness σ0 = dF/dx at F = 0 [N/m]; typical 1e4–1e8 (1e5 matches Table I's LuGre).
    pub sigma0_n_per_m: Real,
    /// Shape exponent α (dimensionless), default 1; typical 0.5–2 (α ≥ 1 for ductile, α < 1
    /// for brittle contacts in Dahl's papers).
    #[serde(default = "default_dahl_exponent")]
    pub dahl_exponent: Real,
    /// Viscous coefficient σ2 [N s/m], absolute; default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Equivalent deflection z = F/σ0 [m].
    #[serde(skip)]
    z: Real,
}

fn default_dahl_exponent() -> Real {
    1.0
}

impl Dahl {
    /// A Dahl law: μd, rest stiffness σ0 [N/m], exponent α, viscous σ2 [N s/m].
    pub fn new(
        mu_dynamic: Real,
        sigma0_n_per_m: Real,
        dahl_exponent: Real,
        sigma2_n_s_per_m: Real,
    ) -> Self {
        Self {
            mu_dynamic,
            mu_static: None,
            sigma0_n_per_m,
            dahl_exponent,
            sigma2_n_s_per_m,
            z: 0.0,
        }
    }
}

resodrive_core::register_plugin_schema!("friction", "dahl", Dahl);

#[typetag::serde(name = "dahl")]
impl FrictionLaw for Dahl {
    #[inline]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let n = input.normal_load_n;
        let f_coulomb = self.mu_dynamic * n;
        if !(n > 0.0) || !(f_coulomb > 0.0) {
            self.z = 0.0;
            let viscous = if n > 0.0 {
                self.sigma2_n_s_per_m * input.velocity_m_s
            } else {
                0.0
            };
            return ContactOutput::unstuck(viscous);
        }
        let sigma0 = self.sigma0_n_per_m;
        let z = limit(self.z, f_coulomb / sigma0);
        let v = input.velocity_m_s;
        if v == 0.0 {
            self.z = z;
            return ContactOutput::unstuck(sigma0 * z);
        }
        // Travel over the step in units of the presliding length F_c/σ0.
        let travel = sigma0 * v.abs() * input.dt_s / f_coulomb;
        let alpha = self.dahl_exponent;
        let (z_end, z_mean) = if alpha == 1.0 {
            exp_relax(z, f_coulomb.copysign(v) / sigma0, travel)
        } else {
            let dir = sgn(v);
            let u = (1.0 - sigma0 * z * dir / f_coulomb).max(0.0);
            let u_end = if alpha > 1.0 {
                (u.powf(1.0 - alpha) + (alpha - 1.0) * travel).powf(-1.0 / (alpha - 1.0))
            } else {
                let p = u.powf(1.0 - alpha) - (1.0 - alpha) * travel;
                if p > 0.0 {
                    p.powf(1.0 / (1.0 - alpha))
                } else {
                    0.0
                }
            };
            let z_end = dir * (1.0 - u_end) * f_coulomb / sigma0;
            (z_end, 0.5 * (z + z_end))
        };
        self.z = z_end;
        ContactOutput::unstuck(sigma0 * z_mean + self.sigma2_n_s_per_m * v)
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        // sgn(v) is ±1 or 0, so grouping μd·N first changes no bit.
        sliding_steady_state(velocity_m_s, normal_load_n, self.sigma2_n_s_per_m, |_| {
            self.mu_dynamic * normal_load_n
        })
    }

    fn mu_static(&self) -> Real {
        self.mu_dynamic
    }

    fn mu_dynamic(&self) -> Real {
        self.mu_dynamic
    }

    fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("mu_dynamic", self.mu_dynamic)?;
        if let Some(mu_static) = self.mu_static
            && mu_static != self.mu_dynamic
        {
            return Err(ParamError::new(
                "mu_static",
                format!(
                    "Dahl has no stiction (its force approaches F_c = mu_dynamic·N): omit mu_static or set it equal to mu_dynamic ({}), got {mu_static}",
                    self.mu_dynamic
                ),
            ));
        }
        ParamError::positive("sigma0_n_per_m", self.sigma0_n_per_m)?;
        ParamError::in_range("dahl_exponent", self.dahl_exponent, 1e-2, 100.0)?;
        ParamError::non_negative("sigma2_n_s_per_m", self.sigma2_n_s_per_m)
    }

    fn reset(&mut self) {
        self.z = 0.0;
    }

    fn state(&self) -> Real {
        self.z
    }
}
