//! `resodrive bench [--json] [--seconds S]`: servo-step throughput per friction law, drive
//! and stage (docs/performance.md).
//!
//! Cases: `single_axis/<law>/<drive>` (`stages/piline-single-axis.toml` with `--set`
//! overrides, law ∈ coulomb, stribeck, lugre; drive ∈ single_source, dsdf),
//! `single_axis/lugre/dsdf+lugre_compensated` (the same LuGre/DSDF axis with its controller
//! wrapped in the LuGre friction observer: its cost over `single_axis/lugre/dsdf` is the
//! observer's) and `xy_stage/lugre/dsdf` (`stages/u781-xy.toml`, both axes). Each case runs the stage-file
//! path ([`Engine`]) from rest, `--repetitions` times for `--seconds`/repetitions of wall
//! time each; the figures are the medians. The XY stage runs with its rigid stack
//! ([`Engine::new`]); a lone horizontal axis without it ([`Engine::without_stack`]: its
//! loads are static, the same numbers either way, `stack_single_axis` test).
//!
//! `--stepping envelope` runs every case with its motors on `stepping = "envelope"` (the
//! averaged contact on the grid its envelopes need); each case reports the mean
//! `substeps_per_cycle` it took, `ns_per_substep` over those, and `ns_per_servo_step`, the
//! figure to compare between the two.
//!
//! `dispatch_overhead`: single_axis/lugre/dsdf through the engine (the stage file's trait
//! objects) over the same axis run by [`MonoAxis`] with concrete `LuGre`/`Coulomb` contacts
//! (same bits, `perf_dispatch` test). `parallel_speedup`: a batch of independent
//! single-axis runs ([`run_batch`]) on a 1-thread pool over the same batch on all cores.

use resodrive::bench::cases::{
    COMPENSATED_CASE, DRIVES, LAWS, case_stage, case_stage_stepping, case_trajectories,
    compensated_case_stage,
};
use resodrive::bench::{MonoAxis, concrete};
use resodrive::core::{Error, Real};
use resodrive::friction::{Coulomb, FrictionLaw, LuGre};
use resodrive::sim::batch::{run_batch, with_threads};
use resodrive::sim::engine::Engine;
use resodrive::sim::experiment::RunSpec;
use resodrive::sim::stage::StageConfig;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `resodrive bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// Wall time per case [s] (split over the repetitions).
    #[arg(long, default_value_t = 2.0)]
    pub seconds: Real,
    /// Repetitions per case (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repetitions: u32,
    /// Commanded ramp velocity of the single-axis cases and radius speed of the XY circle
    /// [mm/s] (default: the slow experiment, 1 µm/s).
    #[arg(long, default_value_t = DEFAULT_VELOCITY_MM_S)]
    pub velocity_mm_s: Real,
    /// Directory holding `piline-single-axis.toml` and `u781-xy.toml` (default: `stages/`
    /// under the current directory, else the repository's).
    #[arg(long)]
    pub stages: Option<PathBuf>,
    /// Run only the cases whose name starts with this (`single_axis/lugre`); skips the
    /// dispatch and batch measurements unless they match `dispatch` or `parallel`.
    #[arg(long)]
    pub only: Option<String>,
    /// Run exactly this many servo cycles per repetition instead of `--seconds` (for
    /// instruction counts under callgrind: the same work every time).
    #[arg(long)]
    pub cycles: Option<u64>,
    /// The motors' substep grid in every case: `fixed` (the stage's 256 substeps a cycle,
    /// the reference path) or `envelope` (as few as the averaged contact's envelopes need,
    /// `stepping = "envelope"`).
    #[arg(long, value_enum, default_value_t = SteppingArg::Fixed)]
    pub stepping: SteppingArg,
}

/// `--stepping`: the resonant plate's `stepping` key in every case.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SteppingArg {
    /// `stepping = "fixed"`.
    Fixed,
    /// `stepping = "envelope"`.
    Envelope,
}

impl SteppingArg {
    fn key(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Envelope => "envelope",
        }
    }
}

/// Default commanded velocity [mm/s]: the long, slow experiments (0.001 mm/s).
pub const DEFAULT_VELOCITY_MM_S: Real = 0.001;

/// One case's figures (medians).
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// `single_axis/<law>/<drive>` or `xy_stage/lugre/dsdf`.
    pub name: String,
    /// Servo cycles per wall-clock second.
    pub servo_steps_per_s: Real,
    /// Simulated time over wall time.
    pub realtime_factor: Real,
    /// Wall time per servo cycle [ns] (all axes of the stage and its rigid stack together):
    /// the figure to compare across steppings.
    pub ns_per_servo_step: Real,
    /// Mean substeps an axis takes per servo cycle (the stage's `substeps` on the fixed
    /// grid; fewer with `--stepping envelope`).
    pub substeps_per_cycle: Real,
    /// Wall time per servo cycle over [`Self::substeps_per_cycle`] [ns].
    pub ns_per_substep: Real,
}

/// The `--json` document.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The substep grid of every case (`--stepping`).
    pub stepping: SteppingArg,
    /// Every case, in a fixed order.
    pub cases: Vec<CaseResult>,
    /// single_axis/lugre/dsdf: stage-file (trait object) path time over monomorphized time.
    pub dispatch_overhead: Real,
    /// Batch of independent runs: one-core wall time over all-cores wall time.
    pub parallel_speedup: Real,
}

fn bad(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

fn stages_dir(arg: &Option<PathBuf>) -> PathBuf {
    match arg {
        Some(dir) => dir.clone(),
        None => {
            let local = Path::new("stages");
            if local.join("piline-single-axis.toml").is_file() {
                local.to_path_buf()
            } else {
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../../stages")
            }
        }
    }
}

/// Servo steps a second of `step`, median of `reps` runs of `budget` (wall time or cycles), each
/// from a fresh start made by `make` (so every repetition simulates the same cycles).
fn rate<T>(
    reps: u32,
    budget: Budget,
    mut make: impl FnMut() -> T,
    mut step: impl FnMut(&mut T),
) -> Real {
    let mut rates: Vec<Real> = (0..reps.max(1))
        .map(|_| {
            let mut sim = make();
            // Warm-up: caches, branch predictors, the controller's first transient.
            for _ in 0..200 {
                step(&mut sim);
            }
            let start = Instant::now();
            let mut steps = 0u64;
            loop {
                let chunk = match budget {
                    Budget::Cycles(n) => n,
                    Budget::Seconds(_) => 250,
                };
                for _ in 0..chunk {
                    step(&mut sim);
                }
                steps += chunk;
                let wall = start.elapsed().as_secs_f64();
                match budget {
                    Budget::Seconds(s) if wall < s => {}
                    _ => break steps as Real / wall.max(1e-9),
                }
            }
        })
        .collect();
    median(&mut rates)
}

/// How long each repetition runs.
#[derive(Clone, Copy, Debug)]
enum Budget {
    /// At least this wall time [s].
    Seconds(Real),
    /// Exactly this many servo cycles.
    Cycles(u64),
}

fn median(values: &mut [Real]) -> Real {
    values.sort_by(|a, b| a.total_cmp(b));
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

fn case_result(
    name: String,
    stage: &StageConfig,
    steps_per_s: Real,
    substeps_per_cycle: Real,
) -> CaseResult {
    CaseResult {
        name,
        servo_steps_per_s: steps_per_s,
        realtime_factor: steps_per_s / stage.servo_rate_hz,
        ns_per_servo_step: 1e9 / steps_per_s,
        substeps_per_cycle,
        ns_per_substep: 1e9 / (steps_per_s * substeps_per_cycle),
    }
}

/// Servo cycles over which [`substeps_per_cycle`] averages: 0.1 s at 20 kHz, past the
/// controller's first transient.
const SUBSTEP_COUNT_CYCLES: u64 = 2000;

/// Mean substeps per axis and servo cycle of `engine` over [`SUBSTEP_COUNT_CYCLES`] cycles
/// (a motor reporting 0 took the clock's).
fn substeps_per_cycle(mut engine: Engine, clock_substeps: u32) -> Real {
    let (mut sum, mut count) = (0u64, 0u64);
    for _ in 0..SUBSTEP_COUNT_CYCLES {
        engine.step(&mut ());
        for axis in engine.axes() {
            let n = axis.output.substeps;
            sum += u64::from(if n == 0 { clock_substeps } else { n });
            count += 1;
        }
    }
    sum as Real / count.max(1) as Real
}

/// How every measurement of a `bench` run goes: the commanded velocity [m/s], the
/// repetitions, each one's budget, and where its lines are printed.
#[derive(Clone, Copy)]
struct Plan<'a> {
    velocity: Real,
    reps: u32,
    each: Budget,
    say: &'a dyn Fn(String),
}

/// `dispatch_overhead` of single_axis/lugre/dsdf (module docs); prints the figures.
fn dispatch(single: &Path, plan: Plan<'_>) -> Result<Real, Error> {
    let lugre = dispatch_case::<LuGre>(single, "lugre", plan)?;
    // The same for Coulomb contacts (text output only): the cheapest loop, where a virtual
    // call weighs most.
    if !matches!(plan.each, Budget::Cycles(_)) {
        dispatch_case::<Coulomb>(single, "coulomb", plan)?;
    }
    Ok(lugre)
}

/// Stage-file time over monomorphized time of single_axis/`law`/dsdf without the stack;
/// prints it with the virtual-call-per-substep figure.
fn dispatch_case<L: FrictionLaw + Clone + serde::de::DeserializeOwned>(
    single: &Path,
    law: &str,
    plan: Plan<'_>,
) -> Result<Real, Error> {
    let (velocity, reps, each, say) = (plan.velocity, plan.reps, plan.each, plan.say);
    let stage = case_stage(single, law, "dsdf")?;
    let traj = case_trajectories(&stage, velocity).remove(0);
    let axis = &stage.axes[0];
    let drive_law: L = concrete(&axis.friction)
        .ok_or_else(|| bad(format!("{law} case: the drive law is not {law}")))?;
    let guide_law: Coulomb = concrete(&axis.guide_friction)
        .ok_or_else(|| bad(format!("{law} case: the guide law is not Coulomb")))?;
    let engine_alone = rate(
        reps,
        each,
        || Engine::without_stack(&stage, vec![traj.clone()], 0),
        |e| e.step(&mut ()),
    );
    let mono = rate(
        reps,
        each,
        || {
            MonoAxis::new(
                &stage,
                traj.clone(),
                0,
                Box::new(drive_law.clone()),
                Box::new(guide_law.clone()),
            )
            .expect("a resonant_plate axis")
        },
        MonoAxis::step,
    );
    let virtual_calls = rate(
        reps,
        each,
        || {
            let d: Box<dyn FrictionLaw> = Box::new(drive_law.clone());
            let g: Box<dyn FrictionLaw> = Box::new(guide_law.clone());
            MonoAxis::new(&stage, traj.clone(), 0, d, g).expect("a resonant_plate axis")
        },
        MonoAxis::step,
    );
    let overhead = mono / engine_alone;
    say(format!(
        "  dispatch (single_axis/{law}/dsdf, no stack): stage file {engine_alone:.0} steps/s, \
         monomorphized {mono:.0}, virtual call per substep {virtual_calls:.0}: \
         overhead {overhead:.3} (virtual calls {:.3})",
        mono / virtual_calls,
    ));
    Ok(overhead)
}

/// `parallel_speedup` (module docs); prints the figures.
fn parallel(single: &Path, steps_per_s: Real, plan: Plan<'_>) -> Result<Real, Error> {
    let (velocity, reps, each, say) = (plan.velocity, plan.reps, plan.each, plan.say);
    let threads = rayon::current_num_threads().max(1);
    let stage = case_stage(single, "coulomb", "dsdf")?;
    let traj = case_trajectories(&stage, velocity);
    let per_step_s = 1.0 / steps_per_s;
    // Enough members that every thread gets the same share; sized so the one-core batch
    // takes about `each` seconds.
    let members = 2 * threads;
    let seconds = match each {
        Budget::Seconds(s) => s,
        Budget::Cycles(n) => n as Real * per_step_s,
    };
    let cycles = (seconds / per_step_s / members as Real).max(100.0);
    let specs: Vec<RunSpec> = (0..members)
        .map(|i| RunSpec {
            trajectories: traj.clone(),
            duration_s: cycles / stage.servo_rate_hz,
            settle_s: 0.0,
            seed: i as u64,
        })
        .collect();
    let mut ratios = Vec::new();
    for _ in 0..reps {
        let start = Instant::now();
        with_threads(1, || run_batch(&stage, &specs)).map_err(Error::Run)?;
        let serial = start.elapsed().as_secs_f64();
        let start = Instant::now();
        run_batch(&stage, &specs);
        let parallel = start.elapsed().as_secs_f64();
        ratios.push(serial / parallel.max(1e-9));
    }
    let parallel_speedup = median(&mut ratios);
    say(format!(
        "  parallel batch ({members} runs of {cycles:.0} cycles): {parallel_speedup:.2}× on {threads} threads"
    ));
    Ok(parallel_speedup)
}

/// Runs `resodrive bench`.
pub fn run(args: Args) -> Result<(), Error> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(bad(format!("--seconds: must be > 0, got {}", args.seconds)));
    }
    if !(args.velocity_mm_s.is_finite() && args.velocity_mm_s > 0.0) {
        return Err(bad(format!(
            "--velocity-mm-s: must be > 0, got {}",
            args.velocity_mm_s
        )));
    }
    let reps = args.repetitions.max(1);
    let each = match args.cycles {
        Some(n) => Budget::Cycles(n.max(1)),
        None => Budget::Seconds(args.seconds / Real::from(reps)),
    };
    let velocity = args.velocity_mm_s * 1e-3;
    let dir = stages_dir(&args.stages);
    let single = dir.join("piline-single-axis.toml");
    let xy = dir.join("u781-xy.toml");
    // The first failed write to standard output, returned at the end (printing stops there).
    let failed: std::cell::RefCell<Option<Error>> = std::cell::RefCell::new(None);
    let say = |line: String| {
        if !args.json
            && failed.borrow().is_none()
            && let Err(e) = crate::outln!("{line}")
        {
            *failed.borrow_mut() = Some(e);
        }
    };
    say(format!(
        "resodrive bench: {} s per case, median of {reps}, {} mm/s, {} stepping",
        args.seconds,
        args.velocity_mm_s,
        args.stepping.key()
    ));
    // The fixed grid is every stage's own: no override, the cases as they always were.
    let stepping = (args.stepping != SteppingArg::Fixed).then(|| args.stepping.key());

    let wanted = |name: &str| args.only.as_deref().is_none_or(|p| name.starts_with(p));
    // Warm the machine up first (the first case otherwise runs 30 % slow here: clock ramp,
    // page faults of a fresh process), unless counting instructions.
    if args.cycles.is_none() {
        let stage = case_stage(&single, "coulomb", "dsdf")?;
        let mut engine = Engine::without_stack(&stage, case_trajectories(&stage, velocity), 0);
        let start = Instant::now();
        while start.elapsed().as_secs_f64() < 0.3 {
            engine.step(&mut ());
        }
    }
    let mut cases = Vec::new();
    let mut measure = |name: String, stage: StageConfig, stack: bool| {
        let traj = case_trajectories(&stage, velocity);
        let make = || {
            if stack {
                Engine::new(&stage, traj.clone(), 0)
            } else {
                Engine::without_stack(&stage, traj.clone(), 0)
            }
        };
        let r = rate(reps, each, &make, |e| e.step(&mut ()));
        let c = case_result(name, &stage, r, substeps_per_cycle(make(), stage.substeps));
        say(format!(
            "  {:<32} {:>10.0} steps/s {:>7.1}× real time {:>8.1} ns/servo step {:>6.1} substeps {:>7.2} ns/substep",
            c.name,
            c.servo_steps_per_s,
            c.realtime_factor,
            c.ns_per_servo_step,
            c.substeps_per_cycle,
            c.ns_per_substep
        ));
        cases.push(c);
    };
    for law in LAWS {
        for drive in DRIVES {
            let name = format!("single_axis/{law}/{drive}");
            if wanted(&name) {
                // A lone horizontal axis: the rigid stack's loads are static (the same
                // numbers either way, `stack_single_axis` test), so the engine runs
                // without it.
                measure(
                    name,
                    case_stage_stepping(&single, law, drive, stepping)?,
                    false,
                );
            }
        }
    }
    if wanted(COMPENSATED_CASE) {
        let stage = compensated_case_stage(&single, "lugre", "dsdf", stepping)?;
        measure(COMPENSATED_CASE.into(), stage, false);
    }
    if wanted("xy_stage/lugre/dsdf") {
        let stage = case_stage_stepping(&xy, "lugre", "dsdf", stepping)?;
        measure("xy_stage/lugre/dsdf".into(), stage, true);
    }

    let plan = Plan {
        velocity,
        reps,
        each,
        say: &say,
    };
    let dispatch_overhead = if wanted("dispatch") {
        dispatch(&single, plan)?
    } else {
        0.0
    };
    let parallel_speedup = if wanted("parallel") {
        let steps_per_s = cases
            .iter()
            .find(|c| c.name == "single_axis/coulomb/dsdf")
            .map_or(1e5, |c| c.servo_steps_per_s);
        parallel(&single, steps_per_s, plan)?
    } else {
        0.0
    };

    let report = Report {
        stepping: args.stepping,
        cases,
        dispatch_overhead,
        parallel_speedup,
    };
    if let Some(e) = failed.take() {
        return Err(e);
    }
    if args.json {
        super::common::print_json(&report)?;
    }
    Ok(())
}
