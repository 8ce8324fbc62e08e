//! The virtual C-867: a simulated stage behind the controller a GCS client talks to.
//!
//! [`Device`] owns the [`Engine`] and, per axis, what a C-867 keeps: servo state,
//! reference state and mode, the motion profile ([`crate::profile`]) with its velocity
//! and acceleration limits, the on-target settle window, the parameters `SPA` reaches,
//! and the data recorder ([`crate::recorder`]). [`Device::execute`] runs one command
//! between servo cycles; [`Device::step`] advances the stage by one servo cycle.
//!
//! # Axes, units and coordinates
//!
//! Axes are named `1`, `2`, … in stage order (`CST?` gives the stage's names). Values are
//! in PI units: mm and mm/s for linear axes, degrees for rotary ones (the simulator's
//! joint units are m and rad). At power-on the servo is off, the axes are unreferenced and
//! each carriage stands [`POWER_ON_OFFSET_M`] from its reference mark at the centre of
//! travel; positions count from where the carriage powered on until `FRF` has run, and
//! from the reference mark (travel centre = 0) after. Moves need the servo on and the
//! axis referenced (or `RON a 0`); a target outside the travel is refused with error 7 and
//! nothing moves.

use crate::gcs::{self, CommandLine, GcsError};
use crate::profile::{Limits, Profile};
use crate::recorder::{AxisSample, Recorder, TABLES};
use resodrive_core::{Real, TraceSink};
use resodrive_drive::DriveScheme;
use resodrive_sim::engine::Engine;
use resodrive_sim::stack::travel_limits;
use resodrive_sim::stage::{AxisKind, StageConfig};
use resodrive_sim::trajectory::Trajectory;

/// Where each carriage stands at power-on, from its reference mark at the centre of
/// travel, at the slider [m] (−0.1 mm: `FRF` has a short way to go).
pub const POWER_ON_OFFSET_M: Real = -1e-4;
/// Default cruise velocity `VEL` at the slider [m/s] (1 mm/s).
pub const DEFAULT_VELOCITY_M_S: Real = 1e-3;
/// Largest `VEL` at the slider [m/s] (100 mm/s; parameter 0xA).
pub const MAX_VELOCITY_M_S: Real = 0.1;
/// Acceleration and deceleration of the profile at the slider [m/s²]: 100 mm/s², the
/// default acceleration of `resodrive run`'s ramps, so a `MOV` at a given `VEL` starts as
/// a `run` at that velocity does (parameters 0xB, 0xC). Stage files carry no limit of
/// their own.
pub const DEFAULT_ACCELERATION_M_S2: Real = 0.1;
/// Velocity of the referencing move at the slider [m/s] (0.5 mm/s; parameter 0x50).
pub const REFERENCE_VELOCITY_M_S: Real = 5e-4;
/// Settle window of `ONT?` at the slider [m] (100 nm; parameter 0x36).
pub const SETTLE_WINDOW_M: Real = 1e-7;
/// Settle time of `ONT?` [s] (5 ms; parameter 0x3F).
pub const SETTLE_TIME_S: Real = 5e-3;
/// Travel limit reported for an axis without hard stops [PI units].
pub const ENDLESS_LIMIT: Real = 1e9;

/// The drive-scheme parameter of `SPA`/`SPA?` (resodrive's own id): the scheme's
/// registered name (`dsdf`, `single_source`) or its index in `HPA?`'s list.
pub const DRIVE_PARAM: u32 = 0x7000_0001;
/// The servo update time parameter (read-only) [s].
pub const SERVO_TIME_PARAM: u32 = 0x0E00_0200;

/// The `*IDN?` answer's model: PIPython picks its C-867.2U2 presets from it.
pub const MODEL: &str = "C-867.2U2";

/// The drive schemes an axis can switch between, by registered name.
pub type DriveChoices = Vec<(String, Box<dyn DriveScheme>)>;

/// What a [`Device`] is built from.
#[derive(Debug)]
pub struct DeviceSetup {
    /// The validated stage.
    pub stage: StageConfig,
    /// Per axis (stage order), the drive schemes `SPA` can select.
    pub drives: Vec<DriveChoices>,
    /// Seed of the simulation.
    pub seed: u64,
}

/// The outcome of one command.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Response {
    /// The bytes to send back (queries; `None` for set commands).
    pub reply: Option<Vec<u8>>,
    /// The error the command set, if any (`ERR?` returns it).
    pub error: Option<GcsError>,
}

impl Response {
    fn reply(bytes: Vec<u8>) -> Self {
        Self {
            reply: Some(bytes),
            error: None,
        }
    }
    fn ok() -> Self {
        Self::default()
    }
    fn fail(query: bool, error: GcsError) -> Self {
        Self {
            reply: query.then(gcs::empty),
            error: Some(error),
        }
    }
}

/// One input from a client: a command line or one of the single-byte commands.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A line without its `\n`.
    Line(String),
    /// 0x05 (motion mask), 0x07 (ready), 0x08 (macro running), 0x18 (stop all).
    Byte(u8),
}

/// The single bytes that are commands when they start a line.
pub const COMMAND_BYTES: [u8; 4] = [0x05, 0x07, 0x08, 0x18];

#[derive(Debug)]
struct AxisState {
    id: String,
    stage_name: String,
    /// PI units per joint unit (1e3 mm/m; 180/π °/rad).
    unit: Real,
    profile: Profile,
    limits: Limits,
    max_velocity: Real,
    reference_velocity: Real,
    settle_window: Real,
    settle_time_s: Real,
    travel: (Real, Real),
    ron: bool,
    referenced: bool,
    referencing: bool,
    /// Joint position that reads 0 (the power-on position until referenced, then 0).
    origin: Real,
    encoder: Real,
    settled_cycles: u64,
    drive: usize,
}

impl AxisState {
    fn to_pi(&self, joint: Real) -> Real {
        (joint - self.origin) * self.unit
    }
    fn from_pi(&self, pi: Real) -> Real {
        pi / self.unit + self.origin
    }
}

/// The virtual controller in front of a running stage.
pub struct Device {
    engine: Engine,
    axes: Vec<AxisState>,
    drives: Vec<DriveChoices>,
    recorder: Recorder,
    samples: Vec<AxisSample>,
    dt: Real,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device")
            .field("axes", &self.axes)
            .field("time_s", &self.engine.time_s())
            .finish_non_exhaustive()
    }
}

/// Every command the device answers, with the description `HLP?` gives.
pub const COMMANDS: &[(&str, &str)] = &[
    ("#5", "Request Motion Status"),
    ("#7", "Request Controller Ready Status"),
    ("#8", "Query If Macro Is Running"),
    ("#24", "Stop All Axes"),
    ("*IDN?", "Get Device Identification"),
    ("CST?", "Get Assignment Of Stages To Axes"),
    ("CSV?", "Get Current Syntax Version"),
    ("DRC", "Set Data Recorder Configuration"),
    ("DRC?", "Get Data Recorder Configuration"),
    ("DRL?", "Get Number Of Recorded Points"),
    ("DRR?", "Get Recorded Data Values"),
    ("DRT", "Set Data Recorder Trigger Source"),
    ("DRT?", "Get Data Recorder Trigger Source"),
    ("ERR?", "Get Error Number"),
    ("FRF", "Fast Reference Move To Reference Switch"),
    ("FRF?", "Get Referencing Result"),
    ("HDR?", "Get All Data Recorder Options"),
    ("HLP?", "Get List Of Available Commands"),
    ("HLT", "Halt Motion Smoothly"),
    ("HPA?", "Get List Of Available Parameters"),
    ("MOV", "Set Target Position"),
    ("MOV?", "Get Target Position"),
    ("MVR", "Set Target Relative To Current Target"),
    ("ONT?", "Get On Target State"),
    ("POS?", "Get Real Position"),
    ("RON", "Set Reference Mode"),
    ("RON?", "Get Reference Mode"),
    ("RTR", "Set Record Table Rate"),
    ("RTR?", "Get Record Table Rate"),
    ("SAI?", "Get List Of Current Axis Identifiers"),
    ("SPA", "Set Volatile Memory Parameters"),
    ("SPA?", "Get Volatile Memory Parameters"),
    ("STP", "Stop All Axes"),
    ("SVO", "Set Servo Mode"),
    ("SVO?", "Get Servo Mode"),
    ("TMN?", "Get Minimum Commandable Position"),
    ("TMX?", "Get Maximum Commandable Position"),
    ("TNR?", "Get Number Of Record Tables"),
    ("VEL", "Set Closed-Loop Velocity"),
    ("VEL?", "Get Closed-Loop Velocity"),
    ("VER?", "Get Versions Of Firmware And Drivers"),
];

/// A parameter `SPA?`/`HPA?` know.
struct Param {
    id: u32,
    kind: &'static str,
    writable: bool,
    group: &'static str,
    doc: &'static str,
}

const PARAMS: &[Param] = &[
    Param {
        id: 0x0A,
        kind: "FLOAT",
        writable: true,
        group: "Motion",
        doc: "Maximum closed-loop velocity (phys. unit/s)",
    },
    Param {
        id: 0x0B,
        kind: "FLOAT",
        writable: true,
        group: "Motion",
        doc: "Closed-loop acceleration (phys. unit/s2)",
    },
    Param {
        id: 0x0C,
        kind: "FLOAT",
        writable: true,
        group: "Motion",
        doc: "Closed-loop deceleration (phys. unit/s2)",
    },
    Param {
        id: 0x15,
        kind: "FLOAT",
        writable: false,
        group: "Travel",
        doc: "Maximum travel in positive direction (phys. unit)",
    },
    Param {
        id: 0x16,
        kind: "FLOAT",
        writable: false,
        group: "Travel",
        doc: "Value at reference position (phys. unit)",
    },
    Param {
        id: 0x30,
        kind: "FLOAT",
        writable: false,
        group: "Travel",
        doc: "Maximum travel in negative direction (phys. unit)",
    },
    Param {
        id: 0x36,
        kind: "FLOAT",
        writable: true,
        group: "Servo",
        doc: "Settling window (phys. unit)",
    },
    Param {
        id: 0x3C,
        kind: "CHAR",
        writable: false,
        group: "Stage",
        doc: "Stage name",
    },
    Param {
        id: 0x3F,
        kind: "FLOAT",
        writable: true,
        group: "Servo",
        doc: "Settling time (s)",
    },
    Param {
        id: 0x49,
        kind: "FLOAT",
        writable: true,
        group: "Motion",
        doc: "Closed-loop velocity (phys. unit/s)",
    },
    Param {
        id: 0x50,
        kind: "FLOAT",
        writable: true,
        group: "Motion",
        doc: "Velocity for reference moves (phys. unit/s)",
    },
    Param {
        id: SERVO_TIME_PARAM,
        kind: "FLOAT",
        writable: false,
        group: "Servo",
        doc: "Servo update time (s)",
    },
    Param {
        id: DRIVE_PARAM,
        kind: "CHAR",
        writable: true,
        group: "resodrive",
        doc: "Drive scheme (registered name or index)",
    },
];

enum ParamValue {
    Number(Real),
    Text(String),
}

impl Device {
    /// Builds the device: the engine with every axis holding its power-on position, servo
    /// off, unreferenced.
    pub fn new(setup: DeviceSetup) -> Self {
        let stage = &setup.stage;
        let mut axes = Vec::with_capacity(stage.axes.len());
        let mut trajectories = Vec::with_capacity(stage.axes.len());
        for (i, config) in stage.axes.iter().enumerate() {
            let scale = config.joint_scale_m();
            let travel = travel_limits(stage, i);
            let travel = (travel.min_m / scale, travel.max_m / scale);
            let power_on = (POWER_ON_OFFSET_M / scale).clamp(travel.0, travel.1);
            trajectories.push(Trajectory::Hold {
                position_m: power_on,
            });
            let unit = match config.kind {
                AxisKind::Linear => 1e3,
                AxisKind::Rotary => 180.0 / std::f64::consts::PI,
            };
            let drive = setup.drives[i]
                .iter()
                .position(|(name, _)| name == config.drive.typetag_name())
                .unwrap_or(0);
            axes.push(AxisState {
                id: (i + 1).to_string(),
                stage_name: config.name.clone(),
                unit,
                profile: Profile::at_rest(power_on),
                limits: Limits {
                    velocity: DEFAULT_VELOCITY_M_S / scale,
                    acceleration: DEFAULT_ACCELERATION_M_S2 / scale,
                    deceleration: DEFAULT_ACCELERATION_M_S2 / scale,
                },
                max_velocity: MAX_VELOCITY_M_S / scale,
                reference_velocity: REFERENCE_VELOCITY_M_S / scale,
                settle_window: SETTLE_WINDOW_M / scale,
                settle_time_s: SETTLE_TIME_S,
                travel,
                ron: true,
                referenced: false,
                referencing: false,
                origin: power_on,
                encoder: power_on,
                settled_cycles: 0,
                drive,
            });
        }
        let mut engine = Engine::new(stage, trajectories, setup.seed);
        for (axis, state) in engine.axes_mut().iter_mut().zip(&axes) {
            axis.set_servo(false);
            axis.setpoint = Some(state.profile.setpoint());
        }
        let dt = engine.clock().servo_period_s();
        let samples = vec![AxisSample::default(); axes.len()];
        Self {
            engine,
            axes,
            drives: setup.drives,
            recorder: Recorder::new(),
            samples,
            dt,
        }
    }

    /// The engine (time, frames, axes).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Servo period [s].
    pub fn servo_period_s(&self) -> Real {
        self.dt
    }

    /// Advances the stage by one servo cycle: each profile steps, the engine follows it,
    /// then the on-target counters, the referencing state and the data recorder update.
    pub fn step<S: TraceSink + ?Sized>(&mut self, sink: &mut S) {
        let dt = self.dt;
        for (state, axis) in self.axes.iter_mut().zip(self.engine.axes_mut()) {
            if axis.servo_on() {
                let limits = if state.referencing {
                    Limits {
                        velocity: state.reference_velocity,
                        ..state.limits
                    }
                } else {
                    state.limits
                };
                state.profile.step(dt, &limits);
            }
            axis.setpoint = Some(state.profile.setpoint());
        }
        self.engine.step(sink);
        let frames = self.engine.frames();
        let servo = self.engine.axes().iter().map(|a| a.servo_on());
        for ((state, frame), servo_on) in self.axes.iter_mut().zip(frames).zip(servo) {
            state.encoder = frame.encoder_m;
            let inside = (state.profile.target() - frame.encoder_m).abs() <= state.settle_window;
            if servo_on && !state.profile.is_active() && inside {
                state.settled_cycles += 1;
            } else {
                state.settled_cycles = 0;
            }
            if state.referencing && on_target(state, dt) {
                state.referencing = false;
                state.referenced = true;
                state.origin = 0.0;
            }
        }
        for ((sample, state), frame) in self.samples.iter_mut().zip(&self.axes).zip(frames) {
            let u = state.unit;
            *sample = AxisSample {
                commanded: state.to_pi(frame.command_m),
                actual: state.to_pi(frame.encoder_m),
                commanded_velocity: frame.command_velocity_m_s * u,
                actual_velocity: frame.velocity_m_s * u,
                effort: frame.effort,
                normal_load_n: frame.normal_load_n,
            };
        }
        self.recorder.sample(&self.samples);
    }

    /// Whether any axis' profile or referencing move is under way.
    pub fn is_moving(&self) -> bool {
        self.axes
            .iter()
            .any(|a| a.profile.is_active() || a.referencing)
    }

    /// Runs one command at the current servo boundary.
    pub fn execute(&mut self, input: &Input) -> Response {
        match input {
            Input::Byte(b) => self.byte(*b),
            Input::Line(line) => match CommandLine::parse(line) {
                None => Response::ok(),
                Some(cmd) => {
                    let moves = matches!(cmd.name.as_str(), "MOV" | "MVR" | "FRF");
                    self.recorder.command(moves);
                    let query = cmd.is_query();
                    match self.command(&cmd) {
                        Ok(r) => r,
                        Err(e) => Response::fail(query, e),
                    }
                }
            },
        }
    }

    fn byte(&mut self, b: u8) -> Response {
        self.recorder.command(false);
        match b {
            0x05 => {
                let mask = self
                    .axes
                    .iter()
                    .enumerate()
                    .filter(|(_, a)| a.profile.is_active() || a.referencing)
                    .fold(0u64, |m, (i, _)| m | (1 << i.min(63)));
                Response::reply(format!("{mask:X}\n").into_bytes())
            }
            0x07 => {
                let ready = !self.axes.iter().any(|a| a.referencing);
                Response::reply(vec![if ready { 0xB1 } else { 0xB0 }, b'\n'])
            }
            0x08 => Response::reply(b"0\n".to_vec()),
            0x18 => {
                self.stop_all();
                Response {
                    reply: None,
                    error: Some(GcsError::Stopped),
                }
            }
            _ => Response::fail(false, GcsError::UnknownCommand),
        }
    }

    fn stop_all(&mut self) {
        for a in &mut self.axes {
            a.profile.stop_abruptly();
            a.referencing = false;
        }
    }

    fn axis(&self, id: &str) -> Result<usize, GcsError> {
        self.axes
            .iter()
            .position(|a| a.id == id)
            .ok_or(GcsError::InvalidAxis)
    }

    /// The axes a query names (all of them if none).
    fn axes_of(&self, args: &[String]) -> Result<Vec<usize>, GcsError> {
        if args.is_empty() || (args.len() == 1 && args[0].eq_ignore_ascii_case("ALL")) {
            return Ok((0..self.axes.len()).collect());
        }
        args.iter().map(|a| self.axis(a)).collect()
    }

    /// `axis value` pairs of a set command.
    fn pairs(&self, args: &[String]) -> Result<Vec<(usize, Real)>, GcsError> {
        if args.is_empty() || args.len() % 2 != 0 {
            return Err(GcsError::ParamSyntax);
        }
        args.chunks(2)
            .map(|p| {
                let v = gcs::parse_number(&p[1]).ok_or(GcsError::ParamSyntax)?;
                Ok((self.axis(&p[0])?, v))
            })
            .collect()
    }

    fn bools(&self, args: &[String]) -> Result<Vec<(usize, bool)>, GcsError> {
        self.pairs(args)?
            .into_iter()
            .map(|(i, v)| match v {
                0.0 => Ok((i, false)),
                1.0 => Ok((i, true)),
                _ => Err(GcsError::OutOfRange),
            })
            .collect()
    }

    fn per_axis(
        &self,
        args: &[String],
        value: impl Fn(&AxisState) -> String,
    ) -> Result<Response, GcsError> {
        let axes = self.axes_of(args)?;
        let lines = gcs::axis_lines(
            axes.iter()
                .map(|&i| (self.axes[i].id.as_str(), value(&self.axes[i]))),
        );
        Ok(Response::reply(gcs::lines(&lines)))
    }

    fn ont(&self, i: usize) -> bool {
        self.engine.axes()[i].servo_on() && on_target(&self.axes[i], self.dt)
    }

    fn command(&mut self, cmd: &CommandLine) -> Result<Response, GcsError> {
        let args = cmd.args.as_slice();
        let no_args = |r: Response| {
            if args.is_empty() {
                Ok(r)
            } else {
                Err(GcsError::ParamSyntax)
            }
        };
        let b = |v: bool| if v { "1" } else { "0" }.to_string();
        match cmd.name.as_str() {
            "*IDN?" => no_args(Response::reply(
                format!(
                    "(c)2026 resodrive (simulated PI controller), {MODEL}, 0000000000, resodrive-serve {}\n",
                    env!("CARGO_PKG_VERSION")
                )
                .into_bytes(),
            )),
            "CSV?" => no_args(Response::reply(b"2.0\n".to_vec())),
            "VER?" => no_args(Response::reply(gcs::lines(&[
                format!("FW_ARM: resodrive-serve {}", env!("CARGO_PKG_VERSION")),
                "simulated stage: resodrive".to_string(),
            ]))),
            "HLP?" => no_args(Response::reply(self.help())),
            "ERR?" => no_args(Response::reply(b"0\n".to_vec())),
            "SAI?" => {
                if args.len() > 1 || args.first().is_some_and(|a| !a.eq_ignore_ascii_case("ALL")) {
                    return Err(GcsError::ParamSyntax);
                }
                let ids: Vec<String> = self.axes.iter().map(|a| a.id.clone()).collect();
                Ok(Response::reply(gcs::lines(&ids)))
            }
            "CST?" => self.per_axis(args, |a| a.stage_name.clone()),
            "SVO?" => {
                let axes = self.axes_of(args)?;
                let lines = gcs::axis_lines(
                    axes.iter()
                        .map(|&i| (self.axes[i].id.as_str(), b(self.engine.axes()[i].servo_on()))),
                );
                Ok(Response::reply(gcs::lines(&lines)))
            }
            "SVO" => {
                for (i, on) in self.bools(args)? {
                    self.set_servo(i, on);
                }
                Ok(Response::ok())
            }
            "RON?" => self.per_axis(args, |a| b(a.ron)),
            "RON" => {
                for (i, on) in self.bools(args)? {
                    self.axes[i].ron = on;
                }
                Ok(Response::ok())
            }
            "FRF?" => self.per_axis(args, |a| b(a.referenced)),
            "FRF" => {
                let axes = self.axes_of(args)?;
                if axes.iter().any(|&i| !self.engine.axes()[i].servo_on()) {
                    return Err(GcsError::Unreferenced);
                }
                for i in axes {
                    let a = &mut self.axes[i];
                    a.referencing = true;
                    a.referenced = false;
                    a.settled_cycles = 0;
                    a.profile.move_to(0.0);
                }
                Ok(Response::ok())
            }
            "MOV?" => self.per_axis(args, |a| gcs::fmt_g(a.to_pi(a.profile.target()))),
            "MOV" | "MVR" => {
                let relative = cmd.name == "MVR";
                let pairs = self.pairs(args)?;
                let mut targets = Vec::with_capacity(pairs.len());
                for &(i, v) in &pairs {
                    let a = &self.axes[i];
                    if !self.engine.axes()[i].servo_on() || a.referencing || (a.ron && !a.referenced) {
                        return Err(GcsError::Unreferenced);
                    }
                    let target = if relative {
                        a.profile.target() + v / a.unit
                    } else {
                        a.from_pi(v)
                    };
                    if !(target >= a.travel.0 && target <= a.travel.1) {
                        return Err(GcsError::OutOfLimits);
                    }
                    targets.push((i, target));
                }
                for (i, target) in targets {
                    let a = &mut self.axes[i];
                    a.settled_cycles = 0;
                    a.profile.move_to(target);
                }
                Ok(Response::ok())
            }
            "VEL?" => self.per_axis(args, |a| gcs::fmt_g(a.limits.velocity * a.unit)),
            "VEL" => {
                let pairs = self.pairs(args)?;
                for &(i, v) in &pairs {
                    let a = &self.axes[i];
                    if !(v > 0.0 && v / a.unit <= a.max_velocity * (1.0 + 1e-12)) {
                        return Err(GcsError::OutOfRange);
                    }
                }
                for (i, v) in pairs {
                    let a = &mut self.axes[i];
                    a.limits.velocity = v / a.unit;
                }
                Ok(Response::ok())
            }
            "POS?" => self.per_axis(args, |a| gcs::fmt_g(a.to_pi(a.encoder))),
            "ONT?" => {
                let axes = self.axes_of(args)?;
                let lines = gcs::axis_lines(axes.iter().map(|&i| (self.axes[i].id.as_str(), b(self.ont(i)))));
                Ok(Response::reply(gcs::lines(&lines)))
            }
            "TMN?" => self.per_axis(args, |a| gcs::fmt_g(limit(a, a.travel.0))),
            "TMX?" => self.per_axis(args, |a| gcs::fmt_g(limit(a, a.travel.1))),
            "STP" => {
                if !args.is_empty() {
                    return Err(GcsError::ParamSyntax);
                }
                self.stop_all();
                Ok(Response {
                    reply: None,
                    error: Some(GcsError::Stopped),
                })
            }
            "HLT" => {
                let axes = self.axes_of(args)?;
                for i in axes {
                    let a = &mut self.axes[i];
                    a.referencing = false;
                    a.profile.halt(a.limits.deceleration);
                }
                Ok(Response {
                    reply: None,
                    error: Some(GcsError::Stopped),
                })
            }
            "SPA?" => self.spa_query(args),
            "SPA" => self.spa_set(args),
            "HPA?" => no_args(Response::reply(self.hpa())),
            "RTR?" => no_args(Response::reply(format!("{}\n", self.recorder.rate()).into_bytes())),
            "RTR" => {
                let [n] = args else { return Err(GcsError::ParamSyntax) };
                let n = gcs::parse_int(n).ok_or(GcsError::ParamSyntax)?;
                self.recorder.set_rate(n)?;
                Ok(Response::ok())
            }
            "TNR?" => no_args(Response::reply(format!("{TABLES}\n").into_bytes())),
            "DRC" => {
                if args.is_empty() || args.len() % 3 != 0 {
                    return Err(GcsError::ParamSyntax);
                }
                let mut parsed = Vec::new();
                for t in args.chunks(3) {
                    let table = gcs::parse_int(&t[0]).ok_or(GcsError::ParamSyntax)?;
                    let axis = self.axis(&t[1])?;
                    let option = gcs::parse_int(&t[2]).ok_or(GcsError::ParamSyntax)?;
                    parsed.push((table, axis, option));
                }
                for (table, axis, option) in parsed {
                    self.recorder.configure(table, axis, option)?;
                }
                Ok(Response::ok())
            }
            "DRC?" => {
                let tables = self.tables_of(args)?;
                let mut lines = Vec::new();
                for t in tables {
                    let (axis, option) = self.recorder.configuration(t)?;
                    lines.push(format!("{t}={} {option}", self.axes[axis].id));
                }
                Ok(Response::reply(gcs::lines(&lines)))
            }
            "DRT" => {
                // `DRT table source value` (PIPython sends the value, 0); `DRT table
                // source` is taken too.
                let width = match args.len() {
                    n if n > 0 && n % 3 == 0 => 3,
                    n if n > 0 && n % 2 == 0 => 2,
                    _ => return Err(GcsError::ParamSyntax),
                };
                for p in args.chunks(width) {
                    let table = gcs::parse_int(&p[0]).ok_or(GcsError::ParamSyntax)?;
                    let source = gcs::parse_int(&p[1]).ok_or(GcsError::ParamSyntax)?;
                    self.recorder.set_trigger(table, source)?;
                }
                Ok(Response::ok())
            }
            "DRT?" => {
                let tables = self.tables_of(args)?;
                let code = self.recorder.trigger_code();
                let lines: Vec<String> = tables.iter().map(|t| format!("{t}={code} 0")).collect();
                Ok(Response::reply(gcs::lines(&lines)))
            }
            "DRL?" => {
                let tables = self.tables_of(args)?;
                let mut lines = Vec::new();
                for t in tables {
                    lines.push(format!("{t}={}", self.recorder.recorded(t)?));
                }
                Ok(Response::reply(gcs::lines(&lines)))
            }
            "DRR?" => {
                let ints = args
                    .iter()
                    .map(|a| gcs::parse_int(a).ok_or(GcsError::ParamSyntax))
                    .collect::<Result<Vec<_>, _>>()?;
                let (start, n, tables) = match ints.as_slice() {
                    [] => {
                        let n = self.recorder.recorded(1)? as u64;
                        (1, n, &[][..])
                    }
                    [start, n, tables @ ..] => (*start, *n, tables),
                    _ => return Err(GcsError::ParamSyntax),
                };
                let ids: Vec<String> = self.axes.iter().map(|a| a.id.clone()).collect();
                let name = move |i: usize| ids.get(i).cloned().unwrap_or_default();
                Ok(Response::reply(self.recorder.read(start, n, tables, &name, self.dt)?))
            }
            "HDR?" => no_args(Response::reply(self.recorder.help())),
            _ => Err(GcsError::UnknownCommand),
        }
    }

    fn tables_of(&self, args: &[String]) -> Result<Vec<u64>, GcsError> {
        if args.is_empty() {
            return Ok((1..=TABLES as u64).collect());
        }
        args.iter()
            .map(|a| gcs::parse_int(a).ok_or(GcsError::ParamSyntax))
            .collect()
    }

    fn set_servo(&mut self, i: usize, on: bool) {
        let state = &mut self.axes[i];
        let axis = &mut self.engine.axes_mut()[i];
        if on == axis.servo_on() {
            return;
        }
        // The loop closes (or opens) where the carriage is: no jump of the command.
        state.profile = Profile::at_rest(state.encoder);
        state.referencing = false;
        state.settled_cycles = 0;
        axis.setpoint = Some(state.profile.setpoint());
        axis.set_servo(on);
    }

    fn help(&self) -> Vec<u8> {
        let mut lines = vec!["The following commands are valid:".to_string()];
        for (name, doc) in COMMANDS {
            lines.push(format!("{name} - {doc}"));
        }
        lines.push("end of help".to_string());
        gcs::lines(&lines)
    }

    fn hpa(&self) -> Vec<u8> {
        let mut lines = vec!["The following parameters are valid:".to_string()];
        for p in PARAMS {
            lines.push(format!(
                "0x{:X}=\t0\t{}\t{}\t{}\t{}",
                p.id,
                self.axes.len(),
                p.kind,
                p.group,
                p.doc
            ));
        }
        for (k, (name, _)) in self.drives.first().into_iter().flatten().enumerate() {
            lines.push(format!("drive scheme {k}: {name}"));
        }
        lines.push("end of help".to_string());
        gcs::lines(&lines)
    }

    fn param(&self, i: usize, id: u32) -> Result<ParamValue, GcsError> {
        let a = &self.axes[i];
        let u = a.unit;
        Ok(match id {
            0x0A => ParamValue::Number(a.max_velocity * u),
            0x0B => ParamValue::Number(a.limits.acceleration * u),
            0x0C => ParamValue::Number(a.limits.deceleration * u),
            0x15 => ParamValue::Number(limit(a, a.travel.1)),
            0x16 => ParamValue::Number(0.0),
            0x30 => ParamValue::Number(limit(a, a.travel.0)),
            0x36 => ParamValue::Number(a.settle_window * u),
            0x3C => ParamValue::Text(a.stage_name.clone()),
            0x3F => ParamValue::Number(a.settle_time_s),
            0x49 => ParamValue::Number(a.limits.velocity * u),
            0x50 => ParamValue::Number(a.reference_velocity * u),
            SERVO_TIME_PARAM => ParamValue::Number(self.dt),
            DRIVE_PARAM => ParamValue::Text(self.drives[i][a.drive].0.clone()),
            _ => return Err(GcsError::UnknownParameter),
        })
    }

    fn spa_query(&self, args: &[String]) -> Result<Response, GcsError> {
        let mut items = Vec::new();
        if args.is_empty() {
            for i in 0..self.axes.len() {
                for p in PARAMS {
                    items.push((i, p.id));
                }
            }
        } else {
            if args.len() % 2 != 0 {
                return Err(GcsError::ParamSyntax);
            }
            for p in args.chunks(2) {
                let id = gcs::parse_int(&p[1]).ok_or(GcsError::ParamSyntax)?;
                let id = u32::try_from(id).map_err(|_| GcsError::UnknownParameter)?;
                items.push((self.axis(&p[0])?, id));
            }
        }
        let mut lines = Vec::with_capacity(items.len());
        for (i, id) in items {
            let value = match self.param(i, id)? {
                ParamValue::Number(v) => gcs::fmt_g(v),
                ParamValue::Text(s) => s,
            };
            lines.push(format!("{} 0x{id:X}={value}", self.axes[i].id));
        }
        Ok(Response::reply(gcs::lines(&lines)))
    }

    fn spa_set(&mut self, args: &[String]) -> Result<Response, GcsError> {
        if args.is_empty() || args.len() % 3 != 0 {
            return Err(GcsError::ParamSyntax);
        }
        let mut parsed = Vec::new();
        for t in args.chunks(3) {
            let i = self.axis(&t[0])?;
            let id = gcs::parse_int(&t[1]).ok_or(GcsError::ParamSyntax)?;
            let id = u32::try_from(id).map_err(|_| GcsError::UnknownParameter)?;
            let param = PARAMS
                .iter()
                .find(|p| p.id == id)
                .ok_or(GcsError::UnknownParameter)?;
            if !param.writable {
                return Err(GcsError::OutOfRange);
            }
            parsed.push((i, id, t[2].as_str()));
        }
        // Check every value before applying any.
        let mut changes = Vec::new();
        for (i, id, text) in parsed {
            if id == DRIVE_PARAM {
                let choices = &self.drives[i];
                let k = choices
                    .iter()
                    .position(|(name, _)| name.eq_ignore_ascii_case(text))
                    .or_else(|| {
                        gcs::parse_int(text)
                            .map(|k| k as usize)
                            .filter(|&k| k < choices.len())
                    })
                    .ok_or(GcsError::OutOfRange)?;
                changes.push((i, id, k as Real));
                continue;
            }
            let v = gcs::parse_number(text).ok_or(GcsError::ParamSyntax)?;
            let a = &self.axes[i];
            let ok = match id {
                0x0A => v > 0.0 && v >= a.limits.velocity * a.unit * (1.0 - 1e-12),
                0x49 => v > 0.0 && v <= a.max_velocity * a.unit * (1.0 + 1e-12),
                0x36 => v >= 0.0,
                _ => v > 0.0,
            };
            if !ok {
                return Err(GcsError::OutOfRange);
            }
            changes.push((i, id, v));
        }
        for (i, id, v) in changes {
            let a = &mut self.axes[i];
            let joint = v / a.unit;
            match id {
                0x0A => a.max_velocity = joint,
                0x0B => a.limits.acceleration = joint,
                0x0C => a.limits.deceleration = joint,
                0x36 => a.settle_window = joint,
                0x3F => a.settle_time_s = v,
                0x49 => a.limits.velocity = joint,
                0x50 => a.reference_velocity = joint,
                DRIVE_PARAM => {
                    let k = v as usize;
                    a.drive = k;
                    let drive = self.drives[i][k].1.clone();
                    self.engine.axes_mut()[i].set_drive(drive);
                }
                _ => unreachable!("checked above"),
            }
        }
        Ok(Response::ok())
    }
}

fn on_target(a: &AxisState, dt: Real) -> bool {
    !a.profile.is_active() && (a.settled_cycles as Real) * dt >= a.settle_time_s
}

/// A travel limit in PI units (±[`ENDLESS_LIMIT`] without stops).
fn limit(a: &AxisState, joint: Real) -> Real {
    if joint.is_finite() {
        a.to_pi(joint)
    } else {
        ENDLESS_LIMIT.copysign(joint)
    }
}
