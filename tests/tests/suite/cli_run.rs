//! `resodrive run --json` and `resodrive inspect --json` on the PILine stage (DESIGN.md):
//! the documented fields, eq. 7 from the stage's own numbers, `--set`
//! overrides that change the result, and determinism under a seed.

use crate::common;

use serde_json::Value;
use std::f64::consts::TAU;

/// Simulated time of the CLI runs [s]: 1000 servo cycles, quick in a debug build.
const DURATION_S: &str = "0.05";

fn stage_arg() -> String {
    common::piline_stage().display().to_string()
}

/// `resodrive run <stage> --json --duration-s 0.05 --settle-s 0.02 EXTRA…`.
fn run_json(extra: &[&str]) -> Value {
    let stage = stage_arg();
    let mut args = vec![
        "run",
        stage.as_str(),
        "--json",
        "--duration-s",
        DURATION_S,
        "--settle-s",
        "0.02",
    ];
    args.extend_from_slice(extra);
    common::resodrive_json(args)
}

/// `resodrive inspect <stage> --json EXTRA…`.
fn inspect_json(extra: &[&str]) -> Value {
    let stage = stage_arg();
    let mut args = vec!["inspect", stage.as_str(), "--json"];
    args.extend_from_slice(extra);
    common::resodrive_json(args)
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

/// The JSON without the wall-clock fields and the process's peak memory (the only ones a
/// rerun may change: they measure the host, not the simulation).
fn without_wall_clock(mut v: Value) -> Value {
    let object = v.as_object_mut().expect("an object");
    for key in [
        "wall_s",
        "servo_steps_per_s",
        "realtime_factor",
        "peak_rss_mb",
    ] {
        assert!(object.remove(key).is_some(), "`{key}` missing");
    }
    v
}

/// The stage file's own numbers, read with a TOML parser (not through resodrive).
struct StageNumbers {
    preload_n: f64,
    mu_static: f64,
    mu_dynamic: f64,
    carriage_mass_kg: f64,
}

fn stage_numbers() -> StageNumbers {
    let text = std::fs::read_to_string(common::piline_stage()).expect("stage file");
    let tree: toml::Table = toml::from_str(&text).expect("TOML");
    let axis = &tree["axis"][0];
    let f = |v: &toml::Value| v.as_float().expect("a float");
    StageNumbers {
        preload_n: f(&axis["motor"]["preload_n"]),
        mu_static: f(&axis["friction"]["mu_static"]),
        mu_dynamic: f(&axis["friction"]["mu_dynamic"]),
        carriage_mass_kg: f(&axis["carriage_mass_kg"]),
    }
}

/// a_fb = 2 F_p (μs − μd) / ((1 + μs) m) (eq. 7).
fn eq7(n: &StageNumbers, mass_kg: f64) -> f64 {
    2.0 * n.preload_n * (n.mu_static - n.mu_dynamic) / ((1.0 + n.mu_static) * mass_kg)
}

fn assert_rel(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        ((got - want) / want).abs() <= tol,
        "{what}: {got}, expected {want} (±{tol:e} relative)"
    );
}

#[test]
fn run_json_has_the_design_fields() {
    let summary = run_json(&["--velocity-mm-s", "0.1"]);
    assert_eq!(summary["stage"], "PILine single axis (U-781 class)");
    assert_eq!(summary["drive"], "dsdf", "the stage's drive");
    assert_eq!(number(&summary, "duration_s"), 0.05);
    // 0.05 s at the 20 kHz servo rate.
    assert_eq!(summary["servo_steps"].as_u64(), Some(1000));
    let wall = number(&summary, "wall_s");
    assert!(wall > 0.0);
    assert_rel(
        "servo_steps_per_s",
        number(&summary, "servo_steps_per_s"),
        1000.0 / wall,
        1e-9,
    );
    assert_rel(
        "realtime_factor",
        number(&summary, "realtime_factor"),
        0.05 / wall,
        1e-9,
    );
    let axes = summary["axes"].as_object().expect("`axes` object");
    assert_eq!(axes.keys().collect::<Vec<_>>(), ["x"]);
    let x = &axes["x"];
    for &key in common::AXIS_SUMMARY_NUMBERS {
        assert!(number(x, key).is_finite(), "axes.x.{key}");
    }
    assert!(
        x["stick_slip_rad_s"].is_null() || x["stick_slip_rad_s"].is_number(),
        "axes.x.stick_slip_rad_s: {x}"
    );
    assert!(number(x, "rms_error_nm") <= number(x, "max_abs_error_nm"));
    assert!(
        number(x, "mean_velocity_mm_s") > 0.0,
        "a forward ramp moves forward: {x}"
    );
}

#[test]
fn inspect_json_gives_eq12_and_eq7_from_the_stage_numbers() {
    let report = inspect_json(&[]);
    let x = &report["axes"]["x"];
    let n = stage_numbers();
    // ω_n ≈ 413 rad/s (paper, Sec. II-D; eq. 12), f_n = ω_n/2π ≈ 65.8 Hz.
    let omega_n = number(x, "omega_n_rad_s");
    assert_rel("omega_n_rad_s", omega_n, 413.0, 0.01);
    assert_rel(
        "natural_frequency_hz",
        number(x, "natural_frequency_hz"),
        omega_n / TAU,
        1e-12,
    );
    assert_eq!(number(x, "mu_static"), n.mu_static);
    assert_eq!(number(x, "mu_dynamic"), n.mu_dynamic);
    assert_eq!(number(x, "preload_n"), n.preload_n);
    assert_eq!(
        number(x, "carried_mass_kg"),
        n.carriage_mass_kg,
        "one axis, no payload"
    );
    // Breakaway tip force 2F_pμs/(1+μs) (eqs. 2, 4).
    let breakaway = 2.0 * n.preload_n * n.mu_static / (1.0 + n.mu_static);
    assert_rel(
        "breakaway_force_n",
        number(x, "breakaway_force_n"),
        breakaway,
        1e-12,
    );
    assert_rel(
        "breakaway_acceleration_m_s2",
        number(x, "breakaway_acceleration_m_s2"),
        eq7(&n, n.carriage_mass_kg),
        1e-12,
    );
}

#[test]
fn set_carriage_mass_changes_inspect() {
    let n = stage_numbers();
    let report = inspect_json(&["--set", "x.carriage_mass_kg=0.6"]);
    let x = &report["axes"]["x"];
    assert_eq!(number(x, "carried_mass_kg"), 0.6);
    assert_rel(
        "breakaway_acceleration_m_s2",
        number(x, "breakaway_acceleration_m_s2"),
        eq7(&n, 0.6),
        1e-12,
    );
    let report = inspect_json(&["--set", "x.friction.mu_static=0.35"]);
    let x = &report["axes"]["x"];
    assert_eq!(number(x, "mu_static"), 0.35);
    let n35 = StageNumbers {
        mu_static: 0.35,
        ..n
    };
    assert_rel(
        "breakaway_acceleration_m_s2",
        number(x, "breakaway_acceleration_m_s2"),
        eq7(&n35, n35.carriage_mass_kg),
        1e-12,
    );
}

/// Retyping a plugin with `--set` drops the keys the new type does not know (and says so
/// on standard error), and the run changes with it.
#[test]
fn set_friction_type_drops_foreign_keys_and_changes_the_run() {
    let stage = stage_arg();
    let lugre = "x.friction={ type = \"lugre\", mu_static = 0.3, mu_dynamic = 0.2, sigma0_n_per_m = 1.0e7, \
                 sigma1_n_s_per_m = 50.0, stribeck_velocity_m_s = 1.0e-4 }";
    let args = [
        "inspect",
        stage.as_str(),
        "--json",
        "--set",
        lugre,
        "--set",
        "x.friction.type=stribeck",
    ];
    let out = common::resodrive(args);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let stderr = common::stderr(&out);
    for dropped in ["sigma0_n_per_m", "sigma1_n_s_per_m"] {
        assert!(
            stderr.contains(&format!("dropped axis[0].friction.{dropped}")),
            "{stderr}"
        );
    }
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(report["axes"]["x"]["friction"], "stribeck");
    assert_eq!(
        inspect_json(&[])["axes"]["x"]["friction"],
        "coulomb",
        "the stage's own law"
    );

    let ramp = ["--velocity-mm-s", "0.1", "--seed", "3"];
    let base = without_wall_clock(run_json(&ramp));
    let retyped = without_wall_clock(run_json(
        &[
            &ramp[..],
            &["--set", lugre, "--set", "x.friction.type=stribeck"],
        ]
        .concat(),
    ));
    assert_ne!(
        base["axes"], retyped["axes"],
        "a Stribeck tip contact must change the run"
    );
    // `--drive T` is `--set x.drive.type=T`.
    let by_flag = without_wall_clock(run_json(
        &[&ramp[..], &["--drive", "single_source"]].concat(),
    ));
    let by_set = without_wall_clock(run_json(
        &[&ramp[..], &["--set", "x.drive.type=single_source"]].concat(),
    ));
    assert_eq!(by_flag, by_set);
    assert_eq!(by_flag["drive"], "single_source");
    assert_ne!(by_flag["axes"], base["axes"], "another drive, another run");
}

/// Same inputs and seed: the same JSON apart from the wall-clock fields; another seed
/// changes what is seeded (encoder noise here).
#[test]
fn same_seed_same_json() {
    let noisy = [
        "--velocity-mm-s",
        "0.05",
        "--set",
        "x.encoder.noise_m=0.5e-9",
    ];
    let first = without_wall_clock(run_json(&[&noisy[..], &["--seed", "11"]].concat()));
    let second = without_wall_clock(run_json(&[&noisy[..], &["--seed", "11"]].concat()));
    assert_eq!(first, second);
    let other = without_wall_clock(run_json(&[&noisy[..], &["--seed", "12"]].concat()));
    assert_ne!(
        first["axes"], other["axes"],
        "the seed drives the encoder noise"
    );
}
