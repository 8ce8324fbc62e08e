//! A case that fails does not stop the others: with one case whose motor force overflows
//! (a non-finite state after a few servo cycles), the other cases still run and report
//! metrics, the failed one records its error, the exit status is 1, and the merge lists it.

use crate::common;
use crate::sweep_support::*;

#[test]
fn a_failing_case_is_recorded_and_the_sweep_goes_on() {
    let dir = scratch("failures");
    let sweep = sweep_file(
        &dir,
        "fail.toml",
        r#"
[experiment]
duration_s = 0.05

[[case]]
name = "first"

[[case]]
name = "overflow"
# 1e308 N of tip force: the slider's state overflows to a non-finite value.
"x.motor.max_amplitude_n" = 1e308

[[case]]
name = "last"
"x.friction.mu_static" = 0.25
"#,
    );
    let out = run(&dir, &sweep, "out", &["--jobs", "2"], 1);
    let stderr = common::stderr(&out);
    assert!(stderr.contains("1 of 3 cases failed"), "stderr: {stderr}");
    let all = rows(&dir.join("out/results.jsonl"));
    assert_eq!(all.len(), 3, "every case has a row");
    for row in &all {
        let name = row["params"]["case"].as_str().expect("case name");
        if name == "overflow" {
            assert_eq!(row["status"], "failed");
            let error = row["error"].as_str().expect("an error message");
            assert!(error.contains("non-finite"), "error: {error}");
            assert!(row["metrics"]["max_abs_error_nm"].is_null());
        } else {
            assert_eq!(row["status"], "ok", "{name}: {row}");
            assert!(
                row["metrics"]["max_abs_error_nm"]
                    .as_f64()
                    .is_some_and(|v| v.is_finite())
            );
        }
    }
    merge(&dir, &["out"], "merged", 0);
    let summary = std::fs::read_to_string(dir.join("merged/summary.md")).expect("summary");
    assert!(summary.contains("2 ok, 1 failed"), "{summary}");
    assert!(
        summary.contains("## Failed cases") && summary.contains("non-finite"),
        "{summary}"
    );
    // Rerunning does not rerun the failed case: its row is complete.
    let again = run(&dir, &sweep, "out", &[], 1);
    assert!(common::stdout(&again).contains("0 run now, 3 finished earlier"));
}
