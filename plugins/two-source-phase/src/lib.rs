//! The two-source drive of a PILine-type resonant-plate motor, after the paper's ref. [38]
//! (Stiebel et al., WO 2016091443 A1): both electrodes are driven at once at the main
//! resonance f1, and the controller's effort sets the phase difference between them (and the
//! balance of their magnitudes). "In the case of two source driving, both the magnitude and
//! phase difference can be used as the control parameters. The driving concept is
//! implemented precisely at the nonlinear region of friction; however, the motor efficiency
//! deteriorates due to the higher voltages input to both the electrodes. Furthermore, the
//! issue of acoustic noise at low velocities is not eliminated." (paper, Sec. I).
//!
//! Stage file:
//!
//! ```toml
//! drive = { type = "two_source_phase", f1_hz = 156000.0 }
//! # every key: f1_hz, phase_rad = 0, phase_span_rad = π/2, amplitude_balance = 1,
//! # level_at_zero_effort = 1
//! ```
//!
//! # The tip's ellipse
//!
//! Electrode A excites the oblique mode `d_A = (1, 1)`, electrode B its mirror image
//! `d_B = (−1, 1)` (tangential x along the slider, normal y with `y > 0` lifting the tip,
//! MODEL.md §2). Two tones at one frequency, `a_A sin θ` on A and `a_B sin(θ + φ)` on B, move
//! the tip (per unit compliance) along
//!
//! ```text
//! u_x = a_A sin θ − a_B sin(θ + φ) = Im(X e^{iθ}),   X = a_A − a_B e^{iφ}
//! u_y = a_A sin θ + a_B sin(θ + φ) = Im(Y e^{iθ}),   Y = a_A + a_B e^{iφ}
//! ```
//!
//! an ellipse. For equal amplitudes a: `u_x = −2a sin(φ/2) cos(θ + φ/2)`,
//! `u_y = 2a cos(φ/2) sin(θ + φ/2)`: axes along x and y, semi-axes `2a|sin(φ/2)|` and
//! `2a|cos(φ/2)|`, turning one way for `sin φ > 0` and the other for `sin φ < 0`. It
//! degenerates to a line at φ = 0 (pure normal hammering) and at φ = π (pure tangential
//! rubbing). The tip presses hardest where `u_y` is lowest, at `θ = −π/2 − arg Y`; its
//! tangential velocity there is `ω Im(X Ȳ)/|Y|`, and
//!
//! ```text
//! Im(X Ȳ) = −2 a_A a_B sin φ,    Re(X Ȳ) = a_A² − a_B²
//! ```
//!
//! so the thrust a friction contact takes from the tip (the motor's `tip` contact) follows
//! `−sin φ`: it changes sign where the ellipse degenerates, continuously, with no electrode
//! switch. The paper's force model (eq. 2, the `lumped` contact in every reading) reads the
//! push from the magnitudes instead (`(|A| − |B|)/π` averaged, or `Re(X Ȳ)/(π|Y|)`), in
//! which the phase only sets the unloading `|Y|`. Hence both inputs, as ref. [38] has them:
//!
//! # Effort → (amplitudes, phase)
//!
//! With `u` the effort in [−1, 1], `β = amplitude_balance`, `L0 = level_at_zero_effort`,
//! `φ_s = phase_span_rad` and `a_max` the motor's full-voltage amplitude:
//!
//! ```text
//! L(u)  = L0 + (1 − L0)|u|                  common level
//! a_A   = a_max L(u) (1 + βu)/(1 + β)       tone 0, electrode A, phase φ0 = phase_rad
//! a_B   = a_max L(u) (1 − βu)/(1 + β)       tone 1, electrode B, phase φ0 + φ(u)
//! φ(u)  = −φ_s u                            B lags A for u > 0: Im(X Ȳ) > 0, forward
//! ```
//!
//! Both signs push the same way for every u: `a_A − a_B = 2β a_max L u/(1 + β)` and
//! `−sin φ(u) = sin(φ_s u)`, odd and increasing in u for `φ_s ≤ π/2`. At u = 0 the two tones
//! are equal and in phase: the tip hammers normally and pushes neither way. With β = 1 full
//! effort is the single-source drive on one electrode (`a_A = a_max`, `a_B = 0` at u = 1);
//! with β = 0 the magnitudes stay equal and only the phase steers (no push at all in the
//! paper's force model: use it with the `tip` contact).
#![warn(missing_docs)]

use resodrive_core::{ParamError, Real};
use resodrive_drive::{
    DriveScheme, Electrode, ModeDirection, ServoClock, Tone, Waveform, sanitize_amplitude,
    sanitize_effort,
};
use std::f64::consts::FRAC_PI_2;

/// Called by the facade so the linker keeps this crate and its typetag registration.
#[inline(never)]
pub fn link() {}

/// Two-source phase drive: tone 0 on electrode A ([`Electrode::Forward`]) and tone 1 on
/// electrode B ([`Electrode::Reverse`]), both oblique ([`ModeDirection::OBLIQUE`], electrode B
/// mirroring it) at f1, for every effort (the layout never changes: no electrode switch at
/// reversal). [`Waveform::electrode`] stays [`Electrode::Forward`]. The mapping is in the
/// crate docs; phases are relative to absolute time t = 0, so continuous across cycles.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TwoSourcePhase {
    /// Drive frequency f1 of both electrodes [Hz]: the motor's main (oblique) resonance,
    /// typically 155e3–160e3 Hz for a PILine motor.
    pub f1_hz: Real,
    /// Phase φ0 of electrode A's tone at absolute time t = 0 [rad] (default 0; finite).
    #[serde(default)]
    pub phase_rad: Real,
    /// Phase difference at full effort φ_s [rad], in [0, π/2] (default π/2: at |u| = 1
    /// electrode B's tone lags (u > 0) or leads (u < 0) A's by a quarter period, where
    /// `|sin φ|` peaks). Larger spans would fold the handedness back (`sin φ` falls past
    /// π/2) and are refused. Not from the paper.
    #[serde(default = "default_phase_span")]
    pub phase_span_rad: Real,
    /// β in [0, 1]: how far the effort unbalances the two magnitudes (default 1: full effort
    /// is one electrode alone at full voltage; 0: equal magnitudes, phase only). Not from
    /// the paper, which names magnitude and phase as the control inputs without numbers.
    #[serde(default = "default_balance")]
    pub amplitude_balance: Real,
    /// L0 in [0, 1]: the common level at zero effort as a share of full voltage (default 1:
    /// both electrodes stay at their full share however small the effort, the efficiency
    /// cost the paper names); the level rises linearly to 1 at |u| = 1. Not from the paper.
    #[serde(default = "default_level")]
    pub level_at_zero_effort: Real,
}

fn default_phase_span() -> Real {
    FRAC_PI_2
}
fn default_balance() -> Real {
    1.0
}
fn default_level() -> Real {
    1.0
}

/// Amplitudes and phase difference of one effort.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoSourceCommand {
    /// Electrode A's tone amplitude a_A [N].
    pub amplitude_a_n: Real,
    /// Electrode B's tone amplitude a_B [N].
    pub amplitude_b_n: Real,
    /// Phase of B's tone minus A's, φ(u) [rad].
    pub phase_difference_rad: Real,
}

impl TwoSourcePhase {
    /// A two-source phase drive at `f1_hz` [Hz] with every other key at its default.
    pub fn new(f1_hz: Real) -> Self {
        Self {
            f1_hz,
            phase_rad: 0.0,
            phase_span_rad: default_phase_span(),
            amplitude_balance: default_balance(),
            level_at_zero_effort: default_level(),
        }
    }

    /// The amplitudes [N] and phase difference [rad] for `effort` (clamped to [−1, 1]; NaN
    /// is 0) and full-voltage amplitude `max_amplitude_n` [N] (the crate docs' mapping).
    pub fn command(&self, effort: Real, max_amplitude_n: Real) -> TwoSourceCommand {
        let u = sanitize_effort(effort);
        let a_max = sanitize_amplitude(max_amplitude_n);
        let beta = self.amplitude_balance;
        let level = self.level_at_zero_effort + (1.0 - self.level_at_zero_effort) * u.abs();
        let share = a_max * level / (1.0 + beta);
        TwoSourceCommand {
            amplitude_a_n: share * (1.0 + beta * u),
            amplitude_b_n: share * (1.0 - beta * u),
            phase_difference_rad: -self.phase_span_rad * u,
        }
    }
}

resodrive_core::register_plugin_schema!("drive", "two_source_phase", TwoSourcePhase);

#[typetag::serde(name = "two_source_phase")]
impl DriveScheme for TwoSourcePhase {
    fn waveform(
        &mut self,
        effort: Real,
        _cycle: u64,
        _clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform {
        let command = self.command(effort, max_amplitude_n);
        let mut waveform = Waveform::silent();
        waveform.electrode = Electrode::Forward;
        waveform.push_on(
            Electrode::Forward,
            Tone {
                amplitude_n: command.amplitude_a_n,
                frequency_hz: self.f1_hz,
                phase_rad: self.phase_rad,
                mode: ModeDirection::OBLIQUE,
            },
        );
        waveform.push_on(
            Electrode::Reverse,
            Tone {
                amplitude_n: command.amplitude_b_n,
                frequency_hz: self.f1_hz,
                phase_rad: self.phase_rad + command.phase_difference_rad,
                mode: ModeDirection::OBLIQUE,
            },
        );
        waveform
    }

    fn drives_both_electrodes(&self) -> bool {
        true
    }

    fn max_frequency_hz(&self, _clock: &ServoClock) -> Real {
        self.f1_hz
    }

    fn validate(&self, _clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("f1_hz", self.f1_hz)?;
        ParamError::finite("phase_rad", self.phase_rad)?;
        ParamError::in_range("phase_span_rad", self.phase_span_rad, 0.0, FRAC_PI_2)?;
        ParamError::in_range("amplitude_balance", self.amplitude_balance, 0.0, 1.0)?;
        ParamError::in_range("level_at_zero_effort", self.level_at_zero_effort, 0.0, 1.0)
    }
}

/// `Im(X Ȳ)` of the crate docs for a command [N²]: the handedness of the tip's ellipse,
/// positive where the tip moves forward at its deepest press (ψ = 0).
pub fn handedness_n2(command: &TwoSourceCommand) -> Real {
    -2.0 * command.amplitude_a_n * command.amplitude_b_n * command.phase_difference_rad.sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    const A_MAX_N: Real = 20.0;

    fn clock() -> ServoClock {
        ServoClock::new(20e3, 256)
    }

    #[test]
    fn layout_does_not_change_through_reversal() {
        let mut d = TwoSourcePhase::new(156e3);
        for &u in &[-1.0, -0.3, -1e-9, 0.0, 1e-9, 0.3, 1.0] {
            let w = d.waveform(u, 5, &clock(), A_MAX_N);
            assert_eq!(w.electrode, Electrode::Forward, "u = {u}");
            assert_eq!(w.tones().len(), 2, "u = {u}");
            assert_eq!(w.tone_electrode(0), Electrode::Forward, "u = {u}");
            assert_eq!(w.tone_electrode(1), Electrode::Reverse, "u = {u}");
            assert!(w.drives_both_electrodes(), "u = {u}");
            for t in w.tones() {
                assert_eq!(t.frequency_hz, 156e3);
                assert_eq!(t.mode, ModeDirection::OBLIQUE);
            }
        }
    }

    #[test]
    fn defaults_mapping() {
        let d = TwoSourcePhase::new(156e3);
        // u = 0: equal halves (β = 1, L0 = 1), in phase: no handedness.
        let c = d.command(0.0, A_MAX_N);
        assert_eq!(c.amplitude_a_n, 10.0);
        assert_eq!(c.amplitude_b_n, 10.0);
        assert_eq!(c.phase_difference_rad, 0.0);
        assert_eq!(handedness_n2(&c), 0.0);
        // u = 1: electrode A alone at full voltage, B a quarter period behind.
        let c = d.command(1.0, A_MAX_N);
        assert_eq!(c.amplitude_a_n, 20.0);
        assert_eq!(c.amplitude_b_n, 0.0);
        assert!((c.phase_difference_rad + FRAC_PI_2).abs() < 1e-15);
        // u = −0.5: B carries 15 N, A 5 N, B leads by π/4.
        let c = d.command(-0.5, A_MAX_N);
        assert!((c.amplitude_a_n - 5.0).abs() < 1e-12);
        assert!((c.amplitude_b_n - 15.0).abs() < 1e-12);
        assert!((c.phase_difference_rad - FRAC_PI_2 / 2.0).abs() < 1e-15);
        // NaN effort: the u = 0 command.
        assert_eq!(d.command(Real::NAN, A_MAX_N), d.command(0.0, A_MAX_N));
    }

    #[test]
    fn both_inputs_push_the_same_way_and_grow_with_effort() {
        // Over a fine grid, with a span and balance that are not the defaults: the magnitude
        // difference and the ellipse's handedness are odd in u and rise strictly on (−1, 1).
        let mut d = TwoSourcePhase::new(156e3);
        d.amplitude_balance = 0.4;
        d.level_at_zero_effort = 0.6;
        d.phase_span_rad = 1.2;
        let n = 2000;
        let mut last: Option<(Real, Real)> = None;
        for i in 0..=n {
            let u = -1.0 + 2.0 * i as Real / n as Real;
            let c = d.command(u, A_MAX_N);
            let (m, h) = (c.amplitude_a_n - c.amplitude_b_n, handedness_n2(&c));
            let mirror = d.command(-u, A_MAX_N);
            assert!((m + (mirror.amplitude_a_n - mirror.amplitude_b_n)).abs() < 1e-12);
            assert!((h + handedness_n2(&mirror)).abs() < 1e-9);
            if let Some((m0, h0)) = last {
                assert!(m > m0, "magnitude difference not rising at u = {u}");
                assert!(h > h0, "handedness not rising at u = {u}: {h0} -> {h}");
            }
            last = Some((m, h));
        }
    }

    #[test]
    fn phases_are_absolute() {
        // The same effort gives the same tones in every cycle: the phases belong to t = 0.
        let mut d = TwoSourcePhase::new(156e3);
        d.phase_rad = 0.25;
        let a = d.waveform(0.4, 0, &clock(), A_MAX_N);
        let b = d.waveform(0.4, 987_654, &clock(), A_MAX_N);
        assert_eq!(a, b);
        assert_eq!(a.tones()[0].phase_rad, 0.25);
        assert!((a.tones()[1].phase_rad - (0.25 - 0.4 * FRAC_PI_2)).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_key() {
        let ok = TwoSourcePhase::new(156e3);
        assert!(ok.validate(&clock()).is_ok());
        type Spoil = fn(&mut TwoSourcePhase);
        let cases: [(&str, Spoil); 6] = [
            ("f1_hz", |d| d.f1_hz = 0.0),
            ("phase_rad", |d| d.phase_rad = Real::INFINITY),
            ("phase_span_rad", |d| d.phase_span_rad = 2.0),
            ("phase_span_rad", |d| d.phase_span_rad = -0.1),
            ("amplitude_balance", |d| d.amplitude_balance = 1.5),
            ("level_at_zero_effort", |d| {
                d.level_at_zero_effort = Real::NAN
            }),
        ];
        for (key, spoil) in cases {
            let mut d = ok.clone();
            spoil(&mut d);
            assert_eq!(d.validate(&clock()).unwrap_err().key, key);
        }
    }
}
