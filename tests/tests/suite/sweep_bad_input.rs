//! Bad sweep files and flags exit 2 before anything runs, naming the file, line:column and
//! the key path (and the allowed values where there is a list); nothing is written.

use crate::common;
use crate::sweep_support::*;

/// Runs `sweep plan` and `sweep run` on a sweep file with `body`; both must exit 2 with a
/// message holding every one of `needles`. The stage line is line 1, so `body` starts on 2.
fn refused(name: &str, body: &str, needles: &[&str]) {
    let dir = scratch(&format!("bad-{name}"));
    let path = sweep_file(&dir, "bad.toml", body);
    for args in [
        vec!["sweep", "plan", "bad.toml"],
        vec!["sweep", "run", "bad.toml", "--out", "out"],
    ] {
        let out = resodrive_in(&dir, &args);
        expect_code(&out, 2, &format!("{name}: {args:?}"));
        let stderr = common::stderr(&out);
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{name}: `{needle}` not in: {stderr}"
            );
        }
        assert!(stderr.contains(&path.file_name().unwrap().to_string_lossy().to_string()));
    }
    assert!(
        !dir.join("out").exists(),
        "{name}: a refused sweep created its output directory"
    );
}

const OK_EXPERIMENT: &str = "[experiment]\nduration_s = 0.05\n";

#[test]
fn an_unknown_experiment_key_is_named_with_the_allowed_ones() {
    refused(
        "experiment-key",
        "[experiment]\nduration = 0.05\n",
        &[
            "bad.toml:3:1:",
            "experiment.duration:",
            "unknown key",
            "`duration_s`",
        ],
    );
}

#[test]
fn a_range_without_steps_is_named() {
    refused(
        "range",
        &format!(
            "{OK_EXPERIMENT}[grid]\n\"x.friction.mu_static\" = {{ from = 0.25, to = 0.35, steps = 0 }}\n"
        ),
        &[
            "bad.toml:5:",
            "grid.\"x.friction.mu_static\".steps:",
            "[1, 100000]",
        ],
    );
}

#[test]
fn a_value_the_stage_rejects_points_at_its_level() {
    refused(
        "stage-value",
        &format!("{OK_EXPERIMENT}[grid]\n\"x.friction.mu_static\" = [0.3, -0.1]\n"),
        &[
            "bad.toml:5:",
            "grid.\"x.friction.mu_static\"[1]:",
            "axis[0].friction.mu_static",
        ],
    );
}

#[test]
fn a_key_of_no_axis_is_named_with_the_axes() {
    refused(
        "stage-key",
        &format!("{OK_EXPERIMENT}[grid]\n\"y.friction.mu_static\" = [0.3]\n"),
        &["bad.toml:5:", "grid.\"y.friction.mu_static\"", "`x`"],
    );
}

#[test]
fn zipped_keys_of_different_lengths_are_refused() {
    refused(
        "zip",
        &format!("{OK_EXPERIMENT}[zip]\nvelocity_mm_s = [0.025, 0.1]\nduration_s = [0.05]\n"),
        &["bad.toml:6:", "zip.duration_s:", "as many values"],
    );
}

#[test]
fn an_unknown_metric_lists_the_metrics() {
    refused(
        "metric",
        "[experiment]\nduration_s = 0.05\nmetrics = [\"max_error\"]\n",
        &[
            "bad.toml:4:",
            "experiment.metrics[0]:",
            "`max_abs_error_nm`",
        ],
    );
}

#[test]
fn an_unknown_trajectory_lists_the_kinds() {
    refused(
        "trajectory",
        &format!("{OK_EXPERIMENT}[grid]\ntrajectory = [\"ramp\", \"circle\"]\n"),
        &["bad.toml:5:", "grid.trajectory[1]:", "`hold`"],
    );
}

#[test]
fn bad_shards_exit_2() {
    let dir = scratch("bad-shard");
    let tiny = tiny();
    for (shard, needle) in [
        ("3/3", "must be < N"),
        ("1", "K/N"),
        ("slurm", "SLURM_ARRAY_TASK_ID"),
    ] {
        let out = resodrive_in(
            &dir,
            &[
                "sweep",
                "run",
                tiny.to_str().unwrap(),
                "--out",
                "out",
                "--shard",
                shard,
            ],
        );
        expect_code(&out, 2, shard);
        assert!(
            common::stderr(&out).contains(needle),
            "{shard}: {}",
            common::stderr(&out)
        );
    }
    assert!(!dir.join("out").exists());
}
