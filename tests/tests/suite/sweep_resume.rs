//! Resuming after SIGKILL: a sweep killed mid-way, with half a row left at the end of its
//! results (a kill during the write), reruns only the cases without a complete row; the rows
//! written before the kill stay as they were, the half row is dropped, every case ends with
//! exactly one row.

use crate::common;
use crate::sweep_support::*;
use std::process::{Command, Stdio};
use std::time::Duration;

const CASES: usize = 8;

fn complete_lines(path: &std::path::Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

#[test]
fn a_killed_sweep_resumes_with_the_missing_cases_only() {
    let dir = scratch("resume");
    let sweep = sweep_file(
        &dir,
        "resume.toml",
        "[experiment]\nduration_s = 0.3\n[grid]\ndrive = [\"single_source\", \"dsdf\"]\n\"x.friction.mu_static\" = [0.25, 0.28, 0.31, 0.34]\n",
    );
    let results = dir.join("out/results.jsonl");
    let mut child = Command::new(common::binary())
        .args([
            "sweep",
            "run",
            sweep.to_str().expect("UTF-8"),
            "--out",
            "out",
            "--jobs",
            "1",
        ])
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start resodrive sweep run");
    common::poll_until(
        &mut child,
        Duration::from_secs(120),
        "two rows were written",
        || complete_lines(&results) >= 2,
    );
    child.kill().expect("SIGKILL");
    child.wait().expect("reap");
    let before = std::fs::read(&results).expect("results after the kill");
    let done = before.iter().filter(|&&c| c == b'\n').count();
    assert!(
        done < CASES,
        "every case finished before the kill; nothing to resume"
    );
    // A row cut short by a kill during its write.
    let complete_before = before[..before
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |i| i + 1)]
        .to_vec();
    let mut damaged = complete_before.clone();
    damaged.extend_from_slice(br#"{"index":3,"id":"0123456789abcdef","params":{"#);
    std::fs::write(&results, &damaged).expect("write a half row");

    let out = run(&dir, &sweep, "out", &["--jobs", "2"], 0);
    let stdout = common::stdout(&out);
    let expected = format!(
        "{CASES} cases ({} run now, {done} finished earlier)",
        CASES - done
    );
    assert!(
        stdout.contains(&expected),
        "expected `{expected}` in: {stdout}"
    );

    let after = std::fs::read(&results).expect("results after the resume");
    assert!(
        after.starts_with(&complete_before),
        "the rows written before the kill changed"
    );
    let all = rows(&results);
    assert_eq!(all.len(), CASES, "one row per case");
    let mut ids: Vec<&str> = all.iter().map(|r| r["id"].as_str().expect("id")).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), CASES, "a case was run twice");
    assert!(
        !ids.contains(&"0123456789abcdef"),
        "the half row was taken for a result"
    );

    // A third run finds nothing to do.
    let again = run(&dir, &sweep, "out", &[], 0);
    assert!(common::stdout(&again).contains(&format!("0 run now, {CASES} finished earlier")));
}
