//! The inertia (stick-slip) stage of `stages/inertia-linear.toml` with three contact laws:
//! Coulomb, Stribeck and LuGre at the element–slider contact. For each: the open-loop step at
//! full effort, and a closed-loop ramp (the same trajectory for all three) with its mean step
//! per sawtooth period and its following errors; then step size against sawtooth frequency
//! for Coulomb and LuGre.
//!
//! ```text
//! cargo run --release -p resodrive-examples --example inertia_friction [-- VELOCITY_MM_S]
//! ```

use resodrive::core::{Real, ServoClock};
use resodrive::friction::FrictionLaw;
use resodrive::plugins::inertia_drive::{InertiaStack, OpenLoop, Sawtooth};
use resodrive::sim::experiment::{RunSpec, run_quietly};
use resodrive::sim::stage::load_stage;
use std::path::PathBuf;

/// The three contact laws, as `--set` values for `x.friction` (same μs, μd; Stribeck velocity
/// 1 mm/s; LuGre bristles σ0 = 1e7 N/m, σ1 = 100 N s/m ≈ 2·sqrt(σ0 m_e)/2 for the 1 g element).
const LAWS: [(&str, &str); 3] = [
    (
        "coulomb",
        r#"{ type = "coulomb", mu_static = 0.3, mu_dynamic = 0.2 }"#,
    ),
    (
        "stribeck",
        r#"{ type = "stribeck", mu_static = 0.3, mu_dynamic = 0.2, stribeck_velocity_m_s = 1.0e-3 }"#,
    ),
    (
        "lugre",
        r#"{ type = "lugre", mu_static = 0.3, mu_dynamic = 0.2, sigma0_n_per_m = 1.0e7, sigma1_n_s_per_m = 100.0, stribeck_velocity_m_s = 1.0e-3 }"#,
    ),
];

fn stage_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../stages/inertia-linear.toml")
}

/// The stage's axis as an open-loop axis with contact law `law` (guide as in the stage).
fn open_loop(law: &str) -> Result<OpenLoop, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(stage_path())?;
    let root: toml::Table = toml::from_str(&text)?;
    let axis = root["axis"]
        .as_array()
        .and_then(|a| a[0].as_table())
        .ok_or("no [[axis]]")?;
    let untagged = |key: &str| -> Result<toml::Value, Box<dyn std::error::Error>> {
        let mut t = axis[key].as_table().ok_or("not a table")?.clone();
        t.remove("type");
        Ok(toml::Value::Table(t))
    };
    let motor: InertiaStack = untagged("motor")?.try_into()?;
    let drive: Sawtooth = untagged("drive")?.try_into()?;
    let friction: Box<dyn FrictionLaw> = toml::from_str(&toml::to_string(
        &toml::from_str::<toml::Table>(&format!("v = {law}"))?["v"],
    )?)?;
    let guide: Box<dyn FrictionLaw> = toml::from_str(&toml::to_string(&axis["guide_friction"])?)?;
    let mass = axis["carriage_mass_kg"]
        .as_float()
        .ok_or("carriage_mass_kg")?;
    let g = root
        .get("gravity_m_s2")
        .and_then(|v| v.as_float())
        .unwrap_or(9.81);
    let guide_load = mass * g + axis["guide_preload_n"].as_float().unwrap_or(0.0);
    Ok(OpenLoop {
        motor,
        drive,
        friction,
        guide,
        clock: ServoClock::new(
            root["servo_rate_hz"].as_integer().ok_or("servo_rate_hz")? as Real,
            root["substeps"].as_integer().ok_or("substeps")? as u32,
        ),
        slider_mass_kg: mass,
        external_force_n: 0.0,
        guide_normal_load_n: guide_load,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    resodrive::link_plugins();
    let velocity_mm_s: Real = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(0.1);
    let v = velocity_mm_s * 1e-3;
    let duration_s = 0.3;
    println!(
        "stage {}: ramp at {velocity_mm_s} mm/s for {duration_s} s (statistics after 0.05 s)\n",
        stage_path().display()
    );
    println!(
        "{:<9} {:>16} {:>18} {:>14} {:>14} {:>14}",
        "contact",
        "open step (nm)",
        "closed step (nm)",
        "mean (mm/s)",
        "max err (nm)",
        "rms err (nm)"
    );
    for (name, table) in LAWS {
        let ol = open_loop(table)?;
        let f = ol.drive.frequency_hz;
        let open = ol.measure(1.0, (0.02 * f) as usize, 40);
        let stage = load_stage(&stage_path(), &[format!("x.friction={table}")])?;
        let spec = RunSpec::ramp(v, 1.0, duration_s, 0.05).with_seed(1);
        let out = run_quietly(&stage.config, &spec);
        let s = out.axis_summary(0);
        println!(
            "{:<9} {:>16.2} {:>18.3} {:>14.5} {:>14.1} {:>14.1}",
            name,
            open.mean_step_m * 1e9,
            s.mean_velocity_mm_s * 1e-3 / f * 1e9,
            s.mean_velocity_mm_s,
            s.max_abs_error_nm,
            s.rms_error_nm
        );
    }

    println!(
        "\nopen-loop step at full effort against sawtooth frequency (steady state, 40 periods after 0.2 s)"
    );
    println!(
        "{:>10} {:>14} {:>10} {:>14} {:>10}",
        "f (Hz)", "coulomb (nm)", "stuck", "lugre (nm)", "stuck"
    );
    let coulomb = open_loop(LAWS[0].1)?;
    let lugre = open_loop(LAWS[2].1)?;
    for f in [
        250.0, 500.0, 1000.0, 2000.0, 3000.0, 5000.0, 7000.0, 10000.0, 15000.0, 20000.0,
    ] {
        let mut row = Vec::new();
        for base in [&coulomb, &lugre] {
            let mut ol = base.clone();
            ol.drive.frequency_hz = f;
            let s = ol.measure(1.0, ((0.2 * f) as usize).max(20), 40);
            row.push((s.mean_step_m * 1e9, s.stuck_fraction));
        }
        println!(
            "{f:>10.0} {:>14.2} {:>10.3} {:>14.2} {:>10.3}",
            row[0].0, row[0].1, row[1].0, row[1].1
        );
    }
    Ok(())
}
