//! The substep evaluator (rotation recurrence re-anchored every servo cycle) against a
//! double-double reference: the documented bound `(12 + 6n)·2⁻⁵³` per unit phasor holds over
//! one cycle of 256 substeps, for many tones and cycle starts up to an hour into a run; and
//! the phase is continuous from one cycle to the next.

use resodrive::drive::{ModeDirection, ServoClock, Tone, Waveform, WaveformEvaluator};
use std::f64::consts::{PI, TAU};

const U: f64 = f64::EPSILON / 2.0; // unit roundoff 2^-53

/// The documented bound on each component of a unit phasor after `n` steps (|φ| ≤ π).
fn bound(n: usize) -> f64 {
    (12.0 + 6.0 * n as f64) * U
}

/// What the reference itself may be off by: 1 ulp of libm's sin/cos (≤ 2u) and the
/// first-order correction's remainder (~u²).
const REFERENCE_ERROR: f64 = 2.0 * U;

/// 2π − TAU: the part of 2π that the f64 constant misses.
const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(sin, cos)` of the phase of (f, φ) at the exact time t0 + n·dt: f·t carried in
/// double-double, whole cycles removed, 2π·cycles + φ formed in double-double, and the low
/// part applied to first order (error ≤ REFERENCE_ERROR).
fn reference_sin_cos(f: f64, phi: f64, t0: f64, dt: f64, n: usize) -> (f64, f64) {
    let (p, pe) = two_prod(f, t0);
    let (q, qe) = two_prod(f, dt);
    let (m, me) = two_prod(n as f64, q);
    let (s, se) = two_sum(p - p.floor(), m - m.floor());
    let cycles_lo = pe + me + n as f64 * qe + se;
    let (cycles_hi, cycles_lo) = two_sum(s - s.floor(), cycles_lo);
    let (a, ae) = two_prod(TAU, cycles_hi);
    let ae = ae + TAU_LO * cycles_hi + TAU * cycles_lo;
    let (theta, theta_e) = two_sum(a, phi);
    let theta_lo = theta_e + ae;
    let (sin, cos) = theta.sin_cos();
    (sin + cos * theta_lo, cos - sin * theta_lo)
}

/// A small deterministic generator (no dependency): uniform in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn recurrence_stays_within_the_documented_bound_over_one_cycle() {
    let clock = ServoClock::new(20e3, 256);
    let h = clock.substep_s();
    let n_sub = clock.substeps as usize;
    let mut rng = Lcg(0x5eed);
    let mut eval = WaveformEvaluator::new();
    let mut worst_ratio: f64 = 0.0;
    let mut worst_error: f64 = 0.0;
    let mut worst_anchor: f64 = 0.0;
    for case in 0..2000 {
        // Cycle starts from 0 to an hour; tones 100–320 kHz (≥ 16 substeps per period).
        let k = if case < 20 {
            case as u64
        } else {
            (rng.next() * 72e6) as u64
        };
        let t0 = clock.cycle_start_s(k);
        let mut waveform = Waveform::silent();
        for _ in 0..4 {
            waveform.push(Tone {
                amplitude_n: 1.0,
                frequency_hz: 100e3 + 220e3 * rng.next(),
                phase_rad: PI * (2.0 * rng.next() - 1.0),
                mode: ModeDirection::OBLIQUE,
            });
        }
        assert!(clock.min_substeps_for(waveform.max_frequency_hz()) <= clock.substeps);
        eval.anchor(&waveform, t0, h);
        for n in 0..=n_sub {
            for osc in eval.tones() {
                let tone = osc.tone();
                let (s, c) = reference_sin_cos(tone.frequency_hz, tone.phase_rad, t0, h, n);
                let error = (osc.sin() - s).abs().max((osc.cos() - c).abs());
                let tolerance = bound(n) + REFERENCE_ERROR;
                assert!(
                    error <= tolerance,
                    "k {k} n {n} f {} Hz: error {error:e} > {tolerance:e}",
                    tone.frequency_hz
                );
                worst_error = worst_error.max(error);
                worst_ratio = worst_ratio.max(error / tolerance);
                worst_anchor = worst_anchor.max(if n == 0 { error } else { 0.0 });
            }
            eval.advance();
        }
    }
    // The bound is not vacuous: the recurrence does accumulate rounding, but stays below it.
    assert!(worst_error > 0.0);
    println!(
        "worst |error| {worst_error:e} ({:.1} u; bound at n = 256: {:e}); at the anchor {:.1} u; worst error/tolerance {worst_ratio:.3}",
        worst_error / U,
        bound(256),
        worst_anchor / U
    );
}

#[test]
fn mode_forces_follow_the_tones() {
    // w_x and w_y from `next` are the per-tone values summed along the mode directions.
    let clock = ServoClock::new(20e3, 256);
    let mut waveform = Waveform::silent();
    waveform.push(Tone {
        amplitude_n: 12.0,
        frequency_hz: 156e3,
        phase_rad: 0.2,
        mode: ModeDirection::OBLIQUE,
    });
    waveform.push(Tone {
        amplitude_n: 5.0,
        frequency_hz: 176e3,
        phase_rad: 0.2,
        mode: ModeDirection::TANGENTIAL,
    });
    let t0 = clock.cycle_start_s(12_345);
    let mut eval = WaveformEvaluator::new();
    eval.anchor(&waveform, t0, clock.substep_s());
    for n in 0..256 {
        let [a, b] = eval.tones() else {
            panic!("two tones")
        };
        let expected_x = a.value_n() + b.value_n();
        let expected_y = a.value_n();
        let (wx, wy) = eval.next();
        assert_eq!(wx, expected_x, "n {n}");
        assert_eq!(wy, expected_y, "n {n}");
        // and each tone is a·sin of the exact phase within the bound
        let s = reference_sin_cos(156e3, 0.2, t0, clock.substep_s(), n).0;
        assert!((wy - 12.0 * s).abs() <= 12.0 * (bound(n) + REFERENCE_ERROR));
    }
}

#[test]
fn phase_is_continuous_across_servo_cycles() {
    // The last sample of cycle k advanced once more lands on t_k + N·h, the next cycle's
    // anchor t_{k+1} up to the rounding of the two times; the values agree to the bound
    // plus that time mismatch (computed exactly) times the tone's rate.
    let clock = ServoClock::new(20e3, 256);
    let h = clock.substep_s();
    let mut waveform = Waveform::silent();
    waveform.push(Tone {
        amplitude_n: 1.0,
        frequency_hz: 157_123.5,
        phase_rad: 1.0,
        mode: ModeDirection::OBLIQUE,
    });
    let mut eval = WaveformEvaluator::new();
    let mut next = WaveformEvaluator::new();
    for k in (0..20_000u64).step_by(37) {
        let t_k = clock.cycle_start_s(k);
        let t_next = clock.cycle_start_s(k + 1);
        eval.anchor(&waveform, t_k, h);
        for _ in 0..clock.substeps {
            eval.advance();
        }
        next.anchor(&waveform, t_next, h);
        let (end, endc) = (eval.tones()[0].sin(), eval.tones()[0].cos());
        let (start, startc) = (next.tones()[0].sin(), next.tones()[0].cos());
        let (s, e) = two_sum(t_k, clock.substeps as f64 * h); // N·h exact (N a power of two)
        let mismatch_s = ((s - t_next) + e).abs();
        let tolerance = bound(256) + bound(0) + TAU * 157_123.5 * mismatch_s;
        assert!(
            (end - start).abs() <= tolerance && (endc - startc).abs() <= tolerance,
            "k {k}: {end} vs {start}"
        );
    }
}
