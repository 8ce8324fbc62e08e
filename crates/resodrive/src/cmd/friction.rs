//! `resodrive friction LAW.toml MODE [options]`: the friction laboratory.
//!
//! One friction law (a TOML file holding one law table) driven at constant velocities
//! (`stribeck`), along an imposed velocity trace (`velocity`), by an imposed force on a
//! mass (`force`), or through a spring pulled at constant velocity (`drag`). The
//! computation is `resodrive::friction::lab`; this module reads the inputs, checks the
//! flags and writes CSV / JSON.

use super::common::write_stdout;
use super::records::Staged;
use resodrive::core::{Error, ParamError, Real};
use resodrive::friction::FrictionLaw;
use resodrive::friction::lab::{self, DragSetup, TracePoint};
use resodrive::friction::load::{law_from_toml, trace_from_csv};
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Output: CSV to --csv F, else to standard output. --json prints a summary as JSON on standard \
output (then, without --csv, no CSV is printed).

Internal step: ";

/// Arguments of `resodrive friction`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = format!("{AFTER_HELP}{}", lab::STEP_RULES))]
pub struct Args {
    /// TOML file holding one friction law table (`type = "lugre"`, ...); see stages/friction/.
    pub law: PathBuf,
    /// What to do with the law.
    #[command(subcommand)]
    pub mode: Mode,
}

/// Flags every mode takes.
#[derive(clap::Args, Debug)]
pub struct Common {
    /// Normal load N at the contact [N] (F_s = mu_static·N, F_c = mu_dynamic·N).
    #[arg(long, value_name = "N")]
    pub normal_load_n: Real,
    /// Write the CSV rows to this file (default: standard output).
    #[arg(long, value_name = "F")]
    pub csv: Option<PathBuf>,
    /// Print a JSON summary on standard output.
    #[arg(long)]
    pub json: bool,
    /// Replace an existing --csv file (a regular file only).
    #[arg(long)]
    pub force: bool,
}

/// The laboratory's modes.
#[derive(clap::Subcommand, Debug)]
pub enum Mode {
    /// Steady-state friction at constant velocities: columns v_m_s,friction_n.
    #[command(after_long_help = lab::STEP_RULES, allow_negative_numbers = true)]
    Stribeck {
        #[command(flatten)]
        common: Common,
        /// Sliding velocities [m/s], comma separated (e.g. -1e-3,1e-4,1e-3).
        #[arg(
            long,
            value_name = "V1,V2,...",
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        velocities_m_s: Vec<Real>,
    },
    /// Imposed sliding velocity from a CSV trace (t_s,v_m_s; linear in between), one row per
    /// input row: t_s,v_m_s,friction_n,state.
    #[command(after_long_help = lab::STEP_RULES, allow_negative_numbers = true)]
    Velocity {
        #[command(flatten)]
        common: Common,
        /// Input trace with a header naming columns t_s and v_m_s.
        #[arg(long, value_name = "IN.csv")]
        trace: PathBuf,
    },
    /// A mass on the contact pushed by the force in a CSV trace (t_s,force_n; linear in
    /// between), from rest at x = 0, one row per input row: t_s,x_m,v_m_s,friction_n,force_n,state.
    #[command(after_long_help = lab::STEP_RULES, allow_negative_numbers = true)]
    Force {
        #[command(flatten)]
        common: Common,
        /// Moving mass [kg].
        #[arg(long, value_name = "M")]
        mass_kg: Real,
        /// Input trace with a header naming columns t_s and force_n.
        #[arg(long, value_name = "IN.csv")]
        trace: PathBuf,
    },
    /// The mass pulled through a spring whose far end moves at V from t = 0 (the stick-slip
    /// rig), R rows a second: t_s,x_m,v_m_s,spring_n,friction_n,state.
    #[command(after_long_help = lab::STEP_RULES, allow_negative_numbers = true)]
    Drag {
        #[command(flatten)]
        common: Common,
        /// Moving mass [kg].
        #[arg(long, value_name = "M")]
        mass_kg: Real,
        /// Spring stiffness [N/m].
        #[arg(long, value_name = "K")]
        stiffness_n_per_m: Real,
        /// Velocity of the spring's far end [m/s].
        #[arg(long, value_name = "V", allow_hyphen_values = true)]
        pull_velocity_m_s: Real,
        /// Simulated duration [s].
        #[arg(long, value_name = "T")]
        duration_s: Real,
        /// Output rows per second [Hz].
        #[arg(long, value_name = "R", default_value_t = 1000.0)]
        output_rate_hz: Real,
    },
}

/// Runs the friction laboratory.
pub fn run(args: Args) -> Result<(), Error> {
    let law_file = args.law.display().to_string();
    let text = read_input(&args.law, resodrive::core::input::MAX_INPUT_BYTES)?;
    let mut law = law_from_toml(&text, &law_file)?;
    let law_type = law_type(&*law);
    let started = std::time::Instant::now();
    match args.mode {
        Mode::Stribeck {
            common,
            velocities_m_s,
        } => {
            check_common(&common)?;
            let rows = lab::steady_state_curve(&mut *law, common.normal_load_n, &velocities_m_s)
                .map_err(flag_error)?;
            let csv = csv_text(
                "v_m_s,friction_n",
                rows.iter().map(|r| vec![r.v_m_s, r.friction_n]),
            );
            let summary = serde_json::json!({
                "law": law_type, "mode": "stribeck", "normal_load_n": common.normal_load_n,
                "rows": rows.len(),
                "velocities_m_s": rows.iter().map(|r| r.v_m_s).collect::<Vec<_>>(),
                "friction_n": rows.iter().map(|r| r.friction_n).collect::<Vec<_>>(),
                "wall_s": started.elapsed().as_secs_f64(),
            });
            emit(&common, &csv, summary)
        }
        Mode::Velocity { common, trace } => {
            check_common(&common)?;
            let points = read_trace(&trace, "v_m_s")?;
            let run = lab::imposed_velocity(&mut *law, common.normal_load_n, &points)
                .map_err(flag_error)?;
            let csv = csv_text(
                "t_s,v_m_s,friction_n,state",
                run.rows
                    .iter()
                    .map(|r| vec![r.t_s, r.v_m_s, r.friction_n, r.state]),
            );
            let (lo, hi) = range(run.rows.iter().map(|r| r.friction_n));
            let summary = serde_json::json!({
                "law": law_type, "mode": "velocity", "normal_load_n": common.normal_load_n,
                "rows": run.rows.len(), "internal_step_s": run.step_s, "internal_steps": run.steps,
                "min_friction_n": lo, "max_friction_n": hi,
                "wall_s": started.elapsed().as_secs_f64(),
            });
            emit(&common, &csv, summary)
        }
        Mode::Force {
            common,
            mass_kg,
            trace,
        } => {
            check_common(&common)?;
            positive("mass_kg", mass_kg)?;
            let points = read_trace(&trace, "force_n")?;
            let run = lab::imposed_force(&mut *law, common.normal_load_n, mass_kg, &points)
                .map_err(flag_error)?;
            let csv = csv_text(
                "t_s,x_m,v_m_s,friction_n,force_n,state",
                run.rows
                    .iter()
                    .map(|r| vec![r.t_s, r.x_m, r.v_m_s, r.friction_n, r.force_n, r.state]),
            );
            let last = run.rows.last().copied();
            let (lo, hi) = range(run.rows.iter().map(|r| r.x_m));
            let summary = serde_json::json!({
                "law": law_type, "mode": "force", "normal_load_n": common.normal_load_n, "mass_kg": mass_kg,
                "rows": run.rows.len(), "internal_step_s": run.step_s, "internal_steps": run.steps,
                "final_x_m": last.map(|r| r.x_m), "final_v_m_s": last.map(|r| r.v_m_s),
                "min_x_m": lo, "max_x_m": hi,
                "wall_s": started.elapsed().as_secs_f64(),
            });
            emit(&common, &csv, summary)
        }
        Mode::Drag {
            common,
            mass_kg,
            stiffness_n_per_m,
            pull_velocity_m_s,
            duration_s,
            output_rate_hz,
        } => {
            check_common(&common)?;
            let setup = DragSetup {
                normal_load_n: common.normal_load_n,
                mass_kg,
                stiffness_n_per_m,
                pull_velocity_m_s,
                duration_s,
                output_rate_hz,
            };
            setup.validate().map_err(|e| flag_error(e.into()))?;
            let run = lab::spring_drag(&mut *law, &setup).map_err(flag_error)?;
            let wall_s = started.elapsed().as_secs_f64();
            let csv = csv_text(
                "t_s,x_m,v_m_s,spring_n,friction_n,state",
                run.rows
                    .iter()
                    .map(|r| vec![r.t_s, r.x_m, r.v_m_s, r.spring_n, r.friction_n, r.state]),
            );
            let s = &run.summary;
            let summary = serde_json::json!({
                "law": law_type, "mode": "drag", "normal_load_n": common.normal_load_n, "mass_kg": mass_kg,
                "stiffness_n_per_m": stiffness_n_per_m, "pull_velocity_m_s": pull_velocity_m_s,
                "duration_s": duration_s, "output_rate_hz": output_rate_hz, "rows": run.rows.len(),
                "slip_onsets_s": s.slip_onsets_s, "period_s": s.period_s,
                "peak_spring_force_n": s.peak_spring_force_n,
                "internal_step_s": s.step_s, "internal_steps": s.steps, "wall_s": wall_s,
            });
            emit(&common, &csv, summary)
        }
    }
}

/// The registered `type` of a law (from its serialized form).
fn law_type(law: &dyn FrictionLaw) -> String {
    serde_json::to_value(law)
        .ok()
        .and_then(|v| v.get("type").and_then(|t| t.as_str().map(String::from)))
        .unwrap_or_default()
}

/// A file's text, at most `limit` bytes of it.
fn read_input(path: &Path, limit: u64) -> Result<String, Error> {
    let file = path.display().to_string();
    let bytes = resodrive::core::input::read_limited(path, limit)
        .map_err(|e| resodrive::stage::InputError::new(&file, format!("cannot read: {e}")))?;
    Ok(resodrive::stage::text_of(bytes, &file)?)
}

fn read_trace(path: &Path, column: &str) -> Result<Vec<TracePoint>, Error> {
    Ok(trace_from_csv(
        &read_input(path, resodrive::core::input::MAX_TABLE_BYTES)?,
        &path.display().to_string(),
        column,
    )?)
}

/// `normal_load_n` → `--normal-load-n`.
fn flag(key: &str) -> String {
    format!("--{}", key.replace('_', "-"))
}

/// A laboratory error about one of its inputs, phrased with the command-line flag.
fn flag_error(e: Error) -> Error {
    match e {
        Error::Param(p) => Error::Input(format!("{}: {}", flag(&p.key), p.message)),
        other => other,
    }
}

fn positive(key: &str, value: Real) -> Result<(), Error> {
    ParamError::positive(key, value).map_err(|e| flag_error(e.into()))
}

fn check_common(common: &Common) -> Result<(), Error> {
    ParamError::non_negative("normal_load_n", common.normal_load_n)
        .map_err(|e| flag_error(e.into()))?;
    // The output's rules are `run`'s, checked before anything runs (exit 2).
    if let Some(path) = &common.csv {
        Staged::check(path, "--csv", common.force)?;
    }
    Ok(())
}

fn range(values: impl Iterator<Item = Real>) -> (Real, Real) {
    values.fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn csv_text(header: &str, rows: impl Iterator<Item = Vec<Real>>) -> String {
    let mut out = String::with_capacity(4096);
    out.push_str(header);
    out.push('\n');
    for row in rows {
        for (i, value) in row.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            out.push_str(&value.to_string());
        }
        out.push('\n');
    }
    out
}

/// Writes the CSV (to `--csv`, else to stdout unless `--json`) and the JSON summary.
fn emit(common: &Common, csv: &str, summary: serde_json::Value) -> Result<(), Error> {
    match &common.csv {
        Some(path) => {
            // A unique temporary beside the file, published without replacing one that
            // appeared meanwhile (unless --force), removed on a write error.
            Staged::check(path, "--csv", common.force)?.write_all(csv.as_bytes())?;
        }
        None if !common.json => write_stdout(csv)?,
        None => {}
    }
    if common.json {
        write_stdout(&format!("{summary}\n"))?;
    }
    Ok(())
}
