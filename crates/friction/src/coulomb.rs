//! Coulomb friction with stiction and Karnopp-style exact stick.

use crate::common::{coefficient_accessors, karnopp_state, karnopp_step, validate_common};
use crate::{ContactInput, ContactOutput, FrictionLaw};
use resodrive_core::{ParamError, Real};
use serde::{Deserialize, Serialize};

/// Coulomb friction with stiction (Karnopp), registered as `type = "coulomb"`.
///
/// Stuck (`v = 0`): the friction balances the applied force up to `F_s = μs N`; beyond it the
/// body breaks away (against `F_c`). Sliding: `F = F_c sgn(v) + σ2 v` with `F_c = μd N`. A
/// velocity that would change sign (or reach zero) inside a step sticks when the applied
/// force is within `F_s`: the law returns `stuck = true` and the force that brings the body
/// to `v⁺ = 0` exactly, so there is no chattering and no velocity band (stick is `v = 0`
/// exactly). Beyond `F_s` the zero crossing is located and the body slides on the other way
/// (the returned force is the step mean of both parts). At `N = 0` (lifted off) there is no
/// friction at all, the viscous term included.
///
/// ```toml
/// type = "coulomb"
/// mu_static = 0.3          # μs, breakaway F_s = μs N (typical 0.1–0.5)
/// mu_dynamic = 0.2         # μd, sliding F_c = μd N (typical 0.1–0.4, ≤ μs)
/// sigma2_n_s_per_m = 0.0   # viscous σ2 [N s/m] (default 0)
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Coulomb {
    /// Static friction coefficient μs (breakaway `F_s = μs N`), typical 0.1–0.5.
    pub mu_static: Real,
    /// Dynamic (Coulomb) friction coefficient μd (`F_c = μd N`), typical 0.1–0.4; ≤ μs.
    pub mu_dynamic: Real,
    /// Viscous coefficient σ2 [N s/m] (absolute, not scaled by the load); default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Whether the last step ended stuck (for [`FrictionLaw::state`]).
    #[serde(skip)]
    stuck: bool,
}

impl Coulomb {
    /// A Coulomb law with coefficients μs, μd and viscous σ2 [N s/m].
    pub fn new(mu_static: Real, mu_dynamic: Real, sigma2_n_s_per_m: Real) -> Self {
        Self {
            mu_static,
            mu_dynamic,
            sigma2_n_s_per_m,
            stuck: false,
        }
    }
}

resodrive_core::register_plugin_schema!("friction", "coulomb", Coulomb);

#[typetag::serde(name = "coulomb")]
impl FrictionLaw for Coulomb {
    // Always inlined into a monomorphized substep loop (docs/performance.md).
    #[inline(always)]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let (mu_dynamic, sigma2) = (self.mu_dynamic, self.sigma2_n_s_per_m);
        let out = karnopp_step(input, self.mu_static, mu_dynamic, |v, n| {
            (mu_dynamic * n).copysign(v) + sigma2 * v
        });
        self.stuck = out.stuck;
        out
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        if velocity_m_s == 0.0 || !(normal_load_n > 0.0) {
            return 0.0;
        }
        (self.mu_dynamic * normal_load_n).copysign(velocity_m_s)
            + self.sigma2_n_s_per_m * velocity_m_s
    }

    coefficient_accessors!();

    fn validate(&self) -> Result<(), ParamError> {
        validate_common(self.mu_static, self.mu_dynamic, self.sigma2_n_s_per_m)
    }

    karnopp_state!();
}
