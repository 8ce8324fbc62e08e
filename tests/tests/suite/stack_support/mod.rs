//! Shared helpers of the `stack_*` tests: stage files, overrides, the engine, the CLI.
#![allow(dead_code)]

pub use crate::common::workspace_root;
use resodrive::sim::engine::Engine;
use resodrive::sim::stage::{StageConfig, load_stage};
use resodrive::sim::trajectory::Trajectory;
use std::process::{Command, Output};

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

/// Runs `resodrive ARGS…` from the workspace root.
pub fn resodrive(args: &[&str]) -> Output {
    Command::new(crate::common::binary())
        .args(args)
        .current_dir(workspace_root())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run resodrive")
}
