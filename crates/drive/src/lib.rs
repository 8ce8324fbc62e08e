//! Drive schemes turn the controller's effort into the [`Waveform`] held for one servo
//! cycle (MODEL.md §5). The schemes themselves are plugins (`plugins/single-source`,
//! `plugins/dsdf`); this crate holds the trait and the waveform maths they share.
#![warn(missing_docs)]

mod evaluator;
mod phase;

pub use evaluator::{ToneOscillator, WaveformEvaluator};
pub use phase::{
    electrode_for, envelope_x_n, envelope_y_n, mode_forces_at, relative_phase_rad,
    sanitize_amplitude, sanitize_effort, tone_phase_rad, tone_sin_cos, tone_value_n, wrap_pi,
};
pub use resodrive_core::{
    Electrode, MAX_TONES, ModeDirection, ServoClock, Tone, WaveShape, Waveform,
};
use resodrive_core::{ParamError, Real};

/// Turns controller effort into a waveform, once per servo cycle.
///
/// Tones are functions of absolute time, so a scheme sets each tone's phase relative to
/// t = 0, never to the cycle start: that keeps phases continuous across cycles.
#[typetag::serde(tag = "type")]
pub trait DriveScheme: resodrive_core::Plugin {
    /// The waveform for servo cycle `cycle` (which starts at `clock.cycle_start_s(cycle)`)
    /// for effort `effort` ∈ [−1, 1] (the caller clamps). `max_amplitude_n` is a_max, the
    /// tip-force amplitude at full voltage [N] (a property of the motor).
    fn waveform(
        &mut self,
        effort: Real,
        cycle: u64,
        clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform;

    /// The periodic shape of the tones this scheme emits ([`WaveShape::Sine`] unless it says
    /// otherwise), so a stage can refuse a motor that cannot read it
    /// (`MotorModel::accepts`).
    fn shape(&self) -> WaveShape {
        WaveShape::Sine
    }

    /// Whether this scheme's waveforms apply tones through both electrodes at once
    /// ([`Waveform::push_on`]; default false), so a stage can refuse a motor that reads one
    /// electrode only (`MotorModel::accepts`).
    fn drives_both_electrodes(&self) -> bool {
        false
    }

    /// The highest frequency this scheme can emit [Hz]: the substep must resolve it.
    fn max_frequency_hz(&self, clock: &ServoClock) -> Real;

    /// Checks the parameters against the servo clock; the key is relative to the drive table.
    fn validate(&self, clock: &ServoClock) -> Result<(), ParamError>;

    /// Returns any internal state to its initial value.
    fn reset(&mut self) {}
}

// A `drive` table in the stage schema: one of the registered plugins, by `type`.
resodrive_core::plugin_family_json_schema!(DriveScheme, "drive");

resodrive_core::dyn_clone::clone_trait_object!(DriveScheme);
