//! The `lugre_compensated` controller (plugins/friction-compensation) in a stage: it loads
//! from a stage file and through `--set`, bad values are located, `compensation_gain = 0`
//! gives the plain PID's efforts bit for bit, and on a LuGre plant with a matched observer it
//! lowers the plain PID's tracking error.

use crate::common;

use resodrive::sim::experiment::{self, RunOutcome, RunSpec};
use resodrive::sim::stage::{StageConfig, load_stage};
use resodrive::sim::trajectory::Trajectory;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// `examples/stages/piline-lugre-compensated.toml`: LuGre tip contact, matched observer.
fn example_stage() -> PathBuf {
    common::workspace_root().join("examples/stages/piline-lugre-compensated.toml")
}

fn load(sets: &[&str]) -> StageConfig {
    resodrive::link_plugins();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_stage(&example_stage(), &sets)
        .unwrap_or_else(|e| panic!("{e}"))
        .config
}

fn controller_json(stage: &StageConfig) -> serde_json::Value {
    serde_json::to_value(&stage.axes[0].controller).expect("serializes")
}

/// A sine of 0.1 mm at 1 Hz from rest at −A over 1.2 s: two reversals after the start.
fn sine_run(stage: &StageConfig) -> RunOutcome {
    let spec = RunSpec {
        trajectories: vec![Trajectory::Sine {
            centre_m: 0.0,
            amplitude_m: 1e-4,
            frequency_hz: 1.0,
            phase_rad: -std::f64::consts::FRAC_PI_2,
        }],
        duration_s: 1.2,
        settle_s: 0.1,
        seed: 3,
    };
    experiment::run(
        stage,
        &spec,
        &mut (),
        &mut |_, _| {},
        &AtomicBool::new(false),
    )
}

#[test]
fn loads_from_a_stage_file_and_through_set() {
    let stage = load(&[]);
    let c = controller_json(&stage);
    assert_eq!(c["type"], "lugre_compensated");
    assert_eq!(c["feedback"]["type"], "pid");
    assert_eq!(c["observer"]["sigma0_n_per_m"], 1e7);
    assert_eq!(c["compensation_gain"], 1.0);

    // A key of the controller, of its core and of its observer through --set.
    let stage = load(&[
        "x.controller.compensation_gain=0.25",
        "x.controller.feedback.kp_per_m=3e5",
        "x.controller.observer.coulomb_friction_n=3.0",
        "x.controller.velocity_source=commanded",
    ]);
    let c = controller_json(&stage);
    assert_eq!(c["compensation_gain"], 0.25);
    assert_eq!(c["feedback"]["kp_per_m"], 3e5);
    assert_eq!(c["observer"]["coulomb_friction_n"], 3.0);
    assert_eq!(c["velocity_source"], "commanded");

    // The whole table through --set on the reference stage (whose controller is adaptive).
    resodrive::link_plugins();
    let table = "x.controller={ type = \"lugre_compensated\", force_per_effort_n = 20.0, \
                 feedback = { type = \"adaptive_pid\", kp_per_m = 1e7, speed_ref_m_s = 1e-6 }, \
                 observer = { static_friction_n = 4.6, coulomb_friction_n = 3.3, \
                 sigma0_n_per_m = 1e7, stribeck_velocity_m_s = 1e-3 } }";
    let stage = load_stage(&common::piline_stage(), &[table.to_string()])
        .unwrap_or_else(|e| panic!("{e}"))
        .config;
    let c = controller_json(&stage);
    assert_eq!(c["type"], "lugre_compensated");
    assert_eq!(c["feedback"]["type"], "adaptive_pid");
}

#[test]
fn bad_values_exit_2_naming_the_key() {
    let file = example_stage();
    for (set, key) in [
        ("x.controller.compensation_gain=1.5", "compensation_gain"),
        ("x.controller.force_per_effort_n=0", "force_per_effort_n"),
        (
            "x.controller.observer.static_friction_n=1.0",
            "observer.static_friction_n",
        ),
        ("x.controller.feedback.kp_per_m=-1", "feedback.kp_per_m"),
        ("x.controller.velocity_source=predicted", "velocity_source"),
    ] {
        let out = common::resodrive_with_sets("check", &file, &[set]);
        let message = common::refused(&out, set);
        assert!(
            message.contains(&format!("axis[0].controller.{key}")),
            "{set}: {message}"
        );
    }
}

#[test]
fn gain_zero_gives_the_plain_pid_bit_for_bit() {
    let compensated = load(&["x.controller.compensation_gain=0"]);
    // The same core as the stage's own controller.
    let core = controller_json(&compensated)["feedback"].clone();
    let plain = load(&[&format!(
        "x.controller={}",
        resodrive::reproduce::compare::inline_toml(&core)
    )]);
    assert_eq!(controller_json(&plain)["type"], "pid");
    let (a, b) = (sine_run(&compensated), sine_run(&plain));
    let (ea, eb) = (&a.series[0].effort, &b.series[0].effort);
    assert_eq!(ea.len(), eb.len());
    assert!(ea.iter().any(|&u| u != 0.0));
    for (k, (x, y)) in ea.iter().zip(eb).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "effort at cycle {k}: {x} vs {y}");
    }
    for (k, (x, y)) in a.series[0]
        .position_m
        .iter()
        .zip(&b.series[0].position_m)
        .enumerate()
    {
        assert_eq!(x.to_bits(), y.to_bits(), "position at cycle {k}");
    }
}

#[test]
fn the_matched_observer_lowers_the_plain_pids_tracking_error() {
    for drive in ["dsdf", "single_source"] {
        let set = format!("x.drive.type={drive}");
        let plain = sine_run(&load(&[&set, "x.controller.compensation_gain=0"])).axis_summary(0);
        let full = sine_run(&load(&[&set, "x.controller.compensation_gain=1"])).axis_summary(0);
        assert!(
            full.max_abs_error_nm < plain.max_abs_error_nm,
            "{drive}: max error {} nm compensated, {} nm plain",
            full.max_abs_error_nm,
            plain.max_abs_error_nm
        );
        assert!(
            full.rms_error_nm < plain.rms_error_nm,
            "{drive}: rms error {} nm compensated, {} nm plain",
            full.rms_error_nm,
            plain.rms_error_nm
        );
    }
}

#[test]
fn no_servo_step_of_the_compensated_case_allocates() {
    use crate::alloc_support;
    use resodrive::bench::cases::{compensated_case_stage, ramp};
    use resodrive::sim::engine::Engine;
    alloc_support::assert_counting();
    resodrive::link_plugins();
    let stage = compensated_case_stage(&common::piline_stage(), "lugre", "dsdf", None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(controller_json(&stage)["type"], "lugre_compensated");
    for velocity in [1e-6, 1e-3] {
        let mut engine = Engine::without_stack(&stage, vec![ramp(velocity)], 1);
        for _ in 0..200 {
            engine.step(&mut ());
        }
        let n = alloc_support::count(&mut engine, &mut (), 2000);
        assert_eq!(n, 0, "at {velocity} m/s: {n} allocations");
        assert!(engine.axes()[0].state.position_m != 0.0);
    }
}
