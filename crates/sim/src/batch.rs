//! Batches of independent experiments, run in parallel.
//!
//! # Determinism
//!
//! Every member of a batch is a complete [`experiment::run`] with its own engine, seeded by
//! its own [`RunSpec::seed`]; members share nothing mutable. [`run_batch`] hands them to
//! rayon (`par_iter`) and collects the outcomes **in input order**, so the results are the
//! same bits whatever the number of threads or their scheduling (only
//! [`RunOutcome::wall_s`] differs). The `perf_batch` test runs one batch on a 1-thread and
//! a 2-thread pool and compares every series bit for bit.
//!
//! A parameter list (`--set` repeated per member) is a batch of `(stage, spec)` pairs:
//! [`run_members`].

use crate::experiment::{self, RunOutcome, RunSpec};
use crate::stage::StageConfig;
use rayon::prelude::*;
use resodrive_core::TraceSink;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs every spec on `stage` in parallel on the current rayon pool (all cores by default;
/// `pool.install(|| run_batch(..))` for another), without a trace sink. The outcomes are in
/// the order of `specs` and do not depend on the thread count (module docs).
pub fn run_batch(stage: &StageConfig, specs: &[RunSpec]) -> Vec<RunOutcome> {
    let stop = AtomicBool::new(false);
    specs
        .par_iter()
        .map(|spec| experiment::run(stage, spec, &mut (), &mut |_, _| {}, &stop))
        .collect()
}

/// As [`run_batch`] for members that differ in their stage too (a parameter list: one
/// stage per set of `--set` overrides), in input order.
pub fn run_members(members: &[(StageConfig, RunSpec)]) -> Vec<RunOutcome> {
    let stop = AtomicBool::new(false);
    members
        .par_iter()
        .map(|(stage, spec)| experiment::run(stage, spec, &mut (), &mut |_, _| {}, &stop))
        .collect()
}

/// As [`run_members`], but each outcome goes to `done(index, result)` as soon as its run
/// ends (completion order, on the worker thread) instead of being collected, so a caller
/// can write every result while the others still run (`resodrive sweep` appends a row per
/// case). Member `i` records into `make_sink(i)`, handed back with its outcome. A run that
/// panics gives `Err(message)` and the others go on; once `stop` is set, runs in flight
/// stop at their next servo boundary (`interrupted`) and runs not yet started are skipped
/// (no `done` call). Each run's bits are those of [`experiment::run`] on its own: the thread
/// count changes only the order of the calls and [`RunOutcome::wall_s`].
pub fn run_members_each<S, M, D>(
    members: &[(StageConfig, RunSpec)],
    stop: &AtomicBool,
    make_sink: M,
    done: D,
) where
    S: TraceSink,
    M: Fn(usize) -> S + Sync,
    D: Fn(usize, Result<(RunOutcome, S), String>) + Sync,
{
    members
        .par_iter()
        .enumerate()
        .for_each(|(i, (stage, spec))| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut sink = make_sink(i);
                let outcome = experiment::run(stage, spec, &mut sink, &mut |_, _| {}, stop);
                (outcome, sink)
            }))
            .map_err(|panic| {
                panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "the run panicked".to_string())
            });
            done(i, result);
        });
}

/// Runs `f` on a fresh rayon pool of `threads` threads (0: one per core), so that the
/// batches inside it use that many (`with_threads(1, || run_batch(..))` is the one-core
/// reference of `resodrive bench`'s `parallel_speedup`).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    Ok(pool.install(f))
}
