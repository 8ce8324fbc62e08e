//! `resodrive run STAGE [trajectory flags] ...`: one experiment, summarized.

use super::common::{Progress, load, peak_rss_mb, print_json};
use super::records::{Requests, Sinks};
use crate::outln;
use resodrive::core::{Error, Real};
use resodrive::record::MetricsKind;
use resodrive::sim::experiment::{self, ContourRequest, RunOptions, RunSpec};
use resodrive::sim::stage::StageConfig;
use resodrive::sim::trajectory::Trajectory;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The signals that stop a run at the next servo boundary with its files closed: SIGINT
/// (Ctrl-C), SIGTERM (`timeout`, CI cancellation, container stops), SIGHUP (a closed
/// terminal). The exit status is 128 + the signal's number: 130, 143, 129.
pub const STOP_SIGNALS: [(i32, &str); 3] = [
    (signal_hook::consts::SIGINT, "SIGINT"),
    (signal_hook::consts::SIGTERM, "SIGTERM"),
    (signal_hook::consts::SIGHUP, "SIGHUP"),
];

/// The stop flag and the number of the last stop signal received (0: none).
struct StopSignals {
    stop: Arc<AtomicBool>,
    which: Arc<AtomicUsize>,
}

fn stop_signals() -> &'static StopSignals {
    static SIGNALS: OnceLock<StopSignals> = OnceLock::new();
    SIGNALS.get_or_init(|| {
        let signals = StopSignals {
            stop: Arc::new(AtomicBool::new(false)),
            which: Arc::new(AtomicUsize::new(0)),
        };
        for (signal, _) in STOP_SIGNALS {
            // The number first, so that whoever sees the flag also sees which signal set it.
            // A signal that cannot be hooked keeps its default (the process ends).
            let _ = signal_hook::flag::register_usize(
                signal,
                Arc::clone(&signals.which),
                signal as usize,
            );
            let _ = signal_hook::flag::register(signal, Arc::clone(&signals.stop));
        }
        signals
    })
}

/// A flag set by SIGINT, SIGTERM or SIGHUP: the run stops at the next servo boundary.
fn interrupt_flag() -> &'static AtomicBool {
    &stop_signals().stop
}

/// The stop signal received (number and name), if any.
pub fn received_signal() -> Option<(i32, &'static str)> {
    let signals = stop_signals();
    let which = signals.which.load(Ordering::Relaxed) as i32;
    STOP_SIGNALS.iter().copied().find(|&(n, _)| n == which)
}

/// Trajectory kinds of `--trajectory`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Constant velocity after an acceleration-limited start (`--velocity-mm-s`).
    Ramp,
    /// Sine about the start (`--amplitude-mm`, `--frequency-hz`).
    Sine,
    /// Circle on the first two axes (`--radius-mm`, `--frequency-hz`).
    Circle,
    /// Positions from a CSV file (`--file`, columns `t_s,position_m`).
    Csv,
    /// Hold position.
    Hold,
}

/// Trajectory flags shared by `run` and others.
#[derive(clap::Args, Debug, Clone)]
pub struct TrajectoryArgs {
    /// Trajectory kind.
    #[arg(long, value_enum, default_value = "ramp")]
    pub trajectory: Kind,
    /// Ramp velocity [mm/s].
    #[arg(long, default_value_t = 0.1)]
    pub velocity_mm_s: Real,
    /// Ramp acceleration limit [mm/s²].
    #[arg(long, default_value_t = 100.0)]
    pub acceleration_mm_s2: Real,
    /// Sine amplitude [mm].
    #[arg(long, default_value_t = 0.1)]
    pub amplitude_mm: Real,
    /// Sine or circle frequency [Hz].
    #[arg(long, default_value_t = 1.0)]
    pub frequency_hz: Real,
    /// Circle radius [mm].
    #[arg(long, default_value_t = 0.5)]
    pub radius_mm: Real,
    /// CSV trajectory file (`t_s,position_m`).
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// The axis that moves (others hold); default: the first axis (all for `circle`).
    #[arg(long)]
    pub axis: Option<String>,
    /// Simulated duration [s].
    #[arg(long, default_value_t = 1.0)]
    pub duration_s: Real,
    /// Time excluded from error statistics at the start [s]; default: 20 ms after the
    /// acceleration phase.
    #[arg(long)]
    pub settle_s: Option<Real>,
}

/// Arguments of `resodrive run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stage file (TOML or JSON).
    pub stage: PathBuf,
    #[command(flatten)]
    pub traj: TrajectoryArgs,
    /// Drive scheme for every axis (`single_source`, `dsdf`, ...).
    #[arg(long)]
    pub drive: Option<String>,
    /// Override a stage key (`x.friction.type=stribeck`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Seed of every seeded quantity (friction scatter, encoder noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Record an MCAP file (Foxglove; JSON messages, zstd chunks, index).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Record the servo topic as CSV, one row per servo cycle.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Record the vibrator noise signal as a 48 kHz WAV.
    #[arg(long)]
    pub wav: Option<PathBuf>,
    /// With --mcap: also record `/resodrive/<axis>/substep`, one message every N substeps.
    #[arg(long, default_value_t = 0)]
    pub substep_every: u32,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

fn bad(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

/// Centre of `--trajectory circle` [m]: the origin of the first two axes.
pub const CIRCLE_CENTRE_M: [Real; 2] = [0.0, 0.0];

/// Builds one trajectory per axis from the flags; also returns the settle time.
pub fn trajectories(
    stage: &StageConfig,
    t: &TrajectoryArgs,
) -> Result<(Vec<Trajectory>, Real), Error> {
    for (name, v) in [
        ("--velocity-mm-s", t.velocity_mm_s),
        ("--amplitude-mm", t.amplitude_mm),
        ("--frequency-hz", t.frequency_hz),
        ("--radius-mm", t.radius_mm),
    ] {
        if !v.is_finite() {
            return Err(bad(format!("{name}: must be a finite number, got {v}")));
        }
    }
    let clock = stage.clock();
    if clock
        .cycles_in(t.duration_s)
        .is_none_or(|cycles| cycles == 0)
    {
        return Err(bad(format!(
            "--duration-s: must be at least one servo period ({:e} s) and at most {:e} s \
             ({:e} servo cycles at servo_rate_hz {}), got {:e}",
            clock.servo_period_s(),
            clock.max_duration_s(),
            resodrive::core::ServoClock::MAX_CYCLES as f64,
            clock.servo_rate_hz,
            t.duration_s
        )));
    }
    if !(t.acceleration_mm_s2.is_finite() && t.acceleration_mm_s2 > 0.0) {
        return Err(bad(format!(
            "--acceleration-mm-s2: must be > 0, got {}",
            t.acceleration_mm_s2
        )));
    }
    let n = stage.axes.len();
    let moving = match &t.axis {
        Some(name) => stage.axis_index(name).ok_or_else(|| {
            let names: Vec<_> = stage.axes.iter().map(|a| format!("`{}`", a.name)).collect();
            bad(format!(
                "--axis {name}: no such axis; allowed: {}",
                names.join(", ")
            ))
        })?,
        None => 0,
    };
    use resodrive::sim::trajectory::SliderMove;
    let single = match t.trajectory {
        Kind::Ramp => SliderMove::Ramp {
            velocity_mm_s: t.velocity_mm_s,
            acceleration_mm_s2: t.acceleration_mm_s2,
        },
        Kind::Sine => SliderMove::Sine {
            amplitude_mm: t.amplitude_mm,
            frequency_hz: t.frequency_hz,
        },
        Kind::Hold | Kind::Circle | Kind::Csv => SliderMove::Hold,
    };
    let (mut out, settle) =
        single.joint_trajectories(n, moving, stage.axes[moving].joint_scale_m());
    match t.trajectory {
        Kind::Hold | Kind::Ramp | Kind::Sine => {}
        Kind::Circle => {
            if n < 2 {
                return Err(bad(
                    "--trajectory circle needs a stage with at least two axes",
                ));
            }
            if stage.axes[..2]
                .iter()
                .any(|a| a.kind != resodrive::sim::stage::AxisKind::Linear)
            {
                return Err(bad(
                    "--trajectory circle needs linear first and second axes (an XY stage)",
                ));
            }
            if !(t.frequency_hz > 0.0 && t.radius_mm > 0.0) {
                return Err(bad(
                    "--trajectory circle needs --radius-mm > 0 and --frequency-hz > 0",
                ));
            }
            // Spin up from rest over a quarter revolution (tangential acceleration 8πf²r),
            // so neither axis sees a velocity step; the command stays on the circle.
            let spin_up_s = 0.25 / t.frequency_hz;
            let [x, y] = resodrive::sim::trajectory::circle_smooth(
                t.radius_mm * 1e-3,
                t.frequency_hz,
                CIRCLE_CENTRE_M,
                spin_up_s,
            );
            out[0] = x;
            out[1] = y;
        }
        Kind::Csv => {
            let file = t
                .file
                .as_ref()
                .ok_or_else(|| bad("--trajectory csv needs --file F"))?;
            // A file that cannot be read is bad input, like one that does not parse.
            out[moving] = Trajectory::from_csv_file(file).map_err(|e| match e {
                Error::Io { path, source } => bad(format!("--file {path}: {source}")),
                other => other,
            })?;
        }
    }
    let given = t.settle_s.is_some();
    let settle = t.settle_s.unwrap_or(settle);
    if !(settle.is_finite() && settle >= 0.0 && settle < t.duration_s) {
        return Err(bad(if given {
            format!(
                "--settle-s: must be within [0, --duration-s {}), got {settle}",
                t.duration_s
            )
        } else {
            format!(
                "the default settle time, {settle} s (20 ms after the acceleration phase), is not shorter than --duration-s {}: lengthen the run or give --settle-s",
                t.duration_s
            )
        }));
    }
    Ok((out, settle))
}

/// Compressed MCAP bytes of one substep message, roughly (JSON of ~15 fields, zstd): what
/// the `--substep-every` warning multiplies by.
const SUBSTEP_MESSAGE_BYTES: Real = 100.0;

/// The longest WAV: 16-bit samples at 48 kHz within RIFF's 4 GiB [s] (12.4 h).
const MAX_WAV_S: Real = (u32::MAX as Real - 1024.0) / 2.0 / 48_000.0;

/// Checks the recording flags against each other and the run (bad input, exit 2).
fn check_recording(args: &Args, stage: &StageConfig) -> Result<(), Error> {
    if args.substep_every > 0 && args.mcap.is_none() {
        return Err(bad(format!(
            "--substep-every {}: substeps are recorded only in the MCAP; add --mcap F",
            args.substep_every
        )));
    }
    if args.substep_every > 0 {
        let per_axis_s =
            stage.servo_rate_hz * Real::from(stage.substeps) / Real::from(args.substep_every);
        let messages_s = per_axis_s * stage.axes.len() as Real;
        if args.substep_every == 1 {
            eprintln!(
                "warning: --substep-every 1 records every substep: {messages_s:.0} messages per simulated second, about {:.0} MB of MCAP per simulated second",
                messages_s * SUBSTEP_MESSAGE_BYTES / 1e6
            );
        }
    }
    if args.wav.is_some() && args.traj.duration_s > MAX_WAV_S {
        return Err(bad(format!(
            "--wav with --duration-s {}: a 16-bit 48 kHz WAV holds at most {MAX_WAV_S:.0} s (4 GiB)",
            args.traj.duration_s
        )));
    }
    Ok(())
}

/// Runs `resodrive run`.
pub fn run(args: Args) -> Result<(), Error> {
    let stage = load(&args.stage, &args.sets, args.drive.as_deref())?;
    let (trajectories, settle_s) = trajectories(&stage.config, &args.traj)?;
    check_recording(&args, &stage.config)?;
    let spec = RunSpec {
        trajectories,
        duration_s: args.traj.duration_s,
        settle_s,
        seed: args.seed,
    };
    let total = (spec.duration_s * stage.config.servo_rate_hz).round() as u64;
    let requests = Requests {
        mcap: args.mcap.as_deref(),
        csv: args.csv.as_deref(),
        wav: args.wav.as_deref(),
        substep_every: args.substep_every,
        force: args.force,
        metrics: MetricsKind::Run,
    };
    // The handlers first: a signal while the files open must not kill the process.
    let stop = interrupt_flag();
    let mut sinks = Sinks::open(&requests, &stage, args.seed)?;
    let options = RunOptions {
        keep_series: false,
        contour: (args.traj.trajectory == Kind::Circle).then_some(ContourRequest::Circle {
            x: 0,
            y: 1,
            centre_m: CIRCLE_CENTRE_M,
            radius_m: args.traj.radius_mm * 1e-3,
        }),
    };
    let bar = Progress::new(total, "servo cycles");
    let outcome = experiment::run_with(
        &stage.config,
        &spec,
        &options,
        &mut sinks,
        &mut |d, _| bar.set(d),
        stop,
    );
    bar.finish();
    let mut summary = outcome.summary(&stage.config.name);
    let metrics = serde_json::to_value(&summary).map_err(|e| Error::Run(e.to_string()))?;
    let files = sinks.close(&metrics)?;
    let closed = if files.is_empty() {
        "none".to_string()
    } else {
        files.join("; ")
    };
    if let Some(failure) = &outcome.failure {
        eprintln!("files closed: {closed}");
        return Err(Error::Run(failure.clone()));
    }
    if outcome.interrupted {
        let signal = received_signal().map_or("a signal", |(_, name)| name);
        eprintln!(
            "{signal}: interrupted at t = {:.6} s (servo cycle {} of {total}); files closed: {closed}",
            outcome.simulated_s, outcome.servo_steps,
        );
        return Err(Error::Interrupted);
    }
    if let Some(figure) = summary.first_non_finite() {
        eprintln!("files closed: {closed}");
        return Err(Error::Run(format!(
            "the simulation diverged: {figure} is not a finite number (look for an extreme \
             value in the stage or the trajectory)"
        )));
    }
    summary.peak_rss_mb = peak_rss_mb();
    if args.json {
        return print_json(&summary);
    }
    for line in &files {
        outln!("{line}")?;
    }
    outln!(
        "{}: {} drive, {:.3} s simulated in {:.2} s ({:.1}× real time, {:.0} servo steps/s)",
        summary.stage,
        summary.drive,
        summary.duration_s,
        summary.wall_s,
        summary.realtime_factor,
        summary.servo_steps_per_s
    )?;
    for (name, a) in &summary.axes {
        outln!(
            "  {name}: error max {:.1} nm, rms {:.1} nm; mean velocity {:.6} mm/s; ripple {:.3}; noise {:.1} dB; stick-slip {}",
            a.max_abs_error_nm,
            a.rms_error_nm,
            a.mean_velocity_mm_s,
            a.velocity_ripple,
            a.noise_level_db,
            a.stick_slip_rad_s
                .map(|w| format!("{w:.0} rad/s"))
                .unwrap_or_else(|| "none".into())
        )?;
    }
    if let Some(c) = &summary.contour_error_nm {
        outln!("  contour error: max {:.1} nm, rms {:.1} nm", c.max, c.rms)?;
    }
    Ok(())
}
