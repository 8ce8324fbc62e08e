use crate::Real;
use std::f64::consts::TAU;

/// Most tones a [`Waveform`] holds (fixed capacity: building one never allocates).
pub const MAX_TONES: usize = 4;

/// Direction of the vibrator mode a tone excites, as tip-force components per unit amplitude.
///
/// The main PILine mode at f1 is oblique (45°: `cx = cy = 1`); DSDF's second mode at f2 is
/// tangential only (`cx = 1, cy = 0`) (paper, Sec. III-B, Fig. 11).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModeDirection {
    /// Tangential component (along the slider) per unit amplitude.
    pub cx: Real,
    /// Normal component (towards the slider) per unit amplitude.
    pub cy: Real,
}

impl ModeDirection {
    /// The oblique 45° mode of a single-source PILine drive (`cx = cy = 1`).
    pub const OBLIQUE: Self = Self { cx: 1.0, cy: 1.0 };
    /// A purely tangential mode (`cx = 1, cy = 0`), DSDF's second mode.
    pub const TANGENTIAL: Self = Self { cx: 1.0, cy: 0.0 };
}

/// One sinusoidal excitation: `a · sin(2π f t + φ)` along a mode direction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tone {
    /// Tip-force amplitude a [N] (0 to a_max, typically 10–30 N for a PILine motor).
    pub amplitude_n: Real,
    /// Frequency f [Hz] (typical 150–160 kHz for the main mode).
    pub frequency_hz: Real,
    /// Phase φ [rad] at absolute time t = 0.
    pub phase_rad: Real,
    /// Direction of the excited mode.
    pub mode: ModeDirection,
}

impl Tone {
    /// Value of the tone at absolute time `t_s` [N along a unit mode].
    #[inline]
    pub fn value(&self, t_s: Real) -> Real {
        self.amplitude_n * (TAU * self.frequency_hz * t_s + self.phase_rad).sin()
    }

    /// Phase `2π f t + φ` at absolute time `t_s`, reduced to `[0, 2π)` with the
    /// integer number of cycles taken out exactly (good to ~1e-9 rad for t up to hours).
    #[inline]
    pub fn phase_at(&self, t_s: Real) -> Real {
        let cycles = self.frequency_hz * t_s;
        let frac = cycles - cycles.floor();
        (TAU * frac + self.phase_rad).rem_euclid(TAU)
    }
}

/// Which electrode is driven: it sets the direction the pusher pushes (s = ±1 in MODEL.md §2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Electrode {
    /// Electrode A: the pusher pushes towards +x (s = +1).
    #[default]
    Forward,
    /// Electrode B: the pusher pushes towards −x (s = −1).
    Reverse,
}

impl Electrode {
    /// The sign s = ±1 of the tangential push.
    #[inline]
    pub fn sign(self) -> Real {
        match self {
            Electrode::Forward => 1.0,
            Electrode::Reverse => -1.0,
        }
    }
}

/// The periodic shape every tone of a [`Waveform`] follows: a sine (the default, what
/// resonant motors are driven with) or a sawtooth (what inertia/stick-slip drives use).
///
/// A shape is a unit-amplitude periodic function of the tone phase θ = 2π f t + φ; a tone's
/// value is `a · shape(θ)`. Every shape starts at 0 and rises at θ = 0, like `sin`, so a
/// tone of zero phase starts from rest at t = 0. Motors that integrate sines with their own
/// oscillators (resonant modes) may ignore the shape; shape-aware motors read it from
/// [`Waveform::shape`] or through [`Waveform::mode_forces`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WaveShape {
    /// `sin θ`.
    #[default]
    Sine,
    /// A piecewise-linear sawtooth between −1 and +1 that rises during `rise_fraction` of
    /// each period and falls during the rest (0.5: a triangle; 0.9: a slow rise and a fast
    /// fall, the usual inertia-drive wave). With p = θ/2π mod 1 and r = `rise_fraction`:
    /// rising from 0 to 1 over p ∈ [0, r/2), falling from 1 to −1 over [r/2, 1 − r/2),
    /// rising from −1 to 0 over [1 − r/2, 1). The fall crosses zero at p = 1/2.
    Sawtooth {
        /// Share of the period spent rising, in (0, 1).
        rise_fraction: Real,
    },
}

/// What a drive scheme's waveforms are, as far as a motor must know to read them: the
/// shape of their tones and whether they use both electrodes at once. A stage checks the
/// pair once, at validation (`MotorModel::accepts`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaveformTraits {
    /// The periodic shape of every tone.
    pub shape: WaveShape,
    /// Whether tones go through both electrodes at once ([`Waveform::drives_both_electrodes`]).
    pub both_electrodes: bool,
}

impl WaveShape {
    /// The shape's name as a stage file spells it (`"sine"`, `"sawtooth"`).
    pub fn name(self) -> &'static str {
        match self {
            WaveShape::Sine => "sine",
            WaveShape::Sawtooth { .. } => "sawtooth",
        }
    }

    /// Value of the unit shape at phase `phase_rad` [rad] (any real; reduced mod 2π).
    #[inline]
    pub fn value(self, phase_rad: Real) -> Real {
        match self {
            WaveShape::Sine => phase_rad.sin(),
            WaveShape::Sawtooth { rise_fraction } => {
                let p = phase_rad / TAU;
                Self::sawtooth(p - p.floor(), rise_fraction)
            }
        }
    }

    /// The sawtooth at period fraction `p` ∈ [0, 1) with rise fraction `r` ∈ (0, 1)
    /// (see [`WaveShape::Sawtooth`]); `r` outside (0, 1) is clamped to keep it finite.
    #[inline]
    pub fn sawtooth(p: Real, r: Real) -> Real {
        let r = r.clamp(1e-9, 1.0 - 1e-9);
        let half = 0.5 * r;
        if p < half {
            p / half
        } else if p < 1.0 - half {
            1.0 - 2.0 * (p - half) / (1.0 - r)
        } else {
            -1.0 + (p - (1.0 - half)) / half
        }
    }
}

/// What a drive scheme applies to the motor during one servo cycle (zero-order hold):
/// a set of tones, the shape they follow and the driven electrode. Fixed capacity, `Copy`,
/// never allocates.
///
/// Every tone is applied through one electrode: [`Waveform::electrode`] unless the tone was
/// added with [`Waveform::push_on`], which names its own. A waveform whose tones use both
/// electrodes at once ([`Waveform::drives_both_electrodes`], e.g. a two-source drive) is
/// only for motors that say they read that (`MotorModel::accepts`, [`WaveformTraits`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waveform {
    tones: [Tone; MAX_TONES],
    len: usize,
    /// Per tone: the electrode it names, or `None` for [`Waveform::electrode`].
    tone_electrodes: [Option<Electrode>; MAX_TONES],
    /// The driven electrode (sign of the tangential push).
    pub electrode: Electrode,
    /// The periodic shape of every tone ([`WaveShape::Sine`] unless a drive says otherwise).
    pub shape: WaveShape,
}

impl Default for Waveform {
    fn default() -> Self {
        Self::silent()
    }
}

impl Waveform {
    const NO_TONE: Tone = Tone {
        amplitude_n: 0.0,
        frequency_hz: 0.0,
        phase_rad: 0.0,
        mode: ModeDirection { cx: 0.0, cy: 0.0 },
    };

    /// No tones: the motor is not excited.
    pub const fn silent() -> Self {
        Self {
            tones: [Self::NO_TONE; MAX_TONES],
            len: 0,
            tone_electrodes: [None; MAX_TONES],
            electrode: Electrode::Forward,
            shape: WaveShape::Sine,
        }
    }

    /// Adds a tone. Panics in debug builds beyond [`MAX_TONES`]; ignores it in release.
    #[inline]
    pub fn push(&mut self, tone: Tone) {
        debug_assert!(
            self.len < MAX_TONES,
            "a Waveform holds at most {MAX_TONES} tones"
        );
        if self.len < MAX_TONES {
            self.tones[self.len] = tone;
            self.tone_electrodes[self.len] = None;
            self.len += 1;
        }
    }

    /// Adds a tone applied through `electrode`, whatever [`Waveform::electrode`] says (a
    /// drive that excites both electrodes at once adds one tone on each). Panics in debug
    /// builds beyond [`MAX_TONES`]; ignores it in release.
    #[inline]
    pub fn push_on(&mut self, electrode: Electrode, tone: Tone) {
        let index = self.len;
        self.push(tone);
        if index < MAX_TONES {
            self.tone_electrodes[index] = Some(electrode);
        }
    }

    /// The electrode tone `index` is applied through: the one [`Waveform::push_on`] named,
    /// else [`Waveform::electrode`] (also for an index past the tones).
    #[inline]
    pub fn tone_electrode(&self, index: usize) -> Electrode {
        self.tone_electrodes
            .get(index)
            .copied()
            .flatten()
            .unwrap_or(self.electrode)
    }

    /// Whether the tones are applied through both electrodes at once.
    pub fn drives_both_electrodes(&self) -> bool {
        let mut used = [false; 2];
        for i in 0..self.len {
            used[usize::from(self.tone_electrode(i) == Electrode::Reverse)] = true;
        }
        used[0] && used[1]
    }

    /// The tones, in the order they were pushed.
    #[inline]
    pub fn tones(&self) -> &[Tone] {
        &self.tones[..self.len]
    }

    /// Mutable access to the tones (e.g. for a motor whose modes filter the amplitudes).
    #[inline]
    pub fn tones_mut(&mut self) -> &mut [Tone] {
        &mut self.tones[..self.len]
    }

    /// The highest tone frequency [Hz] (0 when silent): what the substep must resolve.
    pub fn max_frequency_hz(&self) -> Real {
        self.tones()
            .iter()
            .map(|t| t.frequency_hz)
            .fold(0.0, Real::max)
    }

    /// Signed mode displacement forces `(w_x, w_y)` at absolute time `t_s` [N]:
    /// `w_x = Σ cx_i a_i sin(2π f_i t + φ_i)`, `w_y = Σ cy_i a_i sin(…)` (MODEL.md §2);
    /// with a non-sine [`Waveform::shape`], `sin` is replaced by that shape.
    #[inline]
    pub fn mode_forces(&self, t_s: Real) -> (Real, Real) {
        let mut wx = 0.0;
        let mut wy = 0.0;
        for tone in self.tones() {
            let v = match self.shape {
                WaveShape::Sine => tone.value(t_s),
                shape => tone.amplitude_n * shape.value(tone.phase_at(t_s)),
            };
            wx += tone.mode.cx * v;
            wy += tone.mode.cy * v;
        }
        (wx, wy)
    }
}

#[cfg(test)]
mod shape_tests {
    use super::*;

    #[test]
    fn sawtooth_is_continuous_and_spans_minus_one_to_one() {
        for &r in &[0.5, 0.8, 0.9, 0.97] {
            let n = 100_000;
            let mut prev = WaveShape::sawtooth(0.0, r);
            assert_eq!(prev, 0.0);
            let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
            // The steepest slope is 2/(1 − r) per unit p: consecutive samples differ by at most that.
            let max_jump = 2.0 / (1.0 - r) / n as Real * (1.0 + 1e-9);
            for i in 1..=n {
                let p = i as Real / n as Real;
                let v = WaveShape::sawtooth(p - p.floor(), r);
                assert!((v - prev).abs() <= max_jump, "jump at p = {p}, r = {r}");
                lo = lo.min(v);
                hi = hi.max(v);
                prev = v;
            }
            assert!((hi - 1.0).abs() < 1e-4 && (lo + 1.0).abs() < 1e-4);
            assert!(
                (WaveShape::sawtooth(0.5, r)).abs() < 1e-12,
                "the fall crosses zero mid-period"
            );
        }
    }

    #[test]
    fn rise_lasts_the_rise_fraction() {
        let r = 0.9;
        // Rising slope 2/r per unit period, falling slope −2/(1 − r).
        let rise = (WaveShape::sawtooth(0.2, r) - WaveShape::sawtooth(0.1, r)) / 0.1;
        let fall = (WaveShape::sawtooth(0.52, r) - WaveShape::sawtooth(0.50, r)) / 0.02;
        assert!((rise - 2.0 / r).abs() < 1e-9);
        assert!((fall + 2.0 / (1.0 - r)).abs() < 1e-9);
    }

    #[test]
    fn sine_shape_keeps_mode_forces_unchanged() {
        let mut w = Waveform::silent();
        assert_eq!(w.shape, WaveShape::Sine);
        w.push(Tone {
            amplitude_n: 2.0,
            frequency_hz: 1000.0,
            phase_rad: 0.3,
            mode: ModeDirection::OBLIQUE,
        });
        let t = 1.234e-4;
        let expected = 2.0 * (TAU * 1000.0 * t + 0.3).sin();
        assert_eq!(w.mode_forces(t), (expected, expected));
        w.shape = WaveShape::Sawtooth { rise_fraction: 0.9 };
        let p = 1000.0 * t + 0.3 / TAU;
        let saw = 2.0 * WaveShape::sawtooth(p - p.floor(), 0.9);
        let (wx, wy) = w.mode_forces(t);
        assert!((wx - saw).abs() < 1e-12 && (wy - saw).abs() < 1e-12);
    }
}
