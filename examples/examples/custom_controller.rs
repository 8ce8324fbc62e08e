//! A position controller written outside the control crate, registered by typetag, used
//! from a stage file, and compared with the stage's own adaptive PID.
//!
//! `pi_feedforward` is a PI loop with velocity feedforward and a conditional integrator
//! (anti-windup: the integral stops growing while the effort is saturated):
//! u = clamp(k_p e + k_i ∫e dt + k_ff v_cmd, −1, 1), e = x_cmd − x_measured.
//!
//! ```text
//! cargo run -p resodrive-examples --release --example custom_controller
//! ```

use resodrive::control::Controller;
use resodrive::core::{Error, ParamError, Real, Setpoint};
use serde::{Deserialize, Serialize};

/// PI with velocity feedforward, registered as `type = "pi_feedforward"`.
///
/// ```toml
/// controller = { type = "pi_feedforward", kp_per_m = 1e6, ki_per_m_s = 3e8, kff_s_per_m = 300.0 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PiFeedforward {
    /// Proportional gain K_p [effort per m]; typical 1e5–1e6 /m (1e6: 100 nm → 10 %).
    pub kp_per_m: Real,
    /// Integral gain K_i [effort per (m·s)]; typical 1e7–1e9.
    #[serde(default)]
    pub ki_per_m_s: Real,
    /// Velocity feedforward K_ff [effort per (m/s)]; typical 0–1e3 s/m.
    #[serde(default)]
    pub kff_s_per_m: Real,
    /// The integral ∫e dt [m s]: run-time state, not configuration.
    #[serde(skip)]
    integral_m_s: Real,
}

// Its keys in `resodrive schema` and `resodrive plugins --keys pi_feedforward`.
resodrive::core::register_plugin_schema!("controller", "pi_feedforward", PiFeedforward);

#[typetag::serde(name = "pi_feedforward")]
impl Controller for PiFeedforward {
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        let e = setpoint.position_m - measured_m;
        let unclamped = self.kp_per_m * e
            + self.ki_per_m_s * (self.integral_m_s + e * period_s)
            + self.kff_s_per_m * setpoint.velocity_m_s;
        // Integrate only while the effort is not saturated (or the error pulls it back).
        if unclamped.abs() < 1.0 || e * unclamped < 0.0 {
            self.integral_m_s += e * period_s;
        }
        unclamped.clamp(-1.0, 1.0)
    }

    fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("kp_per_m", self.kp_per_m)?;
        ParamError::non_negative("ki_per_m_s", self.ki_per_m_s)?;
        ParamError::non_negative("kff_s_per_m", self.kff_s_per_m)
    }

    fn reset(&mut self) {
        self.integral_m_s = 0.0;
    }
}

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    let controllers = [
        ("adaptive_pid (the file's)", vec![]),
        (
            "pi_feedforward",
            vec![
                "x.controller={ type = \"pi_feedforward\", kp_per_m = 1.0e6, ki_per_m_s = 3.0e8, kff_s_per_m = 300.0 }"
                    .to_string(),
            ],
        ),
    ];
    // Either moves the slider at the commanded speed.
    resodrive_examples::ramp_on_single_axis("controller", &controllers)
}
