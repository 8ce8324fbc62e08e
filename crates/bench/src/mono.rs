//! The monomorphized single-axis runner that `resodrive bench` measures the stage-file path
//! against (`dispatch_overhead`).

use resodrive_core::ServoClock;
use resodrive_friction::FrictionLaw;
use resodrive_motor::{MotorModel, ResonantPlate};
use resodrive_sim::engine::Axis;
use resodrive_sim::stage::StageConfig;
use resodrive_sim::trajectory::Trajectory;
use serde::de::DeserializeOwned;

/// A plugin value (a `Box<dyn FrictionLaw>` or `Box<dyn MotorModel>` from a stage file) as
/// the concrete type `T`, through its serialized form (the `type` tag removed): `None` if
/// it is another type. Parameters only; internal state is reset by the caller.
pub fn concrete<T: DeserializeOwned>(value: &impl serde::Serialize) -> Option<T> {
    let mut json = serde_json::to_value(value).ok()?;
    json.as_object_mut()?.remove("type")?;
    serde_json::from_value(json).ok()
}

/// Axis 0 of a stage run outside the [`Engine`](resodrive_sim::engine::Engine), its motor a
/// concrete [`ResonantPlate`] and its two contacts of the type parameters: concrete laws give
/// the monomorphized substep loop, `dyn FrictionLaw` the one with a virtual call per contact
/// and substep. Controller and drive scheme stay trait objects (one call per servo cycle).
///
/// It is the engine's own [`Axis`] (built by [`Axis::new`], stepped by [`Axis::command`])
/// with the motor's cycle called directly instead of through `dyn MotorModel`, and no rigid
/// stack ([`Engine::without_stack`](resodrive_sim::engine::Engine::without_stack)): same
/// seeds, same order, so the same bits (`perf_dispatch` test). The reference of
/// `resodrive bench`'s `dispatch_overhead`.
#[derive(Debug)]
pub struct MonoAxis<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized> {
    clock: ServoClock,
    cycle: u64,
    axis: Axis,
    motor: ResonantPlate,
    drive_law: Box<D>,
    guide_law: Box<G>,
}

impl<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized> MonoAxis<D, G> {
    /// Axis 0 of `stage` along `trajectory`, seeded as the engine seeds it, with the given
    /// contact laws (copies of the stage's, concrete or boxed as `dyn`). `None` if the
    /// stage has no axis or the axis' motor is not a `resonant_plate`.
    pub fn new(
        stage: &StageConfig,
        trajectory: Trajectory,
        seed: u64,
        mut drive_law: Box<D>,
        mut guide_law: Box<G>,
    ) -> Option<Self> {
        let mut motor: ResonantPlate = concrete(&stage.axes.first()?.motor)?;
        let axis = Axis::new(stage, 0, trajectory, seed);
        motor.reset(axis.seed());
        drive_law.reset();
        guide_law.reset();
        Some(Self {
            clock: stage.clock(),
            cycle: 0,
            axis,
            motor,
            drive_law,
            guide_law,
        })
    }

    /// Servo cycles done so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// The axis: its slider state ([`Axis::state`]) and what the motor reported about the
    /// last cycle ([`Axis::output`]).
    pub fn axis(&self) -> &Axis {
        &self.axis
    }

    /// One servo cycle: encoder, controller, drive scheme, motor (as
    /// [`Engine::step`](resodrive_sim::engine::Engine::step) steps 1–4 for this axis).
    #[inline]
    pub fn step(&mut self) {
        let k = self.cycle;
        let waveform = self.axis.command(&self.clock, k).waveform;
        let input = self.axis.load.cycle_input(self.clock, k);
        self.axis.output = self.motor.integrate_cycle_with(
            &input,
            &waveform,
            &mut self.axis.state,
            &mut *self.drive_law,
            &mut *self.guide_law,
            &mut (),
        );
        self.cycle += 1;
    }
}
