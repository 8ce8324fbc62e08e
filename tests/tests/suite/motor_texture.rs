//! Friction variability (MODEL.md §2): texture along the travel, seeded scatter, and a dead
//! zone that is not direction-symmetric.

use crate::motor_support;

use motor_support::{ALIGNED_HZ, CREST_PHASE_RAD, Frames, Rig, one_tone};
use resodrive::core::{Electrode, ModeDirection, Real};
use resodrive::motor::{MotorModel, ResonantPlate};

const MU_S: Real = 0.3;
const PRELOAD_N: Real = 10.0; // Table I

fn varied(texture: Real, scatter: Real) -> ResonantPlate {
    let mut m = ResonantPlate::default();
    m.texture_amplitude = texture;
    m.texture_wavelength_m = 50e-6;
    m.scatter = scatter;
    m.scatter_length_m = 100e-6;
    m
}

fn profile(motor: &ResonantPlate) -> Vec<Real> {
    (0..2000)
        .map(|i| motor.friction_factor(i as Real * 7.3e-6 - 5e-3, 1.0))
        .collect()
}

#[test]
fn same_seed_same_profile_other_seed_other_profile() {
    let mut a = varied(0.05, 0.1);
    let mut b = varied(0.05, 0.1);
    a.reset(7);
    b.reset(7);
    assert_eq!(profile(&a), profile(&b));
    let first = profile(&a);
    b.reset(8);
    let other = profile(&b);
    let diff = first
        .iter()
        .zip(&other)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, Real::max);
    assert!(
        diff > 0.05,
        "seeds 7 and 8 give nearly the same profile: {diff}"
    );
    // Resetting again with the first seed restores it.
    b.reset(7);
    assert_eq!(profile(&b), first);
}

#[test]
fn scatter_has_the_requested_spread_and_texture_its_amplitude() {
    let mut m = varied(0.0, 0.1);
    m.reset(3);
    // One full period of the scatter profile (1024 correlation lengths), finely sampled.
    let n = 100_000;
    let period = 1024.0 * 100e-6;
    let values: Vec<Real> = (0..n)
        .map(|i| m.friction_factor(i as Real * period / n as Real, 1.0) - 1.0)
        .collect();
    let mean = values.iter().sum::<Real>() / n as Real;
    let rms = (values.iter().map(|v| v * v).sum::<Real>() / n as Real).sqrt();
    assert!(mean.abs() < 1e-3, "{mean}");
    assert!((rms / 0.1 - 1.0).abs() < 0.01, "{rms}");
    // Smooth: neighbours 10 µm apart (0.1 L) are strongly correlated (exp(−0.01) ≈ 0.99).
    let step = (10e-6 / (period / n as Real)) as usize;
    let corr = values
        .iter()
        .zip(&values[step..])
        .map(|(a, b)| a * b)
        .sum::<Real>()
        / ((n - step) as Real * rms * rms);
    assert!(corr > 0.97, "correlation at 0.1 L: {corr}");

    let mut t = varied(0.05, 0.0);
    t.reset(3);
    let texture: Vec<Real> = (0..5000)
        .map(|i| t.friction_factor(i as Real * 1e-7, 1.0) - 1.0)
        .collect();
    let max = texture.iter().copied().fold(Real::NEG_INFINITY, Real::max);
    let min = texture.iter().copied().fold(Real::INFINITY, Real::min);
    assert!(
        (max - 0.05).abs() < 1e-4 && (min + 0.05).abs() < 1e-4,
        "[{min}, {max}]"
    );
}

/// Breakaway amplitude of an oblique tone on `electrode` (ramped by 1e-4 of the nominal
/// breakaway per cycle).
fn breakaway_amplitude(motor: ResonantPlate, electrode: Electrode, seed: u64) -> Real {
    let mut rig = Rig::new(motor, MU_S, 0.2, seed);
    let nominal = 2.0 * PRELOAD_N * MU_S / (1.0 + MU_S);
    for k in 0..20_000 {
        let a = nominal * (0.7 + 1e-4 * k as Real);
        let mut frames = Frames::default();
        rig.cycle_with(
            &one_tone(
                a,
                ALIGNED_HZ,
                CREST_PHASE_RAD,
                ModeDirection::OBLIQUE,
                electrode,
            ),
            &mut frames,
        );
        if frames.0.iter().any(|f| f.velocity_m_s != 0.0) {
            return a;
        }
    }
    panic!("no breakaway");
}

#[test]
fn direction_asymmetry_shifts_the_breakaway_per_direction() {
    let asym = 0.2;
    let mut motor = ResonantPlate::default();
    motor.direction_asymmetry = asym;
    let forward = breakaway_amplitude(motor.clone(), Electrode::Forward, 1);
    let backward = breakaway_amplitude(motor, Electrode::Reverse, 1);
    // F ≥ μs(1 ± a)(2F_p − F)  ⇒  F = 2F_p μ'/(1 + μ'), μ' = μs(1 ± a) (eqs. 2, 4).
    let expect = |mu: Real| 2.0 * PRELOAD_N * mu / (1.0 + mu);
    let (ef, eb) = (expect(MU_S * (1.0 + asym)), expect(MU_S * (1.0 - asym)));
    println!(
        "breakaway forward {forward:.4} N (expect {ef:.4}), backward {backward:.4} N (expect {eb:.4})"
    );
    assert!((forward / ef - 1.0).abs() < 2e-3);
    assert!((backward / eb - 1.0).abs() < 2e-3);
    let symmetric_f = breakaway_amplitude(ResonantPlate::default(), Electrode::Forward, 1);
    let symmetric_b = breakaway_amplitude(ResonantPlate::default(), Electrode::Reverse, 1);
    assert!((symmetric_f - symmetric_b).abs() < 1e-12);
}

#[test]
fn texture_moves_the_breakaway_along_the_travel() {
    // The slider sits at x = 0 where the seeded texture has some value T(0): breakaway
    // follows μs(1 + T(0)).
    let mut motor = varied(0.1, 0.0);
    motor.reset(11);
    let level = motor.friction_factor(0.0, 1.0);
    assert!(
        (level - 1.0).abs() > 0.01,
        "pick a seed where the texture is not ≈ 0 at x = 0: {level}"
    );
    let measured = breakaway_amplitude(motor, Electrode::Forward, 11);
    let mu = MU_S * level;
    let expect = 2.0 * PRELOAD_N * mu / (1.0 + mu);
    assert!(
        (measured / expect - 1.0).abs() < 2e-3,
        "{measured} vs {expect}"
    );
}
