//! The `adaptive_pid` controller (the paper's, Sec. II-C, Fig. 3): gains fall as the commanded
//! speed rises, by the documented law or a table; the integral does not jump when the gains
//! change; at rest it is the `pid` law; anti-windup and feed-forward are shared.

use resodrive::control::{AdaptivePid, Controller};
use resodrive::core::Setpoint;

const T: f64 = 50e-6;

fn load(toml_text: &str) -> Box<dyn Controller> {
    resodrive::link_plugins();
    let c: Box<dyn Controller> =
        toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"));
    c.validate().unwrap_or_else(|e| panic!("{toml_text}: {e}"));
    c
}

/// Effort for a fresh controller with 100 nm of error while commanded at `speed`,
/// feed-forward off: the scheduled kp times the error.
fn proportional_effort(c: &mut Box<dyn Controller>, speed: f64) -> f64 {
    c.reset();
    let sp = Setpoint {
        position_m: 1e-7,
        velocity_m_s: speed,
        acceleration_m_s2: 0.0,
    };
    c.effort(&sp, 0.0, T)
}

#[test]
fn gains_fall_as_speed_rises() {
    let (kp, v_ref) = (1e6, 1e-4);
    let mut c = load(&format!(
        "type = \"adaptive_pid\"\nkp_per_m = {kp}\nspeed_ref_m_s = {v_ref}\n"
    ));
    let speeds = [0.0, 1e-6, 2.5e-5, 1e-4, 6e-4, 1e-3, 1e-2];
    let efforts: Vec<f64> = speeds
        .iter()
        .map(|&v| proportional_effort(&mut c, v))
        .collect();
    for (pair, v) in efforts.windows(2).zip(&speeds[1..]) {
        assert!(
            pair[1] < pair[0],
            "effort at {v} m/s ({}) not below the slower one ({})",
            pair[1],
            pair[0]
        );
    }
    // The law K_0/(1 + |v|/v_ref): full gain at rest, half at v_ref, direction-blind.
    assert!((efforts[0] - kp * 1e-7).abs() < 1e-15);
    assert!((efforts[3] - 0.5 * kp * 1e-7).abs() < 1e-15);
    assert_eq!(proportional_effort(&mut c, -6e-4), efforts[4]);
    assert!((efforts[5] - kp * 1e-7 / 11.0).abs() < 1e-15);
}

#[test]
fn table_schedule_and_floor() {
    let mut c = load(
        "type = \"adaptive_pid\"\nkp_per_m = 1e6\nmin_gain_scale = 0.25\n\
         schedule = [{ speed_m_s = 0, scale = 1 }, { speed_m_s = 1e-4, scale = 0.5 }, { speed_m_s = 1e-3, scale = 0.1 }]\n",
    );
    let at = |c: &mut Box<dyn Controller>, v| proportional_effort(c, v) / 0.1; // kp·e = 0.1
    assert!((at(&mut c, 0.0) - 1.0).abs() < 1e-12);
    assert!((at(&mut c, 5e-5) - 0.75).abs() < 1e-12);
    assert!((at(&mut c, 1e-4) - 0.5).abs() < 1e-12);
    assert!(
        (at(&mut c, 1e-3) - 0.25).abs() < 1e-12,
        "floor above the table's 0.1"
    );
    assert!((at(&mut c, 1.0) - 0.25).abs() < 1e-12);
}

#[test]
fn at_rest_it_is_the_pid_law() {
    // Same keys, same core: with the command at rest the two give identical efforts.
    let keys = "kp_per_m = 3e5\nki_per_m_s = 4e8\nkd_s_per_m = 30.0\nderivative_filter_hz = 3000.0\n\
                effort_limit = 0.7\nintegrator_limit = 0.4\n";
    let mut pid = load(&format!("type = \"pid\"\n{keys}"));
    let mut adaptive = load(&format!("type = \"adaptive_pid\"\n{keys}"));
    for k in 0..5_000 {
        let x = 1e-6 * (k as f64 * 0.01).sin() + 3e-9 * ((k * 7919 % 13) as f64 - 6.0);
        let sp = Setpoint {
            position_m: 5e-7,
            velocity_m_s: 0.0,
            acceleration_m_s2: 0.0,
        };
        assert_eq!(
            pid.effort(&sp, x, T),
            adaptive.effort(&sp, x, T),
            "cycle {k}"
        );
    }
}

#[test]
fn changing_gains_do_not_bump_the_integral() {
    let mut c = AdaptivePid::new(2e5, 1e-4);
    c.ki_per_m_s = 1e9;
    let e = 1e-8;
    let slow = Setpoint {
        position_m: e,
        velocity_m_s: 0.0,
        acceleration_m_s2: 0.0,
    };
    for _ in 0..100 {
        c.effort(&slow, 0.0, T);
    }
    let before = c.state().integral_effort();
    // Speed jumps to 9·v_ref: the gains drop to a tenth; the integral only adds ki(v)·e·T.
    let fast = Setpoint {
        velocity_m_s: 9e-4,
        ..slow
    };
    c.effort(&fast, 0.0, T);
    let after = c.state().integral_effort();
    assert!(
        (after - (before + 0.1 * 1e9 * e * T)).abs() < 1e-15,
        "{before} -> {after}"
    );
}

#[test]
fn shares_anti_windup_and_feed_forward() {
    let mut c = load(
        "type = \"adaptive_pid\"\nkp_per_m = 1e5\nki_per_m_s = 1e9\nkff_s_per_m = 500.0\n\
         effort_limit = 0.9\nspeed_ref_m_s = 1e-4\n",
    );
    // Feed-forward is not scheduled: on target at 1 mm/s it is kff·v.
    let sp = Setpoint {
        position_m: 0.0,
        velocity_m_s: 1e-3,
        acceleration_m_s2: 0.0,
    };
    assert!((c.effort(&sp, 0.0, T) - 0.5).abs() < 1e-12);
    // Stuck 100 µm short for 1 s: saturated, and the integral is not wound up.
    c.reset();
    let far = Setpoint {
        position_m: 1e-4,
        velocity_m_s: 0.0,
        acceleration_m_s2: 0.0,
    };
    for _ in 0..20_000 {
        assert_eq!(c.effort(&far, 0.0, T), 0.9);
    }
    assert!(c.effort(&far, 1e-4 + 1e-7, T) < 0.0, "reverses at once");
}

#[test]
fn bad_keys_are_refused() {
    resodrive::link_plugins();
    assert!(
        toml::from_str::<Box<dyn Controller>>(
            "type = \"adaptive_pid\"\nkp_per_m = 1.0\nkp0 = 2.0\n"
        )
        .is_err()
    );
    for (text, key) in [
        ("kp_per_m = 1e5\nspeed_ref_m_s = 0.0", "speed_ref_m_s"),
        ("kp_per_m = 1e5\nmin_gain_scale = 2.0", "min_gain_scale"),
        ("kp_per_m = 1e5\nschedule = []", "schedule"),
        (
            "kp_per_m = 1e5\nschedule = [{ speed_m_s = 1e-3, scale = 1 }, { speed_m_s = 1e-4, scale = 0.5 }]",
            "schedule[1].speed_m_s",
        ),
        (
            "kp_per_m = 1e5\nschedule = [{ speed_m_s = 0, scale = -1 }]",
            "schedule[0].scale",
        ),
        (
            "kp_per_m = 1e5\ndeadband_compensation = 0.5\neffort_limit = 0.4",
            "deadband_compensation",
        ),
    ] {
        let c: Box<dyn Controller> = toml::from_str(&format!("type = \"adaptive_pid\"\n{text}\n"))
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(c.validate().expect_err(text).key, key);
    }
    // A point with an unknown key is refused at parse time.
    assert!(
        toml::from_str::<Box<dyn Controller>>(
            "type = \"adaptive_pid\"\nkp_per_m = 1.0\nschedule = [{ speed = 0, scale = 1 }]\n"
        )
        .is_err()
    );
}
