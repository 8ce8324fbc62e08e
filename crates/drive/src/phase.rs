//! Tones at absolute time, evaluated with their phase reduced exactly.
//!
//! A tone's phase is `θ(t) = 2π f t + φ` with `t` the absolute time since the start of the
//! run (MODEL.md §1). After a second at 175 kHz, `f·t` is ~1.75e5 cycles, and a plain
//! `f * t` in `f64` loses ~3e-11 cycles (2e-10 rad) to rounding; after an hour, 1e-6 rad.
//! [`tone_phase_rad`] takes the rounding error of the product back with a fused
//! multiply-add (`f·t = p + e` exactly), removes the whole cycles from `p` (exact) and
//! keeps only the fraction, so the phase is good to a few 1e-16·2π rad for any `t`. The
//! [`WaveformEvaluator`](crate::WaveformEvaluator) anchors itself with it at every servo
//! cycle start.

use resodrive_core::{Electrode, Real, Tone, WaveShape, Waveform};
use std::f64::consts::{PI, TAU};

/// Phase of a sinusoid of frequency `frequency_hz` [Hz] and phase `phase_rad` [rad] at
/// t = 0, at absolute time `t_s` [s]: `2π f t + φ` reduced to `[0, 2π)`.
///
/// Accurate to ~1e-15 rad for every finite `t_s` (the product `f·t` is split exactly into
/// its rounded value and its rounding error, and the whole cycles are removed before the
/// multiplication by 2π). Non-finite inputs give a non-finite result; the drive schemes
/// validate their frequencies and the servo engine's time is finite.
#[inline]
pub fn tone_phase_rad(frequency_hz: Real, phase_rad: Real, t_s: Real) -> Real {
    let cycles = frequency_hz * t_s;
    // Exact rounding error of the product (fma computes f·t − p with one rounding).
    let cycles_error = frequency_hz.mul_add(t_s, -cycles);
    // `cycles - floor(cycles)` is exact; adding the small error keeps ~1 ulp of 1.
    let fraction = (cycles - cycles.floor()) + cycles_error;
    (TAU * fraction + phase_rad).rem_euclid(TAU)
}

/// The same phase as [`tone_phase_rad`] (modulo 2π) in `(−2π, 2π)`, with less rounding:
/// the fraction of a cycle is taken in [−½, ½] and φ is wrapped to (−π, π], so each
/// rounding acts on a smaller number. Error ≤ ~10u (u = 2⁻⁵³) for |φ| ≤ π: 2π·¼u from the
/// fraction, ½u·2π·|frac| from the f64 value of 2π, 2u for 2π·frac, 4u for the sum.
#[inline]
pub(crate) fn centered_phase_rad(frequency_hz: Real, phase_rad: Real, t_s: Real) -> Real {
    let cycles = frequency_hz * t_s;
    let cycles_error = frequency_hz.mul_add(t_s, -cycles);
    // Exact (Sterbenz) for |cycles| ≥ ½; cycles itself below that.
    let fraction = (cycles - cycles.round()) + cycles_error;
    let phase = if phase_rad.abs() <= PI {
        phase_rad
    } else {
        wrap_pi(phase_rad)
    };
    TAU * fraction + phase
}

/// `(sin θ, cos θ)` of `tone` at absolute time `t_s` [s], θ = 2π f t + φ with the
/// whole cycles removed exactly (see [`tone_phase_rad`]); error ≤ ~12u for |φ| ≤ π.
#[inline]
pub fn tone_sin_cos(tone: &Tone, t_s: Real) -> (Real, Real) {
    centered_phase_rad(tone.frequency_hz, tone.phase_rad, t_s).sin_cos()
}

/// Value `a sin(2π f t + φ)` of `tone` at absolute time `t_s` [N along its unit mode],
/// with the accurate phase of [`tone_phase_rad`] (use it for references and for one-off
/// evaluations; the substep loop uses [`WaveformEvaluator`](crate::WaveformEvaluator)).
#[inline]
pub fn tone_value_n(tone: &Tone, t_s: Real) -> Real {
    tone.amplitude_n * tone_sin_cos(tone, t_s).0
}

/// Signed mode forces `(w_x, w_y)` [N] of `waveform` at absolute time `t_s` (MODEL.md §2):
/// `w_x = Σ cx_i a_i sin θ_i(t)`, `w_y = Σ cy_i a_i sin θ_i(t)`, with accurate phases;
/// `sin` is replaced by the waveform's [`WaveShape`] when it is not a sine.
pub fn mode_forces_at(waveform: &Waveform, t_s: Real) -> (Real, Real) {
    let mut wx = 0.0;
    let mut wy = 0.0;
    for tone in waveform.tones() {
        let value = match waveform.shape {
            WaveShape::Sine => tone_value_n(tone, t_s),
            shape => {
                tone.amplitude_n
                    * shape.value(centered_phase_rad(tone.frequency_hz, tone.phase_rad, t_s))
            }
        };
        wx += tone.mode.cx * value;
        wy += tone.mode.cy * value;
    }
    (wx, wy)
}

/// Beat envelope of the tangential (x) component at `t_s` [N]:
/// `|Σ cx_i a_i e^{iθ_i(t)}|`, the magnitude of the analytic signal of `w_x`.
///
/// For tones close in frequency (DSDF: f2 − f1 = f_servo ≪ f1) this is the slowly varying
/// envelope that `w_x(t)` touches once per carrier period (for sine tones; for another
/// [`WaveShape`] it is the envelope of the fundamentals): for two tones it is
/// `sqrt(a1² + a2² + 2 a1 a2 cos(θ2 − θ1))`, from `|a1 − a2|` to `a1 + a2`.
pub fn envelope_x_n(waveform: &Waveform, t_s: Real) -> Real {
    envelope(waveform, t_s, |tone| tone.mode.cx)
}

/// Beat envelope of the normal (y) component at `t_s` [N]: `|Σ cy_i a_i e^{iθ_i(t)}|`.
pub fn envelope_y_n(waveform: &Waveform, t_s: Real) -> Real {
    envelope(waveform, t_s, |tone| tone.mode.cy)
}

fn envelope(waveform: &Waveform, t_s: Real, component: impl Fn(&Tone) -> Real) -> Real {
    let (mut re, mut im) = (0.0, 0.0);
    for tone in waveform.tones() {
        let (s, c) = tone_sin_cos(tone, t_s);
        let a = component(tone) * tone.amplitude_n;
        re += a * c;
        im += a * s;
    }
    re.hypot(im)
}

/// Phase of tone `b` relative to tone `a` at `t_s`, `θ_b(t) − θ_a(t)`, wrapped to
/// `(−π, π]` [rad]. For DSDF this is the beat phase: 0 where the envelope peaks.
pub fn relative_phase_rad(a: &Tone, b: &Tone, t_s: Real) -> Real {
    let d = tone_phase_rad(b.frequency_hz, b.phase_rad, t_s)
        - tone_phase_rad(a.frequency_hz, a.phase_rad, t_s);
    wrap_pi(d)
}

/// `angle_rad` wrapped to `(−π, π]`.
#[inline]
pub fn wrap_pi(angle_rad: Real) -> Real {
    let r = angle_rad.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// Effort as the drive schemes use it: clamped to [−1, 1]; NaN or infinite effort is
/// treated as 0 (no drive) so that no NaN reaches the motor.
#[inline]
pub fn sanitize_effort(effort: Real) -> Real {
    if effort.is_finite() {
        effort.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// The full-voltage amplitude a_max [N] as the drive schemes use it: `max_amplitude_n`,
/// or 0 where it is negative or not finite, so that no NaN reaches the motor.
#[inline]
pub fn sanitize_amplitude(max_amplitude_n: Real) -> Real {
    if max_amplitude_n.is_finite() {
        max_amplitude_n.max(0.0)
    } else {
        0.0
    }
}

/// The electrode that drives the slider the way of effort `u`: [`Electrode::Forward`] for
/// u ≥ 0, [`Electrode::Reverse`] below.
#[inline]
pub fn electrode_for(u: Real) -> Electrode {
    if u >= 0.0 {
        Electrode::Forward
    } else {
        Electrode::Reverse
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_is_exact_where_the_product_is_exact() {
        // f·t is an exact integer plus a quarter: phase π/2.
        let f = 2.0_f64.powi(17); // 131072 Hz, a power of two: f·t is exact
        let t = 12345.25 / f;
        let phase = tone_phase_rad(f, 0.0, t);
        assert!((phase - PI / 2.0).abs() < 1e-15, "phase {phase}");
    }

    #[test]
    fn phase_is_accurate_at_large_times() {
        // t = 3600 s at 155 kHz: the naive phase is off by ~1e-6 rad; the split one is not.
        // Reference: f = 155e3 = 155 · 1000 and t = 3600 + 1/7 s; compute f·t with the
        // integer part removed analytically: 155e3 · (1/7) = 22142.857142..., fraction 6/7.
        let f = 155e3;
        let t: Real = 3600.0 + 1.0 / 7.0;
        // The stored t differs from 3600 + 1/7 by δ. `t − 3600` is exact (a multiple of
        // t's ulp 2^-41 below 1) and so is its difference from fl(1/7) (Sterbenz), hence δ
        // is known to |fl(1/7) − 1/7| ≤ 2^-56 s, i.e. f·δ to 2.2e-12 cycles (1.4e-11 rad).
        let tail = (t - 3600.0) - 1.0 / 7.0;
        let reference = (TAU * (6.0 / 7.0 + f * tail)).rem_euclid(TAU);
        let phase = tone_phase_rad(f, 0.0, t);
        assert!(
            (phase - reference).abs() < 1e-10,
            "phase {phase} reference {reference}"
        );
        let naive = (TAU * f * t).rem_euclid(TAU);
        // The naive product is visibly worse (this is why the split exists).
        assert!((naive - reference).abs() > (phase - reference).abs());
    }

    #[test]
    fn wrap_pi_range() {
        for &a in &[0.0, 1.0, -1.0, 3.5, -3.5, 100.0, -100.0, PI] {
            let w = wrap_pi(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-12);
        }
    }

    #[test]
    fn sanitize() {
        assert_eq!(sanitize_effort(Real::NAN), 0.0);
        assert_eq!(sanitize_effort(Real::INFINITY), 0.0);
        assert_eq!(sanitize_effort(2.0), 1.0);
        assert_eq!(sanitize_effort(-0.25), -0.25);
    }
}
