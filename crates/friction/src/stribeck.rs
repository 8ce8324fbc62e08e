//! Stribeck friction with stiction and Karnopp-style exact stick.

use crate::common::{
    coefficient_accessors, default_stribeck_exponent, karnopp_state, karnopp_step,
    sliding_steady_state, stribeck_decay, stribeck_level, validate_common, validate_stribeck,
};
use crate::{ContactInput, ContactOutput, FrictionLaw};
use resodrive_core::{ParamError, Real};
use serde::{Deserialize, Serialize};

/// Static Stribeck curve with Karnopp stick, registered as `type = "stribeck"`:
///
/// `F(v) = (F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)) sgn(v) + σ2 v`, `F_s = μs N`, `F_c = μd N`.
///
/// The stick logic is the one of [`crate::Coulomb`]: stuck while `|F_applied| ≤ F_s`, a sign
/// change inside a step sticks with `v⁺ = 0` exactly (or, beyond `F_s`, passes through rest);
/// the body breaks away against `F(0⁺) = F_s`.
/// The exponential is evaluated only while sliding. `N = 0`: no friction.
///
/// ```toml
/// type = "stribeck"
/// mu_static = 1.5              # μs (typical 0.1–0.5 on metals; 1.5 with N = 1 gives Table I's F_s)
/// mu_dynamic = 1.0             # μd ≤ μs
/// stribeck_velocity_m_s = 1e-3 # v_s [m/s] (typical 1e-4–1e-2)
/// stribeck_exponent = 2.0      # δ (default 2)
/// sigma2_n_s_per_m = 0.4       # σ2 [N s/m] (default 0)
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stribeck {
    /// Static friction coefficient μs (`F_s = μs N`), typical 0.1–0.5.
    pub mu_static: Real,
    /// Dynamic friction coefficient μd (`F_c = μd N`), typical 0.1–0.4; ≤ μs.
    pub mu_dynamic: Real,
    /// Stribeck velocity v_s [m/s], typical 1e-4–1e-2 (Canudas de Wit 1995, Table I: 1e-3).
    pub stribeck_velocity_m_s: Real,
    /// Stribeck exponent δ (dimensionless), default 2; typical 0.5–2.
    #[serde(default = "default_stribeck_exponent")]
    pub stribeck_exponent: Real,
    /// Viscous coefficient σ2 [N s/m] (absolute), default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Whether the last step ended stuck.
    #[serde(skip)]
    stuck: bool,
}

impl Stribeck {
    /// A Stribeck law: μs, μd, v_s [m/s], δ, σ2 [N s/m].
    pub fn new(
        mu_static: Real,
        mu_dynamic: Real,
        stribeck_velocity_m_s: Real,
        stribeck_exponent: Real,
        sigma2_n_s_per_m: Real,
    ) -> Self {
        Self {
            mu_static,
            mu_dynamic,
            stribeck_velocity_m_s,
            stribeck_exponent,
            sigma2_n_s_per_m,
            stuck: false,
        }
    }

    /// The Stribeck level `g(|v|) = F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)` [N] (no viscous part).
    #[inline(always)]
    pub fn level(&self, speed_m_s: Real, normal_load_n: Real) -> Real {
        stribeck_level!(self, speed_m_s, normal_load_n)
    }
}

resodrive_core::register_plugin_schema!("friction", "stribeck", Stribeck);

#[typetag::serde(name = "stribeck")]
impl FrictionLaw for Stribeck {
    // Always inlined into a monomorphized substep loop (docs/performance.md).
    #[inline(always)]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let this = &*self;
        let out = karnopp_step(input, this.mu_static, this.mu_static, |v, n| {
            this.level(v.abs(), n).copysign(v) + this.sigma2_n_s_per_m * v
        });
        self.stuck = out.stuck;
        out
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        let level = |speed| self.level(speed, normal_load_n);
        sliding_steady_state(velocity_m_s, normal_load_n, self.sigma2_n_s_per_m, level)
    }

    coefficient_accessors!();

    fn validate(&self) -> Result<(), ParamError> {
        validate_common(self.mu_static, self.mu_dynamic, self.sigma2_n_s_per_m)?;
        validate_stribeck(self.stribeck_velocity_m_s, self.stribeck_exponent)
    }

    karnopp_state!();
}
