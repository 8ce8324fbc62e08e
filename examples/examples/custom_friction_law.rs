//! A friction law written outside the friction crate, registered by typetag, used from a
//! stage file, and compared with the stage's own Coulomb law.
//!
//! `tanh_coulomb` is the regularized Coulomb law common in control papers:
//! F = μd N tanh(v / v_s) + σ2 v. It has no stiction and no stick state: at rest it holds
//! nothing, so a loaded slider creeps at a speed about v_s · F_applied/(μd N). That is what
//! it is for here: to show how a law plugs in, and that the loader, the motor and the
//! engine take it without knowing it (the motor's monomorphized fast path recognises only
//! the built-in laws and runs any other through `dyn FrictionLaw`).
//!
//! ```text
//! cargo run -p resodrive-examples --release --example custom_friction_law
//! ```

use resodrive::core::{Error, ParamError, Real};
use resodrive::friction::{ContactInput, ContactOutput, FrictionLaw};
use serde::{Deserialize, Serialize};

/// Regularized Coulomb friction, registered as `type = "tanh_coulomb"`.
///
/// ```toml
/// friction = { type = "tanh_coulomb", mu_dynamic = 0.2, slip_velocity_m_s = 1e-5 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TanhCoulomb {
    /// Sliding friction coefficient μd (F_c = μd N), typical 0.1–0.4.
    pub mu_dynamic: Real,
    /// Velocity v_s [m/s] over which the force rises to F_c (typical 1e-6–1e-4 m/s).
    pub slip_velocity_m_s: Real,
    /// Viscous coefficient σ2 [N s/m], default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
}

// Its keys in `resodrive schema` and `resodrive plugins --keys tanh_coulomb`.
resodrive::core::register_plugin_schema!("friction", "tanh_coulomb", TanhCoulomb);

#[typetag::serde(name = "tanh_coulomb")]
impl FrictionLaw for TanhCoulomb {
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let v = input.velocity_m_s;
        let n = input.normal_load_n.max(0.0);
        let mut f = self.steady_state(v, n);
        // Friction must not reverse the motion within one step (it would do positive work):
        // at most the force that brings the body to rest.
        let to_rest = input.applied_force_n + input.mass_kg * v / input.dt_s;
        if v != 0.0 && (f - to_rest) * v.signum() > 0.0 {
            f = to_rest;
        }
        ContactOutput {
            friction_force_n: f,
            stuck: false,
        }
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        if !(normal_load_n > 0.0) {
            return 0.0;
        }
        self.mu_dynamic * normal_load_n * (velocity_m_s / self.slip_velocity_m_s).tanh()
            + self.sigma2_n_s_per_m * velocity_m_s
    }

    // No stiction: the breakaway level is the sliding one.
    fn mu_static(&self) -> Real {
        self.mu_dynamic
    }

    fn mu_dynamic(&self) -> Real {
        self.mu_dynamic
    }

    fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("mu_dynamic", self.mu_dynamic)?;
        ParamError::positive("slip_velocity_m_s", self.slip_velocity_m_s)?;
        ParamError::non_negative("sigma2_n_s_per_m", self.sigma2_n_s_per_m)
    }

    // Stateless.
    fn reset(&mut self) {}

    fn state(&self) -> Real {
        0.0
    }
}

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    let laws = [
        ("coulomb (the file's)", vec![]),
        (
            "tanh_coulomb",
            vec![
                "x.friction={ type = \"tanh_coulomb\", mu_dynamic = 0.2, slip_velocity_m_s = 1e-5, sigma2_n_s_per_m = 20.0 }"
                    .to_string(),
            ],
        ),
    ];
    // Either moves the slider at the commanded speed.
    resodrive_examples::ramp_on_single_axis("drive-contact law", &laws)
}
