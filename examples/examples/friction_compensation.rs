//! The `lugre_compensated` controller against the plain PID it wraps: the stage
//! `examples/stages/piline-lugre-compensated.toml` (LuGre tip contact, an observer matched
//! to it) along a 0.1 mm, 1 Hz sine, under single-source, DSDF and the two-source phase
//! drive (`two_source_phase`, the paper's ref. [38]), each with `compensation_gain` 0 (the
//! plain PID, bit-identical efforts) and 1 (the whole friction estimate fed forward): the
//! two plugins that test the paper's claims about conventional drives and model-based
//! control, side by side on one stage.
//!
//! ```text
//! cargo run -p resodrive-examples --release --example friction_compensation
//! ```

use resodrive::core::{Error, Real};
use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::load_stage;
use resodrive::sim::trajectory::Trajectory;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Sine amplitude [m]: 0.1 mm, the smaller of the paper's two (Figs. 26–27).
const AMPLITUDE_M: Real = 1e-4;
/// Sine frequency [Hz]: the reproduction's choice for the 0.1 mm sine (peak 0.63 mm/s).
const FREQUENCY_HZ: Real = 1.0;
/// Simulated time [s]: two reversals after the start at rest at −A.
const DURATION_S: Real = 1.2;
/// Excluded from the statistics at the start [s] (the reproduction's sine settle time).
const SETTLE_S: Real = 0.1;

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("stages/piline-lugre-compensated.toml");
    println!(
        "sine {} mm at {FREQUENCY_HZ} Hz for {DURATION_S} s (statistics after {SETTLE_S} s)\n",
        AMPLITUDE_M * 1e3
    );
    println!(
        "{:<16} {:>6} {:>14} {:>14}",
        "drive", "gain", "max error nm", "rms error nm"
    );
    for drive in ["single_source", "dsdf", "two_source_phase"] {
        for gain in [0.0, 1.0] {
            let sets = vec![
                format!("x.drive.type={drive}"),
                format!("x.controller.compensation_gain={gain}"),
            ];
            let stage = load_stage(&file, &sets)?.config;
            let spec = RunSpec {
                trajectories: vec![Trajectory::Sine {
                    centre_m: 0.0,
                    amplitude_m: AMPLITUDE_M,
                    frequency_hz: FREQUENCY_HZ,
                    phase_rad: -std::f64::consts::FRAC_PI_2,
                }],
                duration_s: DURATION_S,
                settle_s: SETTLE_S,
                seed: 0,
            };
            let outcome = experiment::run(
                &stage,
                &spec,
                &mut (),
                &mut |_, _| {},
                &AtomicBool::new(false),
            );
            let s = outcome.axis_summary(0);
            println!(
                "{drive:<16} {gain:>6} {:>14.1} {:>14.1}",
                s.max_abs_error_nm, s.rms_error_nm
            );
        }
    }
    Ok(())
}
