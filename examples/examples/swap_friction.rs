//! Swap the friction law of the PILine axis's drive contact from the command line's point
//! of view: the same stage file (`stages/piline-single-axis.toml`), three laws set by
//! overrides (Coulomb with stiction as in the file, Stribeck, LuGre), both drives, one
//! ramp at 0.025 mm/s (a speed of the paper's Table, MODEL.md §7), one table of results.
//!
//! ```text
//! cargo run -p resodrive-examples --release --example swap_friction
//! ```

use resodrive::core::{Error, Real};
use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::load_stage;
use std::path::Path;

/// Commanded velocity [m/s]: 0.025 mm/s (MODEL.md §7: single source ≈ 500 nm, DSDF < 10 nm
/// on the real stage).
const VELOCITY_M_S: Real = 0.025e-3;
/// Acceleration limit of the ramp [m/s²] (the CLI's default, 100 mm/s²).
const ACCELERATION_M_S2: Real = 0.1;
/// Simulated time [s]: 12.5 µm of travel.
const DURATION_S: Real = 0.5;
/// Excluded from the statistics at the start [s] (the CLI's 20 ms after the acceleration).
const SETTLE_S: Real = 0.02 + VELOCITY_M_S / ACCELERATION_M_S2;

/// The three tip–friction-bar laws, as `--set` overrides on the stage's own `friction`
/// table: μs, μd (Table I: 0.2) and the viscous term σ2 stay the file's; the rest are our
/// choices.
const LAWS: [(&str, &[&str]); 3] = [
    // The stage file's own law: Karnopp Coulomb with stiction.
    ("coulomb", &[]),
    // Stribeck: the friction falls from μs to μd over v_s = 0.1 mm/s (the speed range the
    // paper controls), Gaussian shape.
    (
        "stribeck",
        &[
            "x.friction.type=stribeck",
            "x.friction.stribeck_velocity_m_s=1.0e-4",
        ],
    ),
    // LuGre: σ0 = 1e8 N/m gives a presliding range μs·2F_p/σ0 = 60 nm at the 20 N preload;
    // σ1 = √(σ0·m) ≈ 5.5e3 N s/m damps the bristles about critically for the 0.3 kg slider.
    (
        "lugre",
        &[
            "x.friction.type=lugre",
            "x.friction.sigma0_n_per_m=1.0e8",
            "x.friction.sigma1_n_s_per_m=5.5e3",
            "x.friction.stribeck_velocity_m_s=1.0e-4",
        ],
    ),
];

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    let stage_file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../stages/piline-single-axis.toml");
    println!(
        "{} at {} mm/s for {DURATION_S} s (statistics after {:.2} s)\n",
        stage_file.display(),
        VELOCITY_M_S * 1e3,
        SETTLE_S
    );
    println!(
        "{:<10} {:<14} {:>14} {:>14} {:>18} {:>8}",
        "friction", "drive", "max error nm", "rms error nm", "mean vel. mm/s", "ripple"
    );
    for (law, friction) in LAWS {
        for drive in ["single_source", "dsdf"] {
            let mut overrides: Vec<String> = friction.iter().map(|s| s.to_string()).collect();
            overrides.push(format!("x.drive.type={drive}"));
            let stage = load_stage(&stage_file, &overrides)?;
            let spec = RunSpec::ramp(VELOCITY_M_S, ACCELERATION_M_S2, DURATION_S, SETTLE_S);
            let outcome = experiment::run_quietly(&stage.config, &spec);
            let s = outcome.axis_summary(0);
            println!(
                "{law:<10} {drive:<14} {:>14.1} {:>14.1} {:>18.6} {:>8.3}",
                s.max_abs_error_nm, s.rms_error_nm, s.mean_velocity_mm_s, s.velocity_ripple
            );
        }
    }
    Ok(())
}
