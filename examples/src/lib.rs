//! Runnable examples of resodrive; see `examples/`. The library holds what the plugin
//! examples share.
#![warn(missing_docs)]

use resodrive::core::Error;
use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::load_stage;
use std::path::{Path, PathBuf};

/// The single-axis preset, `stages/piline-single-axis.toml`.
pub fn single_axis_preset() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../stages/piline-single-axis.toml")
}

/// Runs the single-axis preset once per `(label, overrides)` case (`--set` lines, none for
/// the file as it is) on a 0.1 mm/s ramp for 0.5 s, prints a table headed `what` with each
/// case's maximum and RMS error and mean velocity, and panics unless every case moves the
/// slider at the commanded speed within 20 %: a plugin that loads but does not drive the
/// slider fails here. The statistics start at 0.25 s, the reproduction's settle point: the
/// preset's fitted soft loop takes about 0.1 s to settle onto a ramp.
pub fn ramp_on_single_axis(what: &str, cases: &[(&str, Vec<String>)]) -> Result<(), Error> {
    const VELOCITY_M_S: f64 = 0.1e-3;
    const ACCELERATION_M_S2: f64 = 0.1;
    let file = single_axis_preset();
    let width = cases
        .iter()
        .map(|(label, _)| label.len())
        .chain([what.len()])
        .max()
        .unwrap_or(0);
    println!(
        "{what:<width$} {:>14} {:>14} {:>16}",
        "max error nm", "rms error nm", "mean v mm/s"
    );
    for (label, overrides) in cases {
        let stage = load_stage(&file, overrides)?;
        let spec = RunSpec::ramp(VELOCITY_M_S, ACCELERATION_M_S2, 0.5, 0.25);
        let s = experiment::run_quietly(&stage.config, &spec).axis_summary(0);
        println!(
            "{label:<width$} {:>14.1} {:>14.1} {:>16.6}",
            s.max_abs_error_nm, s.rms_error_nm, s.mean_velocity_mm_s
        );
        let commanded_mm_s = VELOCITY_M_S * 1e3;
        assert!(
            (s.mean_velocity_mm_s - commanded_mm_s).abs() < 0.2 * commanded_mm_s,
            "{label}: the slider does not follow"
        );
    }
    Ok(())
}
