//! Breakaway of the lumped resonant-plate motor: the tone amplitude at which the slider starts
//! to move (eqs. 2 and 4) and its acceleration right after breakaway (eq. 7), plus the
//! ratchet of the signed reading of eq. 2.

use crate::motor_support;

use motor_support::{Frames, Rig, oblique};
use resodrive::core::Real;
use resodrive::motor::{NormalLoad, ResonantPlate};

const MU_S: Real = 0.3;
const MU_D: Real = 0.2; // Table I
const PRELOAD_N: Real = 10.0; // Table I

/// Ramps the carrier amplitude by `step` (relative to the breakaway force) per cycle from
/// `start`, and returns (amplitude of the first sliding cycle, acceleration in the first
/// sliding substep, that substep's drive force and normal load).
fn ramp_to_breakaway(motor: ResonantPlate, start: Real, step: Real) -> (Real, Real, Real, Real) {
    let mut rig = Rig::new(motor, MU_S, MU_D, 1);
    let breakaway = 2.0 * PRELOAD_N * MU_S / (1.0 + MU_S); // eqs. 2, 4
    for k in 0..10_000 {
        let amplitude = breakaway * (start + step * k as Real);
        let mut frames = Frames::default();
        rig.cycle_with(&oblique(amplitude), &mut frames);
        if let Some(f) = frames.0.iter().find(|f| f.velocity_m_s != 0.0) {
            return (
                amplitude,
                f.acceleration_m_s2,
                f.drive_force_n,
                f.normal_load_n,
            );
        }
    }
    panic!("no breakaway");
}

#[test]
fn acceleration_right_after_breakaway_matches_eq7() {
    let (amplitude, accel, force, normal) = ramp_to_breakaway(ResonantPlate::default(), 0.98, 1e-4);
    let mass = 0.3;
    let breakaway = 2.0 * PRELOAD_N * MU_S / (1.0 + MU_S);
    let eq7 = 2.0 * PRELOAD_N * (MU_S - MU_D) / ((1.0 + MU_S) * mass);
    println!(
        "breakaway at a = {amplitude:.5} N (eq. 2/4: {breakaway:.5} N); F_acx = {force:.5} N, N = {normal:.5} N"
    );
    println!(
        "acceleration {accel:.5} m/s² vs eq. 7 {eq7:.5} m/s² ({:+.3} %)",
        100.0 * (accel / eq7 - 1.0)
    );
    assert!(
        (amplitude / breakaway - 1.0).abs() < 2e-3,
        "breakaway amplitude {amplitude} vs {breakaway}"
    );
    assert!(
        (accel / eq7 - 1.0).abs() < 0.02,
        "acceleration {accel} vs eq. 7 {eq7}"
    );
    // eq. 2 at breakaway: N = 2F_p − F_acy with F_acy = F_acx (45° mode).
    assert!((normal - (2.0 * PRELOAD_N - force)).abs() < 1e-12);
}

#[test]
fn signed_reading_breaks_away_forward_at_the_same_level() {
    let mut motor = ResonantPlate::default();
    motor.normal_load = NormalLoad::Signed;
    let (amplitude, accel, _, _) = ramp_to_breakaway(motor, 0.98, 1e-4);
    let breakaway = 2.0 * PRELOAD_N * MU_S / (1.0 + MU_S);
    let eq7 = 2.0 * PRELOAD_N * (MU_S - MU_D) / ((1.0 + MU_S) * 0.3);
    assert!(
        (amplitude / breakaway - 1.0).abs() < 2e-3,
        "{amplitude} vs {breakaway}"
    );
    assert!((accel / eq7 - 1.0).abs() < 0.02, "{accel} vs {eq7}");
}

/// Signed eq. 2 is a ratchet: the tip pulls back while it presses, so backward slip needs
/// 2F_pμs/(1−μs) ≈ 8.57 N, forward only 2F_pμs/(1+μs) ≈ 4.62 N.
#[test]
fn signed_reading_is_a_ratchet() {
    let backward = 2.0 * PRELOAD_N * MU_S / (1.0 - MU_S);
    let run = |amplitude: Real| {
        let mut motor = ResonantPlate::default();
        motor.normal_load = NormalLoad::Signed;
        let mut rig = Rig::new(motor, MU_S, MU_D, 1);
        let mut min_v = Real::INFINITY;
        for _ in 0..40 {
            let mut frames = Frames::default();
            rig.cycle_with(&oblique(amplitude), &mut frames);
            min_v = frames
                .0
                .iter()
                .map(|f| f.velocity_m_s)
                .fold(min_v, Real::min);
        }
        (min_v, rig.state.position_m)
    };
    let (min_below, x_below) = run(0.9 * backward);
    let (min_above, _) = run(1.1 * backward);
    println!(
        "below backward breakaway: min v = {min_below:e}, x = {x_below:e}; above: min v = {min_above:e}"
    );
    assert!(x_below > 0.0, "moves forward");
    assert!(min_below >= 0.0, "never slips back below 2F_pμs/(1−μs)");
    assert!(min_above < 0.0, "slips back above 2F_pμs/(1−μs)");
}

/// The rectified reading never pulls: below breakaway nothing moves, above it the slider
/// only ever moves forward.
#[test]
fn rectified_reading_only_pushes() {
    let breakaway = 2.0 * PRELOAD_N * MU_S / (1.0 + MU_S);
    let mut rig = Rig::new(ResonantPlate::default(), MU_S, MU_D, 1);
    for _ in 0..20 {
        rig.cycle(&oblique(0.99 * breakaway));
    }
    assert_eq!(rig.state.position_m, 0.0);
    let mut min_v = Real::INFINITY;
    for _ in 0..20 {
        let mut frames = Frames::default();
        rig.cycle_with(&oblique(3.0 * breakaway), &mut frames);
        min_v = frames
            .0
            .iter()
            .map(|f| f.velocity_m_s)
            .fold(min_v, Real::min);
    }
    assert!(rig.state.position_m > 0.0);
    assert!(min_v >= 0.0);
}
