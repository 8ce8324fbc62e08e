//! Inertia drive in closed loop: ramps at 0.01–1 mm/s on `stages/inertia-linear.toml`
//! reach the commanded mean velocity, and the stage file loads through the registry.

use crate::inertia_support;

use inertia_support::*;
use resodrive::sim::experiment::{RunSpec, run_quietly};
use resodrive::sim::stage::load_stage;

#[test]
fn stage_file_loads_with_the_inertia_plugins() {
    resodrive::link_plugins();
    let stage = load_stage(&stage_path(), &[]).expect("stage loads");
    let axis = &stage.config.axes[0];
    assert_eq!(axis.motor.typetag_name(), "inertia_stack");
    assert_eq!(axis.drive.typetag_name(), "sawtooth");
    let figures = axis
        .motor
        .figures(stage.config.carried_mass_kg(0), axis.friction.as_ref());
    let get = |k: &str| {
        figures
            .iter()
            .find(|f| f.key == k)
            .map(|f| f.value)
            .expect(k)
    };
    assert_eq!(get("ideal_step_m"), 1.5e-6);
    assert!(
        get("max_step_frequency_hz") > 2000.0,
        "the stage's 2 kHz sawtooth must sit below it"
    );
    assert_eq!(get("preload_n"), 2.0);
}

#[test]
fn bad_drive_parameters_are_refused_with_their_key() {
    resodrive::link_plugins();
    for (set, key) in [
        ("x.drive.rise_fraction=0.4", "rise_fraction"),
        ("x.drive.frequency_hz=0.0", "frequency_hz"),
        ("x.drive.peak_voltage_v=150.0", "peak_voltage_v"),
        ("x.motor.blocked_force_n=75.0", "blocked_force_n"),
        ("substeps=32", "element_mass_kg"),
    ] {
        let err = load_stage(&stage_path(), &[set.to_string()])
            .expect_err(set)
            .to_string();
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn ramps_reach_the_commanded_mean_velocity() {
    resodrive::link_plugins();
    let stage = load_stage(&stage_path(), &[]).expect("stage loads");
    let config = &stage.config;
    let axis = stage_axis();
    let mass = axis["carriage_mass_kg"].as_float().unwrap();
    let mu_d = axis["friction"]["mu_dynamic"].as_float().unwrap();
    let preload = axis["motor"]["preload_n"].as_float().unwrap();
    let f = axis["drive"]["frequency_hz"].as_float().unwrap();
    let rise = axis["drive"]["rise_fraction"].as_float().unwrap();
    let t_f = (1.0 - rise) / f;
    // A slider that keeps the mean speed deviates from uniform motion by the slip loss of each
    // fall, a_d T_f² (33 nm here); the controller's own error must stay below that again.
    let ripple_m = mu_d * preload / mass * t_f * t_f;
    for &v in &[1e-5, 1e-4, 1e-3] {
        let spec = RunSpec::ramp(v, 1.0, 0.3, 0.05).with_seed(7);
        let out = run_quietly(config, &spec);
        let summary = out.axis_summary(0);
        let mean = summary.mean_velocity_mm_s * 1e-3;
        assert!((mean - v).abs() <= 0.05 * v, "v = {v}: mean {mean:e} m/s");
        assert!(
            summary.max_abs_error_nm * 1e-9 < 2.0 * ripple_m,
            "v = {v}: max error {} nm",
            summary.max_abs_error_nm
        );
        println!(
            "v = {:.3} mm/s: mean {:.5} mm/s, max error {:.1} nm, rms {:.1} nm",
            v * 1e3,
            summary.mean_velocity_mm_s,
            summary.max_abs_error_nm,
            summary.rms_error_nm
        );
    }
}
