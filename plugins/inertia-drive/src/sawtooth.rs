//! The `sawtooth` drive scheme: a slow rise and a fast fall of the stack voltage.

use resodrive_core::{ParamError, Real, WaveShape};
use resodrive_drive::{
    DriveScheme, Electrode, ModeDirection, ServoClock, Tone, Waveform, sanitize_effort,
    tone_phase_rad,
};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Sawtooth drive of an inertia (stick-slip) motor, registered as `type = "sawtooth"`.
///
/// The stack voltage swings about the middle of its rated range along a sawtooth
/// ([`WaveShape::Sawtooth`]) of `frequency_hz` that rises during `rise_fraction` of each
/// period and falls during the rest. Effort u ∈ [−1, 1] sets the swing, `|u| · peak_voltage_v`
/// peak to peak, and its sign the direction: for u < 0 the wave is inverted (slow fall, fast
/// rise: rise fraction 1 − r, phase + π), so the waveform is `u · a · s_r(θ)` and continuous
/// in u through 0. The tone amplitude is `|u| · a_max · peak_voltage_v / rated_voltage_v`
/// with a_max the motor's force amplitude at the full rated swing.
///
/// The phase is a function of absolute time (continuous across servo cycles); a sawtooth
/// period usually spans several servo cycles (2 kHz: ten 50 µs cycles). With
/// `hold_per_period = true` (the default) the effort is latched once per sawtooth period, at
/// the servo-cycle start nearest the middle of the fast phase, where the wave crosses zero:
/// a new amplitude then never makes the stack jump during the slow phase (a jump of Δd
/// there shakes element and stuck slider at the loaded resonance and makes the slider slip
/// where it should stick). When a period is shorter than a servo cycle the effort is taken
/// every cycle.
///
/// ```toml
/// drive = { type = "sawtooth", frequency_hz = 2000.0, rise_fraction = 0.9,
///           peak_voltage_v = 100.0, rated_voltage_v = 100.0 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Sawtooth {
    /// Sawtooth frequency f [Hz] (inertia drives: 0.1–20 kHz, typically 1–5 kHz).
    pub frequency_hz: Real,
    /// Share r of each period spent on the slow (stick) phase, in (0.5, 1) (typical 0.8–0.95).
    pub rise_fraction: Real,
    /// Peak-to-peak voltage swing at |u| = 1 [V] (≤ `rated_voltage_v`).
    pub peak_voltage_v: Real,
    /// Voltage range over which the motor's free stroke / blocked force is given [V]
    /// (PICMA stacks: 100 V, or 120 V).
    pub rated_voltage_v: Real,
    /// Phase φ at absolute time t = 0 [rad] (default 0: the wave starts at zero, rising).
    #[serde(default)]
    pub phase_rad: Real,
    /// Latch the effort once per period, mid fall (default true); false: every servo cycle.
    #[serde(default = "default_hold")]
    pub hold_per_period: bool,
    #[serde(skip)]
    held: Held,
}

fn default_hold() -> bool {
    true
}

/// The latched effort.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Held {
    effort: Real,
    primed: bool,
}

impl Sawtooth {
    /// A sawtooth at `frequency_hz` [Hz] with rise fraction `rise_fraction`, full rated swing.
    pub fn new(frequency_hz: Real, rise_fraction: Real) -> Self {
        Self {
            frequency_hz,
            rise_fraction,
            peak_voltage_v: 100.0,
            rated_voltage_v: 100.0,
            phase_rad: 0.0,
            hold_per_period: true,
            held: Held::default(),
        }
    }

    /// Duration of the fast phase T_f = (1 − r)/f [s].
    pub fn fall_time_s(&self) -> Real {
        (1.0 - self.rise_fraction) / self.frequency_hz
    }

    /// Whether servo cycle `cycle` takes a new effort (see the type's doc).
    fn takes_effort(&self, cycle: u64, clock: &ServoClock) -> bool {
        let per_cycle = self.frequency_hz * clock.servo_period_s();
        if !self.hold_per_period || per_cycle >= 1.0 || !self.held.primed {
            return true;
        }
        // Period fraction at the cycle start, shifted so the fall's zero crossing (p = 1/2)
        // sits at the middle of the window [0, f·T_servo): exactly one cycle start per period
        // falls in it, since consecutive starts are f·T_servo apart.
        let p = tone_phase_rad(
            self.frequency_hz,
            self.phase_rad,
            clock.cycle_start_s(cycle),
        ) / TAU;
        let q = (p - 0.5 + 0.5 * per_cycle).rem_euclid(1.0);
        q < per_cycle
    }
}

resodrive_core::register_plugin_schema!("drive", "sawtooth", Sawtooth);

#[typetag::serde(name = "sawtooth")]
impl DriveScheme for Sawtooth {
    fn waveform(
        &mut self,
        effort: Real,
        cycle: u64,
        clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform {
        if self.takes_effort(cycle, clock) {
            self.held = Held {
                effort: sanitize_effort(effort),
                primed: true,
            };
        }
        let u = self.held.effort;
        let a_max = if max_amplitude_n.is_finite() {
            max_amplitude_n.max(0.0)
        } else {
            0.0
        };
        let amplitude_n = u.abs() * a_max * self.peak_voltage_v / self.rated_voltage_v;
        let r = self.rise_fraction;
        let mut waveform = Waveform::silent();
        let (electrode, rise_fraction, phase_rad) = if u >= 0.0 {
            (Electrode::Forward, r, self.phase_rad)
        } else {
            // −s_r(θ) = s_{1−r}(θ + π): the same wave inverted.
            (Electrode::Reverse, 1.0 - r, self.phase_rad + PI)
        };
        waveform.electrode = electrode;
        waveform.shape = WaveShape::Sawtooth { rise_fraction };
        waveform.push(Tone {
            amplitude_n,
            frequency_hz: self.frequency_hz,
            phase_rad,
            mode: ModeDirection::TANGENTIAL,
        });
        waveform
    }

    /// A sawtooth of rise fraction r (1 − r for a negative effort, the same wave inverted).
    fn shape(&self) -> WaveShape {
        WaveShape::Sawtooth {
            rise_fraction: self.rise_fraction,
        }
    }

    /// `f / (1 − r)`: a tone as fast as the fall, so the engine's 16 substeps per carrier
    /// period become 16 substeps per fall.
    fn max_frequency_hz(&self, _clock: &ServoClock) -> Real {
        self.frequency_hz / (1.0 - self.rise_fraction)
    }

    fn validate(&self, _clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("frequency_hz", self.frequency_hz)?;
        if !(self.rise_fraction > 0.5 && self.rise_fraction < 1.0) {
            return Err(ParamError::new(
                "rise_fraction",
                format!(
                    "must be within (0.5, 1): the slow phase is the longer one (reverse with the effort's sign), got {}",
                    self.rise_fraction
                ),
            ));
        }
        ParamError::positive("rated_voltage_v", self.rated_voltage_v)?;
        ParamError::positive("peak_voltage_v", self.peak_voltage_v)?;
        if self.peak_voltage_v > self.rated_voltage_v {
            return Err(ParamError::new(
                "peak_voltage_v",
                format!(
                    "must be ≤ rated_voltage_v ({} V): the linear stack model holds within the rated range, got {}",
                    self.rated_voltage_v, self.peak_voltage_v
                ),
            ));
        }
        ParamError::finite("phase_rad", self.phase_rad)
    }

    fn reset(&mut self) {
        self.held = Held::default();
    }
}
