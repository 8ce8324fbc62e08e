//! The dual-source dual-frequency (DSDF) drive, the paper's proposal (Sec. III, MODEL.md §5).
//!
//! Both electrodes are driven: the first source at f1 excites the main oblique mode; the
//! second, at f2 = f1 + f_servo, excites a tangential mode (paper, Fig. 11(b)). Because the
//! frequency difference equals the servo rate, the tangential force `w_x` is a beat whose
//! envelope `|a1 e^{iθ1(t)} + a2 e^{iθ2(t)}|` peaks at the start of every servo cycle and
//! falls to `|a1 − a2|` halfway through it ("their phase differences are zero, the slider
//! force exceeds the static friction force level as soon as the servo cycle begins",
//! Sec. III, Fig. 13). At high effort the modulation depth fades to zero and the drive
//! becomes single-source ("at high speed DSDF becomes single-source", MODEL.md §5).
//!
//! Stage file:
//!
//! ```toml
//! drive = { type = "dsdf", f1_hz = 156000.0 }   # f2 = f1 + servo rate, depth 1
//! ```
#![warn(missing_docs)]

use resodrive_core::{ParamError, Real};
use resodrive_drive::{
    DriveScheme, ModeDirection, ServoClock, Tone, Waveform, electrode_for, sanitize_amplitude,
    sanitize_effort,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Called by the facade so the linker keeps this crate and its typetag registration.
#[inline(never)]
pub fn link() {}

/// Relative tolerance of the synchronization check `f2 − f1 = f_servo` (relative to
/// f_servo): far below any physical mistuning, far above the rounding of `f1 + f_servo`.
pub const SYNC_RELATIVE_TOLERANCE: Real = 1e-12;

/// How the modulation depth falls between `depth_fade_start_effort` and
/// `depth_fade_end_effort`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DepthFade {
    /// Straight line from full depth to 0 (a kink in the thrust curve at both ends).
    #[default]
    Linear,
    /// `3r² − 2r³` (smoothstep): zero slope at both ends, no kink in the thrust curve.
    Smoothstep,
}

/// DSDF drive: electrode by sign(u) ([`Electrode::Forward`](resodrive_drive::Electrode::Forward) for u ≥ 0); tone 0 oblique
/// ([`ModeDirection::OBLIQUE`]) at f1 with `a1 = |u|·a_max`; tone 1 tangential
/// ([`ModeDirection::TANGENTIAL`]) at f2 with `a2 = depth(|u|)·a1`.
///
/// Phases (relative to absolute time t = 0, so continuous across cycles):
/// `φ1 = phase_rad`, `φ2 = phase_rad + second_phase_rad`. The beat phase is then
/// `θ2(t) − θ1(t) = 2π (f2 − f1) t + second_phase_rad`; with `f2 − f1 = f_servo` it is
/// `2πk + second_phase_rad` at every cycle start `t_k = k/f_servo`, so for
/// `second_phase_rad = 0` the envelope is at its maximum `a1 + a2` exactly at every t_k.
/// An unsynchronized drive (`allow_unsynchronized = true`) keeps the same phases: it is
/// aligned at t = 0 and its envelope peak drifts through the servo cycle at `f2 − f1 − f_servo`.
///
/// `depth(|u|) = modulation_depth` for `|u| ≤ depth_fade_start_effort`, 0 for
/// `|u| ≥ depth_fade_end_effort` (there the drive is single-source), in between falling
/// along `depth_fade_shape`. The waveform always holds both tones (a2 may be 0), in this
/// order, so a motor that keeps one resonator per tone index sees a fixed layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Dsdf {
    /// Main drive frequency f1 [Hz] (oblique mode), typically 155e3–160e3 Hz.
    pub f1_hz: Real,
    /// Second frequency f2 [Hz] (tangential mode). Default `f1_hz + servo rate`
    /// (176 kHz for f1 = 156 kHz at 20 kHz); anything else is refused unless
    /// `allow_unsynchronized = true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f2_hz: Option<Real>,
    /// Phase φ1 of the f1 tone at t = 0 [rad] (default 0).
    #[serde(default)]
    pub phase_rad: Real,
    /// Modulation depth a2/a1 at low effort, in [0, 1] (default 1: the envelope falls to
    /// zero mid-cycle; the paper's two sources have equal waveforms, Fig. 13).
    #[serde(default = "default_modulation_depth")]
    pub modulation_depth: Real,
    /// Effort |u| up to which the depth is full, in [0, 1] (default 0.5; not from the paper,
    /// which gives no number: half of full voltage, so the low-speed range is pure DSDF).
    #[serde(default = "default_fade_start")]
    pub depth_fade_start_effort: Real,
    /// Effort |u| from which the depth is 0 and the drive single-source, in
    /// [`depth_fade_start_effort`, 1] (default 0.8; not from the paper). Equal to the start
    /// gives a step; 1 together with a start of 1 never fades.
    #[serde(default = "default_fade_end")]
    pub depth_fade_end_effort: Real,
    /// Shape of the fade: `"linear"` (default) or `"smoothstep"`.
    #[serde(default)]
    pub depth_fade_shape: DepthFade,
    /// Phase of the tangential tone relative to the beat alignment [rad] (default 0: the
    /// envelope peaks at every cycle start). A value ψ moves the peak to `t_k − ψ/(2π f_servo)`.
    #[serde(default)]
    pub second_phase_rad: Real,
    /// Accept `f2 − f1 ≠ f_servo` (default false: refused, the envelope would drift).
    #[serde(default)]
    pub allow_unsynchronized: bool,
}

fn default_modulation_depth() -> Real {
    1.0
}
fn default_fade_start() -> Real {
    0.5
}
fn default_fade_end() -> Real {
    0.8
}

impl Dsdf {
    /// A synchronized DSDF drive at `f1_hz` with every other key at its default.
    pub fn new(f1_hz: Real) -> Self {
        Self {
            f1_hz,
            f2_hz: None,
            phase_rad: 0.0,
            modulation_depth: default_modulation_depth(),
            depth_fade_start_effort: default_fade_start(),
            depth_fade_end_effort: default_fade_end(),
            depth_fade_shape: DepthFade::Linear,
            second_phase_rad: 0.0,
            allow_unsynchronized: false,
        }
    }

    /// The second frequency f2 [Hz]: `f2_hz` if given, else `f1_hz + servo rate`.
    #[inline]
    pub fn f2_hz(&self, clock: &ServoClock) -> Real {
        self.f2_hz.unwrap_or(self.f1_hz + clock.servo_rate_hz)
    }

    /// Modulation depth a2/a1 at effort `effort` (its magnitude is used; clamped to [0, 1]).
    pub fn depth_at(&self, effort: Real) -> Real {
        let x = sanitize_effort(effort).abs();
        let (start, end) = (self.depth_fade_start_effort, self.depth_fade_end_effort);
        let fade = if x <= start {
            1.0
        } else if x >= end {
            0.0
        } else {
            let r = (end - x) / (end - start);
            match self.depth_fade_shape {
                DepthFade::Linear => r,
                DepthFade::Smoothstep => r * r * (3.0 - 2.0 * r),
            }
        };
        self.modulation_depth * fade
    }
}

resodrive_core::register_plugin_schema!("drive", "dsdf", Dsdf);

#[typetag::serde(name = "dsdf")]
impl DriveScheme for Dsdf {
    fn waveform(
        &mut self,
        effort: Real,
        _cycle: u64,
        clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform {
        let u = sanitize_effort(effort);
        let a_max = sanitize_amplitude(max_amplitude_n);
        let a1 = u.abs() * a_max;
        let mut waveform = Waveform::silent();
        waveform.electrode = electrode_for(u);
        waveform.push(Tone {
            amplitude_n: a1,
            frequency_hz: self.f1_hz,
            phase_rad: self.phase_rad,
            mode: ModeDirection::OBLIQUE,
        });
        waveform.push(Tone {
            amplitude_n: self.depth_at(u) * a1,
            frequency_hz: self.f2_hz(clock),
            phase_rad: self.phase_rad + self.second_phase_rad,
            mode: ModeDirection::TANGENTIAL,
        });
        waveform
    }

    fn max_frequency_hz(&self, clock: &ServoClock) -> Real {
        self.f1_hz.max(self.f2_hz(clock))
    }

    fn validate(&self, clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("f1_hz", self.f1_hz)?;
        if let Some(f2) = self.f2_hz {
            ParamError::positive("f2_hz", f2)?;
        }
        ParamError::finite("phase_rad", self.phase_rad)?;
        ParamError::finite("second_phase_rad", self.second_phase_rad)?;
        ParamError::in_range("modulation_depth", self.modulation_depth, 0.0, 1.0)?;
        ParamError::in_range(
            "depth_fade_start_effort",
            self.depth_fade_start_effort,
            0.0,
            1.0,
        )?;
        ParamError::in_range(
            "depth_fade_end_effort",
            self.depth_fade_end_effort,
            self.depth_fade_start_effort,
            1.0,
        )
        .map_err(|e| {
            ParamError::new(
                e.key,
                format!("{} (from depth_fade_start_effort to 1)", e.message),
            )
        })?;
        let servo_hz = clock.servo_rate_hz;
        let f2 = self.f2_hz(clock);
        let difference = f2 - self.f1_hz;
        let synchronized =
            (difference - servo_hz).abs() <= SYNC_RELATIVE_TOLERANCE * servo_hz.abs();
        if !synchronized && !self.allow_unsynchronized {
            return Err(ParamError::new(
                "f2_hz",
                format!(
                    "must be f1_hz + servo rate = {required} Hz so that the beat peaks at every servo-cycle \
                     start (got {f2} Hz: f2 − f1 = {difference} Hz, servo rate {servo_hz} Hz); omit f2_hz \
                     to get {required} Hz, or set allow_unsynchronized = true",
                    required = self.f1_hz + servo_hz
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_drive::Electrode;

    #[test]
    fn layout_and_amplitudes() {
        let clock = ServoClock::new(20e3, 256);
        let mut d = Dsdf::new(156e3);
        let w = d.waveform(-0.2, 7, &clock, 20.0);
        assert_eq!(w.electrode, Electrode::Reverse);
        let [t1, t2] = w.tones() else {
            panic!("two tones expected")
        };
        assert_eq!(t1.mode, ModeDirection::OBLIQUE);
        assert_eq!(t2.mode, ModeDirection::TANGENTIAL);
        assert!((t1.amplitude_n - 4.0).abs() < 1e-12);
        assert!((t2.amplitude_n - 4.0).abs() < 1e-12);
        assert_eq!(t2.frequency_hz, 176e3);
        assert_eq!(d.max_frequency_hz(&clock), 176e3);
    }

    #[test]
    fn fade_shapes() {
        let mut d = Dsdf::new(156e3);
        d.depth_fade_start_effort = 0.4;
        d.depth_fade_end_effort = 0.8;
        assert_eq!(d.depth_at(0.4), 1.0);
        assert!((d.depth_at(0.6) - 0.5).abs() < 1e-12);
        assert_eq!(d.depth_at(-0.8), 0.0);
        d.depth_fade_shape = DepthFade::Smoothstep;
        assert!((d.depth_at(0.5) - (0.75f64.powi(2) * (3.0 - 1.5))).abs() < 1e-12);
        d.depth_fade_start_effort = 1.0;
        d.depth_fade_end_effort = 1.0;
        assert_eq!(d.depth_at(1.0), 1.0);
    }
}
