//! The presets' outputs held to recorded bytes: for each preset, a fixed run's `run --json`
//! (minus the wall-clock fields) and its MCAP — the file's bytes and, apart from framing
//! and compression, its messages — must be what tests/data/golden/ recorded. A refactoring
//! that leaves a preset's values as they are must leave these alone; a change that means to
//! move them re-records the files (below) and says why in its commit.
//!
//! Re-record: `RESODRIVE_BLESS_GOLDEN=1 cargo test --release --test suite golden_outputs::`,
//! with `RESODRIVE_GOLDEN_BIN=PATH` to record another build's outputs (the binary before a
//! change, to prove the change left them alone).

use crate::common;
use crate::records_cli_support::{messages, scratch_dir};
use serde_json::{Value, json};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Each preset with the flags of its fixed run: long enough for the loop to settle and the
/// single-source stick-slip to start, short enough for CI.
const CASES: &[(&str, &[&str])] = &[
    (
        "piline-single-axis.toml",
        &["--velocity-mm-s", "0.1", "--duration-s", "0.1"],
    ),
    (
        "piline-single-axis.toml",
        &[
            "--velocity-mm-s",
            "0.025",
            "--duration-s",
            "0.1",
            "--drive",
            "single_source",
        ],
    ),
    (
        "piline-two-source.toml",
        &["--velocity-mm-s", "0.1", "--duration-s", "0.05"],
    ),
    (
        "u781-xy.toml",
        &["--trajectory", "circle", "--duration-s", "0.05"],
    ),
    (
        "xyz-stack.toml",
        &["--velocity-mm-s", "0.1", "--duration-s", "0.05"],
    ),
    (
        "rotary-stage.toml",
        &["--velocity-mm-s", "0.1", "--duration-s", "0.05"],
    ),
    (
        "inertia-linear.toml",
        &["--velocity-mm-s", "0.1", "--duration-s", "0.05"],
    ),
];

/// `run --json` fields that depend on the machine, not on the simulation.
const WALL_CLOCK_FIELDS: &[&str] = &[
    "wall_s",
    "servo_steps_per_s",
    "realtime_factor",
    "peak_rss_mb",
];

/// 64-bit FNV-1a: a fixed, dependency-free digest (a change detector, not a signature).
fn fnv1a(bytes: impl IntoIterator<Item = u8>, mut hash: u64) -> u64 {
    for b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// What case `index` produces with `bin`: the JSON summary without wall-clock fields, the
/// MCAP file's digest, and the digest and count of its messages (topic, schema name, log and
/// publish time, payload, in file order).
fn outputs(bin: &PathBuf, index: usize) -> Value {
    let (stage, flags) = CASES[index];
    // The MCAP's metadata holds the command line and the stage's text: a copy of stages/
    // in a scratch directory, relative paths and a fixed argv[0] keep both the same from
    // one checkout, machine and binary to the next.
    let dir = scratch_dir(&format!("golden-{index}"));
    copy_dir(
        &common::workspace_root().join("stages"),
        &dir.join("stages"),
    );
    let out = Command::new(bin)
        .arg0("resodrive")
        .current_dir(&dir)
        .arg("run")
        .arg(format!("stages/{stage}"))
        .args(flags)
        .args(["--json", "--mcap", "run.mcap"])
        .output()
        .expect("run resodrive");
    let mcap = dir.join("run.mcap");
    assert!(
        out.status.success(),
        "{stage} {flags:?}: exit {:?}\n{}",
        out.status.code(),
        common::stderr(&out)
    );
    let mut summary: Value = serde_json::from_slice(&out.stdout).expect("run --json is JSON");
    let object = summary.as_object_mut().expect("a JSON object");
    for field in WALL_CLOCK_FIELDS {
        assert!(object.remove(*field).is_some(), "run --json lost `{field}`");
    }
    let bytes = std::fs::read(&mcap).expect("the MCAP was written");
    let all = messages(&bytes);
    let mut digest = FNV_OFFSET;
    for m in &all {
        for part in [m.topic.as_bytes(), m.schema.as_bytes(), m.text.as_bytes()] {
            digest = fnv1a(part.iter().copied().chain([0]), digest);
        }
        digest = fnv1a(m.log_time.to_le_bytes(), digest);
        digest = fnv1a(m.publish_time.to_le_bytes(), digest);
    }
    json!({
        "stage": stage,
        "flags": flags,
        "run_json": summary,
        "mcap_file_digest": format!("{:016x}", fnv1a(bytes.iter().copied(), FNV_OFFSET)),
        "mcap_messages": all.len(),
        "mcap_messages_digest": format!("{digest:016x}"),
    })
}

/// Copies the directory tree `from` to `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("scratch stages directory");
    for entry in std::fs::read_dir(from).expect("stages/ reads") {
        let path = entry.expect("stages/ entry").path();
        let target = to.join(path.file_name().expect("a file name"));
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).expect("copy a stage file");
        }
    }
}

fn golden_file(index: usize) -> PathBuf {
    let (stage, _) = CASES[index];
    common::workspace_root()
        .join("tests/data/golden")
        .join(format!("{index}-{}.json", stage.trim_end_matches(".toml")))
}

#[test]
fn every_preset_gives_the_recorded_outputs() {
    let bin = std::env::var_os("RESODRIVE_GOLDEN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| common::binary().to_path_buf());
    let bless = std::env::var_os("RESODRIVE_BLESS_GOLDEN").is_some();
    let mut differ = Vec::new();
    for index in 0..CASES.len() {
        let got = outputs(&bin, index);
        let file = golden_file(index);
        if bless {
            std::fs::create_dir_all(file.parent().unwrap()).unwrap();
            let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
            std::fs::write(&file, text).unwrap();
            continue;
        }
        let text = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("{}: {e} (re-record: see this module)", file.display()));
        let want: Value = serde_json::from_str(&text).expect("golden file is JSON");
        if got != want {
            differ.push(format!(
                "{}:\n  recorded {}\n  now      {}",
                file.display(),
                want,
                got
            ));
        }
    }
    assert!(
        differ.is_empty(),
        "outputs moved from the recorded ones:\n{}",
        differ.join("\n")
    );
}
