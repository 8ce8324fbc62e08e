//! Merge checks its inputs against the plan: shards of two different sweep files are refused
//! (exit 2, nothing written), a missing shard is reported by id (exit 1), and a shard given
//! twice is reported as duplicated.

use crate::common;
use crate::sweep_support::*;

const BODY: &str =
    "[experiment]\nduration_s = 0.05\n[grid]\ndrive = [\"single_source\", \"dsdf\"]\n";

#[test]
fn shards_of_two_sweep_files_are_refused_and_gaps_are_reported() {
    let dir = scratch("merge-checks");
    let a = sweep_file(&dir, "a.toml", BODY);
    let b = sweep_file(
        &dir,
        "b.toml",
        &format!("{BODY}\"x.friction.mu_static\" = [0.25]\n"),
    );
    run(&dir, &a, "a0", &["--shard", "0/2"], 0);
    run(&dir, &a, "a1", &["--shard", "1/2"], 0);
    run(&dir, &b, "b1", &["--shard", "1/2"], 0);

    let out = merge(&dir, &["a0", "b1"], "mixed", 2);
    let stderr = common::stderr(&out);
    assert!(stderr.contains("different sweep files"), "stderr: {stderr}");
    assert!(
        stderr.contains("a0") && stderr.contains("b1"),
        "names both directories: {stderr}"
    );
    assert!(
        !dir.join("mixed/results.csv").exists(),
        "a refused merge wrote results"
    );

    let out = merge(&dir, &["a0"], "half", 1);
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("a1/manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    let missing = manifest["cases"][0].as_str().expect("shard 1's case id");
    assert!(
        common::stderr(&out).contains(missing),
        "the missing id is named: {}",
        common::stderr(&out)
    );
    let summary = std::fs::read_to_string(dir.join("half/summary.md")).expect("summary");
    assert!(
        summary.contains("1 missing") && summary.contains(missing),
        "{summary}"
    );

    let out = merge(&dir, &["a0", "a1", "a0"], "twice", 1);
    assert!(
        common::stderr(&out).contains("duplicated 1"),
        "{}",
        common::stderr(&out)
    );

    merge(&dir, &["a0", "a1"], "full", 0);
    // The same --out again needs --force.
    merge(&dir, &["a0", "a1"], "full", 2);
}
