//! `reproduce --compare`: a configuration `DRIVE[+CONTROLLER]` per column of the
//! constant-velocity, sine and noise tables, all on the same stage with only the named
//! tables changed; the paper's pair by default (no comparison in the output then); unknown
//! names are bad input. Shortened runs; nothing here asserts which configuration wins.

use crate::common;

use resodrive::core::Real;
use resodrive::reproduce::{self, Configuration, ExperimentKind, Options, Reproduction, report};
use resodrive::sim::stage::load_stage;
use serde_json::Value;
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

const COMPENSATED: &str = "single_source+lugre_compensated";

fn configurations() -> Vec<Configuration> {
    ["single_source", "dsdf", "two_source_phase", COMPENSATED]
        .iter()
        .map(|c| Configuration::parse(c).expect("parses"))
        .collect()
}

/// Constant velocity, sines and noise in quick mode at a tenth of its length, four
/// configurations.
fn compared() -> &'static (reproduce::Plan, Reproduction) {
    static RUN: OnceLock<(reproduce::Plan, Reproduction)> = OnceLock::new();
    RUN.get_or_init(|| {
        resodrive::link_plugins();
        let mut options = Options::new(common::piline_stage());
        options.quick = true;
        options.only = vec![
            ExperimentKind::ConstantVelocity,
            ExperimentKind::Sine,
            ExperimentKind::Noise,
        ];
        options.duration_scale = 0.1;
        options.compare = configurations();
        let plan = reproduce::plan(&options).expect("plans");
        let outcome = reproduce::execute(&plan, &|_, _| {}, &AtomicBool::new(false));
        (plan, outcome)
    })
}

#[test]
fn configuration_names_round_trip() {
    for text in ["dsdf", "single_source", COMPENSATED] {
        let c = Configuration::parse(text).expect("parses");
        assert_eq!(c.as_str(), text);
        let json = serde_json::to_string(&c).expect("serializes");
        assert_eq!(json, format!("\"{text}\""));
        assert_eq!(
            serde_json::from_str::<Configuration>(&json).expect("reads"),
            c
        );
    }
    for bad in ["", "+pid", "dsdf+", "a b", "dsdf+pid+pid"] {
        assert!(Configuration::parse(bad).is_err(), "`{bad}` accepted");
    }
    assert!(Options::new("s.toml").is_paper_pair());
}

#[test]
fn every_table_has_a_row_per_configuration_in_order() {
    let (_, r) = compared();
    let v = serde_json::to_value(&r.results).expect("serializes");
    let names: Vec<String> = configurations().iter().map(|c| c.as_str()).collect();
    assert_eq!(
        serde_json::from_value::<Vec<String>>(v["meta"]["compare"].clone()).expect("list"),
        names
    );
    for section in ["constant_velocity", "sine", "noise"] {
        let rows = v[section].as_array().expect("rows");
        assert!(!rows.is_empty(), "{section}");
        assert_eq!(rows.len() % names.len(), 0, "{section}");
        for group in rows.chunks(names.len()) {
            let drives: Vec<&str> = group.iter().map(|g| g["drive"].as_str().unwrap()).collect();
            assert_eq!(drives, names, "{section}");
            for g in group {
                assert!(g["max_abs_error_nm"].as_f64().is_some_and(Real::is_finite));
            }
        }
    }
}

#[test]
fn a_configuration_changes_only_the_named_tables() {
    let (plan, r) = compared();
    let base = load_stage(&plan.options.stage_path, &[])
        .expect("loads")
        .config;
    let stage_controller = serde_json::to_value(&base.axes[0].controller).expect("json");
    let v = serde_json::to_value(&r.results).expect("serializes");
    let rows = v["constant_velocity"].as_array().expect("rows");
    let strip = |overrides: &[String]| {
        let mut value = common::stage_json(&plan.options.stage_path, overrides);
        let axis = value["axis"][0].as_object_mut().expect("table").clone();
        for a in value["axis"].as_array_mut().expect("axes") {
            let t = a.as_object_mut().expect("table");
            t.remove("drive");
            t.remove("controller");
        }
        (value, axis)
    };
    for group in rows.chunks(4) {
        let overrides: Vec<Vec<String>> = group
            .iter()
            .map(|g| serde_json::from_value(g["run"]["overrides"].clone()).expect("list"))
            .collect();
        let stages: Vec<_> = overrides.iter().map(|o| strip(o)).collect();
        assert_eq!(
            stages[0].0, stages[1].0,
            "single-source and DSDF differ beyond drive"
        );
        assert_eq!(
            stages[0].0, stages[2].0,
            "single-source and the two-source drive differ beyond drive"
        );
        assert_eq!(
            stages[0].0, stages[3].0,
            "the compensated run differs beyond drive and controller"
        );
        assert_eq!(stages[0].1["drive"]["type"], "single_source");
        assert_eq!(stages[1].1["drive"]["type"], "dsdf");
        assert_eq!(stages[2].1["drive"]["type"], "two_source_phase");
        assert_eq!(stages[3].1["drive"]["type"], "single_source");
        for s in &stages[..3] {
            assert_eq!(s.1["controller"], stage_controller);
        }
        let c = &stages[3].1["controller"];
        assert_eq!(c["type"], "lugre_compensated");
        // The fitted core is kept as it is.
        assert_eq!(c["feedback"], stage_controller);
        // The observer's levels from the motor's breakaway figure (eqs. 2, 4).
        let figure = |key: &str| {
            r.results
                .meta
                .motor_figures
                .iter()
                .find(|f| f.key == key)
                .map(|f| f.value)
                .expect("figure")
        };
        assert_eq!(
            c["observer"]["static_friction_n"],
            figure("breakaway_force_n")
        );
        let per_effort = c["force_per_effort_n"].as_f64().expect("number");
        assert!(
            (per_effort - figure("breakaway_force_n") / figure("breakaway_effort")).abs()
                < 1e-9 * per_effort
        );
    }
}

#[test]
fn the_report_compares_every_configuration_in_its_own_column() {
    let (_, r) = compared();
    let md = report::markdown(&r.results, &report::ReportInputs::default());
    let section = md
        .split("## Comparison of configurations")
        .nth(1)
        .expect("a comparison section")
        .split("\n## ")
        .next()
        .expect("text");
    let labels: Vec<String> = configurations().iter().map(|c| c.label()).collect();
    let header = format!("| axis, mm/s | {} |", labels.join(" | "));
    assert!(section.contains(&header), "no `{header}` in:\n{section}");
    // A finding per configuration against DSDF at every constant velocity, with its numbers.
    for row in r
        .results
        .constant_velocity
        .iter()
        .filter(|row| !row.drive.is_dsdf())
    {
        let dsdf = r
            .results
            .constant_velocity
            .iter()
            .find(|d| d.drive.is_dsdf() && d.velocity_mm_s == row.velocity_mm_s)
            .expect("a DSDF row");
        let verdict = if row.max_abs_error_nm <= dsdf.max_abs_error_nm {
            "**not borne out**"
        } else {
            "borne out"
        };
        let line = format!(
            "{} mm/s: {} {:.1} nm against DSDF {:.1} nm: {verdict}",
            reproduce::num(row.velocity_mm_s),
            row.drive.label(),
            row.max_abs_error_nm,
            dsdf.max_abs_error_nm
        );
        assert!(section.contains(&line), "no `{line}` in:\n{section}");
    }
}

#[test]
fn without_compare_there_is_no_comparison() {
    resodrive::link_plugins();
    let mut options = Options::new(common::piline_stage());
    options.quick = true;
    options.only = vec![ExperimentKind::ConstantVelocity];
    options.duration_scale = 0.05;
    let plan = reproduce::plan(&options).expect("plans");
    assert!(plan.jobs.iter().all(|j| j.drive.controller.is_none()));
    let outcome = reproduce::execute(&plan, &|_, _| {}, &AtomicBool::new(false));
    let v: Value = serde_json::to_value(&outcome.results).expect("json");
    assert!(v["meta"].get("compare").is_none());
    let md = report::markdown(&outcome.results, &report::ReportInputs::default());
    assert!(!md.contains("## Comparison of configurations"));
}

#[test]
fn unknown_names_exit_2_listing_the_registered_ones() {
    let out_dir = std::env::temp_dir().join(format!("resodrive-compare-{}", std::process::id()));
    for (compare, listed) in [
        ("single_source,no_such_drive", "`dsdf`"),
        ("single_source+no_such_controller", "`lugre_compensated`"),
        ("single_source,single_source", "twice"),
    ] {
        let out = common::resodrive([
            "reproduce".as_ref(),
            "--quick".as_ref(),
            "--out".as_ref(),
            out_dir.as_os_str(),
            "--compare".as_ref(),
            compare.as_ref(),
        ]);
        let message = common::refused(&out, compare);
        assert!(message.contains(listed), "{compare}: {message}");
    }
    assert!(!out_dir.exists(), "bad input wrote an output directory");
}
