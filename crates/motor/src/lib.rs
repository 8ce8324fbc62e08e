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
    AveragedTangential, ContactKind, MIN_ENVELOPE_SUBSTEPS, NormalLoad, ResonantPlate,
    RockingNormalLoad, Stepping,
};
pub use slider::{Slider, SliderStep, TravelLimits};

use resodrive_core::{
    AxisState, ChannelValues, ParamError, Real, ServoClock, Signals, SubstepFrame, WaveShape,
    Waveform, WaveformTraits,
};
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

/// One servo cycle handed to [`MotorModel::integrate`]: everything held for the cycle and
/// everything the motor advances, borrowed.
pub struct Cycle<'a> {
    /// The load the rest of the stage imposes (held).
    pub input: &'a CycleInput,
    /// The waveform the drive applies (held, ZOH).
    pub waveform: &'a Waveform,
    /// Slider position and velocity, advanced by the motor.
    pub state: &'a mut AxisState,
    /// The axis' two friction contacts.
    pub contacts: Contacts<'a>,
    /// Receives substep frames when it wants them (`&mut ()`: none).
    pub probe: &'a mut dyn SubstepProbe,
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
    /// The motor's own channels for the cycle, in the order it declares them
    /// ([`MotorModel::signals`]; units and meaning as declared there).
    pub channels: ChannelValues,
    /// Substeps the cycle took when the motor chose their number itself (the resonant
    /// plate's `stepping = "envelope"`: e.g. 32 for DSDF against the clock's 256); 0 means
    /// the clock's `substeps`.
    pub substeps: u32,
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

/// Receives substep frames from inside [`MotorModel::integrate`] when asked to.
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
/// servo cycle (which calls [`MotorModel::integrate`], the method a family writes). It never allocates after `reset`.
#[typetag::serde(tag = "type")]
pub trait MotorModel: resodrive_core::Plugin {
    /// Integrates the axis over servo cycle `cycle.input.cycle` under the (held)
    /// `cycle.waveform`, advancing `cycle.state` (slider position and velocity) and the
    /// motor's own state. The one method a family must write; callers use
    /// [`MotorModel::integrate_cycle`].
    fn integrate(&mut self, cycle: Cycle<'_>) -> CycleOutput;

    /// [`MotorModel::integrate`] with the cycle's parts as arguments (not to be overridden).
    #[inline]
    fn integrate_cycle(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        contacts: Contacts<'_>,
        probe: &mut dyn SubstepProbe,
    ) -> CycleOutput {
        self.integrate(Cycle {
            input,
            waveform,
            state,
            contacts,
            probe,
        })
    }

    /// Whether this motor reads the waveforms a drive with `traits` emits. Default: every
    /// shape, one electrode at a time. A motor that integrates its own sine oscillators,
    /// ignoring [`Waveform::shape`], refuses the other shapes; one that reads only
    /// [`Waveform::electrode`] refuses tones on both electrodes at once. A stage pairing
    /// the motor with a drive it refuses is refused at load ([`mismatch`]) instead of
    /// running as if the drive were a one-electrode sine.
    fn accepts(&self, traits: &WaveformTraits) -> bool {
        !traits.both_electrodes
    }

    /// The channels this motor reports in [`CycleOutput::channels`] and
    /// [`SubstepFrame::channels`], with names, units and which one is its noise signal;
    /// records label them so (default: none). Declared once, the same for every instance.
    fn signals(&self) -> &'static Signals {
        &Signals::NONE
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

/// The refusal of a drive whose waveforms (`traits`) the motor cannot read, or `None` when
/// the pair works: names the motor, the drive (`drive_name`, its plugin name) and what the
/// motor reads instead (the shapes it reads, or one electrode at a time). The key is the
/// axis' `drive` table.
pub fn mismatch(
    motor: &dyn MotorModel,
    traits: &WaveformTraits,
    drive_name: &str,
) -> Option<ParamError> {
    if motor.accepts(traits) {
        return None;
    }
    let one_electrode = |shape: WaveShape| WaveformTraits {
        shape,
        both_electrodes: false,
    };
    let message = if !motor.accepts(&one_electrode(traits.shape)) {
        let readable: Vec<&str> = [WaveShape::Sine, WaveShape::Sawtooth { rise_fraction: 0.9 }]
            .into_iter()
            .filter(|&s| motor.accepts(&one_electrode(s)))
            .map(WaveShape::name)
            .collect();
        format!(
            "drive `{drive_name}` emits {} waveforms, which motor `{}` cannot read; it reads {}: choose a drive that emits one of them",
            traits.shape.name(),
            motor.typetag_name(),
            readable.join(", ")
        )
    } else {
        format!(
            "drive `{drive_name}` excites both electrodes at once, which motor `{}` cannot read (it drives one electrode at a time): choose a one-electrode drive or a motor that reads both (resonant_plate)",
            motor.typetag_name()
        )
    };
    Some(ParamError::new("drive", message))
}
