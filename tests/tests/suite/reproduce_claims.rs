//! `reproduce` through the library: a shortened quick reproduction, and the checks that its
//! claims follow from its own numbers (never from stored ones). Nothing here asserts which
//! drive wins: the rules are applied to whatever the physics gives.

use crate::common;

use resodrive::core::Real;
use resodrive::reproduce::{self, ExperimentKind, Options, Reproduction, report};
use serde_json::Value;
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

/// Quick mode at 0.3 of its length: every experiment but the sines (whose reversals need
/// longer runs, see [`sines`]).
fn short() -> &'static (reproduce::Plan, Reproduction) {
    static RUN: OnceLock<(reproduce::Plan, Reproduction)> = OnceLock::new();
    RUN.get_or_init(|| {
        run(
            &[
                ExperimentKind::ConstantVelocity,
                ExperimentKind::Noise,
                ExperimentKind::ForceWaveforms,
                ExperimentKind::Sensitivity,
            ],
            0.3,
        )
    })
}

/// The sines in quick mode at 0.6 of its length: one reversal per sine inside the runs.
fn sines() -> &'static (reproduce::Plan, Reproduction) {
    static RUN: OnceLock<(reproduce::Plan, Reproduction)> = OnceLock::new();
    RUN.get_or_init(|| run(&[ExperimentKind::Sine], 0.6))
}

fn run(only: &[ExperimentKind], scale: Real) -> (reproduce::Plan, Reproduction) {
    resodrive::link_plugins();
    let mut options = Options::new(common::piline_stage());
    options.quick = true;
    options.only = only.to_vec();
    options.duration_scale = scale;
    let plan = reproduce::plan(&options).expect("the preset stage plans");
    let outcome = reproduce::execute(&plan, &|_, _| {}, &AtomicBool::new(false));
    (plan, outcome)
}

fn json(r: &Reproduction) -> Value {
    serde_json::to_value(&r.results).expect("results serialize")
}

fn f(v: &Value, key: &str) -> Real {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

#[test]
fn json_has_exactly_the_contract_keys_and_fields() {
    for (_, r) in [short(), sines()] {
        let v = json(r);
        let mut keys: Vec<&str> = v
            .as_object()
            .expect("object")
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "constant_velocity",
                "force_waveforms",
                "meta",
                "noise",
                "sensitivity",
                "sine",
                "targets"
            ]
        );
        for row in v["constant_velocity"].as_array().expect("rows") {
            for k in ["velocity_mm_s", "max_abs_error_nm", "rms_error_nm"] {
                f(row, k);
            }
            assert!(
                row.get("paper_nm").is_some(),
                "paper_nm present (null where the paper gives none)"
            );
        }
        for row in v["sine"].as_array().expect("rows") {
            for k in ["amplitude_mm", "reversal_error_nm", "max_abs_error_nm"] {
                f(row, k);
            }
        }
        for row in v["noise"].as_array().expect("rows") {
            for k in ["velocity_mm_s", "noise_level_db"] {
                f(row, k);
            }
            assert!(row.get("dominant_rad_s").is_some());
        }
        for section in ["constant_velocity", "sine", "noise", "force_waveforms"] {
            for row in v[section].as_array().expect("rows") {
                let d = row["drive"].as_str().expect("drive is a string");
                assert!(d == "single_source" || d == "dsdf", "{section}: drive {d}");
            }
        }
        let meta = &v["meta"];
        assert!(meta["stage"].is_string() && meta["version"].is_string());
        assert_eq!(meta["quick"], Value::Bool(true));
        assert!(meta["seed"].is_u64());
        f(meta, "wall_s");
    }
    // One row per experiment point and drive.
    let v = json(&short().1);
    assert_eq!(
        v["constant_velocity"].as_array().map(Vec::len),
        Some(2 * reproduce::CV_VELOCITIES_MM_S.len())
    );
    assert_eq!(
        v["noise"].as_array().map(Vec::len),
        Some(2 * reproduce::NOISE_VELOCITIES_MM_S.len())
    );
    assert_eq!(
        json(&sines().1)["sine"].as_array().map(Vec::len),
        Some(2 * reproduce::SINES.len())
    );
}

/// The rules, written out again here from its text.
fn rule_holds(id: &str, n: &Value) -> bool {
    let g = |k: &str| f(n, k);
    if id.starts_with("dsdf_below_10nm") {
        g("dsdf_max_abs_error_nm") < 10.0
    } else if id.starts_with("single_source_matches_paper") {
        let (e, p) = (g("single_source_max_abs_error_nm"), g("paper_nm"));
        if id.ends_with("_0.1mm_s") {
            e >= p / 3.0 // "> 1000 nm", within a factor 3
        } else {
            e >= p / 3.0 && e <= 3.0 * p
        }
    } else if id.starts_with("single_source_10x_worse") {
        g("single_source_max_abs_error_nm") >= 10.0 * g("dsdf_max_abs_error_nm")
    } else if id.starts_with("sine_reversal_5x") {
        g("single_source_reversal_error_nm") >= 5.0 * g("dsdf_reversal_error_nm")
    } else if id.starts_with("single_source_20db_louder") {
        g("single_source_noise_level_db") - g("dsdf_noise_level_db") >= 20.0
    } else if id.starts_with("single_source_omega0") {
        // ω0 ≈ the paper's, within a factor 1.5; no stick-slip misses.
        n.get("single_source_stick_slip_rad_s").is_some() && {
            let (w, p) = (g("single_source_stick_slip_rad_s"), g("paper_rad_s"));
            w >= p / 1.5 && w <= 1.5 * p
        }
    } else if id.starts_with("dsdf_advantage_10x") {
        g("points_at_10x") >= 0.8 * g("points")
    } else {
        panic!("unknown target {id}")
    }
}

#[test]
fn every_verdict_follows_from_the_numbers_of_the_run() {
    for (_, r) in [short(), sines()] {
        let v = json(r);
        let rows = |s: &str| v[s].as_array().cloned().unwrap_or_default();
        let find = |s: &str, key: &str, x: Real, drive: &str| {
            rows(s)
                .into_iter()
                .find(|r| f(r, key) == x && r["drive"] == drive)
                .expect("row exists")
        };
        for t in v["targets"].as_array().expect("targets") {
            let id = t["id"].as_str().expect("id");
            let n = &t["numbers"];
            let pass = t["pass"].as_bool().expect("pass");
            assert_eq!(
                pass,
                rule_holds(id, n),
                "{id}: pass = {pass} but the numbers say otherwise: {n}"
            );
            assert_eq!(t["verdict"], if pass { "meets" } else { "misses" }, "{id}");
            // The target's numbers are the rows' numbers.
            if let Some(v_mm_s) = id.split("_at_").nth(1).and_then(|s| s.strip_suffix("mm_s")) {
                let x: Real = v_mm_s.parse().expect("velocity in the id");
                if id.contains("noise") || id.contains("20db") {
                    assert_eq!(
                        f(n, "single_source_noise_level_db"),
                        f(
                            &find("noise", "velocity_mm_s", x, "single_source"),
                            "noise_level_db"
                        )
                    );
                    assert_eq!(
                        f(n, "dsdf_noise_level_db"),
                        f(&find("noise", "velocity_mm_s", x, "dsdf"), "noise_level_db")
                    );
                } else {
                    for (key, drive) in [
                        ("single_source_max_abs_error_nm", "single_source"),
                        ("dsdf_max_abs_error_nm", "dsdf"),
                    ] {
                        if n.get(key).is_some() {
                            assert_eq!(
                                f(n, key),
                                f(
                                    &find("constant_velocity", "velocity_mm_s", x, drive),
                                    "max_abs_error_nm"
                                ),
                                "{id}"
                            );
                        }
                    }
                }
            } else if let Some(a) = id.split("_at_").nth(1).and_then(|s| s.strip_suffix("mm")) {
                let x: Real = a.parse().expect("amplitude in the id");
                assert_eq!(
                    f(n, "single_source_reversal_error_nm"),
                    f(
                        &find("sine", "amplitude_mm", x, "single_source"),
                        "reversal_error_nm"
                    )
                );
                assert_eq!(
                    f(n, "dsdf_reversal_error_nm"),
                    f(
                        &find("sine", "amplitude_mm", x, "dsdf"),
                        "reversal_error_nm"
                    )
                );
            }
        }
        // Row verdicts of the constant-velocity table.
        for row in rows("constant_velocity") {
            let e = f(&row, "max_abs_error_nm");
            let expected = match (row["paper_nm"].as_f64(), row["paper_relation"].as_str()) {
                (None, _) => "no_target",
                (Some(p), Some("<")) => {
                    if e < p {
                        "meets"
                    } else {
                        "misses"
                    }
                }
                (Some(p), Some(">")) => {
                    if e >= p / 3.0 {
                        "meets"
                    } else {
                        "misses"
                    }
                }
                (Some(p), Some(_)) => {
                    if e >= p / 3.0 && e <= 3.0 * p {
                        "meets"
                    } else {
                        "misses"
                    }
                }
                (Some(_), None) => panic!("a paper value without its relation: {row}"),
            };
            assert_eq!(row["verdict"], expected, "{row}");
        }
        // Sensitivity: the advantage and its 10× flag are the two errors'.
        for row in rows("sensitivity") {
            let (s, d) = (
                f(&row, "single_source_max_abs_error_nm"),
                f(&row, "dsdf_max_abs_error_nm"),
            );
            assert_eq!(row["meets_10x"].as_bool(), Some(s >= 10.0 * d), "{row}");
            match row["advantage"].as_f64() {
                Some(a) => assert!((a - s / d).abs() <= 1e-12 * a.abs(), "{row}"),
                None => assert_eq!(d, 0.0, "{row}"),
            }
        }
    }
}

/// The `id` of every target in a results document.
fn target_ids(results: &Value) -> Vec<&str> {
    results["targets"]
        .as_array()
        .expect("targets")
        .iter()
        .filter_map(|t| t["id"].as_str())
        .collect()
}

#[test]
fn the_targets_cover_every_rule_the_run_can_decide() {
    let v = json(&short().1);
    let ids = target_ids(&v);
    let expected: [(&str, &[&str]); 4] = [
        ("dsdf_below_10nm_at_", &["0.001", "0.025", "0.1", "1"]),
        (
            "single_source_matches_paper_at_",
            &["0.001", "0.025", "0.1"],
        ),
        ("single_source_10x_worse_at_", &["0.025", "0.1"]),
        ("single_source_20db_louder_at_", &["0.2", "0.6"]),
    ];
    for (prefix, velocities) in expected {
        for vel in velocities {
            assert!(
                ids.contains(&format!("{prefix}{vel}mm_s").as_str()),
                "{ids:?}"
            );
        }
    }
    let sine = json(&sines().1);
    let sine_ids = target_ids(&sine);
    assert_eq!(
        sine_ids,
        [
            "sine_reversal_5x_smaller_with_dsdf_at_1mm",
            "sine_reversal_5x_smaller_with_dsdf_at_0.1mm"
        ]
    );
    for row in sine["sine"].as_array().expect("rows") {
        assert!(
            row["reversals"].as_u64() >= Some(1),
            "a shortened sine still holds a reversal: {row}"
        );
    }
}

#[test]
fn both_drives_of_every_pair_run_the_same_stage_but_for_the_drive_type() {
    for (plan, r) in [short(), sines()] {
        let v = json(r);
        for section in ["constant_velocity", "sine", "noise", "force_waveforms"] {
            let rows = v[section].as_array().expect("rows");
            assert_eq!(rows.len() % 2, 0);
            for pair in rows.chunks(2) {
                let (a, b) = (&pair[0], &pair[1]);
                assert_eq!(
                    (a["drive"].as_str(), b["drive"].as_str()),
                    (Some("single_source"), Some("dsdf")),
                    "{section}"
                );
                let oa: Vec<String> =
                    serde_json::from_value(a["run"]["overrides"].clone()).expect("overrides");
                let ob: Vec<String> =
                    serde_json::from_value(b["run"]["overrides"].clone()).expect("overrides");
                let drive_key = |o: &String| {
                    o.ends_with(".drive.type=single_source") || o.ends_with(".drive.type=dsdf")
                };
                let strip = |o: &[String]| {
                    o.iter()
                        .filter(|o| !drive_key(o))
                        .cloned()
                        .collect::<Vec<_>>()
                };
                assert_eq!(
                    strip(&oa),
                    strip(&ob),
                    "{section}: overrides other than the drive differ"
                );
                assert!(
                    oa.iter().any(|o| o == "x.drive.type=single_source")
                        && ob.iter().any(|o| o == "x.drive.type=dsdf")
                );
                assert_eq!(
                    a["run"]["stage_fingerprint"], b["run"]["stage_fingerprint"],
                    "{section}"
                );
                for k in ["seed", "duration_s", "settle_s", "trajectory"] {
                    assert_eq!(a["run"][k], b["run"][k], "{section}: {k}");
                }
                // Load both stages again from the file and compare them without the drive tables.
                let load = |o: &[String]| {
                    let mut value = common::stage_json(&plan.options.stage_path, o);
                    let drive = value["axis"][0]["drive"]["type"].clone();
                    for axis in value["axis"].as_array_mut().expect("axes") {
                        axis.as_object_mut().expect("table").remove("drive");
                    }
                    (value, drive)
                };
                let ((sa, da), (sb, db)) = (load(&oa), load(&ob));
                assert_eq!(sa, sb, "{section}: the stages differ beyond the drive");
                assert_eq!(
                    (da.as_str(), db.as_str()),
                    (Some("single_source"), Some("dsdf"))
                );
            }
        }
    }
}

#[test]
fn the_report_states_what_the_results_say() {
    for (plan, r) in [short(), sines()] {
        let md = report::markdown(
            &r.results,
            &report::ReportInputs {
                stage_source: &plan.stage.source,
                invocation: "test",
                ..Default::default()
            },
        );
        let targets = &r.results.targets;
        for t in targets {
            let line = md
                .lines()
                .find(|l| l.starts_with(&format!("| `{}` |", t.id)))
                .unwrap_or_else(|| panic!("no table row for {}", t.id));
            let expected = if t.pass {
                "| meets |"
            } else {
                "| **misses** |"
            };
            assert!(line.ends_with(expected), "{}: {line}", t.id);
        }
        let passed = targets.iter().filter(|t| t.pass).count();
        let section = md
            .split("## What agrees and what does not")
            .nth(1)
            .expect("section")
            .split("\n## ")
            .next()
            .expect("body");
        let (agrees, disagrees) = section
            .split_once("**Does not agree")
            .expect("an agrees and a disagrees part");
        // The list items of a part, up to the comparisons without a rule.
        let items = |part: &str| {
            let list = part.split("**Other comparisons").next().unwrap_or_default();
            list.lines().filter(|l| l.starts_with("- ")).count()
        };
        assert_eq!(items(agrees), passed, "{section}");
        assert_eq!(items(disagrees), targets.len() - passed, "{section}");
        for t in targets {
            let listed_in = |part: &str| {
                part.lines()
                    .any(|l| l.starts_with(&format!("- [{}] {}:", t.role.as_str(), t.paper)))
            };
            assert_eq!(listed_in(agrees), t.pass, "{}", t.id);
            assert_eq!(listed_in(disagrees), !t.pass, "{}", t.id);
            // Every miss says what was tried against it and why it still misses.
            if !t.pass {
                let head = format!("- [{}] {}:", t.role.as_str(), t.paper);
                let mut after = disagrees.lines().skip_while(|l| !l.starts_with(&head));
                after.next();
                assert!(
                    after.next().is_some_and(|l| l.starts_with("  - Tried: "))
                        && after
                            .next()
                            .is_some_and(|l| l.starts_with("  - Why it misses: ")),
                    "{}: no tried / why under the miss\n{disagrees}",
                    t.id
                );
            }
        }
        assert!(
            md.contains("## Model changes tried") && md.contains("rocking_normal_load"),
            "the model-change section"
        );
        assert!(
            md.contains(plan.stage.source.lines().next().unwrap_or("")),
            "the stage file is quoted"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_results() {
    let a = run(&[ExperimentKind::ConstantVelocity], 0.1);
    let b = run(&[ExperimentKind::ConstantVelocity], 0.1);
    assert_eq!(
        a.1.results.without_wall_clock(),
        b.1.results.without_wall_clock()
    );
    let text =
        |r: &Reproduction| serde_json::to_string(&r.results.without_wall_clock()).expect("json");
    assert_eq!(text(&a.1), text(&b.1));
}

#[test]
fn fitted_targets_are_the_single_source_data_and_the_rest_are_predictions() {
    for (_, r) in [short(), sines()] {
        let res = &r.results;
        for t in &res.targets {
            let fitted = t.id.starts_with("single_source_matches_paper")
                || t.id.starts_with("single_source_omega0");
            assert_eq!(
                t.role,
                if fitted {
                    reproduce::targets::Role::Fitted
                } else {
                    reproduce::targets::Role::Predicted
                },
                "{}",
                t.id
            );
        }
        let count = |role, pass: bool| {
            res.targets
                .iter()
                .filter(|t| t.role == role && (t.pass || !pass))
                .count()
        };
        use reproduce::targets::Role::{Fitted, Predicted};
        assert_eq!(res.meta.fitted, count(Fitted, false));
        assert_eq!(res.meta.fitted_met, count(Fitted, true));
        assert_eq!(res.meta.predictions, count(Predicted, false));
        assert_eq!(res.meta.predictions_held, count(Predicted, true));
        assert_eq!(res.meta.fitted + res.meta.predictions, res.targets.len());
    }
    // The ω0 targets and the spread's target are decided when their runs are there.
    let ids: Vec<&str> = short()
        .1
        .results
        .targets
        .iter()
        .map(|t| t.id.as_str())
        .collect();
    for id in [
        "single_source_omega0_at_0.2mm_s",
        "single_source_omega0_at_0.6mm_s",
        "dsdf_advantage_10x_at_80pct_of_the_spread",
        "dsdf_advantage_10x_under_every_friction_law",
    ] {
        assert!(ids.contains(&id), "{ids:?}");
    }
}

#[test]
fn constant_velocity_rows_are_steady_state_means_over_the_seeds() {
    let (plan, r) = short();
    let seeds = reproduce::cv_seeds(plan.options.seed, plan.options.quick);
    assert!(seeds.len() >= 2, "quick mode runs several seeds");
    for row in &r.results.constant_velocity {
        assert_eq!(row.seeds, seeds);
        assert!(
            row.max_abs_error_nm_min <= row.max_abs_error_nm
                && row.max_abs_error_nm <= row.max_abs_error_nm_max,
            "{row:?}"
        );
        // The steady state starts after the experiment's own settle time and leaves at
        // least a fifth of the run.
        assert!(row.steady_from_s + 1e-12 >= row.run.settle_s.min(0.8 * row.run.duration_s));
        assert!(row.steady_from_s <= 0.8 * row.run.duration_s + 1e-9);
        // The start-up's peak is before the steady state, and the error entering it is
        // part of neither statistic twice: a settled run's error stays within 10 nm.
        if let Some(t) = row.startup.settled_within_10nm_s
            && t <= row.steady_from_s
        {
            assert!(row.max_abs_error_nm_max <= 10.0 + 1e-9, "{row:?}");
        }
    }
    // The sensitivity baseline is the first seed's constant-velocity run.
    for s in r.results.sensitivity.iter().filter(|s| s.baseline) {
        let cv = |d: reproduce::Drive| {
            r.results
                .constant_velocity
                .iter()
                .find(|c| c.velocity_mm_s == s.velocity_mm_s && c.drive == d)
                .expect("cv row")
        };
        let single = cv(reproduce::Drive::single_source());
        assert!(
            single.max_abs_error_nm_min <= s.single_source_max_abs_error_nm
                && s.single_source_max_abs_error_nm <= single.max_abs_error_nm_max
        );
    }
}

#[test]
fn a_stage_of_two_axes_runs_each_axis_in_turn() {
    resodrive::link_plugins();
    let mut options = Options::new(common::workspace_root().join("stages/u781-xy.toml"));
    options.quick = true;
    options.only = vec![ExperimentKind::ConstantVelocity];
    options.duration_scale = 0.1;
    let plan = reproduce::plan(&options).expect("the XY preset plans");
    assert_eq!(plan.axes.len(), 2);
    for job in &plan.jobs {
        // The moving axis is the one whose trajectory is set; the drive changes on both.
        for a in &plan.axes {
            assert!(
                job.overrides
                    .iter()
                    .any(|o| o.starts_with(&format!("{a}.drive.type=")))
            );
        }
    }
    let r = reproduce::execute(&plan, &|_, _| {}, &AtomicBool::new(false));
    let res = &r.results;
    for a in &plan.axes {
        let rows = res
            .constant_velocity
            .iter()
            .filter(|c| &c.axis == a)
            .count();
        assert_eq!(rows, 2 * reproduce::CV_VELOCITIES_MM_S.len(), "axis {a}");
    }
    let second = &plan.axes[1];
    let suffix = format!("_on_{second}");
    let on_second: Vec<_> = res.targets.iter().filter(|t| &t.axis == second).collect();
    assert!(!on_second.is_empty());
    assert!(on_second.iter().all(|t| t.id.ends_with(&suffix)));
    assert!(
        res.targets
            .iter()
            .filter(|t| t.axis == plan.axis)
            .all(|t| !t.id.contains("_on_"))
    );
}
