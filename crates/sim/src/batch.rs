//! Batches of independent experiments, run in parallel, and the monomorphized single-axis
//! runner that `resodrive bench` measures the stage-file path against.
//!
//! # Determinism
//!
//! Every member of a batch is a complete [`experiment::run`] with its own engine, seeded by
//! its own [`RunSpec::seed`]; members share nothing mutable. [`run_batch`] hands them to
//! rayon (`par_iter`) and collects the outcomes **in input order**, so the results are the
//! same bits whatever the number of threads or their scheduling (only
//! [`RunOutcome::wall_s`] differs). The `perf_batch` test runs one batch on a 1-thread and
//! a 2-thread pool and compares every series bit for bit.
//!
//! A parameter list (`--set` repeated per member) is a batch of `(stage, spec)` pairs:
//! [`run_members`].

use crate::encoder::Encoder;
use crate::engine::{AxisLoad, command, seed_for};
use crate::experiment::{self, RunOutcome, RunSpec};
use crate::stack::static_load;
use crate::stage::StageConfig;
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use resodrive_control::Controller;
use resodrive_core::{AxisState, Real, ServoClock, TraceSink};
use resodrive_drive::DriveScheme;
use resodrive_friction::FrictionLaw;
use resodrive_motor::{CycleOutput, MotorModel, ResonantPlate};
use serde::de::DeserializeOwned;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs every spec on `stage` in parallel on the current rayon pool (all cores by default;
/// `pool.install(|| run_batch(..))` for another), without a trace sink. The outcomes are in
/// the order of `specs` and do not depend on the thread count (module docs).
pub fn run_batch(stage: &StageConfig, specs: &[RunSpec]) -> Vec<RunOutcome> {
    let stop = AtomicBool::new(false);
    specs
        .par_iter()
        .map(|spec| experiment::run(stage, spec, &mut (), &mut |_, _| {}, &stop))
        .collect()
}

/// As [`run_batch`] for members that differ in their stage too (a parameter list: one
/// stage per set of `--set` overrides), in input order.
pub fn run_members(members: &[(StageConfig, RunSpec)]) -> Vec<RunOutcome> {
    let stop = AtomicBool::new(false);
    members
        .par_iter()
        .map(|(stage, spec)| experiment::run(stage, spec, &mut (), &mut |_, _| {}, &stop))
        .collect()
}

/// As [`run_members`], but each outcome goes to `done(index, result)` as soon as its run
/// ends (completion order, on the worker thread) instead of being collected, so a caller
/// can write every result while the others still run (`resodrive sweep` appends a row per
/// case). Member `i` records into `make_sink(i)`, handed back with its outcome. A run that
/// panics gives `Err(message)` and the others go on; once `stop` is set, runs in flight
/// stop at their next servo boundary (`interrupted`) and runs not yet started are skipped
/// (no `done` call). Each run's bits are those of [`experiment::run`] on its own: the thread
/// count changes only the order of the calls and [`RunOutcome::wall_s`].
pub fn run_members_each<S, M, D>(
    members: &[(StageConfig, RunSpec)],
    stop: &AtomicBool,
    make_sink: M,
    done: D,
) where
    S: TraceSink,
    M: Fn(usize) -> S + Sync,
    D: Fn(usize, Result<(RunOutcome, S), String>) + Sync,
{
    members
        .par_iter()
        .enumerate()
        .for_each(|(i, (stage, spec))| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut sink = make_sink(i);
                let outcome = experiment::run(stage, spec, &mut sink, &mut |_, _| {}, stop);
                (outcome, sink)
            }))
            .map_err(|panic| {
                panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "the run panicked".to_string())
            });
            done(i, result);
        });
}

/// Runs `f` on a fresh rayon pool of `threads` threads (0: one per core), so that the
/// batches inside it use that many (`with_threads(1, || run_batch(..))` is the one-core
/// reference of `resodrive bench`'s `parallel_speedup`).
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    Ok(pool.install(f))
}

/// A plugin value (a `Box<dyn FrictionLaw>` or `Box<dyn MotorModel>` from a stage file) as
/// the concrete type `T`, through its serialized form (the `type` tag removed): `None` if
/// it is another type. Parameters only; internal state is reset by the caller.
pub fn concrete<T: DeserializeOwned>(value: &impl serde::Serialize) -> Option<T> {
    let mut json = serde_json::to_value(value).ok()?;
    json.as_object_mut()?.remove("type")?;
    serde_json::from_value(json).ok()
}

/// Axis 0 of a stage run outside the [`Engine`](crate::engine::Engine), its motor a concrete
/// [`ResonantPlate`] and its two contacts of the type parameters: concrete laws give the
/// monomorphized substep loop, `dyn FrictionLaw` the one with a virtual call per contact and
/// substep. Controller and drive scheme stay trait objects (one call per servo cycle).
///
/// It repeats [`Engine::step`](crate::engine::Engine::step) for one axis without the rigid
/// stack ([`Engine::without_stack`](crate::engine::Engine::without_stack)): same seeds, same
/// order, so the same bits (`perf_dispatch` test). The reference of `resodrive bench`'s
/// `dispatch_overhead`.
#[derive(Debug)]
pub struct MonoAxis<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized> {
    clock: ServoClock,
    cycle: u64,
    motor: ResonantPlate,
    drive_law: Box<D>,
    guide_law: Box<G>,
    controller: Box<dyn Controller>,
    drive: Box<dyn DriveScheme>,
    encoder: Encoder,
    trajectory: Trajectory,
    load: AxisLoad,
    scale_m: Real,
    max_amplitude_n: Real,
    /// Slider position and velocity.
    pub state: AxisState,
    /// What the motor reported about the last cycle.
    pub output: CycleOutput,
}

impl<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized> MonoAxis<D, G> {
    /// Axis 0 of `stage` along `trajectory`, seeded as the engine seeds it, with the given
    /// contact laws (copies of the stage's, concrete or boxed as `dyn`). `None` if the
    /// axis' motor is not a `resonant_plate`.
    pub fn new(
        stage: &StageConfig,
        trajectory: Trajectory,
        seed: u64,
        mut drive_law: Box<D>,
        mut guide_law: Box<G>,
    ) -> Option<Self> {
        let config = stage.axes.first()?;
        let axis_seed = seed_for(seed, 0);
        let mut motor: ResonantPlate = concrete(&config.motor)?;
        motor.reset(axis_seed);
        drive_law.reset();
        guide_law.reset();
        let mut controller = config.controller.clone();
        controller.reset();
        let mut drive = config.drive.clone();
        drive.reset();
        let load = static_load(stage, 0);
        let scale_m = config.joint_scale_m();
        let start = trajectory.setpoint(0.0);
        Some(Self {
            clock: stage.clock(),
            cycle: 0,
            max_amplitude_n: motor.max_amplitude_n(),
            motor,
            drive_law,
            guide_law,
            controller,
            drive,
            // The engine's encoder stream tag (engine.rs).
            encoder: Encoder::new(&config.encoder, axis_seed ^ 0x5eed_e4c0_de00_0001),
            state: AxisState {
                position_m: (start.position_m * scale_m)
                    .clamp(load.travel.min_m, load.travel.max_m),
                velocity_m_s: 0.0,
            },
            trajectory,
            load,
            scale_m,
            output: CycleOutput::default(),
        })
    }

    /// Servo cycles done so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// One servo cycle: encoder, controller, drive scheme, motor (as [`Engine::step`]
    /// (crate::engine::Engine::step) steps 1–4 for this axis).
    #[inline]
    pub fn step(&mut self) {
        let k = self.cycle;
        let waveform = command(
            &mut self.encoder,
            self.trajectory.setpoint(self.clock.cycle_start_s(k)),
            Some(self.controller.as_mut()),
            self.drive.as_mut(),
            &self.clock,
            k,
            self.scale_m,
            self.max_amplitude_n,
            self.state.position_m,
        )
        .waveform;
        let input = self.load.cycle_input(self.clock, k);
        self.output = self.motor.integrate_cycle_with(
            &input,
            &waveform,
            &mut self.state,
            &mut *self.drive_law,
            &mut *self.guide_law,
            &mut (),
        );
        self.cycle += 1;
    }
}
