//! The `pid` controller loaded from a stage snippet: derivative on the measurement (no
//! kick on a setpoint step), derivative filter, anti-windup (the integral stays bounded while
//! saturated and the output leaves saturation quickly), saturation, feed-forward and the
//! static-friction offset.

use resodrive::control::{Controller, Pid};
use resodrive::core::Setpoint;

const T: f64 = 50e-6; // 20 kHz servo

fn load(toml_text: &str) -> Box<dyn Controller> {
    resodrive::link_plugins();
    let c: Box<dyn Controller> =
        toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"));
    c.validate().unwrap_or_else(|e| panic!("{toml_text}: {e}"));
    c
}

fn load_pid(toml_text: &str) -> Pid {
    let pid: Pid = toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"));
    pid
}

fn at(position_m: f64) -> Setpoint {
    Setpoint {
        position_m,
        velocity_m_s: 0.0,
        acceleration_m_s2: 0.0,
    }
}

#[test]
fn setpoint_step_gives_no_derivative_kick() {
    let (kp, kd) = (1e5, 100.0);
    let mut pid = load_pid(&format!("kp_per_m = {kp}\nkd_s_per_m = {kd}\n"));
    for _ in 0..10 {
        assert_eq!(pid.effort(&at(0.0), 0.0, T), 0.0);
    }
    let step = 1e-6;
    let u = pid.effort(&at(step), 0.0, T);
    // Derivative on the error would add kd·Δe/T = 2 (twice full effort); on the measurement, 0.
    let kick_on_error = kd * step / T;
    assert!(kick_on_error >= 1.0);
    assert_eq!(pid.state().last_terms().derivative, 0.0);
    assert!((u - kp * step).abs() < 1e-15, "effort {u}");
    // When the measurement moves, the derivative brakes it: −kd·Δx/T.
    let u = pid.effort(&at(step), 2e-8, T);
    let expected = kp * (step - 2e-8) - kd * 2e-8 / T;
    assert!((u - expected).abs() < 1e-12, "effort {u} vs {expected}");
}

#[test]
fn derivative_filter_is_first_order() {
    let (kd, fc) = (10.0, 2000.0);
    let mut pid = load_pid(&format!(
        "kp_per_m = 0.0\nkd_s_per_m = {kd}\nderivative_filter_hz = {fc}\n"
    ));
    pid.effort(&at(0.0), 0.0, T);
    // A single encoder step of 1 nm: raw velocity 2e-5 m/s for one cycle, then 0.
    let raw = 1e-9 / T;
    let keep = (-std::f64::consts::TAU * fc * T).exp();
    let mut filtered = 0.0;
    for k in 0..20 {
        let u = pid.effort(&at(0.0), 1e-9, T);
        let raw_k = if k == 0 { raw } else { 0.0 };
        filtered = keep * filtered + (1.0 - keep) * raw_k;
        assert!((u + kd * filtered).abs() < 1e-15, "cycle {k}: {u}");
    }
    // Unfiltered, the same step gives the whole kd·raw in one cycle.
    let mut raw_pid = load_pid(&format!("kp_per_m = 0.0\nkd_s_per_m = {kd}\n"));
    raw_pid.effort(&at(0.0), 0.0, T);
    assert!((raw_pid.effort(&at(0.0), 1e-9, T) + kd * raw).abs() < 1e-15);
}

#[test]
fn saturated_output_does_not_wind_up_the_integrator() {
    // The slider is stuck 100 µm short for 1 s: kp·e alone is 10 × full effort.
    let (kp, ki) = (1e5, 1e9);
    let mut pid = load(&format!(
        "type = \"pid\"\nkp_per_m = {kp}\nki_per_m_s = {ki}\neffort_limit = 0.8\n"
    ));
    let target = 1e-4;
    for _ in 0..20_000 {
        let u = pid.effort(&at(target), 0.0, T);
        assert_eq!(u, 0.8);
    }
    // A plain integrator would now hold ki·e·t = 1e5 (in effort units). Then the slider
    // arrives with 100 nm of overshoot: the effort reverses at once.
    let u = pid.effort(&at(target), target + 1e-7, T);
    assert!(u < 0.0, "effort {u} after the error changed sign");
    assert!(
        (u - (-kp * 1e-7 - ki * 1e-7 * T)).abs() < 1e-12,
        "effort {u}: the integral had stayed at 0"
    );
}

#[test]
fn integral_saturation_recovers_within_the_predicted_cycles() {
    // A small persistent error saturates the output through the integral alone.
    let (kp, ki, limit) = (1e4, 1e9, 1.0);
    let mut pid = load_pid(&format!("kp_per_m = {kp}\nki_per_m_s = {ki}\n"));
    let e = 1e-6;
    let mut frozen_cycles = 0;
    for _ in 0..4_000 {
        let u = pid.effort(&at(e), 0.0, T);
        assert!(u <= limit);
        assert!(pid.state().integral_effort() <= limit, "integrator limit");
        frozen_cycles += pid.state().last_terms().integrator_frozen as usize;
    }
    assert!(
        frozen_cycles > 3_000,
        "conditional integration engaged ({frozen_cycles} cycles)"
    );
    // Held just where P + I reaches the limit (within one increment), not at ki·e·t = 200.
    let held = pid.state().integral_effort();
    assert!(
        held <= limit - kp * e + ki * e * T + 1e-12,
        "integral {held}"
    );
    // Reverse the error: I falls by ki·e·T a cycle, so the effort turns negative within
    // ceil((held − kp·e)/(ki·e·T)) + 1 cycles.
    let predicted = ((held - kp * e) / (ki * e * T)).ceil() as usize + 1;
    let cycles = (1..=10 * predicted)
        .find(|_| pid.effort(&at(-e), 0.0, T) < 0.0)
        .expect("the effort reverses");
    assert!(
        cycles <= predicted,
        "took {cycles} cycles, predicted {predicted}"
    );
}

#[test]
fn integrator_limit_caps_the_integral_below_saturation() {
    let mut pid = load_pid("kp_per_m = 0.0\nki_per_m_s = 1e9\nintegrator_limit = 0.3\n");
    let mut u = 0.0;
    for _ in 0..30_000 {
        u = pid.effort(&at(1e-9), 0.0, T); // I grows 5e-5 per cycle: 1.5 after 1.5 s unclamped
    }
    assert_eq!(pid.state().integral_effort(), 0.3);
    assert_eq!(u, 0.3);
    assert!(!pid.state().last_terms().integrator_frozen);
}

#[test]
fn feed_forward_and_static_friction_offset() {
    let mut pid = load_pid(
        "kp_per_m = 1e5\nkff_s_per_m = 300.0\nkaff_s2_per_m = 2.0\n\
         deadband_compensation = 0.15\ndeadband_error_m = 2e-9\n",
    );
    // On target, moving at 1 mm/s accelerating at 0.01 m/s²: kff·v + kaff·a + offset.
    let sp = Setpoint {
        position_m: 0.0,
        velocity_m_s: 1e-3,
        acceleration_m_s2: 0.01,
    };
    let u = pid.effort(&sp, 0.0, T);
    assert!((u - (0.3 + 0.02 + 0.15)).abs() < 1e-12, "{u}");
    let back = Setpoint {
        velocity_m_s: -1e-4,
        acceleration_m_s2: 0.0,
        ..sp
    };
    let u = pid.effort(&back, 0.0, T);
    assert!((u - (-0.03 - 0.15)).abs() < 1e-12, "{u}");
    // At rest: offset in the sign of the error outside the band, none inside it.
    let u = pid.effort(&at(-5e-9), 0.0, T);
    assert!((u - (-5e-4 - 0.15)).abs() < 1e-12, "{u}");
    let u = pid.effort(&at(1e-9), 0.0, T);
    assert!((u - 1e-4).abs() < 1e-15, "{u}");
    // Saturation to the effort limit (1 by default).
    let fast = Setpoint {
        velocity_m_s: 1.0,
        ..sp
    };
    assert_eq!(pid.effort(&fast, 0.0, T), 1.0);
}

#[test]
fn reset_forgets_the_memory() {
    let mut pid = load("type = \"pid\"\nkp_per_m = 1e5\nki_per_m_s = 1e8\nkd_s_per_m = 10.0\n");
    let first: Vec<f64> = (0..50)
        .map(|k| pid.effort(&at(1e-7), k as f64 * 1e-10, T))
        .collect();
    pid.reset();
    let again: Vec<f64> = (0..50)
        .map(|k| pid.effort(&at(1e-7), k as f64 * 1e-10, T))
        .collect();
    assert_eq!(first, again);
}

#[test]
fn bad_keys_are_refused() {
    resodrive::link_plugins();
    let err = toml::from_str::<Box<dyn Controller>>("type = \"pid\"\nkp = 0.8\n")
        .expect_err("unitless key");
    assert!(err.to_string().contains("kp"), "{err}");
    for (text, key) in [
        ("kp_per_m = -1.0", "kp_per_m"),
        ("kp_per_m = 1e5\neffort_limit = 1.5", "effort_limit"),
        (
            "kp_per_m = 1e5\nintegrator_limit = -0.1",
            "integrator_limit",
        ),
        ("kp_per_m = 1e5\nkd_s_per_m = inf", "kd_s_per_m"),
    ] {
        let c: Box<dyn Controller> = toml::from_str(&format!("type = \"pid\"\n{text}\n")).unwrap();
        assert_eq!(c.validate().expect_err(text).key, key);
    }
}
