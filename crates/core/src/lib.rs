//! The shared vocabulary of resodrive.
//!
//! Everything inside the simulator is SI and `f64` ([`Real`]): 25 mm of travel at 1 nm
//! is 2.5e7 steps, beyond what `f32` resolves. Names that cross an API carry their unit
//! (`_m`, `_s`, `_hz`, `_n`, `_kg`); people-facing output uses nm, µm and mm/s.
#![warn(missing_docs)]

mod clock;
mod error;
pub mod input;
pub mod schema;
mod trace;
mod waveform;

pub use clock::ServoClock;
pub use error::{Error, InputError, ParamError, Validate};
pub use trace::{
    AxisFrame, Channel, ChannelValues, MAX_CHANNELS, Signals, SubstepFrame, TraceSink,
};
pub use waveform::{
    Electrode, MAX_TONES, ModeDirection, Tone, WaveShape, Waveform, WaveformTraits,
};

/// What every plugin is, whatever its family (friction law, drive scheme, controller, motor
/// family): debuggable, sendable between threads, and clonable behind a `Box<dyn …>` (a stage
/// is cloned per axis and per batch member). Every `Clone + Debug + Send + Sync` type is a
/// plugin: there is nothing to write but `#[derive(Clone, Debug)]`. Each family's trait names
/// `Plugin` as its supertrait and adds only the methods that are its job; its boxes clone
/// through [`dyn_clone::clone_trait_object!`].
pub trait Plugin: dyn_clone::DynClone + std::fmt::Debug + Send + Sync {}

impl<T: Clone + std::fmt::Debug + Send + Sync> Plugin for T {}

/// Re-exported so a plugin family's crate clones its boxes without its own dependency.
pub use dyn_clone;

/// The one floating-point type of the simulator (SI units throughout).
pub type Real = f64;

/// Where an axis should be at one servo instant: position, velocity and acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Setpoint {
    /// Commanded position [m].
    pub position_m: Real,
    /// Commanded velocity [m/s] (typical 1e-6 to 1e-3 in the paper's experiments).
    pub velocity_m_s: Real,
    /// Commanded acceleration [m/s²].
    pub acceleration_m_s2: Real,
}

/// Mechanical state of one axis' moving part (slider and everything it carries).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisState {
    /// Joint position along the axis [m] (or [rad] for a rotary axis).
    pub position_m: Real,
    /// Joint velocity [m/s] (or [rad/s]).
    pub velocity_m_s: Real,
}
