use super::*;
use resodrive_friction::{ContactInput, FrictionLaw, LuGre};

const T: Real = 50e-6;

/// Observer parameters matched to `plant` at normal load `normal_n`.
fn matched(plant: &LuGre, normal_n: Real) -> ObserverParams {
    ObserverParams {
        static_friction_n: plant.mu_static * normal_n,
        coulomb_friction_n: plant.mu_dynamic * normal_n,
        sigma0_n_per_m: plant.sigma0_n_per_m,
        sigma1_n_s_per_m: plant.sigma1_n_s_per_m,
        sigma2_n_s_per_m: plant.sigma2_n_s_per_m,
        stribeck_velocity_m_s: plant.stribeck_velocity_m_s,
        stribeck_exponent: plant.stribeck_exponent,
    }
}

fn pid() -> Pid {
    let mut pid = Pid::new(2e5);
    pid.ki_per_m_s = 2e8;
    pid.kd_s_per_m = 20.0;
    pid.kff_s_per_m = 300.0;
    pid.derivative_filter_hz = Some(2000.0);
    pid.effort_limit = 0.8;
    pid
}

fn compensated(gain: Real) -> LugreCompensated {
    let plant = LuGre::canudas_de_wit_1995();
    let mut c = LugreCompensated::new(Feedback::Pid(pid()), matched(&plant, 3.0), 20.0);
    c.compensation_gain = gain;
    c
}

/// A deterministic wandering servo history: setpoints and encoder readings that saturate
/// the PID now and then, reverse, and stop.
fn history(k: usize) -> (Setpoint, Real) {
    let t = k as Real * T;
    let v = 1e-3 * (TAU * 3.0 * t).sin();
    let position = 1e-3 / (TAU * 3.0) * (1.0 - (TAU * 3.0 * t).cos());
    let measured = position - 2e-6 * (TAU * 7.0 * t).sin() + ((k * 7919) % 13) as Real * 1e-9;
    (
        Setpoint {
            position_m: position,
            velocity_m_s: v,
            acceleration_m_s2: 0.0,
        },
        (measured * 1e9).round() * 1e-9,
    )
}

#[test]
fn gain_zero_is_bit_identical_to_the_plain_pid() {
    let mut plain = pid();
    let mut comp = compensated(0.0);
    let mut saturated = 0;
    for k in 0..20_000 {
        let (sp, x) = history(k);
        let a = plain.effort(&sp, x, T);
        let b = comp.effort(&sp, x, T);
        assert_eq!(a.to_bits(), b.to_bits(), "cycle {k}: {a} vs {b}");
        saturated += usize::from(a.abs() == 0.8);
    }
    // The history exercises the anti-windup, not only the linear range.
    assert!(saturated > 0);
    // And full gain does change the effort on the same history.
    let mut full = compensated(1.0);
    let mut plain = pid();
    let differs = (0..2000).any(|k| {
        let (sp, x) = history(k);
        plain.effort(&sp, x, T).to_bits() != full.effort(&sp, x, T).to_bits()
    });
    assert!(differs);
}

#[test]
fn estimate_converges_to_the_plant_lugre_in_steady_sliding() {
    // The plant: crates/friction's LuGre (Canudas de Wit 1995 Table I, at N = 3 N), stepped
    // at the motor's substep (256 per servo cycle) with the same velocity history.
    let normal = 3.0;
    let substeps = 256;
    let h = T / substeps as Real;
    for &(speed, label) in &[
        (2e-5, "far below v_s"),
        (1e-3, "at v_s"),
        (1e-2, "above v_s"),
    ] {
        for sign in [1.0, -1.0] {
            let mut plant = LuGre::canudas_de_wit_1995();
            let params = matched(&plant, normal);
            let mut observer = FrictionObserver::default();
            let cycles = 4000; // 0.2 s: a ramp over the first half, then constant
            let mut compared = 0;
            for k in 0..cycles {
                let ramp = (k as Real / (cycles / 2) as Real).min(1.0);
                let v = sign * speed * ramp;
                let mut plant_force = 0.0;
                for _ in 0..substeps {
                    plant_force = plant
                        .step(&ContactInput {
                            velocity_m_s: v,
                            normal_load_n: normal,
                            applied_force_n: 0.0,
                            mass_kg: 1.0,
                            dt_s: h,
                        })
                        .friction_force_n;
                }
                let estimate = observer.step(&params, v, T);
                if k >= cycles * 3 / 4 {
                    compared += 1;
                    let error = (estimate - plant_force).abs() / plant_force.abs();
                    assert!(
                        error < 0.02,
                        "{label}, v = {v}: estimate {estimate} N, plant {plant_force} N"
                    );
                    assert_eq!(estimate.signum(), sign);
                }
            }
            assert!(compared > 0);
        }
    }
}

#[test]
fn the_update_is_stable_at_a_stiff_servo_step() {
    // σ0 = 1e9 N/m at 1 m/s: σ0|v|T/g ≈ 5e7; explicit Euler would blow up.
    let mut params = matched(&LuGre::canudas_de_wit_1995(), 1.0);
    params.sigma0_n_per_m = 1e9;
    let mut observer = FrictionObserver::default();
    for k in 0..1000 {
        let v = if (k / 100) % 2 == 0 { 1.0 } else { -1.0 };
        let f = observer.step(&params, v, T);
        assert!(f.is_finite());
        assert!(observer.z_m().abs() <= params.static_friction_n / params.sigma0_n_per_m);
    }
    // At rest ẑ holds (presliding): the estimate is the bristle force alone.
    let z = observer.z_m();
    let f = observer.step(&params, 0.0, T);
    assert_eq!(observer.z_m(), z);
    assert_eq!(f, params.sigma0_n_per_m * z);
}

#[test]
fn commanded_velocity_source_ignores_the_encoder() {
    let mut c = compensated(1.0);
    c.velocity_source = VelocitySource::Commanded;
    let sp = Setpoint {
        position_m: 0.0,
        velocity_m_s: 1e-3,
        acceleration_m_s2: 0.0,
    };
    c.effort(&sp, 0.0, T);
    c.effort(&sp, 5e-6, T); // the encoder says 0.1 m/s
    assert_eq!(c.observer_velocity_m_s(), 1e-3);
    let mut m = compensated(1.0);
    m.effort(&sp, 0.0, T);
    m.effort(&sp, 5e-6, T);
    assert!((m.observer_velocity_m_s() - 0.1).abs() < 1e-12);
}

#[test]
fn validation_names_keys() {
    let mut c = compensated(1.0);
    assert!(c.validate().is_ok());
    c.compensation_gain = 1.5;
    assert_eq!(c.validate().unwrap_err().key, "compensation_gain");
    c.compensation_gain = 0.5;
    c.force_per_effort_n = 0.0;
    assert_eq!(c.validate().unwrap_err().key, "force_per_effort_n");
    c.force_per_effort_n = 20.0;
    c.observer.static_friction_n = 0.5 * c.observer.coulomb_friction_n;
    assert_eq!(c.validate().unwrap_err().key, "observer.static_friction_n");
    c.observer = compensated(1.0).observer;
    if let Feedback::Pid(p) = &mut c.feedback {
        p.effort_limit = 0.0;
    }
    assert_eq!(c.validate().unwrap_err().key, "feedback.effort_limit");
}
