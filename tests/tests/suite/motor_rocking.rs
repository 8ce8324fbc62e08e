//! The vibrator's rocking mode (MODEL.md §3, eqs. 11–16): natural frequency from a
//! free-decay simulation against eq. 12, and its damping.

use crate::motor_support;

use motor_support::{Rig, oblique, omega_n_eq12};
use resodrive::core::{Real, Waveform};
use resodrive::motor::{MotorModel, ResonantPlate};

/// Pushes the slider for a few cycles (the net tip force rocks the vibrator), waits until the
/// slider is stuck again, then records θ at every servo-cycle end while nothing drives it.
fn free_decay(zeta: Real) -> (Vec<Real>, Real) {
    let mut motor = ResonantPlate::default();
    motor.rocking_damping_ratio = zeta;
    let mut rig = Rig::new(motor, 0.3, 0.2, 1);
    for _ in 0..4 {
        rig.cycle(&oblique(15.0));
    }
    let silent = Waveform::silent();
    while rig.state.velocity_m_s != 0.0 {
        rig.cycle(&silent);
    }
    let period = rig.clock.servo_period_s();
    // 0.4 s: ≈ 26 periods of the 65.8 Hz mode.
    let angles = (0..8000).map(|_| rig.cycle(&silent).channels[0]).collect();
    (angles, period)
}

/// Times of the zero crossings of a sampled signal (linear interpolation).
fn zero_crossings(x: &[Real], dt: Real) -> Vec<Real> {
    x.windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0] > 0.0) != (w[1] > 0.0))
        .map(|(i, w)| (i as Real + w[0] / (w[0] - w[1])) * dt)
        .collect()
}

#[test]
fn free_decay_frequency_matches_eq12() {
    let zeta = 0.02; // the default, not in the paper
    let (theta, dt) = free_decay(zeta);
    let crossings = zero_crossings(&theta, dt);
    assert!(crossings.len() > 40, "{} crossings", crossings.len());
    let half_periods = (crossings.len() - 1) as Real;
    let damped_period = 2.0 * (crossings[crossings.len() - 1] - crossings[0]) / half_periods;
    let omega_d = std::f64::consts::TAU / damped_period;
    let omega_n = omega_d / (1.0 - zeta * zeta).sqrt();
    let eq12 = omega_n_eq12();
    println!(
        "free decay: ω_d = {omega_d:.3} rad/s, ω_n = {omega_n:.3} rad/s; eq. 12: {eq12:.3} rad/s ({:+.4} %)",
        100.0 * (omega_n / eq12 - 1.0)
    );
    assert!((omega_n / eq12 - 1.0).abs() < 0.005);
    // The paper's value (Sec. II-D): ≈ 413 rad/s.
    assert!((omega_n / 413.0 - 1.0).abs() < 0.01);

    // Damping: successive positive peaks decay by exp(−2πζ/√(1−ζ²)).
    let peaks: Vec<Real> = theta
        .windows(3)
        .filter(|w| w[1] > w[0] && w[1] >= w[2] && w[1] > 0.0)
        .map(|w| w[1])
        .collect();
    let n = peaks.len() - 1;
    let zeta_measured = {
        let delta = (peaks[0] / peaks[n]).ln() / n as Real;
        delta / (4.0 * std::f64::consts::PI * std::f64::consts::PI + delta * delta).sqrt()
    };
    println!("log decrement over {n} periods: ζ = {zeta_measured:.5} (set {zeta})");
    assert!((zeta_measured / zeta - 1.0).abs() < 0.02);
}

#[test]
fn undamped_free_decay_keeps_its_amplitude() {
    let (theta, dt) = free_decay(0.0);
    let crossings = zero_crossings(&theta, dt);
    let omega = std::f64::consts::TAU
        / (2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as Real);
    assert!((omega / omega_n_eq12() - 1.0).abs() < 0.005, "{omega}");
    let first = theta[..400].iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    let last = theta[theta.len() - 400..]
        .iter()
        .fold(0.0, |m: Real, x| m.max(x.abs()));
    assert!(first > 0.0);
    assert!((last / first - 1.0).abs() < 1e-3, "{first} → {last}");
}

/// The reported tip velocity is the cycle mean of θ̇·l/2: its sum over cycles times T·2/l
/// gives back the angle.
#[test]
fn tip_velocity_integrates_to_the_angle() {
    let mut rig = Rig::new(ResonantPlate::default(), 0.3, 0.2, 1);
    let mut integral = 0.0;
    let mut angle = 0.0;
    for k in 0..200 {
        let w = if k < 4 {
            oblique(15.0)
        } else {
            Waveform::silent()
        };
        let out = rig.cycle(&w);
        integral += out.channels[1] * rig.clock.servo_period_s() * 2.0 / 0.025;
        angle = out.channels[0];
    }
    assert!(angle != 0.0);
    assert!(
        (integral - angle).abs() < 1e-12 * angle.abs().max(1e-12),
        "{integral} vs {angle}"
    );
}

#[test]
fn figures_report_eq12() {
    let motor = ResonantPlate::default();
    let law = resodrive::friction::Coulomb::new(0.3, 0.2, 0.0);
    let figures = motor.figures(0.3, &law);
    let get = |key: &str| {
        figures
            .iter()
            .find(|f| f.key == key)
            .map(|f| f.value)
            .unwrap_or(Real::NAN)
    };
    assert!((get("omega_n_rad_s") / omega_n_eq12() - 1.0).abs() < 1e-12);
    assert!((get("natural_frequency_hz") - omega_n_eq12() / std::f64::consts::TAU).abs() < 1e-9);
    assert!((get("natural_frequency_hz") / 65.8 - 1.0).abs() < 0.01); // paper: 65.8 Hz
}
