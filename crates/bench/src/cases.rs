//! The cases of `resodrive bench`, shared by the command, the criterion benches
//! (`benches/benches/servo_step.rs`) and the `perf_*` tests, so all three measure and check
//! the same stages: `single_axis/<law>/<drive>` (`stages/piline-single-axis.toml` with
//! `--set` overrides) and `xy_stage/lugre/dsdf` (`stages/u781-xy.toml`).

use resodrive_core::{Error, Real};
use resodrive_sim::stage::{StageConfig, StageSource};
use resodrive_sim::trajectory::{Trajectory, circle_smooth};
use std::path::Path;

/// Friction laws of the single-axis cases.
pub const LAWS: [&str; 3] = ["coulomb", "stribeck", "lugre"];
/// Drive schemes of the cases.
pub const DRIVES: [&str; 2] = ["single_source", "dsdf"];

/// The `--set` overrides of law `law` and drive `drive` on axis `axis` of moving mass
/// `mass_kg`. LuGre: σ0 = 1e7 N/m, σ1 at critical damping 2√(σ0 m), v_s = 1 mm/s (μs, μd
/// and σ2 kept from the stage); Stribeck: v_s = 1 mm/s.
pub fn overrides(axis: &str, law: &str, drive: &str, mass_kg: Real) -> Vec<String> {
    let mut sets = vec![format!("{axis}.drive.type={drive}")];
    match law {
        "stribeck" => sets.extend([
            format!("{axis}.friction.type=stribeck"),
            format!("{axis}.friction.stribeck_velocity_m_s=1e-3"),
        ]),
        "lugre" => {
            let sigma0: Real = 1e7;
            sets.extend([
                format!("{axis}.friction.type=lugre"),
                format!("{axis}.friction.sigma0_n_per_m={sigma0:e}"),
                format!(
                    "{axis}.friction.sigma1_n_s_per_m={:e}",
                    2.0 * (sigma0 * mass_kg).sqrt()
                ),
                format!("{axis}.friction.stribeck_velocity_m_s=1e-3"),
            ])
        }
        _ => sets.push(format!("{axis}.friction.type={law}")),
    }
    sets
}

/// Loads `file` with every axis set to `law` and `drive` ([`overrides`], σ1 from each
/// axis' carried mass), each motor on the stage's own stepping.
pub fn case_stage(file: &Path, law: &str, drive: &str) -> Result<StageConfig, Error> {
    case_stage_stepping(file, law, drive, None)
}

/// [`case_stage`] with every axis' motor (a `resonant_plate`) set to `stepping`
/// (`"fixed"` or `"envelope"`; `None` keeps the stage's).
pub fn case_stage_stepping(
    file: &Path,
    law: &str,
    drive: &str,
    stepping: Option<&str>,
) -> Result<StageConfig, Error> {
    let source = StageSource::read(file)?;
    Ok(source
        .load(&case_overrides(&source, law, drive, stepping)?)?
        .config)
}

/// The overrides of [`case_stage_stepping`] for the stage read from `source`: [`overrides`]
/// of every axis, σ1 from the mass each carries in the stage as written, and the stepping.
fn case_overrides(
    source: &StageSource,
    law: &str,
    drive: &str,
    stepping: Option<&str>,
) -> Result<Vec<String>, Error> {
    let plain = source.load(&[])?.config;
    let mut sets = Vec::new();
    for (i, axis) in plain.axes.iter().enumerate() {
        sets.extend(overrides(&axis.name, law, drive, plain.carried_mass_kg(i)));
        if let Some(stepping) = stepping {
            sets.push(format!("{}.motor.stepping={stepping}", axis.name));
        }
    }
    Ok(sets)
}

/// The case of the friction-compensating controller: the LuGre/DSDF single axis with its
/// controller wrapped as `reproduce --compare dsdf+lugre_compensated` wraps it (the fitted
/// core kept, the observer sized from the axis' LuGre law).
pub const COMPENSATED_CASE: &str = "single_axis/lugre/dsdf+lugre_compensated";

/// [`case_stage_stepping`] of `law`, `drive` and `stepping` with every axis' controller replaced by a
/// `lugre_compensated` one around it
/// ([`resodrive_sim::compare::controller_overrides`]).
pub fn compensated_case_stage(
    file: &Path,
    law: &str,
    drive: &str,
    stepping: Option<&str>,
) -> Result<StageConfig, Error> {
    use resodrive_sim::compare::{LUGRE_COMPENSATED, controller_overrides};
    let source = StageSource::read(file)?;
    let mut sets = case_overrides(&source, law, drive, stepping)?;
    let cased = source.load(&sets)?;
    sets.extend(controller_overrides(&cased, LUGRE_COMPENSATED)?);
    Ok(source.load(&sets)?.config)
}

/// A ramp at `velocity_m_s` [m/s] from 0 with a 0.1 m/s² start.
pub fn ramp(velocity_m_s: Real) -> Trajectory {
    Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s,
        acceleration_m_s2: 0.1,
    }
}

/// The trajectories of a case: a [`ramp`] at `velocity_m_s` on a single axis; on an XY
/// stage a circle of 0.5 mm radius whose path speed is `velocity_m_s` (after a 10 ms
/// spin-up), the other axes holding.
pub fn case_trajectories(stage: &StageConfig, velocity_m_s: Real) -> Vec<Trajectory> {
    if stage.axes.len() >= 2 {
        let radius = 0.5e-3;
        let frequency = velocity_m_s / (std::f64::consts::TAU * radius);
        let [x, y] = circle_smooth(radius, frequency, [0.0, 0.0], 0.01);
        let mut out = vec![Trajectory::Hold { position_m: 0.0 }; stage.axes.len()];
        out[0] = x;
        out[1] = y;
        out
    } else {
        vec![ramp(velocity_m_s)]
    }
}
