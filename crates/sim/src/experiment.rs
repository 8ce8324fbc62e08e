//! One experiment: a stage, a trajectory per axis, a duration and a seed; the servo loop
//! run to the end (or until stopped), and the summary figures of DESIGN.md (`run --json`)
//! computed as it goes, in streaming form ([`crate::metrics`]'s `Streaming*`), so that a
//! run's memory does not grow with its duration. The per-cycle series are kept too when
//! asked ([`RunOptions::keep_series`], what [`run`] does for analyses of short runs).

use crate::engine::Engine;
use crate::metrics::{
    self, DOMINANT_BAND_HZ, RunningErrorStats, StreamingRipple, StreamingSlope, StreamingSpectrum,
    StreamingStickSlip, VELOCITY_RIPPLE_WINDOW_S,
};
use crate::stage::StageConfig;
use crate::trajectory::Trajectory;
use resodrive_core::{AxisFrame, Real, TraceSink};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// What to run.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// One trajectory per axis, in stage order.
    pub trajectories: Vec<Trajectory>,
    /// Simulated duration [s].
    pub duration_s: Real,
    /// Time excluded from the error statistics at the start (acceleration, settling) [s].
    pub settle_s: Real,
    /// Seed of every seeded quantity.
    pub seed: u64,
}

impl RunSpec {
    /// A one-axis stage's ramp from rest at 0 to `velocity_m_s` [m/s] at `acceleration_m_s2`
    /// [m/s², > 0], run for `duration_s` [s] with the statistics from `settle_s` [s], seed 0:
    /// the constant-velocity run the examples and most tests make.
    pub fn ramp(
        velocity_m_s: Real,
        acceleration_m_s2: Real,
        duration_s: Real,
        settle_s: Real,
    ) -> Self {
        RunSpec {
            trajectories: vec![Trajectory::Ramp {
                start_m: 0.0,
                velocity_m_s,
                acceleration_m_s2,
            }],
            duration_s,
            settle_s,
            seed: 0,
        }
    }

    /// This run with `seed` for every seeded quantity.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
}

/// Per-cycle series of one axis, sampled at the end of every servo cycle.
#[derive(Clone, Debug, Default)]
pub struct AxisSeries {
    /// Following error command − encoder at each cycle start [m].
    pub error_m: Vec<Real>,
    /// Command [m].
    pub command_m: Vec<Real>,
    /// Commanded velocity [m/s].
    pub command_velocity_m_s: Vec<Real>,
    /// True position at the cycle end [m].
    pub position_m: Vec<Real>,
    /// True velocity at the cycle end [m/s].
    pub velocity_m_s: Vec<Real>,
    /// Effort held during the cycle.
    pub effort: Vec<Real>,
    /// The motor's noise signal [m/s] ([`AxisFrame::noise_m_s`]; the vibrator tip velocity,
    /// cycle mean, for the resonant plate).
    pub noise_m_s: Vec<Real>,
}

impl AxisSeries {
    fn with_capacity(n: usize) -> Self {
        Self {
            error_m: Vec::with_capacity(n),
            command_m: Vec::with_capacity(n),
            command_velocity_m_s: Vec::with_capacity(n),
            position_m: Vec::with_capacity(n),
            velocity_m_s: Vec::with_capacity(n),
            effort: Vec::with_capacity(n),
            noise_m_s: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, f: &AxisFrame) {
        self.error_m.push(f.error_m);
        self.command_m.push(f.command_m);
        self.command_velocity_m_s.push(f.command_velocity_m_s);
        self.position_m.push(f.position_m);
        self.velocity_m_s.push(f.velocity_m_s);
        self.effort.push(f.effort);
        self.noise_m_s.push(f.noise_m_s());
    }
}

/// Servo cycles of series reserved up front at most (the series of longer runs grow as they
/// go): 2^20 cycles are 52 s at 20 kHz, 59 MB for one axis' seven series.
const MAX_RESERVED_CYCLES: u64 = 1 << 20;

/// What a run keeps besides its summary.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Keep every cycle's [`AxisSeries`] in [`RunOutcome::series`] (56 B per cycle and
    /// axis: 1.1 MB per simulated second at 20 kHz); without, the series are empty and the
    /// memory is flat in the duration.
    pub keep_series: bool,
    /// A contour error to accumulate ([`RunOutcome::contour`]).
    pub contour: Option<ContourRequest>,
}

/// The contour error of an XY move, accumulated while running.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContourRequest {
    /// Distance of the true position of axes `x`, `y` from the circle of `radius_m` [m]
    /// about `centre_m` [m] ([`metrics::circle_contour_error`]).
    Circle {
        /// Index of the x axis.
        x: usize,
        /// Index of the y axis.
        y: usize,
        /// Centre of the circle [m].
        centre_m: [Real; 2],
        /// Radius [m].
        radius_m: Real,
    },
    /// The following error's part normal to the commanded velocity
    /// ([`metrics::contour_error`]).
    Path {
        /// Index of the x axis.
        x: usize,
        /// Index of the y axis.
        y: usize,
    },
}

/// The summary figures of one axis, accumulated one servo cycle at a time after the
/// settle time.
struct AxisMetrics {
    settle_samples: usize,
    seen: usize,
    error: RunningErrorStats,
    slope: StreamingSlope,
    ripple: StreamingRipple,
    stick_slip: StreamingStickSlip,
    noise: StreamingSpectrum,
}

impl AxisMetrics {
    fn new(settle_samples: usize, servo_rate_hz: Real) -> Self {
        Self {
            settle_samples,
            seen: 0,
            error: RunningErrorStats::default(),
            slope: StreamingSlope::default(),
            ripple: StreamingRipple::new(1.0 / servo_rate_hz, VELOCITY_RIPPLE_WINDOW_S),
            stick_slip: StreamingStickSlip::new(STICK_THRESHOLD_M_S),
            noise: StreamingSpectrum::new(servo_rate_hz),
        }
    }

    #[inline]
    fn push(&mut self, f: &AxisFrame) {
        let k = self.seen;
        self.seen += 1;
        if k < self.settle_samples {
            return;
        }
        self.error.push(f.error_m);
        self.slope.push(f.position_m);
        self.ripple.push(f.position_m);
        self.stick_slip.push(f.velocity_m_s);
        self.noise.push(f.noise_m_s());
    }

    fn summary(&self, servo_rate_hz: Real) -> AxisSummary {
        let stats = self.error.stats();
        AxisSummary {
            max_abs_error_nm: stats.max_abs_m * 1e9,
            rms_error_nm: stats.rms_m * 1e9,
            mean_velocity_mm_s: self.slope.slope(1.0 / servo_rate_hz) * 1e3,
            velocity_ripple: self.ripple.ripple(),
            noise_level_db: self.noise.level_db(),
            dominant_rad_s: self.noise.dominant_rad_s(DOMINANT_BAND_HZ),
            stick_slip_rad_s: self.stick_slip.frequency_rad_s(servo_rate_hz),
        }
    }
}

/// Accumulates the metrics (and the series, when kept) and forwards everything to an
/// inner sink.
struct Collector<'a, S: TraceSink + ?Sized> {
    keep_series: bool,
    series: Vec<AxisSeries>,
    metrics: Vec<AxisMetrics>,
    contour: Option<(ContourRequest, RunningErrorStats)>,
    settle_samples: usize,
    cycles: usize,
    inner: &'a mut S,
}

impl<S: TraceSink + ?Sized> Collector<'_, S> {
    fn push_contour(&mut self, axes: &[AxisFrame]) {
        let Some((request, stats)) = &mut self.contour else {
            return;
        };
        match *request {
            ContourRequest::Circle {
                x,
                y,
                centre_m,
                radius_m,
            } => {
                if let (Some(fx), Some(fy)) = (axes.get(x), axes.get(y)) {
                    stats.push(
                        ((fx.position_m - centre_m[0]).hypot(fy.position_m - centre_m[1])
                            - radius_m)
                            .abs(),
                    );
                }
            }
            ContourRequest::Path { x, y } => {
                if let (Some(fx), Some(fy)) = (axes.get(x), axes.get(y)) {
                    let (ex, ey) = (fx.error_m, fy.error_m);
                    let (vx, vy) = (fx.command_velocity_m_s, fy.command_velocity_m_s);
                    let speed = vx.hypot(vy);
                    stats.push(if speed > 0.0 {
                        (ex * (vy / speed) - ey * (vx / speed)).abs()
                    } else {
                        ex.hypot(ey)
                    });
                }
            }
        }
    }
}

impl<S: TraceSink + ?Sized> TraceSink for Collector<'_, S> {
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        if self.keep_series {
            for (s, f) in self.series.iter_mut().zip(axes) {
                s.push(f);
            }
        }
        for (m, f) in self.metrics.iter_mut().zip(axes) {
            m.push(f);
        }
        if self.cycles >= self.settle_samples {
            self.push_contour(axes);
        }
        self.cycles += 1;
        self.inner.servo(cycle, t_s, axes);
    }
    fn wants_substeps(&self) -> bool {
        self.inner.wants_substeps()
    }
    fn substep(&mut self, axis: usize, frame: &resodrive_core::SubstepFrame) {
        self.inner.substep(axis, frame);
    }
}

impl RunSummary {
    /// The first figure of the summary that is not a finite number, named by its path in
    /// `run --json` (`axes.x.max_abs_error_nm = NaN`), or `None`. A diverged simulation
    /// shows here, and is a failed run, not a result.
    pub fn first_non_finite(&self) -> Option<String> {
        let mut figures: Vec<(String, Real)> = Vec::new();
        for (name, a) in &self.axes {
            let at = |key: &str| format!("axes.{name}.{key}");
            figures.extend([
                (at("max_abs_error_nm"), a.max_abs_error_nm),
                (at("rms_error_nm"), a.rms_error_nm),
                (at("mean_velocity_mm_s"), a.mean_velocity_mm_s),
                (at("velocity_ripple"), a.velocity_ripple),
                (at("noise_level_db"), a.noise_level_db),
            ]);
            figures.extend(a.dominant_rad_s.map(|w| (at("dominant_rad_s"), w)));
            figures.extend(a.stick_slip_rad_s.map(|w| (at("stick_slip_rad_s"), w)));
        }
        if let Some(c) = &self.contour_error_nm {
            figures.push(("contour_error_nm.max".into(), c.max));
            figures.push(("contour_error_nm.rms".into(), c.rms));
        }
        figures
            .into_iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(key, v)| format!("{key} = {v}"))
    }
}

/// Summary figures of one axis (DESIGN.md, `run --json`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct AxisSummary {
    /// Largest |command − encoder| after the settle time [nm].
    pub max_abs_error_nm: Real,
    /// RMS of command − encoder after the settle time [nm].
    pub rms_error_nm: Real,
    /// Mean velocity over the measured part [mm/s] (least-squares slope of position).
    pub mean_velocity_mm_s: Real,
    /// Velocity ripple: std-dev of the 1 ms-smoothed velocity over its mean magnitude.
    pub velocity_ripple: Real,
    /// A-weighted vibrator tip velocity level, dB re 1e-9 m/s (MODEL.md §3).
    pub noise_level_db: Real,
    /// Dominant low-frequency peak of the noise signal [rad/s], if any.
    pub dominant_rad_s: Option<Real>,
    /// Stick-slip onset rate ×2π [rad/s], `null` without stick-slip.
    pub stick_slip_rad_s: Option<Real>,
}

/// The outcome of a run.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Servo cycles simulated.
    pub servo_steps: u64,
    /// Simulated time reached [s].
    pub simulated_s: Real,
    /// Whether the run was stopped before its end (interrupt).
    pub interrupted: bool,
    /// Why the run failed mid-way (a non-finite state), if it did; the series end there.
    pub failure: Option<String>,
    /// Wall-clock time of the servo loop [s].
    pub wall_s: Real,
    /// Per-axis series; empty unless [`RunOptions::keep_series`] ([`run`] keeps them).
    pub series: Vec<AxisSeries>,
    /// Per-axis summary figures, accumulated while running ([`RunOutcome::axis_summary`]).
    pub summaries: Vec<AxisSummary>,
    /// The contour error of [`RunOptions::contour`], when asked for.
    pub contour: Option<ContourErrorNm>,
    /// Per-axis names.
    pub axis_names: Vec<String>,
    /// The drive scheme of the first axis (`"dsdf"`).
    pub drive: String,
    /// Servo rate [Hz].
    pub servo_rate_hz: Real,
    /// Settle time used for the statistics [s].
    pub settle_s: Real,
}

/// Stick threshold for the stick-slip detector [m/s]: far below the slowest commanded
/// speed of the paper (1 µm/s), far above numerical noise of a stuck slider (exactly 0).
pub const STICK_THRESHOLD_M_S: Real = 1e-8;

impl RunOutcome {
    /// Summary figures of axis `i` (accumulated while running, in streaming form: max and
    /// RMS error and the stick-slip rate equal the slice functions of [`metrics`] bit for
    /// bit, the mean velocity and ripple to rounding, the noise figures exactly up to
    /// [`metrics::WELCH_SEGMENT_SAMPLES`] measured cycles and as Welch's average beyond).
    pub fn axis_summary(&self, i: usize) -> AxisSummary {
        self.summaries[i].clone()
    }

    /// Contour error of the kept series (see [`RunOptions::keep_series`]; zero without) of
    /// the XY path of axes `x` and `y` after the settle time [nm]: for a
    /// circle (`Some((centre_m, radius_m))`) the distance of the true position from the
    /// circle ([`metrics::circle_contour_error`]), otherwise the part of the following
    /// error normal to the commanded velocity ([`metrics::contour_error`]).
    pub fn contour_error_nm(
        &self,
        x: usize,
        y: usize,
        circle: Option<([Real; 2], Real)>,
    ) -> ContourErrorNm {
        let (sx, sy) = (&self.series[x], &self.series[y]);
        let dt = 1.0 / self.servo_rate_hz;
        let settle = ((self.settle_s / dt).round() as usize).min(sx.error_m.len());
        let stats = match circle {
            Some((centre_m, radius_m)) => metrics::circle_contour_error(
                &sx.position_m,
                &sy.position_m,
                centre_m,
                radius_m,
                settle,
            ),
            None => metrics::contour_error(
                &sx.error_m,
                &sy.error_m,
                &sx.command_velocity_m_s,
                &sy.command_velocity_m_s,
                settle,
            ),
        };
        ContourErrorNm {
            max: stats.max_abs_m * 1e9,
            rms: stats.rms_m * 1e9,
        }
    }

    /// The summary of DESIGN.md's `run --json`.
    pub fn summary(&self, stage_name: &str) -> RunSummary {
        let axes = self
            .axis_names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), self.axis_summary(i)))
            .collect();
        let wall = self.wall_s.max(1e-9);
        RunSummary {
            stage: stage_name.to_string(),
            drive: self.drive.clone(),
            duration_s: self.simulated_s,
            servo_steps: self.servo_steps,
            axes,
            wall_s: self.wall_s,
            servo_steps_per_s: self.servo_steps as Real / wall,
            realtime_factor: self.simulated_s / wall,
            interrupted: self.interrupted,
            contour_error_nm: self.contour,
            peak_rss_mb: None,
        }
    }
}

/// DESIGN.md's `run --json` document.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Stage name.
    pub stage: String,
    /// Drive scheme of the first axis.
    pub drive: String,
    /// Simulated duration [s].
    pub duration_s: Real,
    /// Servo cycles simulated.
    pub servo_steps: u64,
    /// Per-axis figures by axis name.
    pub axes: BTreeMap<String, AxisSummary>,
    /// Wall-clock time [s].
    pub wall_s: Real,
    /// Servo cycles per wall-clock second.
    pub servo_steps_per_s: Real,
    /// Simulated time over wall-clock time.
    pub realtime_factor: Real,
    /// True when stopped early by an interrupt.
    pub interrupted: bool,
    /// Contour error of an XY move ([`RunOutcome::contour_error_nm`]), when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contour_error_nm: Option<ContourErrorNm>,
    /// Peak resident memory of the process [MB] (the OS's high-water mark, VmHWM), when the
    /// caller measured it (`run --json` does): 10–20 MB for a one-axis run of any duration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_mb: Option<Real>,
}

/// Contour error statistics of an XY move [nm].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ContourErrorNm {
    /// Largest contour error after the settle time [nm].
    pub max: Real,
    /// RMS contour error after the settle time [nm].
    pub rms: Real,
}

/// Runs `spec` on `stage`, forwarding every frame to `sink` and keeping the series
/// ([`run_with`] with [`RunOptions::keep_series`]). `progress(done, total)` is called every
/// 1000 cycles; `stop` is polled at every servo boundary.
pub fn run<S: TraceSink + ?Sized>(
    stage: &StageConfig,
    spec: &RunSpec,
    sink: &mut S,
    progress: &mut dyn FnMut(u64, u64),
    stop: &AtomicBool,
) -> RunOutcome {
    let options = RunOptions {
        keep_series: true,
        contour: None,
    };
    run_with(stage, spec, &options, sink, progress, stop)
}

/// Runs `spec` on `stage` as [`run`] does, with no sink, no progress report and nothing to
/// stop it: the outcome alone, for a library caller, an example or a test.
pub fn run_quietly(stage: &StageConfig, spec: &RunSpec) -> RunOutcome {
    run(
        stage,
        spec,
        &mut (),
        &mut |_, _| {},
        &AtomicBool::new(false),
    )
}

/// Runs `spec` on `stage` as [`run`] does, keeping what `options` asks for: without the
/// series the memory does not depend on the duration.
pub fn run_with<S: TraceSink + ?Sized>(
    stage: &StageConfig,
    spec: &RunSpec,
    options: &RunOptions,
    sink: &mut S,
    progress: &mut dyn FnMut(u64, u64),
    stop: &AtomicBool,
) -> RunOutcome {
    let mut engine = Engine::new(stage, spec.trajectories.clone(), spec.seed);
    let total = (spec.duration_s * stage.servo_rate_hz).round() as u64;
    let drive = engine
        .axes()
        .first()
        .map(|a| a.drive_name().to_string())
        .unwrap_or_default();
    let axis_names = engine.axes().iter().map(|a| a.name.clone()).collect();
    let dt = 1.0 / stage.servo_rate_hz;
    let settle_samples = (spec.settle_s / dt).round() as usize;
    let reserve = if options.keep_series {
        total.min(MAX_RESERVED_CYCLES) as usize
    } else {
        0
    };
    let mut collector = Collector {
        keep_series: options.keep_series,
        series: if options.keep_series {
            (0..stage.axes.len())
                .map(|_| AxisSeries::with_capacity(reserve))
                .collect()
        } else {
            Vec::new()
        },
        metrics: (0..stage.axes.len())
            .map(|_| AxisMetrics::new(settle_samples, stage.servo_rate_hz))
            .collect(),
        contour: options
            .contour
            .map(|request| (request, RunningErrorStats::default())),
        settle_samples,
        cycles: 0,
        inner: sink,
    };
    let start = std::time::Instant::now();
    let mut interrupted = false;
    let mut failure = None;
    for k in 0..total {
        if stop.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        engine.step(&mut collector);
        if let Some(axis) = engine
            .axes()
            .iter()
            .find(|a| !(a.state.position_m.is_finite() && a.state.velocity_m_s.is_finite()))
        {
            failure = Some(format!(
                "axis {}: non-finite state at t = {:.6} s (servo cycle {})",
                axis.name,
                engine.time_s(),
                engine.cycle()
            ));
            break;
        }
        if k % 1000 == 999 {
            progress(k + 1, total);
        }
    }
    progress(engine.cycle(), total);
    let wall_s = start.elapsed().as_secs_f64();
    let summaries = collector
        .metrics
        .iter()
        .map(|m| m.summary(stage.servo_rate_hz))
        .collect();
    let contour = collector.contour.map(|(_, stats)| {
        let stats = stats.stats();
        ContourErrorNm {
            max: stats.max_abs_m * 1e9,
            rms: stats.rms_m * 1e9,
        }
    });
    RunOutcome {
        servo_steps: engine.cycle(),
        simulated_s: engine.time_s(),
        interrupted,
        failure,
        wall_s,
        series: collector.series,
        summaries,
        contour,
        axis_names,
        drive,
        servo_rate_hz: stage.servo_rate_hz,
        settle_s: spec.settle_s,
    }
}
