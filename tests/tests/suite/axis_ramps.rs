//! Closed-loop ramps on the PILine single axis: at 0.01, 0.1 and 1 mm/s
//! the slider's mean velocity after the acceleration phase is within 5 % of the command,
//! with both drives, on `stages/piline-single-axis.toml` as it stands (only the drive is
//! overridden).

use crate::common;

use resodrive::core::Real;
use resodrive::sim::experiment::{self, AxisSummary, RunSpec};
use resodrive::sim::metrics;
use resodrive::sim::stage::load_stage;

/// Acceleration limit of the ramp [m/s²] (the CLI's default 100 mm/s²): 1 mm/s is reached
/// after 10 ms.
const ACCELERATION_M_S2: Real = 0.1;

/// Time excluded from the statistics after the acceleration phase [s]: the start-up of the
/// preset's fitted (soft) loop, which catches up the lag of the ramp within ≈ 0.2 s (the
/// reproduction's steady state starts at 0.25 s, docs/reproduction.md). Within it the mean
/// velocity runs well over the command while the lag is made up.
const SETTLE_AFTER_ACCELERATION_S: Real = 0.25;

/// Runs a ramp at `velocity_mm_s` for `duration_s` with drive `drive` and returns the axis
/// summary (mean velocity is the least-squares slope of the true position after settling).
fn ramp(drive: &str, velocity_mm_s: Real, duration_s: Real) -> AxisSummary {
    ramp_run(drive, velocity_mm_s, duration_s).0
}

/// [`ramp`], also returning the mean velocity [mm/s] of each of [`WINDOWS`] equal windows
/// of the measured stretch.
fn ramp_run(drive: &str, velocity_mm_s: Real, duration_s: Real) -> (AxisSummary, Vec<Real>) {
    resodrive::link_plugins();
    let overrides = vec![format!("x.drive.type={drive}")];
    let stage = load_stage(&common::piline_stage(), &overrides).unwrap_or_else(|e| panic!("{e}"));
    let velocity_m_s = velocity_mm_s * 1e-3;
    let spec = RunSpec::ramp(
        velocity_m_s,
        ACCELERATION_M_S2,
        duration_s,
        SETTLE_AFTER_ACCELERATION_S + velocity_m_s / ACCELERATION_M_S2,
    )
    .with_seed(1);
    let outcome = experiment::run_quietly(&stage.config, &spec);
    assert!(!outcome.interrupted);
    assert_eq!(outcome.drive, drive);
    let summary = outcome.axis_summary(0);
    eprintln!(
        "{drive:>13} {velocity_mm_s:>5} mm/s for {duration_s} s: mean velocity {:.6} mm/s, \
         max error {:.1} nm, rms {:.1} nm, ripple {:.3}",
        summary.mean_velocity_mm_s,
        summary.max_abs_error_nm,
        summary.rms_error_nm,
        summary.velocity_ripple
    );
    let dt = 1.0 / outcome.servo_rate_hz;
    let settle = (spec.settle_s / dt).round() as usize;
    let measured = &outcome.series[0].position_m[settle..];
    let len = measured.len() / WINDOWS;
    let windows: Vec<Real> = (0..WINDOWS)
        .map(|w| metrics::mean_velocity(&measured[w * len..(w + 1) * len], dt, 0) * 1e3)
        .collect();
    eprintln!("{drive:>13} {velocity_mm_s:>5} mm/s window means [mm/s]: {windows:.4?}");
    (summary, windows)
}

/// Windows of the measured stretch in [`ramps_hold_their_velocity_in_every_window`].
const WINDOWS: usize = 5;

/// Asserts the mean velocity is within 5 % of the command.
fn assert_reaches(drive: &str, velocity_mm_s: Real, duration_s: Real) {
    let summary = ramp(drive, velocity_mm_s, duration_s);
    let relative = (summary.mean_velocity_mm_s - velocity_mm_s) / velocity_mm_s;
    assert!(
        relative.abs() <= 0.05,
        "{drive} at {velocity_mm_s} mm/s: mean velocity {} mm/s ({:+.2} %)",
        summary.mean_velocity_mm_s,
        100.0 * relative
    );
}

// Durations: long enough that the measured stretch covers thousands of encoder counts and
// many periods of any limit cycle (0.01 mm/s × 0.98 s ≈ 9.8 µm; 1 mm/s × 0.27 s ≈ 270 µm),
// short enough for well under 10 s per test in release.

/// One test per drive, velocity [mm/s] and duration [s]: [`assert_reaches`].
macro_rules! ramp_tests {
    ($($name:ident: $drive:literal, $velocity_mm_s:literal, $duration_s:literal;)*) => {
        $(
            #[test]
            fn $name() {
                assert_reaches($drive, $velocity_mm_s, $duration_s);
            }
        )*
    };
}

ramp_tests! {
    single_source_ramp_0_01_mm_s: "single_source", 0.01, 1.25;
    single_source_ramp_0_1_mm_s: "single_source", 0.1, 0.75;
    single_source_ramp_1_mm_s: "single_source", 1.0, 0.55;
    dsdf_ramp_0_01_mm_s: "dsdf", 0.01, 1.25;
    dsdf_ramp_0_1_mm_s: "dsdf", 0.1, 0.75;
    dsdf_ramp_1_mm_s: "dsdf", 1.0, 0.55;
}

/// The ramp goes backwards too: the reverse electrode drives the slider at −0.1 mm/s.
#[test]
fn reverse_ramps_reach_their_velocity() {
    for drive in ["single_source", "dsdf"] {
        assert_reaches(drive, -0.1, 0.55);
    }
}

/// The velocity is held, not only reached on average: over each fifth of the measured
/// stretch the mean velocity is within 5 % of the command. This catches a slider that
/// falls behind (saturation, a dead zone) and catches up later, which the whole-stretch
/// mean hides; it does not catch a limit cycle about the ramp shorter than a window.
#[test]
fn ramps_hold_their_velocity_in_every_window() {
    let mut failures = Vec::new();
    for drive in ["single_source", "dsdf"] {
        for (velocity_mm_s, duration_s) in [(0.01, 1.25), (0.1, 0.75), (1.0, 0.55)] {
            let (_, windows) = ramp_run(drive, velocity_mm_s, duration_s);
            for (w, v) in windows.iter().enumerate() {
                if ((v - velocity_mm_s) / velocity_mm_s).abs() > 0.05 {
                    failures.push(format!(
                        "{drive} at {velocity_mm_s} mm/s, window {w}: {v:.4} mm/s"
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "velocity not held:\n{}",
        failures.join("\n")
    );
}
