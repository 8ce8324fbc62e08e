//! The conventional single-source drive of a PILine-type resonant-plate motor (MODEL.md §5):
//! one electrode, chosen by the sign of the effort, driven at the main resonance f1, which
//! excites the oblique 45° mode (paper, Sec. II, Fig. 8(a)).
//!
//! Stage file:
//!
//! ```toml
//! drive = { type = "single_source", f1_hz = 156000.0 }
//! ```
#![warn(missing_docs)]

use resodrive_core::{ParamError, Real};
use resodrive_drive::{
    DriveScheme, ModeDirection, ServoClock, Tone, Waveform, electrode_for, sanitize_amplitude,
    sanitize_effort,
};

/// Called by the facade so the linker keeps this crate and its typetag registration.
#[inline(never)]
pub fn link() {}

/// Single-source drive: electrode by sign(u) ([`Electrode::Forward`](resodrive_drive::Electrode::Forward) for u ≥ 0) and one
/// oblique tone ([`ModeDirection::OBLIQUE`]) at f1 with amplitude `a1 = |u| · a_max`.
///
/// The waveform always holds exactly one tone (amplitude 0 at u = 0), so a motor that
/// keeps one resonator per tone index sees a fixed layout.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SingleSource {
    /// Drive frequency f1 [Hz]: the motor's main (oblique) resonance, typically
    /// 155e3–160e3 Hz for a PILine motor (the paper simulates 160 kHz, Sec. II-D).
    pub f1_hz: Real,
    /// Phase φ1 of the tone at absolute time t = 0 [rad] (default 0).
    #[serde(default)]
    pub phase_rad: Real,
}

impl SingleSource {
    /// A single-source drive at `f1_hz` [Hz], phase 0.
    pub fn new(f1_hz: Real) -> Self {
        Self {
            f1_hz,
            phase_rad: 0.0,
        }
    }
}

resodrive_core::register_plugin_schema!("drive", "single_source", SingleSource);

#[typetag::serde(name = "single_source")]
impl DriveScheme for SingleSource {
    fn waveform(
        &mut self,
        effort: Real,
        _cycle: u64,
        _clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform {
        let u = sanitize_effort(effort);
        let a_max = sanitize_amplitude(max_amplitude_n);
        let mut waveform = Waveform::silent();
        waveform.electrode = electrode_for(u);
        waveform.push(Tone {
            amplitude_n: u.abs() * a_max,
            frequency_hz: self.f1_hz,
            phase_rad: self.phase_rad,
            mode: ModeDirection::OBLIQUE,
        });
        waveform
    }

    fn max_frequency_hz(&self, _clock: &ServoClock) -> Real {
        self.f1_hz
    }

    fn validate(&self, _clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("f1_hz", self.f1_hz)?;
        ParamError::finite("phase_rad", self.phase_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_drive::Electrode;

    #[test]
    fn electrode_and_amplitude() {
        let clock = ServoClock::new(20e3, 256);
        let mut s = SingleSource::new(156e3);
        let w = s.waveform(-0.4, 3, &clock, 20.0);
        assert_eq!(w.electrode, Electrode::Reverse);
        assert_eq!(w.tones().len(), 1);
        assert!((w.tones()[0].amplitude_n - 8.0).abs() < 1e-12);
        let w = s.waveform(0.0, 3, &clock, 20.0);
        assert_eq!(w.electrode, Electrode::Forward);
        assert_eq!(w.tones()[0].amplitude_n, 0.0);
        let w = s.waveform(Real::NAN, 3, &clock, 20.0);
        assert_eq!(w.tones()[0].amplitude_n, 0.0);
    }

    #[test]
    fn validation() {
        let clock = ServoClock::new(20e3, 256);
        assert!(SingleSource::new(156e3).validate(&clock).is_ok());
        let e = SingleSource::new(-1.0).validate(&clock).unwrap_err();
        assert_eq!(e.key, "f1_hz");
        let e = SingleSource::new(Real::NAN).validate(&clock).unwrap_err();
        assert_eq!(e.key, "f1_hz");
    }
}
