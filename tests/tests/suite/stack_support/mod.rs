//! Shared helpers of the `stack_*` tests: stage files, overrides, the engine, the CLI.
#![allow(dead_code)]

use resodrive::sim::engine::Engine;
use resodrive::sim::stage::{StageConfig, load_stage};
use resodrive::sim::trajectory::Trajectory;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// A stage file of `stages/` with `--set` overrides.
pub fn stage(file: &str, overrides: &[&str]) -> StageConfig {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_stage(&workspace_root().join("stages").join(file), &sets)
        .unwrap_or_else(|e| panic!("{file}: {e}"))
        .config
}

/// Index of axis `name`.
pub fn axis(stage: &StageConfig, name: &str) -> usize {
    stage.axis_index(name).expect("axis exists")
}

/// Every axis holding 0 but `moving`, which follows `trajectory`.
pub fn one_moving(stage: &StageConfig, moving: usize, trajectory: Trajectory) -> Vec<Trajectory> {
    (0..stage.axes.len())
        .map(|i| {
            if i == moving {
                trajectory.clone()
            } else {
                Trajectory::Hold { position_m: 0.0 }
            }
        })
        .collect()
}

/// Runs `engine` for `cycles` servo cycles, calling `each` after every one.
pub fn run(engine: &mut Engine, cycles: u64, mut each: impl FnMut(&Engine)) {
    for _ in 0..cycles {
        engine.step(&mut ());
        each(engine);
    }
}

/// The `resodrive` binary of this build's profile (built on first use into the same
/// target directory, `cargo build -p resodrive --profile <profile>`).
pub fn binary() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("path of the test executable");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>/deps/<test>")
            .to_path_buf();
        let target_dir = profile_dir
            .parent()
            .expect("target/<profile>")
            .to_path_buf();
        let profile = match profile_dir.file_name().and_then(|n| n.to_str()) {
            Some("debug") => "dev".to_string(),
            Some(name) => name.to_string(),
            None => panic!("cannot tell the profile from {}", profile_dir.display()),
        };
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args(["build", "--quiet", "-p", "resodrive", "--profile", &profile])
            .arg("--manifest-path")
            .arg(workspace_root().join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", &target_dir)
            .status()
            .expect("run cargo build -p resodrive");
        assert!(status.success(), "cargo build -p resodrive failed");
        profile_dir.join(format!("resodrive{}", std::env::consts::EXE_SUFFIX))
    })
}

/// Runs `resodrive ARGS…` from the workspace root.
pub fn resodrive(args: &[&str]) -> Output {
    Command::new(binary())
        .args(args)
        .current_dir(workspace_root())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run resodrive")
}
