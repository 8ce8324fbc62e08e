//! Stage files and the servo loop of resodrive.
//!
//! - [`stage`]: the stage-file schema, `--set` overrides, validation with located errors;
//! - [`encoder`]: the quantized, optionally noisy position encoder;
//! - [`trajectory`]: setpoint generators (ramp, sine, point-to-point, table, circle);
//! - [`engine`]: the servo step, the hot path;
//! - [`stack`]: the rigid stack of stacked axes on rapier3d-f64 (loads, coupling, poses);
//! - [`metrics`]: following error, velocity ripple, noise level, stick-slip frequency;
//! - [`push`]: a drive's push against effort and its breakaway effort (`inspect`);
//! - [`experiment`]: one run of a stage along a trajectory, summarized;
//! - [`compare`]: the overrides that swap an axis' controller (`reproduce --compare`, the
//!   compensated bench case);
//! - [`batch`]: independent runs in parallel (rayon, deterministic), the monomorphized
//!   single-axis runner of `resodrive bench`.
#![warn(missing_docs)]

pub mod batch;
pub mod compare;
pub mod encoder;
pub mod engine;
pub mod experiment;
pub mod metrics;
pub mod push;
pub mod stack;
pub mod trajectory;

/// The stage schema and loader, now the `resodrive-stage` crate (re-exported here so
/// `resodrive_sim::stage::…` paths keep working).
pub use resodrive_stage as stage;
