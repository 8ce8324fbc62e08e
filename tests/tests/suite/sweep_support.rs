//! Helpers of the `sweep_*` tests: scratch directories, sweep files written for a test, the
//! `resodrive sweep` commands run in a directory, and the merged files compared.
#![allow(dead_code)]

use crate::common;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The merged files that must be byte-identical however the sweep was split.
pub const DETERMINISTIC: [&str; 3] = ["results.jsonl", "results.csv", "summary.md"];

/// `sweeps/tiny.toml`.
pub fn tiny() -> PathBuf {
    common::workspace_root().join("sweeps/tiny.toml")
}

/// A fresh, empty scratch directory for test `name`.
pub fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("sweep", name)
}

/// Writes a sweep file `name` in `dir` on the PILine stage: `body` is everything after the
/// `stage` line (its `[experiment]`, `[grid]`, …).
pub fn sweep_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let stage = common::piline_stage();
    let text = format!("stage = {:?}\n{body}", stage.display().to_string());
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write sweep file");
    path
}

pub use common::resodrive_in;

/// Panics with the output unless the command exited `code`.
pub fn expect_code(out: &Output, code: i32, what: &str) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "{what}: expected exit {code}\nstdout: {}\nstderr: {}",
        common::stdout(out),
        common::stderr(out)
    );
}

/// `sweep run SWEEP --out OUT [extra…]` in `cwd`, asserting exit `code`.
pub fn run(cwd: &Path, sweep: &Path, out: &str, extra: &[&str], code: i32) -> Output {
    let mut args = vec![
        "sweep",
        "run",
        sweep.to_str().expect("UTF-8 path"),
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    let o = resodrive_in(cwd, &args);
    expect_code(&o, code, &format!("sweep run {out} {extra:?}"));
    o
}

/// `sweep merge DIRS… --out OUT` in `cwd`, asserting exit `code`.
pub fn merge(cwd: &Path, dirs: &[&str], out: &str, code: i32) -> Output {
    let mut args = vec!["sweep", "merge"];
    args.extend_from_slice(dirs);
    args.extend_from_slice(&["--out", out]);
    let o = resodrive_in(cwd, &args);
    expect_code(&o, code, &format!("sweep merge {dirs:?}"));
    o
}

/// The complete rows of a `results.jsonl`, parsed.
pub fn rows(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).expect("results.jsonl reads");
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("row {l:?}: {e}")))
        .collect()
}

/// Asserts that the deterministic merged files of `a` and `b` are equal byte for byte.
pub fn assert_same_merge(a: &Path, b: &Path, what: &str) {
    for name in DETERMINISTIC {
        let x = std::fs::read(a.join(name))
            .unwrap_or_else(|e| panic!("{}: {e}", a.join(name).display()));
        let y = std::fs::read(b.join(name))
            .unwrap_or_else(|e| panic!("{}: {e}", b.join(name).display()));
        assert!(
            x == y,
            "{what}: {name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}
