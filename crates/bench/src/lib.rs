//! What `resodrive bench` measures, in one place that the command, the criterion benches
//! (`benches/benches/servo_step.rs`) and the `perf_*` tests all reach: the cases' stages and
//! trajectories ([`cases`]) and the monomorphized single-axis runner ([`MonoAxis`]) that
//! the stage-file path's dispatch cost is measured against.

#![warn(missing_docs)]

pub mod cases;
pub mod mono;

pub use mono::{MonoAxis, concrete};
