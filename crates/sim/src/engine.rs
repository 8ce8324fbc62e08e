//! The servo loop: one call of [`Engine::step`] advances the whole stage by one servo period.
//!
//! The engine holds the plugins and the state; it does no physics of its own beyond the
//! order of the stages of a servo cycle. Each axis' mechanics over the cycle's N_sub
//! substeps belong to its motor model ([`MotorModel::integrate_cycle`]): one virtual call
//! per axis and servo cycle, the friction laws lent to it as trait objects. What the axes
//! impose on each other (carried mass, guide loads, gravity along inclined axes, coupling)
//! comes from the rigid stack ([`crate::stack`]), stepped once per servo cycle.
//!
//! Units: a linear axis works in metres throughout. A rotary axis' slider, encoder and
//! controller work at its friction ring (arc length s = rθ [m], so the gains of a linear
//! axis carry over); its trajectory and its [`AxisFrame`]s are in joint units (rad, rad/s),
//! which is what the records' revolute `/tf` joints and the summaries read (so a rotary
//! axis' `max_abs_error_nm` is in nrad).

use crate::encoder::Encoder;
use crate::stack::{JointMotion, Stack, static_load};
use crate::stage::StageConfig;
use crate::trajectory::Trajectory;
use resodrive_control::Controller;
use resodrive_core::{
    AxisFrame, AxisState, Real, ServoClock, Setpoint, Signals, SubstepFrame, TraceSink, Waveform,
};
use resodrive_drive::DriveScheme;
use resodrive_friction::FrictionLaw;
use resodrive_motor::{Contacts, CycleInput, CycleOutput, MotorModel, SubstepProbe, TravelLimits};

/// One axis in the running engine.
#[derive(Debug)]
pub struct Axis {
    /// The axis' name from the stage file.
    pub name: String,
    motor: Box<dyn MotorModel>,
    drive: Box<dyn DriveScheme>,
    friction: Box<dyn FrictionLaw>,
    guide: Box<dyn FrictionLaw>,
    controller: Box<dyn Controller>,
    encoder: Encoder,
    /// Slider position and velocity (owned by this axis' integrator).
    pub state: AxisState,
    /// What the axis is commanded to follow.
    pub trajectory: Trajectory,
    /// Load and limits held for the next cycle (mass, external force, guide load, stops).
    pub load: AxisLoad,
    /// What the motor reported about the last cycle (reaction on the parent, forces).
    pub output: CycleOutput,
    /// Metres at the slider per joint unit (1; a rotary axis: its ring radius [m/rad]).
    pub scale_m: Real,
    /// A setpoint from outside (joint units) that the controller follows instead of
    /// `trajectory` while it is `Some`: an online profile generator (`resodrive serve`)
    /// sets it before every [`Engine::step`]. `None` (default): the trajectory.
    pub setpoint: Option<Setpoint>,
    /// Servo on (default): the controller closes the loop. Off: the effort is 0 (the drive
    /// idles) and the controller is not called; see [`Axis::set_servo`].
    servo_on: bool,
    max_amplitude_n: Real,
    /// The motor's channel declaration ([`MotorModel::signals`]), read once: it is static
    /// for a motor, and every servo frame carries it.
    signals: &'static Signals,
    seed: u64,
}

/// What the rest of the stage imposes on an axis, refreshed once per servo cycle (at the
/// slider: a rotary axis' mass is I/r², its force a torque over r).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisLoad {
    /// Moving mass [kg].
    pub moving_mass_kg: Real,
    /// External force along the axis [N] (gravity along it, coupling from the stack).
    pub external_force_n: Real,
    /// Guide normal load [N] (what the guide bears across its travel, plus preload).
    pub guide_normal_load_n: Real,
    /// Hard stops.
    pub travel: TravelLimits,
}

impl AxisLoad {
    /// The motor's input for servo cycle `cycle` under this load.
    #[inline]
    pub fn cycle_input(&self, clock: ServoClock, cycle: u64) -> CycleInput {
        CycleInput {
            clock,
            cycle,
            moving_mass_kg: self.moving_mass_kg,
            external_force_n: self.external_force_n,
            guide_normal_load_n: self.guide_normal_load_n,
            travel: self.travel,
        }
    }
}

/// What [`Axis::command`] decided for one axis and cycle.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// The trajectory's setpoint [joint units].
    pub setpoint: Setpoint,
    /// The setpoint at the slider [m].
    pub at_slider: Setpoint,
    /// The encoder's reading [m at the slider].
    pub encoder_m: Real,
    /// The controller's effort, clamped to [−1, 1].
    pub effort: Real,
    /// The drive scheme's waveform for the cycle.
    pub waveform: Waveform,
}

impl Axis {
    /// Axis `i` of `stage` along `trajectory`: its plugins copied from the stage and reset,
    /// its motor and encoder seeded from the run's `seed` (the one place a run's seed is
    /// split per axis, [`Axis::seed`]), at rest where the trajectory starts (clamped to the
    /// stops), under the [`static_load`] until a stack refreshes it. Servo on, no external
    /// setpoint.
    pub fn new(stage: &StageConfig, i: usize, trajectory: Trajectory, seed: u64) -> Self {
        let config = &stage.axes[i];
        let axis_seed = seed_for(seed, i as u64);
        let load = static_load(stage, i);
        let scale_m = config.joint_scale_m();
        let start = trajectory.setpoint(0.0);
        let mut axis = Axis {
            name: config.name.clone(),
            motor: config.motor.clone(),
            drive: config.drive.clone(),
            friction: config.friction.clone(),
            guide: config.guide_friction.clone(),
            controller: config.controller.clone(),
            // The encoder's noise stream: the axis seed with a tag of its own, so it does
            // not repeat the motor's scatter.
            encoder: Encoder::new(&config.encoder, axis_seed ^ 0x5eed_e4c0_de00_0001),
            seed: axis_seed,
            state: AxisState {
                position_m: clamp_to(start.position_m * scale_m, &load.travel),
                velocity_m_s: 0.0,
            },
            trajectory,
            load,
            output: CycleOutput::default(),
            scale_m,
            setpoint: None,
            servo_on: true,
            max_amplitude_n: 0.0,
            signals: &Signals::NONE,
        };
        // Every plugin starts from its reset state, the motor's seeded.
        axis.motor.reset(axis_seed);
        axis.friction.reset();
        axis.guide.reset();
        axis.controller.reset();
        axis.drive.reset();
        axis.max_amplitude_n = axis.motor.max_amplitude_n();
        axis.signals = axis.motor.signals();
        axis
    }

    /// The seed this axis' motor was reset with ([`seed_for`] of the run's seed and the
    /// axis' index): a copy of the motor reset with it draws the same scatter.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps 1–3 of the servo step at cycle `k` (shared by [`Engine::step`] and the
    /// monomorphized single-axis runner of `resodrive bench`): the encoder reads the
    /// slider, the controller follows the setpoint (the external one if set, else the
    /// trajectory's at t_k; joint units, × `scale_m` at the slider, exact for 1), its effort
    /// is clamped to [−1, 1] (0 if not finite; 0 with the servo off), and the drive scheme
    /// turns it into the cycle's waveform.
    #[inline]
    pub fn command(&mut self, clock: &ServoClock, k: u64) -> Command {
        let setpoint = self
            .setpoint
            .unwrap_or_else(|| self.trajectory.setpoint(clock.cycle_start_s(k)));
        let scale_m = self.scale_m;
        let encoder_m = self.encoder.sample(self.state.position_m);
        let at_slider = Setpoint {
            position_m: setpoint.position_m * scale_m,
            velocity_m_s: setpoint.velocity_m_s * scale_m,
            acceleration_m_s2: setpoint.acceleration_m_s2 * scale_m,
        };
        let effort = if self.servo_on {
            self.controller
                .effort(&at_slider, encoder_m, clock.servo_period_s())
                .clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let effort = if effort.is_finite() { effort } else { 0.0 };
        Command {
            setpoint,
            at_slider,
            encoder_m,
            effort,
            waveform: self.drive.waveform(effort, k, clock, self.max_amplitude_n),
        }
    }

    /// The drive scheme's registered name (`"dsdf"`).
    pub fn drive_name(&self) -> &'static str {
        self.drive.typetag_name()
    }

    /// Replaces the drive scheme from the next servo cycle on (reset first), e.g. to switch
    /// an axis between single-source and DSDF while the stage runs.
    pub fn set_drive(&mut self, mut drive: Box<dyn DriveScheme>) {
        drive.reset();
        self.drive = drive;
    }

    /// Switches the servo loop on or off from the next cycle on. Off: effort 0. Switching
    /// it on resets the controller (integrator and derivative memory), as a controller
    /// does when its loop closes afresh.
    pub fn set_servo(&mut self, on: bool) {
        if on && !self.servo_on {
            self.controller.reset();
        }
        self.servo_on = on;
    }

    /// Whether the servo loop is on ([`Axis::set_servo`]).
    pub fn servo_on(&self) -> bool {
        self.servo_on
    }
}

/// The running simulation of a stage.
#[derive(Debug)]
pub struct Engine {
    clock: ServoClock,
    axes: Vec<Axis>,
    frames: Vec<AxisFrame>,
    joints: Vec<JointMotion>,
    stack: Option<Stack>,
    cycle: u64,
}

impl Engine {
    /// Builds an engine from a validated stage, one trajectory per axis (in stage order),
    /// and a seed for every seeded quantity (friction scatter, encoder noise). Each axis
    /// starts at rest where its trajectory starts. The rigid stack ([`Stack`]) refreshes
    /// every axis' load once per servo cycle.
    pub fn new(stage: &StageConfig, trajectories: Vec<Trajectory>, seed: u64) -> Self {
        let mut engine = Self::without_stack(stage, trajectories, seed);
        let stack = Stack::new(stage, &engine.joints);
        for (axis, load) in engine.axes.iter_mut().zip(stack.loads()) {
            axis.load = *load;
        }
        engine.stack = Some(stack);
        engine
    }

    /// The same engine without the rigid stack: every axis keeps the load of
    /// [`static_load`] (its carried mass, the weight along and across its direction, the
    /// preload) for the whole run, and nothing couples the axes. A lone horizontal axis
    /// runs the same numbers either way (`stack_single_axis` test).
    pub fn without_stack(stage: &StageConfig, trajectories: Vec<Trajectory>, seed: u64) -> Self {
        assert_eq!(
            trajectories.len(),
            stage.axes.len(),
            "one trajectory per axis"
        );
        let clock = stage.clock();
        let axes = trajectories
            .into_iter()
            .enumerate()
            .map(|(i, trajectory)| Axis::new(stage, i, trajectory, seed))
            .collect::<Vec<_>>();
        let frames = vec![AxisFrame::default(); axes.len()];
        let joints = axes
            .iter()
            .map(|a| JointMotion {
                position: a.state.position_m / a.scale_m,
                velocity: 0.0,
                acceleration: 0.0,
            })
            .collect();
        Self {
            clock,
            axes,
            frames,
            joints,
            stack: None,
            cycle: 0,
        }
    }

    /// The rigid stack, if the engine has one ([`Engine::new`]).
    pub fn stack(&self) -> Option<&Stack> {
        self.stack.as_ref()
    }

    /// The servo clock.
    pub fn clock(&self) -> &ServoClock {
        &self.clock
    }

    /// Servo cycles done so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Simulated time [s].
    pub fn time_s(&self) -> Real {
        self.clock.cycle_start_s(self.cycle)
    }

    /// The axes, in stage order.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Mutable axes (to change a trajectory or a load between cycles).
    pub fn axes_mut(&mut self) -> &mut [Axis] {
        &mut self.axes
    }

    /// The frames of the last servo cycle, one per axis.
    pub fn frames(&self) -> &[AxisFrame] {
        &self.frames
    }

    /// Advances the stage by one servo period T_servo. For every axis, in stage order:
    ///
    /// 1. sample the encoder at t_k = k·T_servo;
    /// 2. the controller turns setpoint(t_k) and the reading into an effort u ∈ [−1, 1];
    /// 3. the drive scheme turns u into the waveform held for the whole cycle (ZOH);
    /// 4. the motor model integrates N_sub substeps of motor force, contact and guide
    ///    friction, slider and vibrator, under the load the stack gave for this cycle;
    ///
    /// then 5. the rigid stack takes every joint's motion over the cycle and answers each
    /// axis' load for the next cycle ([`Stack::step`]; rapier itself steps only when a pose
    /// is read); 6. hands the cycle's frames to `sink`. Allocates nothing itself; rapier's
    /// step makes a few small allocations when it runs (see [`crate::stack`]).
    pub fn step<S: TraceSink + ?Sized>(&mut self, sink: &mut S) {
        let k = self.cycle;
        let period = self.clock.servo_period_s();
        let wants_substeps = sink.wants_substeps();
        for (i, axis) in self.axes.iter_mut().enumerate() {
            let s = axis.scale_m;
            // 1.–3. Encoder, controller, drive scheme.
            let Command {
                setpoint,
                at_slider,
                encoder_m,
                effort,
                waveform,
            } = axis.command(&self.clock, k);
            // 4. Motor, contacts, slider, vibrator over N_sub substeps.
            let input = axis.load.cycle_input(self.clock, k);
            let contacts = Contacts {
                drive: axis.friction.as_mut(),
                guide: axis.guide.as_mut(),
            };
            let velocity_start = axis.state.velocity_m_s;
            let out = if wants_substeps {
                let mut probe = Probe {
                    sink: &mut *sink,
                    axis: i,
                };
                axis.motor
                    .integrate_cycle(&input, &waveform, &mut axis.state, contacts, &mut probe)
            } else {
                axis.motor
                    .integrate_cycle(&input, &waveform, &mut axis.state, contacts, &mut ())
            };
            axis.output = out;
            self.joints[i] = JointMotion {
                position: axis.state.position_m / s,
                velocity: axis.state.velocity_m_s / s,
                acceleration: (axis.state.velocity_m_s - velocity_start) / period / s,
            };
            self.frames[i] = AxisFrame {
                command_m: setpoint.position_m,
                command_velocity_m_s: setpoint.velocity_m_s,
                position_m: axis.state.position_m / s,
                encoder_m: encoder_m / s,
                error_m: (at_slider.position_m - encoder_m) / s,
                velocity_m_s: axis.state.velocity_m_s / s,
                effort,
                waveform,
                normal_load_n: out.normal_load_n,
                friction_n: out.friction_n,
                guide_friction_n: out.guide_friction_n,
                signals: axis.signals,
                channels: out.channels,
            };
        }
        self.cycle += 1;
        // 5. The rigid stack: loads for the next cycle.
        if let Some(stack) = &mut self.stack {
            let t_next_mid = self.clock.cycle_start_s(self.cycle) + 0.5 * period;
            stack.step(t_next_mid, &self.joints);
            for (axis, load) in self.axes.iter_mut().zip(stack.loads()) {
                axis.load = *load;
            }
        }
        // 6. Trace.
        sink.servo(k, self.clock.cycle_start_s(self.cycle), &self.frames);
    }
}

fn clamp_to(position_m: Real, travel: &TravelLimits) -> Real {
    position_m.clamp(travel.min_m, travel.max_m)
}

/// Adapts a [`TraceSink`] to the motor's [`SubstepProbe`] for one axis.
struct Probe<'a, S: TraceSink + ?Sized> {
    sink: &'a mut S,
    axis: usize,
}

impl<S: TraceSink + ?Sized> SubstepProbe for Probe<'_, S> {
    fn wants_substeps(&self) -> bool {
        true
    }
    fn substep(&mut self, frame: &SubstepFrame) {
        self.sink.substep(self.axis, frame);
    }
}

/// A per-axis seed derived from the run's seed (SplitMix64 of seed and index).
pub fn seed_for(seed: u64, index: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(index + 1));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
