//! Bad output paths are bad input: exit 2 before any simulation runs (a 60 s run that would
//! take many seconds returns at once), nothing created, nothing existing overwritten without
//! `--force`; with `--force` the file is replaced by a valid record.

use crate::common;
use crate::records_cli_support;

use records_cli_support::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// A run long enough that simulating any of it would show: 60 s simulated.
const LONG: [&str; 2] = ["--duration-s", "60"];

/// Well below the wall time of the 60 s run (many seconds in release, far more in debug), far
/// above the time to load a stage and check paths.
const FAST: Duration = Duration::from_secs(5);

fn run_timed(dir: &Path, outputs: &[&str]) -> (std::process::Output, Duration) {
    let stage = stage();
    let mut args = vec!["run", stage.to_str().expect("UTF-8 path")];
    args.extend_from_slice(&LONG);
    args.extend_from_slice(outputs);
    common::binary(); // built (or found) before the clock starts
    let start = Instant::now();
    let out = resodrive_in(dir, &args);
    (out, start.elapsed())
}

fn assert_bad_input(out: &std::process::Output, elapsed: Duration, mentions: &[&str]) {
    let stderr = common::stderr(out);
    assert_eq!(
        out.status.code(),
        Some(2),
        "exit 2 (bad input); stderr: {stderr}"
    );
    assert!(elapsed < FAST, "took {elapsed:?}: it simulated first");
    for m in mentions {
        assert!(stderr.contains(m), "stderr names {m}: {stderr}");
    }
    assert!(
        common::stdout(out).is_empty(),
        "no summary: {}",
        common::stdout(out)
    );
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn missing_directory_exits_2_at_once_and_creates_nothing() {
    let dir = scratch_dir("missing-dir");
    let (out, elapsed) = run_timed(&dir, &["--mcap", "/nonexistent/dir/x.mcap"]);
    assert_bad_input(&out, elapsed, &["--mcap", "/nonexistent/dir"]);
    assert!(!Path::new("/nonexistent/dir").exists());

    // Every path is checked before any file is opened: the good CSV is not created either.
    let (out, elapsed) = run_timed(
        &dir,
        &[
            "--csv",
            "ok.csv",
            "--mcap",
            "missing/x.mcap",
            "--wav",
            "ok.wav",
        ],
    );
    assert_bad_input(&out, elapsed, &["--mcap", "missing"]);
    assert_eq!(entries(&dir), Vec::<String>::new(), "nothing created");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn existing_file_needs_force() {
    let dir = scratch_dir("existing");
    let precious = b"results of last week's run, not a valid MCAP\n".repeat(100);
    let target = dir.join("old.mcap");
    std::fs::write(&target, &precious).expect("write the existing file");

    let (out, elapsed) = run_timed(&dir, &["--csv", "new.csv", "--mcap", "old.mcap"]);
    assert_bad_input(&out, elapsed, &["old.mcap", "--force"]);
    assert_eq!(
        std::fs::read(&target).expect("still there"),
        precious,
        "the existing file is byte-identical"
    );
    assert_eq!(entries(&dir), ["old.mcap"], "no CSV, no .partial");

    // The same for CSV and WAV targets.
    for flag in ["--csv", "--wav"] {
        let (out, elapsed) = run_timed(&dir, &[flag, "old.mcap"]);
        assert_bad_input(&out, elapsed, &[flag, "--force"]);
        assert_eq!(std::fs::read(&target).expect("still there"), precious);
    }

    // With --force the file is replaced, by a valid MCAP of the run.
    let out = run_in(
        &dir,
        &["--duration-s", "0.05", "--mcap", "old.mcap", "--force"],
    );
    assert_success(&out, "run --force");
    let bytes = std::fs::read(&target).expect("replaced");
    assert_ne!(bytes, precious);
    let servo = counts(&messages(&bytes))
        .get("/resodrive/x/servo")
        .copied()
        .unwrap_or(0);
    assert_eq!(servo, cycles_for(0.05));
    assert_eq!(entries(&dir), ["old.mcap"], "no .partial left");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_outputs_on_one_path_are_bad_input() {
    let dir = scratch_dir("same-path");
    let (out, elapsed) = run_timed(&dir, &["--mcap", "run.out", "--csv", "./run.out"]);
    assert_bad_input(&out, elapsed, &["run.out"]);
    assert_eq!(entries(&dir), Vec::<String>::new(), "nothing created");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_directory_is_not_an_output_file() {
    let dir = scratch_dir("is-dir");
    std::fs::create_dir(dir.join("sub")).expect("sub dir");
    let (out, elapsed) = run_timed(&dir, &["--mcap", "sub", "--force"]);
    assert_bad_input(&out, elapsed, &["sub"]);
    assert_eq!(entries(&dir), ["sub"]);
    assert_eq!(entries(&dir.join("sub")), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mcap_only_flags_without_mcap_or_out_of_range_exit_2_at_once() {
    let dir = scratch_dir("mcap-only-flags");
    for (flags, mentions) in [
        (&["--tf-every", "5"][..], &["--tf-every", "add --mcap"][..]),
        (
            &["--mcap-zstd-level", "-3"],
            &["--mcap-zstd-level", "add --mcap"],
        ),
        (
            &["--mcap", "run.mcap", "--mcap-zstd-level", "20"],
            &["--mcap-zstd-level", "-7..=19"],
        ),
        (
            &["--mcap", "run.mcap", "--mcap-zstd-level", "-8"],
            &["--mcap-zstd-level", "-7..=19"],
        ),
    ] {
        let (out, elapsed) = run_timed(&dir, flags);
        assert_bad_input(&out, elapsed, mentions);
    }
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
}
