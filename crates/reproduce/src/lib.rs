//! `resodrive reproduce`: the paper's experiments (Sec. IV, MODEL.md §7) run in simulation,
//! both drives on one stage, and the results set against the paper's measurements.
//!
//! Library code, no printing: the `resodrive reproduce` command parses its flags and calls
//! [`output::write`], which plans, runs, and writes the report directory (`report.md`,
//! `results.json`, the figures of [`figures`] and the WAV files).
//!
//! How a reproduction goes:
//!
//! 1. [`plan`] loads the stage once per distinct override set, builds every run of every
//!    chosen experiment ([`ExperimentKind`]) for both drives, and drops duplicates (the
//!    sensitivity baseline *is* the constant-velocity run at the same speed). The two runs
//!    of a pair differ in exactly one override, `<axis>.drive.type=single_source` or
//!    `=dsdf`, applied to every axis after the user's `--set`s and the experiment's own.
//!    The constant-velocity, sine and noise experiments run one job per [`Configuration`]
//!    of [`Options::compare`] (default the same pair); a configuration's runs add its
//!    drive's override and, for `DRIVE+CONTROLLER`, its controller's table ([`compare`]).
//! 2. [`execute`] runs the plan's independent runs in parallel (rayon; the results keep the
//!    plan's order, so the outcome does not depend on scheduling), each one
//!    [`resodrive_sim::experiment::run`], and reduces each run to its figures of merit and the
//!    decimated series the figures need.
//! 3. The [`Results`] document (`results.json`, `--json`) holds one row per experiment and
//!    drive, the verdict of every target of the issue ([`targets`]) computed from those
//!    rows, and `meta`; the only wall-clock numbers are in `meta`.
//! 4. [`report::markdown`] writes `report.md` from the results alone: every claim in it is
//!    a number in the results.
//!
//! Nothing here knows which drive is "supposed" to win: a verdict is the rule applied to
//! the numbers the run produced.
#![warn(missing_docs)]

mod analysis;
mod experiments;
pub mod figures;
pub mod output;
pub mod report;
mod sinks;
pub mod steady;
pub mod targets;

pub use analysis::{Spectrum, amplitude_spectrum_db, decimate_min_max};
pub use experiments::{
    CV_DURATION_FULL_S, CV_VELOCITIES_MM_S, NOISE_DURATION_FULL_S, NOISE_VELOCITIES_MM_S,
    PAPER_OMEGA0_RAD_S, RAMP_ACCELERATION_M_S2, REVERSAL_WINDOW_S, SETTLE_EXTRA_S, SINES, SineCase,
    cv_seeds, paper_constant_velocity,
};
pub use steady::{StartUp, Steady};

use resodrive_core::{Error, Real, SubstepFrame};
use resodrive_sim::experiment::{self, RunSpec};
use resodrive_sim::stage::{InputError, LoadedStage, StageConfig, parse_stage, text_of};
use resodrive_sim::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The experiments of a reproduction (MODEL.md §7, the paper's Sec. IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentKind {
    /// Constant velocity 0.001, 0.025, 0.1, 1 mm/s (Figs. 18–23).
    ConstantVelocity,
    /// Sines of 1 mm and 0.1 mm amplitude (Figs. 24–27).
    Sine,
    /// Vibrator noise at 0.2 and 0.6 mm/s (Sec. II-D, eqs. 11–16).
    Noise,
    /// Substep force and acceleration over two servo cycles (Figs. 9, 10, 13–16).
    ForceWaveforms,
    /// The DSDF advantage over a spread of parameters.
    Sensitivity,
}

impl ExperimentKind {
    /// Every experiment, in report order.
    pub const ALL: [ExperimentKind; 5] = [
        ExperimentKind::ConstantVelocity,
        ExperimentKind::Sine,
        ExperimentKind::Noise,
        ExperimentKind::ForceWaveforms,
        ExperimentKind::Sensitivity,
    ];

    /// The name used on the command line and in JSON (`constant_velocity`).
    pub fn as_str(self) -> &'static str {
        match self {
            ExperimentKind::ConstantVelocity => "constant_velocity",
            ExperimentKind::Sine => "sine",
            ExperimentKind::Noise => "noise",
            ExperimentKind::ForceWaveforms => "force_waveforms",
            ExperimentKind::Sensitivity => "sensitivity",
        }
    }

    /// Parses a command-line name (`constant_velocity`, also `cv`, `force`).
    pub fn parse(name: &str) -> Option<Self> {
        match name.trim() {
            "constant_velocity" | "cv" => Some(ExperimentKind::ConstantVelocity),
            "sine" => Some(ExperimentKind::Sine),
            "noise" => Some(ExperimentKind::Noise),
            "force_waveforms" | "force" => Some(ExperimentKind::ForceWaveforms),
            "sensitivity" => Some(ExperimentKind::Sensitivity),
            _ => None,
        }
    }
}

/// One configuration of a comparison, `DRIVE[+CONTROLLER]`: a registered drive-scheme type
/// name for every axis and, optionally, a registered controller type that replaces the
/// stage's controller ([`Configuration::overrides`]). Everything else is the stage as given.
///
/// Serialized as its text (`"dsdf"`, `"single_source+lugre_compensated"`), so the paper's
/// pair writes the same JSON as the closed two-drive enum it replaces.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Configuration {
    /// The drive scheme's registered `type` (`single_source`, `dsdf`, …).
    pub drive: String,
    /// The controller's registered `type`, when it replaces the stage's.
    pub controller: Option<String>,
}

/// The name the paper's conventional drive is registered under.
pub const SINGLE_SOURCE: &str = "single_source";
/// The name the paper's dual-source dual-frequency drive is registered under.
pub const DSDF: &str = "dsdf";

/// The controller type that wraps the stage's PID core with a LuGre friction observer.
pub use resodrive_sim::compare::LUGRE_COMPENSATED;

/// How a `DRIVE+CONTROLLER` configuration changes the stage's controller (in
/// `resodrive-sim`, which the compensated bench case shares).
pub use resodrive_sim::compare;

/// The back-compatible name of a configuration (the rows' `drive` field).
pub type Drive = Configuration;

impl Configuration {
    /// The conventional single-source drive with the stage's controller.
    pub fn single_source() -> Self {
        Self::drive(SINGLE_SOURCE)
    }

    /// The paper's DSDF drive with the stage's controller.
    pub fn dsdf() -> Self {
        Self::drive(DSDF)
    }

    /// Drive `name` with the stage's controller.
    pub fn drive(name: &str) -> Self {
        Self {
            drive: name.to_string(),
            controller: None,
        }
    }

    /// The paper's pair, single-source first: the default comparison.
    pub fn paper_pair() -> Vec<Self> {
        vec![Self::single_source(), Self::dsdf()]
    }

    /// Parses `DRIVE[+CONTROLLER]` (names not checked against the registry here; an unknown
    /// one fails when the stage is loaded, and the command line lists the registered ones).
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let (drive, controller) = match text.split_once('+') {
            Some((d, c)) => (d.trim(), Some(c.trim())),
            None => (text, None),
        };
        let valid = |s: &str| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if !valid(drive) || controller.is_some_and(|c| !valid(c)) {
            return Err(format!(
                "`{text}`: expected DRIVE or DRIVE+CONTROLLER (registered type names)"
            ));
        }
        Ok(Self {
            drive: drive.to_string(),
            controller: controller.map(str::to_string),
        })
    }

    /// The text form, `DRIVE` or `DRIVE+CONTROLLER` (file names, JSON, `--compare`).
    pub fn as_str(&self) -> String {
        match &self.controller {
            Some(c) => format!("{}+{c}", self.drive),
            None => self.drive.clone(),
        }
    }

    /// A label for people (`single-source`, `DSDF`, `single-source + lugre_compensated`).
    pub fn label(&self) -> String {
        let drive = match self.drive.as_str() {
            SINGLE_SOURCE => "single-source".to_string(),
            DSDF => "DSDF".to_string(),
            other => other.to_string(),
        };
        match &self.controller {
            Some(c) => format!("{drive} + {c}"),
            None => drive,
        }
    }

    /// Whether this is the paper's single-source drive with the stage's controller.
    pub fn is_single_source(&self) -> bool {
        self.drive == SINGLE_SOURCE && self.controller.is_none()
    }

    /// Whether this is the paper's DSDF drive with the stage's controller.
    pub fn is_dsdf(&self) -> bool {
        self.drive == DSDF && self.controller.is_none()
    }
}

impl std::fmt::Display for Configuration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.as_str())
    }
}

impl Serialize for Configuration {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.as_str())
    }
}

impl<'de> Deserialize<'de> for Configuration {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Configuration::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// What to reproduce.
#[derive(Clone, Debug)]
pub struct Options {
    /// The stage file (TOML or JSON).
    pub stage_path: PathBuf,
    /// `--set KEY=VALUE` overrides applied to every run, before the experiment's own.
    pub sets: Vec<String>,
    /// Base seed of every seeded quantity (the sensitivity spread adds seed + 1, + 2).
    pub seed: u64,
    /// Shorter runs and fewer sensitivity points (CI).
    pub quick: bool,
    /// The experiments to run; empty means all of them.
    pub only: Vec<ExperimentKind>,
    /// Multiplies every run's measured duration (1 = as documented; tests use less).
    pub duration_scale: Real,
    /// The configurations of the constant-velocity, sine and noise tables, in column order
    /// (default: the paper's pair). Force waveforms and the sensitivity spread always run
    /// the paper's pair: they measure the DSDF advantage.
    pub compare: Vec<Configuration>,
}

impl Options {
    /// All experiments on `stage_path`, seed 0, full length.
    pub fn new(stage_path: impl Into<PathBuf>) -> Self {
        Self {
            stage_path: stage_path.into(),
            sets: Vec::new(),
            seed: 0,
            quick: false,
            only: Vec::new(),
            duration_scale: 1.0,
            compare: Configuration::paper_pair(),
        }
    }

    /// Whether the comparison is the paper's pair alone (then the output is the two-drive
    /// reproduction's, byte for byte).
    pub fn is_paper_pair(&self) -> bool {
        self.compare == Configuration::paper_pair()
    }

    /// Whether experiment `kind` is selected.
    pub fn runs(&self, kind: ExperimentKind) -> bool {
        self.only.is_empty() || self.only.contains(&kind)
    }
}

/// One simulation run of the plan.
#[derive(Clone, Debug)]
pub struct Job {
    /// Which experiments use it (a run can serve two: the sensitivity baseline).
    pub used_by: Vec<String>,
    /// The moving axis (the others hold position at 0).
    pub axis: String,
    /// The configuration (drive, and controller if replaced) of every axis.
    pub drive: Drive,
    /// Every override applied, in order: the user's, the experiment's, then the drive's.
    pub overrides: Vec<String>,
    /// The run's seed.
    pub seed: u64,
    /// The moving axis' trajectory (the others hold at 0).
    pub trajectory: Trajectory,
    /// Simulated duration [s].
    pub duration_s: Real,
    /// Excluded from the statistics at the start [s].
    pub settle_s: Real,
    /// Servo cycles whose substeps are recorded, `[first, last)`.
    pub substep_cycles: Option<(u64, u64)>,
    /// Whether the vibrator signal is kept whole (noise runs: WAV and spectrum).
    pub keep_signal: bool,
    /// Fingerprint of the loaded stage with the drive tables removed (FNV-1a of its JSON):
    /// the two runs of a pair must have the same.
    pub stage_fingerprint: String,
    stage: Arc<StageConfig>,
}

impl Job {
    /// The stage this job runs (overrides applied).
    pub fn stage(&self) -> &StageConfig {
        &self.stage
    }

    /// Servo cycles this job simulates.
    pub fn cycles(&self) -> u64 {
        (self.duration_s * self.stage.servo_rate_hz).round() as u64
    }
}

/// Everything [`execute`] needs: the loaded stage, the runs and how experiments use them.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The options it was made from.
    pub options: Options,
    /// The base stage as loaded with the user's `--set`s only.
    pub stage: LoadedStage,
    /// The first moving axis (the stage's first; sensitivity and force waveforms run on it).
    pub axis: String,
    /// Every axis the experiments move in turn (all of the stage's, in stage order).
    pub axes: Vec<String>,
    /// The distinct runs, in experiment order.
    pub jobs: Vec<Job>,
    experiments: experiments::Experiments,
}

impl Plan {
    /// Servo cycles over all runs (the progress total).
    pub fn total_cycles(&self) -> u64 {
        self.jobs.iter().map(Job::cycles).sum()
    }
}

/// Loads the stage and builds every run. Bad input (stage file, `--set`, a sensitivity
/// override the stage rejects) is an [`Error::Located`] naming it.
pub fn plan(options: &Options) -> Result<Plan, Error> {
    if !(options.duration_scale.is_finite() && options.duration_scale > 0.0) {
        return Err(Error::Input(format!(
            "duration scale must be > 0, got {}",
            options.duration_scale
        )));
    }
    let file = options.stage_path.display().to_string();
    let bytes = resodrive_core::input::read_limited(
        &options.stage_path,
        resodrive_core::input::MAX_INPUT_BYTES,
    )
    .map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
    let source = text_of(bytes, &file)?;
    let base = parse_stage(&source, &file, &options.sets)?;
    let axis = base
        .config
        .axes
        .first()
        .map(|a| a.name.clone())
        .ok_or_else(|| InputError::new(&file, "the stage has no axis"))?;
    let axes: Vec<String> = base.config.axes.iter().map(|a| a.name.clone()).collect();
    let mut builder = experiments::Builder::new(options, &base, &source, &file, &axis)?;
    let experiments = builder.build(&axes)?;
    let jobs = builder.into_jobs();
    Ok(Plan {
        options: options.clone(),
        stage: base,
        axis,
        axes,
        jobs,
        experiments,
    })
}

/// What one run left for the experiments.
#[derive(Clone, Debug)]
struct JobOutput {
    summary: experiment::AxisSummary,
    servo_rate_hz: Real,
    simulated_s: Real,
    interrupted: bool,
    wall_s: Real,
    /// Moving distance after the settle time [m].
    distance_m: Real,
    /// Decimated series for figures.
    trace: Trace,
    /// Reversal error over the trajectory's direction changes (sines).
    reversal: Option<(resodrive_sim::metrics::ErrorStats, usize)>,
    /// Vibrator tip velocity after the settle time [m/s] (kept for noise runs).
    signal_m_s: Vec<Real>,
    /// Friction force variation P99 − P1 of the cycle means after settling [N].
    friction_variation_n: Real,
    /// Half the P99 − P1 spread of the rocking angle after settling [rad].
    rocking_amplitude_rad: Real,
    /// Recorded substeps.
    substeps: Vec<SubstepFrame>,
    /// The start-up (constant-velocity and noise runs: the ramp; others: up to the settle time).
    startup: StartUp,
    /// The steady state after the run's own settle point ([`steady`]).
    steady: Steady,
}

/// Decimated time series of one run for the figures (≤ [`TRACE_POINTS`] buckets): per
/// bucket its start time, the command and true position at that time and the smallest and
/// largest following error inside it (so no error peak is lost).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Trace {
    /// Bucket start times [s].
    pub t_s: Vec<Real>,
    /// Command at the bucket start [m].
    pub command_m: Vec<Real>,
    /// True position at the bucket start [m].
    pub position_m: Vec<Real>,
    /// Smallest command − encoder in the bucket [m].
    pub error_min_m: Vec<Real>,
    /// Largest command − encoder in the bucket [m].
    pub error_max_m: Vec<Real>,
}

/// Buckets of a [`Trace`].
pub const TRACE_POINTS: usize = 2000;

/// One drive's side of a figure.
#[derive(Clone, Debug)]
pub struct DriveTrace {
    /// The drive.
    pub drive: Drive,
    /// Its decimated series.
    pub trace: Trace,
}

/// A constant-velocity figure: both drives at one velocity.
#[derive(Clone, Debug)]
pub struct VelocityPlot {
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// Settle time (shaded) [s].
    pub settle_s: Real,
    /// File name of the figure (`cv_0.025mm_s.png`).
    pub figure: String,
    /// Single-source and DSDF.
    pub drives: Vec<DriveTrace>,
}

/// A sine figure: both drives at one amplitude, with the reversal times.
#[derive(Clone, Debug)]
pub struct SinePlot {
    /// The sine.
    pub case: SineCase,
    /// Direction changes counted [s].
    pub reversals_s: Vec<Real>,
    /// Window around each reversal [s].
    pub window_s: Real,
    /// File name of the whole-run figure.
    pub figure: String,
    /// File name of the zoom on the first reversal.
    pub zoom_figure: String,
    /// Single-source and DSDF.
    pub drives: Vec<DriveTrace>,
}

/// A noise figure and the sound: both drives at one velocity.
#[derive(Clone, Debug)]
pub struct NoisePlot {
    /// The moving axis.
    pub axis: String,
    /// File name of the spectrum figure.
    pub figure: String,
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// Servo rate the signals are sampled at [Hz].
    pub sample_rate_hz: Real,
    /// Per drive: the vibrator tip velocity after settling [m/s] and its spectrum.
    pub drives: Vec<(Drive, Vec<Real>, Spectrum)>,
    /// ω_n of the motor, if it has one [rad/s].
    pub omega_n_rad_s: Option<Real>,
    /// The paper's ω0 at this velocity, if it gives one [rad/s].
    pub paper_omega0_rad_s: Option<Real>,
}

/// A force-waveform figure: one drive at one speed, substep by substep.
#[derive(Clone, Debug)]
pub struct ForcePlot {
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// `"low"` or `"high"`.
    pub speed: String,
    /// The drive.
    pub drive: Drive,
    /// File name of the figure.
    pub figure: String,
    /// Servo period [s] (cycle boundaries are drawn).
    pub servo_period_s: Real,
    /// The carrier f1 of the drive [Hz], when the drive table gives one.
    pub carrier_hz: Option<Real>,
    /// Whether the motor reads the contact carrier-averaged (`normal_load = "averaged"`):
    /// its substep forces are then carrier means, and the figure draws the pulses beneath
    /// them from the envelope.
    pub carrier_averaged: bool,
    /// The substeps, times relative to the window start in `t_s`.
    pub frames: Vec<SubstepFrame>,
}

/// Data for the figures (not serialized).
#[derive(Clone, Debug, Default)]
pub struct Plots {
    /// Constant-velocity pairs.
    pub constant_velocity: Vec<VelocityPlot>,
    /// Sine pairs.
    pub sine: Vec<SinePlot>,
    /// Noise pairs.
    pub noise: Vec<NoisePlot>,
    /// Force waveforms.
    pub force: Vec<ForcePlot>,
}

/// The outcome of [`execute`].
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// The results document (`results.json`).
    pub results: Results,
    /// What the figures draw.
    pub plots: Plots,
}

/// Runs every job of `plan` in parallel, reporting progress as `progress(done, total)` in
/// servo cycles (from any thread; called often, keep it cheap), polling `stop` at every
/// servo boundary. An interrupted reproduction still returns, its `meta.interrupted` set.
pub fn execute(
    plan: &Plan,
    progress: &(dyn Fn(u64, u64) + Sync),
    stop: &AtomicBool,
) -> Reproduction {
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    let total = plan.total_cycles();
    let done = AtomicU64::new(0);
    let outputs: Vec<JobOutput> = plan
        .jobs
        .par_iter()
        .map(|job| {
            let mut reported = 0u64;
            let mut tick = |d: u64, _t: u64| {
                let delta = d.saturating_sub(reported);
                reported = d.max(reported);
                let now = done.fetch_add(delta, Ordering::Relaxed) + delta;
                progress(now, total);
            };
            run_job(job, &mut tick, stop)
        })
        .collect();
    let wall_s = start.elapsed().as_secs_f64();
    experiments::assemble(plan, &outputs, wall_s)
}

fn run_job(job: &Job, tick: &mut dyn FnMut(u64, u64), stop: &AtomicBool) -> JobOutput {
    let stage = job.stage();
    let i = stage.axis_index(&job.axis).unwrap_or(0);
    let mut trajectories = vec![Trajectory::Hold { position_m: 0.0 }; stage.axes.len()];
    trajectories[i] = job.trajectory.clone();
    let spec = RunSpec {
        trajectories,
        duration_s: job.duration_s,
        settle_s: job.settle_s,
        seed: job.seed,
    };
    let substeps_per_cycle = stage.substeps as usize;
    let mut sink = sinks::ReproSink::new(
        i,
        job.cycles() as usize,
        job.substep_cycles,
        substeps_per_cycle,
    );
    let outcome = experiment::run(stage, &spec, &mut sink, tick, stop);
    analysis::reduce(job, i, &outcome, sink)
}

/// `results.json`: the top-level keys are exactly these.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// One row per velocity and drive.
    pub constant_velocity: Vec<ConstantVelocityRow>,
    /// One row per amplitude and drive.
    pub sine: Vec<SineRow>,
    /// One row per velocity and drive.
    pub noise: Vec<NoiseRow>,
    /// One row per speed and drive.
    pub force_waveforms: Vec<ForceRow>,
    /// One row per parameter point and velocity.
    pub sensitivity: Vec<SensitivityRow>,
    /// Every target of the issue that the selected experiments can decide.
    pub targets: Vec<targets::Target>,
    /// What was run; the only place for wall-clock numbers.
    pub meta: Meta,
}

/// A verdict of one row or target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The numbers satisfy the target's rule.
    Meets,
    /// They do not.
    Misses,
    /// The paper gives no number to compare with.
    NoTarget,
}

impl Verdict {
    /// `Meets` if `pass`, else `Misses`.
    pub fn of(pass: bool) -> Self {
        if pass {
            Verdict::Meets
        } else {
            Verdict::Misses
        }
    }
}

/// What makes a run reproducible by hand.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// Every override applied (user's, experiment's, drive).
    pub overrides: Vec<String>,
    /// Seed.
    pub seed: u64,
    /// Simulated duration [s].
    pub duration_s: Real,
    /// Excluded from the statistics [s].
    pub settle_s: Real,
    /// The trajectory of the moving axis, for people.
    pub trajectory: String,
    /// The equivalent `resodrive run` command, where `run` can express the trajectory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<String>,
    /// The stage's fingerprint without its drive tables (equal within a pair).
    pub stage_fingerprint: String,
}

/// A constant-velocity row (Figs. 18–23): the steady state over several seeds, the
/// start-up apart.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConstantVelocityRow {
    /// The moving axis.
    pub axis: String,
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// `single_source` or `dsdf`.
    pub drive: Drive,
    /// The seeds run (friction scatter, encoder noise: whatever the stage seeds).
    pub seeds: Vec<u64>,
    /// Largest |command − encoder| in the steady state, mean over the seeds [nm].
    pub max_abs_error_nm: Real,
    /// The smallest of the seeds' steady max errors [nm].
    pub max_abs_error_nm_min: Real,
    /// The largest of the seeds' steady max errors [nm].
    pub max_abs_error_nm_max: Real,
    /// RMS following error in the steady state, mean over the seeds [nm].
    pub rms_error_nm: Real,
    /// The paper's number [nm] (`None` where it gives none: single-source at 1 mm/s).
    pub paper_nm: Option<Real>,
    /// How the paper states it: `"≈"`, `">"` or `"<"`.
    pub paper_relation: Option<String>,
    /// The rule this row is judged by.
    pub target: String,
    /// The rule applied to `max_abs_error_nm`.
    pub verdict: Verdict,
    /// Mean velocity in the steady state (first seed) [mm/s].
    pub mean_velocity_mm_s: Real,
    /// Distance moved in the steady state (first seed) [nm].
    pub distance_nm: Real,
    /// Velocity ripple (1 ms window, first seed) [-].
    pub velocity_ripple: Real,
    /// ω0: the stick→slip onset rate ×2π in the steady state, mean over the seeds that
    /// stick-slip [rad/s], `null` without stick-slip.
    pub stick_slip_rad_s: Option<Real>,
    /// Stick-slip periods in the steady state (first seed).
    pub stick_slip_periods: Real,
    /// Cross-check of ω0: the friction force's fundamental (first seed) [rad/s].
    pub friction_fundamental_rad_s: Option<Real>,
    /// The vibrator spectrum's strongest 5–2000 Hz peak (first seed) [rad/s]: locks onto
    /// ω_n or a harmonic, not ω0.
    pub spectrum_peak_rad_s: Option<Real>,
    /// Start of the steady state (first seed) [s].
    pub steady_from_s: Real,
    /// The start-up (first seed).
    pub startup: StartUp,
    /// The figure.
    pub figure: String,
    /// How it was run (first seed).
    pub run: RunInfo,
}

/// A sine row (Figs. 24–27).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SineRow {
    /// The moving axis.
    pub axis: String,
    /// Amplitude [mm].
    pub amplitude_mm: Real,
    /// Frequency [Hz].
    pub frequency_hz: Real,
    /// Peak commanded velocity 2πfA [mm/s].
    pub peak_velocity_mm_s: Real,
    /// `single_source` or `dsdf`.
    pub drive: Drive,
    /// Largest |error| within ±window of a counted reversal [nm].
    pub reversal_error_nm: Real,
    /// RMS error within those windows [nm].
    pub reversal_rms_nm: Real,
    /// Reversals counted.
    pub reversals: usize,
    /// Window around each reversal [s].
    pub window_s: Real,
    /// Largest |error| after settling [nm].
    pub max_abs_error_nm: Real,
    /// RMS error after settling [nm].
    pub rms_error_nm: Real,
    /// The figures.
    pub figure: String,
    /// How it was run.
    pub run: RunInfo,
}

/// Eq. 15 against the run: A = F_a (d − w/2) / (k_θ (1 − (ω0/ω_n)²)).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForcedAmplitude {
    /// F_a: P99 − P1 of the servo-cycle mean tip friction force after settling [N].
    pub f_a_n: Real,
    /// d − w/2 [m] (Table I: 6.5 mm).
    pub lever_m: Real,
    /// k_θ [N m/rad] (eq. 11).
    pub k_theta_n_m_per_rad: Real,
    /// ω_n [rad/s] (eq. 12).
    pub omega_n_rad_s: Real,
    /// ω0 used: the run's stick→slip rate [rad/s].
    pub omega0_rad_s: Real,
    /// Eq. 15's |A| [rad].
    pub predicted_amplitude_rad: Real,
    /// Half the P99 − P1 spread of the rocking angle after settling [rad].
    pub measured_amplitude_rad: Real,
    /// measured / predicted (`null` when the prediction is 0).
    pub measured_over_predicted: Option<Real>,
}

/// A noise row (Sec. II-D).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NoiseRow {
    /// The moving axis.
    pub axis: String,
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// `single_source` or `dsdf`.
    pub drive: Drive,
    /// A-weighted vibrator tip velocity level in the steady state [dB re 1 nm/s] (MODEL.md §3).
    pub noise_level_db: Real,
    /// Dominant peak 5–2000 Hz of the vibrator tip velocity [rad/s], `null` if silent: the
    /// spectrum peak, which locks onto ω_n or a harmonic (reported beside ω0, not as it).
    pub dominant_rad_s: Option<Real>,
    /// ω0: the run's stick→slip rate in the steady state [rad/s], `null` without stick-slip.
    pub stick_slip_rad_s: Option<Real>,
    /// Cross-check of ω0: the friction force's fundamental [rad/s].
    pub friction_fundamental_rad_s: Option<Real>,
    /// Start of the steady state [s].
    pub steady_from_s: Real,
    /// The paper's ω0 at this velocity [rad/s] (≈150 at 0.2, ≈350 at 0.6 mm/s).
    pub paper_dominant_rad_s: Option<Real>,
    /// Eq. 15 against the measured rocking (`null` without ω0 or motor figures).
    pub forced_amplitude: Option<ForcedAmplitude>,
    /// Largest |error| after settling [nm].
    pub max_abs_error_nm: Real,
    /// The WAV file (0.2 mm/s only), filled in by the writer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wav_file: Option<String>,
    /// Its gain [full scale per m/s] (the same for both drives), filled in by the writer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wav_gain_full_scale_per_m_s: Option<Real>,
    /// The spectrum figure.
    pub figure: String,
    /// How it was run.
    pub run: RunInfo,
}

/// A force-waveform row (Figs. 9, 10, 13–16): figures over the recorded substeps.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForceRow {
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// `"low"` or `"high"`.
    pub speed: String,
    /// `single_source` or `dsdf`.
    pub drive: Drive,
    /// Start of the recorded window [s].
    pub start_s: Real,
    /// Servo cycles recorded.
    pub cycles: u64,
    /// Substeps recorded.
    pub substeps: usize,
    /// Largest drive force [N].
    pub max_drive_force_n: Real,
    /// Mean drive force [N].
    pub mean_drive_force_n: Real,
    /// Mean tip friction force [N].
    pub mean_friction_n: Real,
    /// Smallest normal load [N].
    pub min_normal_load_n: Real,
    /// Largest normal load [N].
    pub max_normal_load_n: Real,
    /// Largest |slider acceleration| [m/s²].
    pub max_abs_acceleration_m_s2: Real,
    /// Fraction of substeps with the slider at rest (|v| < 1e-8 m/s) [-].
    pub stuck_fraction: Real,
    /// The figure.
    pub figure: String,
    /// How it was run.
    pub run: RunInfo,
}

/// A sensitivity row: one parameter point at one velocity.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensitivityRow {
    /// The parameter varied (`mu_static`, `moving_mass`, `friction_law`, `scatter`,
    /// `mode_q`, `encoder`, `seed`).
    pub parameter: String,
    /// The point, for people (`μs = 0.25`).
    pub label: String,
    /// Whether this point is the stage as given.
    pub baseline: bool,
    /// The point's overrides (before the drive's).
    pub overrides: Vec<String>,
    /// Seed.
    pub seed: u64,
    /// Commanded velocity [mm/s].
    pub velocity_mm_s: Real,
    /// Single-source steady max error [nm].
    pub single_source_max_abs_error_nm: Real,
    /// DSDF steady max error [nm].
    pub dsdf_max_abs_error_nm: Real,
    /// Single-source steady ω0 (stick→slip rate) [rad/s].
    pub single_source_stick_slip_rad_s: Option<Real>,
    /// single-source / DSDF (`null` when DSDF's error is 0).
    pub advantage: Option<Real>,
    /// Whether single-source ≥ 10 × DSDF (the 10× rule).
    pub meets_10x: bool,
}

/// What was run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Stage name.
    pub stage: String,
    /// Stage file as given.
    pub stage_file: String,
    /// The first moving axis (sensitivity and force waveforms).
    pub axis: String,
    /// Every axis moved in turn.
    pub axes: Vec<String>,
    /// Base seed.
    pub seed: u64,
    /// Quick mode.
    pub quick: bool,
    /// Duration scale (1 unless a test shortened the runs).
    pub duration_scale: Real,
    /// The experiments run.
    pub experiments: Vec<ExperimentKind>,
    /// The user's `--set`s.
    pub sets: Vec<String>,
    /// The configurations of `--compare` in column order; empty (and absent from the JSON)
    /// for the paper's pair.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub compare: Vec<Configuration>,
    /// resodrive version.
    pub version: String,
    /// Distinct simulation runs.
    pub runs: usize,
    /// Servo cycles simulated over all runs.
    pub servo_cycles: u64,
    /// Whether a run was interrupted.
    pub interrupted: bool,
    /// Targets labelled `fitted` that meet their rule.
    pub fitted_met: usize,
    /// Targets labelled `fitted`.
    pub fitted: usize,
    /// Targets labelled `predicted` that hold.
    pub predictions_held: usize,
    /// Targets labelled `predicted`.
    pub predictions: usize,
    /// The motor's derived figures (`inspect`) on the base stage.
    pub motor_figures: Vec<MotorFigure>,
    /// Wall-clock time of the whole reproduction [s] (not deterministic).
    pub wall_s: Real,
    /// Sum of the runs' wall-clock times [s] (not deterministic).
    pub cpu_s: Real,
}

/// One motor figure (`inspect`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotorFigure {
    /// Key with unit.
    pub key: String,
    /// Value.
    pub value: Real,
    /// What it is.
    pub doc: String,
}

impl Results {
    /// The results without the wall-clock fields (for comparing two runs).
    pub fn without_wall_clock(&self) -> Results {
        let mut r = self.clone();
        r.meta.wall_s = 0.0;
        r.meta.cpu_s = 0.0;
        r
    }
}

/// Resolves the default stage: `stages/piline-single-axis.toml` under the current
/// directory if it exists, else under `repo_root`.
pub fn default_stage_path(repo_root: &Path) -> PathBuf {
    let rel = Path::new("stages/piline-single-axis.toml");
    if rel.is_file() {
        rel.to_path_buf()
    } else {
        repo_root.join(rel)
    }
}

/// FNV-1a 64-bit hash of `bytes`, as 16 hex digits.
fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The fingerprint of `stage` with every axis' drive table removed: equal for two stages
/// that differ only in their drive schemes.
pub fn stage_fingerprint_without_drive(stage: &StageConfig) -> String {
    let mut value = serde_json::to_value(stage).unwrap_or(serde_json::Value::Null);
    if let Some(axes) = value.get_mut("axis").and_then(|a| a.as_array_mut()) {
        for axis in axes {
            if let Some(t) = axis.as_object_mut() {
                t.remove("drive");
            }
        }
    }
    fnv1a_hex(value.to_string().as_bytes())
}

/// Formats a number for file names and labels: `0.025`, `1`, `0.1`.
pub fn num(v: Real) -> String {
    let s = format!("{v}");
    if s.contains('e') {
        format!("{v:.6}")
    } else {
        s
    }
}

/// Named numbers of a target (`BTreeMap`: sorted, so the JSON is deterministic).
pub type Numbers = BTreeMap<String, Real>;
