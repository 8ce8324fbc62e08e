//! Every registered plugin loads from a stage file and runs (typetag registers only crates
//! that are linked), and `resodrive plugins --json` lists exactly the names the loader accepts.

use crate::common;

use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::{LoadedStage, load_stage};
use resodrive::sim::trajectory::Trajectory;
use std::collections::BTreeSet;
use std::sync::atomic::AtomicBool;

/// The plugin tables of an axis, with the `plugins --json` list that names their types.
const PLUGIN_TABLES: [(&str, &str); 5] = [
    ("drive", "drive_schemes"),
    ("friction", "friction_laws"),
    ("guide_friction", "friction_laws"),
    ("controller", "controllers"),
    ("motor", "motor_models"),
];

fn every_plugin_stage() -> LoadedStage {
    resodrive::link_plugins();
    load_stage(&common::data_file("every-plugin.toml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The names the stage loader accepts for the plugin table `table` of an axis: an
/// unregistered `type` makes it list the registered ones ("(allowed: `a`, `b`)"), less
/// the ones this test binary registers itself (`common::TEST_PLUGINS`).
fn loader_names(table: &str) -> BTreeSet<String> {
    resodrive::link_plugins();
    let bogus = vec![format!("x.{table}.type=no_such_plugin")];
    let message = match load_stage(&common::piline_stage(), &bogus) {
        Ok(_) => panic!("`no_such_plugin` accepted as a {table} type"),
        Err(e) => e.to_string(),
    };
    assert!(message.contains("no_such_plugin"), "{message}");
    let (_, list) = message
        .split_once("allowed:")
        .unwrap_or_else(|| panic!("no list of allowed types: {message}"));
    list.split('`')
        .skip(1)
        .step_by(2)
        .filter(|name| !common::TEST_PLUGINS.contains(name))
        .map(str::to_string)
        .collect()
}

/// The `type` of every plugin table of every axis, by `plugins --json` list name.
fn types_used(stage: &LoadedStage) -> Vec<(&'static str, &'static str, String)> {
    let tree: toml::Table = toml::from_str(&stage.source).expect("the fixture is TOML");
    let axes = tree["axis"].as_array().expect("[[axis]] tables");
    let mut used = Vec::new();
    for axis in axes {
        for (table, list) in PLUGIN_TABLES {
            let ty = axis[table]["type"]
                .as_str()
                .expect("a plugin table has a string `type`");
            used.push((table, list, ty.to_string()));
        }
    }
    used
}

#[test]
fn fixture_uses_every_registered_plugin_in_every_role() {
    let stage = every_plugin_stage();
    let used = types_used(&stage);
    for (table, list) in PLUGIN_TABLES {
        let registered = loader_names(table);
        let in_stage: BTreeSet<String> = used
            .iter()
            .filter(|(t, _, _)| *t == table)
            .map(|(_, _, ty)| ty.clone())
            .collect();
        assert_eq!(
            in_stage, registered,
            "`{table}` types in every-plugin.toml against the registry ({list})"
        );
    }
    // The list, so a plugin that silently fails to link is noticed here too.
    let all: BTreeSet<&str> = used.iter().map(|(_, _, ty)| ty.as_str()).collect();
    for name in [
        "single_source",
        "dsdf",
        "two_source_phase",
        "coulomb",
        "stribeck",
        "lugre",
        "dahl",
        "gms",
        "pid",
        "adaptive_pid",
        "resonant_plate",
    ] {
        assert!(all.contains(name), "`{name}` not in every-plugin.toml");
    }
}

#[test]
fn every_plugin_runs_100_servo_cycles_without_nan() {
    let stage = every_plugin_stage();
    let config = &stage.config;
    // Every axis moves: a ramp at 0.1 mm/s with an infinite acceleration limit, so each
    // controller sees an error from the first cycle.
    let trajectories = config
        .axes
        .iter()
        .map(|_| Trajectory::Ramp {
            start_m: 0.0,
            velocity_m_s: 1e-4,
            acceleration_m_s2: f64::INFINITY,
        })
        .collect();
    let cycles = 100;
    let spec = RunSpec {
        trajectories,
        duration_s: cycles as f64 / config.servo_rate_hz,
        settle_s: 0.0,
        seed: 7,
    };
    let outcome = experiment::run(
        config,
        &spec,
        &mut (),
        &mut |_, _| {},
        &AtomicBool::new(false),
    );
    assert_eq!(outcome.servo_steps, cycles);
    for (i, series) in outcome.series.iter().enumerate() {
        let name = &outcome.axis_names[i];
        assert_eq!(series.position_m.len(), cycles as usize, "axis {name}");
        for (what, values) in [
            ("error_m", &series.error_m),
            ("command_m", &series.command_m),
            ("position_m", &series.position_m),
            ("velocity_m_s", &series.velocity_m_s),
            ("effort", &series.effort),
            ("noise_m_s", &series.noise_m_s),
        ] {
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                panic!("axis {name}: {what} is {} at cycle {k}", values[k]);
            }
        }
        assert!(
            series.effort.iter().any(|&u| u != 0.0),
            "axis {name}: the controller never acted on the ramp"
        );
        let summary = outcome.axis_summary(i);
        for (what, v) in [
            ("max_abs_error_nm", summary.max_abs_error_nm),
            ("rms_error_nm", summary.rms_error_nm),
            ("mean_velocity_mm_s", summary.mean_velocity_mm_s),
            ("velocity_ripple", summary.velocity_ripple),
            ("noise_level_db", summary.noise_level_db),
        ] {
            assert!(v.is_finite(), "axis {name}: summary {what} = {v}");
        }
    }
}

/// The CLI accepts the fixture too, and `run --json` on it is NaN-free (JSON has no NaN:
/// serde_json would print `null` for one).
#[test]
fn cli_checks_and_runs_the_fixture() {
    let fixture = common::data_file("every-plugin.toml");
    let out = common::check(&fixture);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    assert!(
        common::stdout(&out).contains("6 axes"),
        "{}",
        common::stdout(&out)
    );
    let summary = common::resodrive_json([
        std::ffi::OsStr::new("run"),
        fixture.as_os_str(),
        "--trajectory".as_ref(),
        "hold".as_ref(),
        "--duration-s".as_ref(),
        "0.005".as_ref(),
        "--settle-s".as_ref(),
        "0".as_ref(),
        "--json".as_ref(),
    ]);
    assert_eq!(summary["servo_steps"], 100);
    let axes = summary["axes"].as_object().expect("axes");
    assert_eq!(axes.len(), 6);
    for (name, axis) in axes {
        for &key in common::AXIS_SUMMARY_NUMBERS {
            assert!(axis[key].is_number(), "axis {name}: {key} = {}", axis[key]);
        }
    }
}

/// `resodrive plugins --json` comes from the loader's registry: its lists are exactly the
/// names the loader accepts, for every plugin trait.
#[test]
fn plugins_json_lists_what_the_loader_accepts() {
    let listed = common::resodrive_json(["plugins", "--json"]);
    for (table, list) in PLUGIN_TABLES {
        let from_cli: BTreeSet<String> = listed[list]
            .as_array()
            .unwrap_or_else(|| panic!("`{list}` missing from plugins --json: {listed}"))
            .iter()
            .map(|v| v.as_str().expect("a plugin name").to_string())
            .collect();
        assert_eq!(
            from_cli,
            loader_names(table),
            "plugins --json `{list}` against the loader's `{table}`"
        );
    }
    let lists = listed.as_object().expect("an object").len();
    assert_eq!(
        lists, 4,
        "drive_schemes, friction_laws, controllers, motor_models: {listed}"
    );
}
