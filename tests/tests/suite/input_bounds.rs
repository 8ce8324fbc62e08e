//! Resource bounds and non-finite numbers, as the hardening fuzz found them: a servo rate of
//! 1e30 passed `check` and panicked in `run` (capacity overflow), 1e12 and `substeps =
//! 4294967295` aborted allocating 80 GB, `--duration-s 1e308` could never end, an encoder
//! resolution of 5e-324 ran to `"max_abs_error_nm": null`. Each is now refused by `check`
//! and `run` alike, exit 2, naming the file, line:column and the key.
use crate::common::{self, workspace_root};
use std::path::{Path, PathBuf};

/// The single-axis preset with `key = …` (the first such line) given `value`, written to a
/// fresh directory; returns its path.
fn preset_with(tag: &str, key: &str, value: &str) -> PathBuf {
    let text = std::fs::read_to_string(workspace_root().join("stages/piline-single-axis.toml"))
        .expect("read the preset");
    let mut done = false;
    let edited: Vec<String> = text
        .lines()
        .map(|line| {
            let t = line.trim_start();
            if !done && t.starts_with(key) && t[key.len()..].trim_start().starts_with('=') {
                done = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect();
    assert!(done, "the preset has a `{key} =` line");
    let dir = std::env::temp_dir().join(format!("resodrive-bounds-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stage.toml");
    std::fs::write(&path, edited.join("\n") + "\n").unwrap();
    path
}

/// `check` and a short `run` of `stage` both exit 2 and say each of `says`.
fn refused(stage: &Path, says: &[&str]) {
    let stage = stage.to_str().unwrap();
    for args in [
        vec!["check", stage],
        vec!["run", stage, "--duration-s", "0.05", "--json"],
    ] {
        let out = common::resodrive(&args);
        let stderr = common::refused(&out, format_args!("{args:?}"));
        for s in says {
            assert!(stderr.contains(s), "{args:?} says {s:?}: {stderr}");
        }
    }
}

#[test]
fn servo_rates_beyond_the_limit_are_refused_with_the_key() {
    for (tag, rate) in [("r30", "1e30"), ("r12", "1e12"), ("r7", "2e6")] {
        let stage = preset_with(tag, "servo_rate_hz", rate);
        refused(&stage, &["stage.toml:", "servo_rate_hz", "at most 1e6"]);
    }
}

#[test]
fn substeps_beyond_the_limits_are_refused_with_the_key() {
    let stage = preset_with("s32", "substeps", "4294967295");
    refused(&stage, &["stage.toml:", "substeps", "1..=65536"]);
    // Within the count limit, but 20 kHz × 65 536 is a 0.76 ns substep.
    let stage = preset_with("s16", "substeps", "65536");
    refused(&stage, &["stage.toml:", "substeps", "substeps per second"]);
}

#[test]
fn a_subnormal_value_is_refused_with_the_key() {
    let stage = preset_with("sub", "resolution_m", "5e-324");
    refused(
        &stage,
        &["stage.toml:", "encoder.resolution_m", "subnormal"],
    );
}

#[test]
fn a_duration_beyond_the_cycle_limit_is_bad_input() {
    let stage = common::piline_stage();
    let stage = stage.to_str().unwrap();
    for duration in ["1e308", "1e12", "1e-9"] {
        let out = common::resodrive(["run", stage, "--duration-s", duration, "--json"]);
        let stderr = common::stderr(&out);
        assert_eq!(
            out.status.code(),
            Some(2),
            "--duration-s {duration}: {stderr}"
        );
        assert!(
            stderr.contains("--duration-s") && stderr.contains("at most"),
            "--duration-s {duration}: {stderr}"
        );
    }
}

/// An endless device named as a stage file, or as the file a table is taken from, is
/// refused at the input limit instead of filling memory.
#[test]
fn an_endless_input_file_is_refused_at_the_limit() {
    refused(Path::new("/dev/zero"), &["/dev/zero", "16 MiB"]);
    let dir = std::env::temp_dir().join(format!("resodrive-bounds-{}-endless", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let stage = dir.join("stage.toml");
    std::fs::write(&stage, "[[axis]]\nfrom = \"/dev/zero#x\"\n").unwrap();
    refused(
        &stage,
        &["stage.toml:2:1", "axis[0].from", "/dev/zero", "16 MiB"],
    );
}
