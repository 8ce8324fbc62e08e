//! Position controllers that run once per servo cycle (MODEL.md §5): `pid` and
//! `adaptive_pid` (the paper's, Fig. 3). Read → update → write: the servo loop samples the
//! encoder, calls [`Controller::effort`], and hands the effort to the drive scheme.
#![warn(missing_docs)]

mod adaptive;
mod pid;

pub use adaptive::{AdaptivePid, GainPoint};
pub use pid::{Pid, PidGains, PidShaping, PidState, PidTerms};
use resodrive_core::{ParamError, Real, Setpoint};

/// A discrete position controller at the servo rate.
#[typetag::serde(tag = "type")]
pub trait Controller: resodrive_core::Plugin {
    /// Effort u ∈ [−1, 1] for this servo cycle from the setpoint and the encoder reading
    /// `measured_m` [m]; `period_s` is the servo period T_servo [s] (> 0).
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real;

    /// Checks the parameters; the key is relative to the controller table.
    fn validate(&self) -> Result<(), ParamError>;

    /// Clears integrator and derivative memory.
    fn reset(&mut self);
}

// A `controller` table in the stage schema: one of the registered plugins, by `type`.
resodrive_core::plugin_family_json_schema!(Controller, "controller");

resodrive_core::dyn_clone::clone_trait_object!(Controller);
