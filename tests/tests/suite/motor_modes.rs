//! Mode dynamics: each mode is a resonator (MODEL.md §2); a commanded amplitude builds and
//! dies away with τ = 2Q/ω_r; Q = 0 is the ideal instantaneous model.

use crate::motor_support;

use motor_support::{ALIGNED_HZ, CREST_PHASE_RAD, Frames, Rig, one_tone};
use resodrive::core::{Electrode, ModeDirection, Real, SubstepFrame, Waveform};
use resodrive::motor::{ModeResonance, ResonantPlate};
use std::f64::consts::TAU;

const AMPLITUDE_N: Real = 10.0;

fn motor_with(q: Real, resonance_hz: Real) -> ResonantPlate {
    let mut motor = ResonantPlate::default();
    motor.modes.oblique = ModeResonance {
        resonance_hz: Some(resonance_hz),
        q,
    };
    motor
}

/// The oblique tone at the mode's resonance, crest-aligned, on `electrode`.
fn aligned_tone(electrode: Electrode) -> Waveform {
    one_tone(
        AMPLITUDE_N,
        ALIGNED_HZ,
        CREST_PHASE_RAD,
        ModeDirection::OBLIQUE,
        electrode,
    )
}

/// Runs `on` cycles of the aligned oblique tone, then `off` silent cycles; returns all frames.
fn step_response(motor: ResonantPlate, on: usize, off: usize) -> (Vec<SubstepFrame>, Real) {
    let mut rig = Rig::new(motor, 0.3, 0.2, 1);
    let tone = aligned_tone(Electrode::Forward);
    let mut frames = Frames::default();
    for _ in 0..on {
        rig.cycle_with(&tone, &mut frames);
    }
    let t_off = rig.time_s();
    for _ in 0..off {
        rig.cycle_with(&Waveform::silent(), &mut frames);
    }
    (frames.0, t_off)
}

/// The crest of each carrier period: (time of the substep midpoint, F_acx there). At
/// resonance the envelope is real, so the crests sit on the first substep of each period
/// (the tone is crest-aligned: 32 substeps per period at 160 kHz).
fn crests(frames: &[SubstepFrame], h: Real) -> Vec<(Real, Real)> {
    frames
        .chunks(32)
        .map(|c| (c[0].t_s - 0.5 * h, c[0].drive_force_n))
        .collect()
}

/// First time the crest sequence crosses `level` (linear interpolation between crests).
/// The least and greatest drive force of `frames` [N].
fn force_range(frames: &[SubstepFrame]) -> (Real, Real) {
    frames
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), f| {
            (lo.min(f.drive_force_n), hi.max(f.drive_force_n))
        })
}

fn crossing_time(crests: &[(Real, Real)], level: Real, rising: bool) -> Real {
    for w in crests.windows(2) {
        let ((t0, a0), (t1, a1)) = (w[0], w[1]);
        let crossed = if rising {
            a0 < level && a1 >= level
        } else {
            a0 > level && a1 <= level
        };
        if crossed {
            return t0 + (level - a0) / (a1 - a0) * (t1 - t0);
        }
    }
    panic!("level {level} never crossed");
}

#[test]
fn amplitude_builds_and_decays_with_tau() {
    let q = 50.0;
    let motor = motor_with(q, ALIGNED_HZ);
    let tau = 2.0 * q / (TAU * ALIGNED_HZ);
    let h = motor_support::clock().substep_s();
    let (frames, t_off) = step_response(motor, 40, 40); // 40 cycles ≈ 20 τ each way
    let crests = crests(&frames, h);
    let rise = crossing_time(&crests, AMPLITUDE_N * (1.0 - (-1.0 as Real).exp()), true);
    // Before the switch-off the mode has settled (20 τ) at the command.
    let settled = crests
        .iter()
        .rev()
        .find(|(t, _)| *t < t_off)
        .map(|c| c.1)
        .unwrap_or(0.0);
    assert!(
        (settled / AMPLITUDE_N - 1.0).abs() < 1e-6,
        "settled at {settled}"
    );
    let after: Vec<(Real, Real)> = crests
        .iter()
        .copied()
        .filter(|(t, _)| *t >= t_off - 0.5 * h)
        .collect();
    let fall = crossing_time(&after, settled * (-1.0 as Real).exp(), false) - t_off;
    println!(
        "τ = 2Q/ω_r = {:.3} µs; rise to 1−1/e at {:.3} µs, fall to 1/e after {:.3} µs",
        tau * 1e6,
        rise * 1e6,
        fall * 1e6
    );
    assert!((rise / tau - 1.0).abs() < 0.01, "rise {rise} vs τ {tau}");
    assert!((fall / tau - 1.0).abs() < 0.01, "fall {fall} vs τ {tau}");
    // Several servo cycles to build (τ ≈ 2 cycles at Q = 50).
    assert!(tau > 1.5 * motor_support::clock().servo_period_s());
}

#[test]
fn q_zero_is_instant() {
    let (frames, t_off) = step_response(ResonantPlate::default(), 4, 4);
    let h = motor_support::clock().substep_s();
    let crests = crests(&frames, h);
    assert!(
        (crests[0].1 - AMPLITUDE_N).abs() < 1e-9,
        "first crest {}",
        crests[0].1
    );
    let after: Vec<&SubstepFrame> = frames.iter().filter(|f| f.t_s > t_off).collect();
    assert!(!after.is_empty());
    assert!(after.iter().all(|f| f.drive_force_n == 0.0));
}

/// Off resonance by Δ = σ = ω_r/(2Q) the steady amplitude is a/√2 (the resonator's
/// half-power point).
#[test]
fn detuned_mode_settles_at_the_resonator_gain() {
    let q = 50.0;
    let sigma_hz = ALIGNED_HZ / (2.0 * q) / TAU; // σ/2π at ω_r ≈ ω_d
    // Solve ω_r − ω_d = ω_r/(2Q) for ω_r.
    let resonance_hz = ALIGNED_HZ / (1.0 - 1.0 / (2.0 * q));
    assert!(resonance_hz - ALIGNED_HZ > sigma_hz);
    let motor = motor_with(q, resonance_hz);
    let mut rig = Rig::new(motor, 0.3, 0.2, 1);
    let tone = one_tone(
        AMPLITUDE_N,
        ALIGNED_HZ,
        0.3,
        ModeDirection::OBLIQUE,
        Electrode::Forward,
    );
    for _ in 0..60 {
        rig.cycle(&tone);
    }
    let envelope = rig.motor.mode_envelope_n(Electrode::Forward, 0);
    let expect = AMPLITUDE_N / (2.0 as Real).sqrt();
    assert!(
        (envelope / expect - 1.0).abs() < 1e-6,
        "{envelope} vs {expect}"
    );
    let mut frames = Frames::default();
    rig.cycle_with(&tone, &mut frames);
    let peak = frames
        .0
        .iter()
        .map(|f| f.drive_force_n)
        .fold(0.0, Real::max);
    // 32 samples per period see the crest to within 1 − cos(π/32) ≈ 0.5 %.
    assert!(
        peak <= expect * (1.0 + 1e-9) && peak > expect * 0.995,
        "{peak} vs {expect}"
    );
}

/// The mode's force is continuous across servo cycles (the recurrence is re-anchored on the
/// absolute phase), also when the tone's frequency changes or the drive switches electrode.
#[test]
fn force_is_continuous_across_cycles_and_frequency_changes() {
    let mut motor = motor_with(50.0, 155_000.0);
    motor.normal_load = resodrive::motor::NormalLoad::Signed; // w_x itself, not rectified
    let mut rig = Rig::new(motor, 0.3, 0.2, 1);
    let mut frames = Frames::default();
    for k in 0..30 {
        let f = if k < 15 { 155_000.0 } else { 156_000.0 };
        rig.cycle_with(
            &one_tone(
                AMPLITUDE_N,
                f,
                0.7,
                ModeDirection::OBLIQUE,
                Electrode::Forward,
            ),
            &mut frames,
        );
    }
    let h = rig.clock.substep_s();
    // |dF/dt| ≤ ω a (plus the slow envelope); one substep moves the force by at most ω a h.
    let bound = TAU * 156_000.0 * AMPLITUDE_N * h * 1.05;
    let worst = frames
        .0
        .windows(2)
        .map(|w| (w[1].drive_force_n - w[0].drive_force_n).abs())
        .fold(0.0, Real::max);
    assert!(frames.0.iter().all(|f| f.drive_force_n.is_finite()));
    assert!(worst < bound, "jump {worst} > {bound}");
}

/// Switching electrode with Q > 0: electrode A's mode rings down (still pushing forward)
/// while electrode B's builds (pushing backward). In the rectified model both pushers act in
/// the same half period, so the net push turns backward once B's envelope exceeds A's
/// (after τ ln 2).
#[test]
fn electrode_switch_rings_down_the_old_mode() {
    let mut rig = Rig::new(motor_with(50.0, ALIGNED_HZ), 0.3, 0.2, 1);
    for _ in 0..20 {
        rig.cycle(&aligned_tone(Electrode::Forward));
    }
    let mut frames = Frames::default();
    rig.cycle_with(&aligned_tone(Electrode::Reverse), &mut frames);
    let first_period = &frames.0[..32];
    let (min, max) = force_range(first_period);
    assert!(
        max > 0.5 * AMPLITUDE_N,
        "old mode still pushes forward: {max}"
    );
    // Both modes cross zero at the same instants (same tone, at resonance), where the two
    // rectified pushes are both ~1e-16 N and their difference is rounding of either sign.
    assert!(
        min >= -1e-12 * AMPLITUDE_N,
        "the net push is still forward: {min}"
    );
    let forward = rig.motor.mode_envelope_n(Electrode::Forward, 0);
    let reverse = rig.motor.mode_envelope_n(Electrode::Reverse, 0);
    let decay = (-rig.clock.servo_period_s() * TAU * ALIGNED_HZ / 100.0).exp();
    let built = AMPLITUDE_N * (1.0 - decay.powi(20)); // after 20 cycles of electrode A
    assert!((forward / (built * decay) - 1.0).abs() < 1e-9, "{forward}");
    assert!(
        (reverse / (AMPLITUDE_N * (1.0 - decay)) - 1.0).abs() < 1e-9,
        "{reverse}"
    );
    let reverse_tone = aligned_tone(Electrode::Reverse);
    rig.cycle(&reverse_tone);
    let mut frames = Frames::default();
    rig.cycle_with(&reverse_tone, &mut frames); // t = 3 T_servo = 150 µs > τ ln 2 ≈ 69 µs
    let (min, max) = force_range(&frames.0);
    assert!(
        max <= 1e-12 * AMPLITUDE_N && min < -0.5 * AMPLITUDE_N,
        "net push backward: [{min}, {max}]"
    );
}
