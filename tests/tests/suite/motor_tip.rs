//! Tip-contact variant (`contact = "tip"`): elliptical tip path, contact stiffness and
//! damping with lift-off, friction on the slip velocity (MODEL.md §2).
//!
//! Sign convention: u_y > 0 lifts the tip (eq. 2: positive w_y unloads the contact); with
//! electrode A the slider moves forward for a negative ellipse phase ψ (the tip presses
//! hardest while it moves forward).

use crate::motor_support;

use motor_support::{Frames, Rig, one_tone};
use resodrive::core::{Electrode, ModeDirection, Real};
use resodrive::friction::Coulomb;
use resodrive::motor::{ContactKind, MotorModel, ResonantPlate};

const CARRIER_HZ: Real = 155_000.0;
const PRELOAD_N: Real = 10.0; // Table I

fn tip(psi: Real) -> ResonantPlate {
    let mut m = ResonantPlate::default();
    m.contact = ContactKind::Tip;
    m.ellipse_phase_rad = psi;
    m
}

struct Run {
    /// Mean normal load over the second half [N].
    mean_normal_n: Real,
    /// Smallest substep normal load [N].
    min_normal_n: Real,
    /// Fraction of substeps lifted off.
    lifted: Real,
    /// Mean velocity over the second half [m/s].
    velocity_m_s: Real,
    position_m: Real,
}

/// Open loop: `cycles` servo cycles of one oblique tone of `amplitude_n`.
fn run(
    motor: ResonantPlate,
    amplitude_n: Real,
    electrode: Electrode,
    cycles: usize,
    guide_n: Real,
) -> Run {
    let mut rig = Rig::new(motor, 0.3, 0.2, 1);
    rig.guide = Box::new(Coulomb::new(0.1, 0.1, 0.0));
    rig.guide_load_n = guide_n / 0.1;
    let w = one_tone(
        amplitude_n,
        CARRIER_HZ,
        0.0,
        ModeDirection::OBLIQUE,
        electrode,
    );
    let (mut n_sum, mut n_min, mut lifted, mut count) = (0.0, Real::INFINITY, 0usize, 0usize);
    let mut x_half = 0.0;
    for k in 0..cycles {
        let mut frames = Frames::default();
        let out = rig.cycle_with(&w, &mut frames);
        if k >= cycles / 2 {
            n_sum += out.normal_load_n;
        }
        if k == cycles / 2 - 1 {
            x_half = rig.state.position_m;
        }
        n_min = frames
            .0
            .iter()
            .map(|f| f.normal_load_n)
            .fold(n_min, Real::min);
        lifted += frames.0.iter().filter(|f| f.normal_load_n == 0.0).count();
        count += frames.0.len();
    }
    let half = (cycles - cycles / 2) as Real;
    Run {
        mean_normal_n: n_sum / half,
        min_normal_n: n_min,
        lifted: lifted as Real / count as Real,
        velocity_m_s: (rig.state.position_m - x_half) / (half * rig.clock.servo_period_s()),
        position_m: rig.state.position_m,
    }
}

#[test]
fn mean_normal_load_is_twice_the_preload() {
    for amplitude in [5.0, 15.0, 50.0] {
        let r = run(tip(-0.3), amplitude, Electrode::Forward, 1000, 0.0);
        println!(
            "a = {amplitude} N: mean N = {:.5} N, min N = {:.3} N",
            r.mean_normal_n, r.min_normal_n
        );
        assert!(
            (r.mean_normal_n / (2.0 * PRELOAD_N) - 1.0).abs() < 1e-3,
            "{}",
            r.mean_normal_n
        );
    }
}

#[test]
fn tip_lifts_off_only_at_large_amplitude() {
    // The tip vibrates with C·a normal to the slider against a static penetration
    // 2F_p/k_c: lift-off above a = 2F_p/(k_c C) ≈ 33 N.
    let m = tip(-0.3);
    let lift_off = 2.0 * PRELOAD_N / (m.contact_stiffness_n_per_m * m.tip_compliance_m_per_n);
    let law = Coulomb::new(0.3, 0.2, 0.0);
    let figure = m
        .figures(0.3, &law)
        .into_iter()
        .find(|f| f.key == "lift_off_amplitude_n")
        .map(|f| f.value);
    assert_eq!(figure, Some(lift_off));
    let below = run(tip(-0.3), 0.8 * lift_off, Electrode::Forward, 200, 0.0);
    let above = run(tip(-0.3), 1.5 * lift_off, Electrode::Forward, 200, 0.0);
    println!(
        "lift-off amplitude {lift_off:.2} N; at 0.8×: min N {:.3}, lifted {:.3}; at 1.5×: lifted {:.3}",
        below.min_normal_n, below.lifted, above.lifted
    );
    assert!(below.min_normal_n > 0.0 && below.lifted == 0.0);
    assert!(above.lifted > 0.05, "{}", above.lifted);
}

#[test]
fn ellipse_phase_and_electrode_set_the_direction() {
    let fwd = run(tip(-0.3), 15.0, Electrode::Forward, 200, 0.0);
    let rev = run(tip(-0.3), 15.0, Electrode::Reverse, 200, 0.0);
    let flipped = run(tip(0.3), 15.0, Electrode::Forward, 200, 0.0);
    println!(
        "ψ = −0.3 A: {:.3e} m; ψ = −0.3 B: {:.3e} m; ψ = +0.3 A: {:.3e} m",
        fwd.position_m, rev.position_m, flipped.position_m
    );
    assert!(fwd.position_m > 0.0 && fwd.velocity_m_s > 0.0);
    assert!(rev.position_m < 0.0 && rev.velocity_m_s < 0.0);
    assert!(flipped.position_m < 0.0);
    // Electrodes A and B are mirror images.
    assert!(
        (fwd.position_m + rev.position_m).abs() < 1e-9 * fwd.position_m.abs(),
        "{} vs {}",
        fwd.position_m,
        rev.position_m
    );
}

/// Open-loop speed against amplitude with a Coulomb guide of 0.3 N: a dead zone (the mean
/// thrust μ_d k_c C a |sin ψ_eff| 2/π stays below the guide friction), then a speed that
/// rises with the amplitude.
#[test]
fn speed_rises_with_amplitude_above_a_dead_zone() {
    let guide_n = 0.3;
    let m = tip(-0.3);
    // First-order thrust per newton of amplitude: N = k_c(δ0 − C a sin(θ + ψ_eff)) against the
    // slip sign sgn(cos θ); the contact damping leads the load by c_c ω/k_c.
    let omega = std::f64::consts::TAU * CARRIER_HZ;
    let psi_eff = m.ellipse_phase_rad
        + (m.contact_damping_n_s_per_m * omega / m.contact_stiffness_n_per_m).atan();
    let thrust_per_n =
        0.2 * m.contact_stiffness_n_per_m * m.tip_compliance_m_per_n * psi_eff.sin().abs() * 2.0
            / std::f64::consts::PI;
    let dead_zone = guide_n / thrust_per_n;
    let amplitudes = [0.5, 0.8, 1.25, 1.6, 2.0].map(|r| r * dead_zone);
    let speeds: Vec<Real> = amplitudes
        .iter()
        .map(|&a| run(tip(-0.3), a, Electrode::Forward, 2000, guide_n).velocity_m_s)
        .collect();
    for (a, v) in amplitudes.iter().zip(&speeds) {
        println!(
            "a = {a:6.2} N ({:.2} × dead zone {dead_zone:.2} N): v = {:.4e} m/s",
            a / dead_zone,
            v
        );
    }
    let top = speeds[4];
    assert!(top > 1e-2, "{top}");
    // Inside the dead zone the slider only creeps (the tip's alternating friction dithers the
    // guide): three orders of magnitude below the speed at twice the dead zone.
    assert!(
        speeds[0].abs() < 1e-3 * top && speeds[1].abs() < 1e-3 * top,
        "{speeds:?}"
    );
    // Above it the speed rises with the amplitude.
    assert!(speeds[2] > 10.0 * speeds[1].abs());
    assert!(speeds[2] < speeds[3] && speeds[3] < speeds[4], "{speeds:?}");
}

/// At a tiny amplitude the tip's inertial force m ü_x stays below the static friction: the
/// law sticks, the slider moves with the tip (v_slip = 0) and goes nowhere on average.
#[test]
fn tiny_vibration_sticks_and_carries_the_slider() {
    let amplitude = 1e-4; // m ω² C a ≈ 0.85 N < μs·2F_p = 6 N
    let m = tip(-0.3);
    let tip_travel = m.tip_compliance_m_per_n * amplitude;
    let mut rig = Rig::new(m, 0.3, 0.2, 1);
    let w = one_tone(
        amplitude,
        CARRIER_HZ,
        0.0,
        ModeDirection::OBLIQUE,
        Electrode::Forward,
    );
    let mut frames = Frames::default();
    for _ in 0..20 {
        rig.cycle_with(&w, &mut frames);
    }
    let later = &frames.0[256..];
    let x0 = later[0].position_m;
    let spread = later
        .iter()
        .map(|f| (f.position_m - x0).abs())
        .fold(0.0, Real::max);
    let v_max = later
        .iter()
        .map(|f| f.velocity_m_s.abs())
        .fold(0.0, Real::max);
    let v_tip = tip_travel * std::f64::consts::TAU * CARRIER_HZ;
    println!(
        "spread {spread:.3e} m (tip travel ±{tip_travel:.1e}), |v| ≤ {v_max:.3e} (tip {v_tip:.3e})"
    );
    assert!(spread <= 2.0 * tip_travel * 1.01, "{spread}");
    assert!((v_max / v_tip - 1.0).abs() < 0.01, "{v_max} vs {v_tip}");
    let fs = 0.3 * 2.0 * PRELOAD_N;
    assert!(later.iter().all(|f| f.friction_n.abs() < fs));
}
