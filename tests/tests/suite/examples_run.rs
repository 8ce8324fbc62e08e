//! Every example under examples/examples/ runs to exit 0: each plugin example asserts that
//! its plugin moves the slider, so a change to the presets or the engine that breaks a
//! recipe of docs/architecture.md fails here rather than in a user's hands.
//!
//! `cargo test --workspace` builds the examples beside this test binary
//! (`target/<profile>/examples/`); run alone, build them first with
//! `cargo build -p resodrive-examples --release --examples`.

use crate::common;
use std::path::PathBuf;
use std::process::Command;

/// The example programs' names, from the source files (so a new example is run too).
fn example_names() -> Vec<String> {
    let dir = common::workspace_root().join("examples/examples");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            (path.extension()? == "rs").then(|| path.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    names
}

/// `target/<profile>/examples/`, next to `target/<profile>/deps/` where this test runs.
fn examples_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    exe.parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>/deps/<test>")
        .join("examples")
}

#[test]
fn every_example_runs_to_success() {
    let names = example_names();
    assert!(names.len() >= 8, "examples found: {names:?}");
    for name in names {
        let bin = examples_dir().join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
        assert!(
            bin.is_file(),
            "{} missing: build the examples (cargo build -p resodrive-examples --release --examples)",
            bin.display()
        );
        let out = Command::new(&bin)
            .current_dir(common::workspace_root())
            .output()
            .expect("run the example");
        assert!(
            out.status.success(),
            "example {name} exited {:?}\nstdout: {}\nstderr: {}",
            out.status.code(),
            common::stdout(&out),
            common::stderr(&out)
        );
    }
}
