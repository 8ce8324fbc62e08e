//! Motor models: what a waveform does to an axis during one servo cycle.
//!
//! A [`MotorModel`] integrates its axis' mechanics over the N_sub substeps of one servo
//! cycle (MODEL.md §1): motor force, contact friction, slider and any internal modes
//! (the vibrator's rocking, §3). One virtual call per servo cycle; the friction laws are
//! handed in by the axis that owns them ([`Contacts`]), so a stage file can swap them.
//!
//! Families: `resonant_plate` (PILine type, the paper's) here; others are plugins.
#![warn(missing_docs)]

mod contact;
mod lanes;
mod modes;
mod resonant_plate;
mod rocking;
mod slider;
mod texture;

pub use modes::{ModeResonance, Modes};
pub use resonant_plate::{
    AveragedTangential, ContactKind, NormalLoad, ResonantPlate, RockingNormalLoad,
};
pub use slider::{Slider, SliderStep, TravelLimits};

use resodrive_core::{AxisState, ParamError, Real, ServoClock, SubstepFrame, WaveShape, Waveform};
use resodrive_friction::FrictionLaw;

/// What the rest of the stage imposes on one axis for one servo cycle (held constant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleInput {
    /// The servo clock.
    pub clock: ServoClock,
    /// Index k of this servo cycle; it starts at `clock.cycle_start_s(k)`.
    pub cycle: u64,
    /// Moving mass of the axis: its carriage, slider and everything it carries [kg].
    pub moving_mass_kg: Real,
    /// Net external force along the axis [N]: gravity along an inclined axis, coupling from
    /// the rest of the stack (0 for a lone horizontal axis).
    pub external_force_n: Real,
    /// Normal load on the guide bearing [N] (carried weight plus preload reaction).
    pub guide_normal_load_n: Real,
    /// Travel limits with hard stops.
    pub travel: TravelLimits,
}

/// The two friction contacts of an axis, owned by the axis and lent for one cycle.
pub struct Contacts<'a> {
    /// Drive contact: motor tip (or friction element) against the slider.
    pub drive: &'a mut dyn FrictionLaw,
    /// Guide bearing of the carriage.
    pub guide: &'a mut dyn FrictionLaw,
}

/// What a motor reports about one servo cycle (means over the cycle unless noted).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CycleOutput {
    /// Mean tangential motor force on the slider [N].
    pub drive_force_n: Real,
    /// Mean normal load at the drive contact [N].
    pub normal_load_n: Real,
    /// Mean drive-contact friction force [N].
    pub friction_n: Real,
    /// Mean guide friction force [N].
    pub guide_friction_n: Real,
    /// Mean reaction force the motor puts on the axis' parent along the axis [N]
    /// (the motor housing sits on the parent).
    pub reaction_force_n: Real,
    /// Vibrator rocking angle at the end of the cycle [rad] (0 for motors without one).
    pub vibrator_angle_rad: Real,
    /// Vibrator tip velocity θ̇·l/2 averaged over the cycle [m/s]: the noise signal (§3).
    pub vibrator_tip_velocity_m_s: Real,
}

/// A derived quantity `resodrive inspect` prints.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Figure {
    /// Machine-readable key, with unit (`omega_n_rad_s`).
    pub key: &'static str,
    /// The value in the unit the key names.
    pub value: Real,
    /// One line for people: what it is and which equation gives it.
    pub doc: &'static str,
}

/// Receives substep frames from inside [`MotorModel::integrate_cycle`] when asked to.
pub trait SubstepProbe {
    /// Whether frames are wanted at all (checked once per cycle).
    fn wants_substeps(&self) -> bool;
    /// One substep.
    fn substep(&mut self, frame: &SubstepFrame);
}

impl SubstepProbe for () {
    #[inline]
    fn wants_substeps(&self) -> bool {
        false
    }
    #[inline]
    fn substep(&mut self, _frame: &SubstepFrame) {}
}

/// A motor family: turns a waveform into motion of its axis over one servo cycle.
///
/// Lifecycle: deserialized from the stage's `motor` table, [`MotorModel::validate`]d,
/// [`MotorModel::reset`] with the run's seed, then [`MotorModel::integrate_cycle`] once per
/// servo cycle. It never allocates after `reset`.
#[typetag::serde(tag = "type")]
pub trait MotorModel: resodrive_core::Plugin {
    /// Integrates the axis over servo cycle `input.cycle` under the (held) `waveform`,
    /// advancing `state` (slider position and velocity) and the motor's own state.
    fn integrate_cycle(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        contacts: Contacts<'_>,
        probe: &mut dyn SubstepProbe,
    ) -> CycleOutput;

    /// Whether this motor reads waveforms of `shape` (default: every shape). A motor that
    /// integrates its own sine oscillators, ignoring [`Waveform::shape`], returns false for
    /// the other shapes, so a stage pairing it with such a drive is refused at load
    /// ([`shape_mismatch`]) instead of running as if the drive were a sine.
    fn accepts(&self, shape: &WaveShape) -> bool {
        let _ = shape;
        true
    }

    /// Whether this motor reads waveforms whose tones use both electrodes at once
    /// ([`Waveform::drives_both_electrodes`]; default false). A motor that reads only
    /// [`Waveform::electrode`] returns false, so a stage pairing it with a drive that
    /// excites both electrodes (`DriveScheme::drives_both_electrodes`) is refused at load
    /// ([`electrode_mismatch`]) instead of running every tone through one electrode.
    fn accepts_both_electrodes(&self) -> bool {
        false
    }

    /// Tip-force amplitude at full voltage a_max [N], handed to the drive scheme.
    fn max_amplitude_n(&self) -> Real;

    /// Checks the parameters (against the clock, too); the key is relative to the motor table.
    fn validate(&self, clock: &ServoClock) -> Result<(), ParamError>;

    /// Returns internal state to rest; `seed` drives any seeded variability.
    fn reset(&mut self, seed: u64);

    /// Derived quantities for `inspect`, for an axis of `moving_mass_kg` with drive contact
    /// friction `drive_friction` (default: none).
    fn figures(&self, moving_mass_kg: Real, drive_friction: &dyn FrictionLaw) -> Vec<Figure> {
        let _ = (moving_mass_kg, drive_friction);
        Vec::new()
    }
}

// A `motor` table in the stage schema: one of the registered plugins, by `type`.
resodrive_core::plugin_family_json_schema!(MotorModel, "motor");

resodrive_core::dyn_clone::clone_trait_object!(MotorModel);

/// The refusal of a drive whose waveform shape the motor cannot read, or `None` when it
/// can: names the motor, the drive (`drive_name`, its plugin name) and the shapes the
/// motor reads. The key is the axis' `drive` table.
pub fn shape_mismatch(
    motor: &dyn MotorModel,
    shape: &WaveShape,
    drive_name: &str,
) -> Option<ParamError> {
    if motor.accepts(shape) {
        return None;
    }
    let readable: Vec<&str> = [WaveShape::Sine, WaveShape::Sawtooth { rise_fraction: 0.9 }]
        .iter()
        .filter(|s| motor.accepts(s))
        .map(|s| s.name())
        .collect();
    Some(ParamError::new(
        "drive",
        format!(
            "drive `{drive_name}` emits {} waveforms, which motor `{}` cannot read; it reads {}: choose a drive that emits one of them",
            shape.name(),
            motor.typetag_name(),
            readable.join(", ")
        ),
    ))
}

/// The refusal of a drive that excites both electrodes at once (`both` true) on a motor
/// that reads one electrode only, or `None` when the pair works. The key is the axis'
/// `drive` table.
pub fn electrode_mismatch(
    motor: &dyn MotorModel,
    both: bool,
    drive_name: &str,
) -> Option<ParamError> {
    if !both || motor.accepts_both_electrodes() {
        return None;
    }
    Some(ParamError::new(
        "drive",
        format!(
            "drive `{drive_name}` excites both electrodes at once, which motor `{}` cannot read (it drives one electrode at a time): choose a one-electrode drive or a motor that reads both (resonant_plate)",
            motor.typetag_name()
        ),
    ))
}
