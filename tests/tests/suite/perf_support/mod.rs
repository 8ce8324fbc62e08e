//! Shared helpers of the `perf_*` tests: the cases of `resodrive bench`.
#![allow(dead_code)]

use resodrive::bench::cases as bench_cases;
use resodrive::sim::stage::StageConfig;
use std::path::{Path, PathBuf};

/// A stage file of `stages/`.
pub fn stage_path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../stages")
        .join(file)
}

/// `file` of `stages/` with every axis on `law` and `drive`, as `resodrive bench` sets them
/// ([`resodrive::bench::cases::case_stage`]).
pub fn case_stage(file: &str, law: &str, drive: &str) -> StageConfig {
    bench_cases::case_stage(&stage_path(file), law, drive)
        .unwrap_or_else(|e| panic!("{file} {law} {drive}: {e}"))
}
