//! The experiment definitions: which runs, how long, with which overrides, and how their
//! outputs become the rows of [`super::Results`].

use super::analysis::{amplitude_spectrum_db, forced_amplitude};
use super::targets;
use super::{
    ConstantVelocityRow, Drive, DriveTrace, ExperimentKind, ForcePlot, ForceRow, Job, JobOutput,
    Meta, MotorFigure, NoisePlot, NoiseRow, Options, Plan, Plots, Reproduction, Results, RunInfo,
    SensitivityRow, SinePlot, SineRow, VelocityPlot, num, stage_fingerprint_without_drive,
};
use resodrive_core::{Error, Real};
use resodrive_sim::stage::{LoadedStage, StageConfig, parse_stage};
use resodrive_sim::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::sync::Arc;

/// Constant velocities [mm/s] of Figs. 18–23 (MODEL.md §7).
pub const CV_VELOCITIES_MM_S: [Real; 4] = [0.001, 0.025, 0.1, 1.0];

/// Full-length duration of each constant-velocity run [s], start-up included: after the
/// settle point (0.25 s or five stick-slip periods after the first onset, [`super::steady`])
/// at least ten single-source stick-slip periods remain at the fitted loop's slowest ω0
/// (≈ 75 rad/s at 0.001 mm/s: 84 ms a period), and the slowest run moves 2.5 µm (2500
/// encoder counts). Quick mode runs half of it.
pub const CV_DURATION_FULL_S: [Real; 4] = [2.5, 2.0, 2.0, 2.0];

/// Seeds of every constant-velocity point: five in full (the headline numbers are means
/// over them, with their spread), two in quick mode.
pub fn cv_seeds(base: u64, quick: bool) -> Vec<u64> {
    (0..if quick { 2 } else { 5 }).map(|k| base + k).collect()
}

/// The acceleration limit of every ramp [m/s²] (100 mm/s²: 1 mm/s is reached in 10 ms,
/// well inside the settle time; the U-781 moves at up to 10 mm/s, so 100 mm/s² is gentle).
pub const RAMP_ACCELERATION_M_S2: Real = 0.1;

/// Settle time beyond the acceleration phase [s]: 50 ms = 1000 servo cycles, several
/// closed-loop time constants and at least one stick-slip period at the paper's ω0, so the
/// start-up (integrator wind-up to breakaway) is excluded from the statistics, as the
/// paper's figures show steady motion.
pub const SETTLE_EXTRA_S: Real = 0.05;

/// Noise velocities [mm/s] (Sec. II-D).
pub const NOISE_VELOCITIES_MM_S: [Real; 2] = [0.2, 0.6];

/// The paper's ω0 at those velocities [rad/s] (Sec. II-D: "approximately 150 rad/s and
/// 350 rad/s").
pub const PAPER_OMEGA0_RAD_S: [Real; 2] = [150.0, 350.0];

/// Full-length noise run [s]: 2 s gives 0.5 Hz spectral bins (ω0 ≈ 150 rad/s is 24 Hz) and
/// a WAV one can listen to. Quick mode runs half of it.
pub const NOISE_DURATION_FULL_S: Real = 2.0;

/// Window around each direction change for `reversal_error_nm` [s]: ±20 ms = 400 servo
/// cycles, the upper end of metrics::reversal_error's 5–20 ms, so a stick at the reversal
/// and its recovery are inside.
pub const REVERSAL_WINDOW_S: Real = 0.02;

/// Settle time of the sine runs [s]: they start at rest at a reversal (phase −π/2), which
/// is excluded with the start-up.
const SINE_SETTLE_S: Real = 0.1;

/// One sine of Figs. 24–27.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SineCase {
    /// Amplitude [mm].
    pub amplitude_mm: Real,
    /// Frequency [Hz].
    pub frequency_hz: Real,
}

impl SineCase {
    /// Peak velocity 2πfA [mm/s].
    pub fn peak_velocity_mm_s(&self) -> Real {
        TAU * self.frequency_hz * self.amplitude_mm
    }
}

/// The sines: the paper gives the amplitudes (1 mm, 0.1 mm) but not the frequencies. 1 mm
/// at 0.5 Hz peaks at 3.1 mm/s and 0.1 mm at 1 Hz at 0.63 mm/s: both sweep through the
/// paper's slow range (0.001–1 mm/s) at every reversal, stay well under the U-781's
/// 10 mm/s, and give periods of 2 s and 1 s like the seconds-long time axes of Figs. 24, 26.
pub const SINES: [SineCase; 2] = [
    SineCase {
        amplitude_mm: 1.0,
        frequency_hz: 0.5,
    },
    SineCase {
        amplitude_mm: 0.1,
        frequency_hz: 1.0,
    },
];

/// The paper's single-source and DSDF numbers at a constant velocity [nm] with their
/// relation (`≈`, `>`, `<`): Sec. IV and Figs. 18–23 (MODEL.md §7). Single-source at 1 mm/s
/// is not given.
/// Other configurations have no paper number.
pub fn paper_constant_velocity(velocity_mm_s: Real, drive: &Drive) -> Option<(Real, &'static str)> {
    if drive.is_dsdf() {
        // Abstract and Figs. 21–23: < 10 nm from 0.001 to 1 mm/s.
        Some((10.0, "<"))
    } else if drive.is_single_source() {
        if velocity_mm_s == 0.001 {
            Some((20.0, "≈")) // Fig. 18
        } else if velocity_mm_s == 0.025 {
            Some((500.0, "≈")) // Fig. 19
        } else if velocity_mm_s == 0.1 {
            Some((1000.0, ">")) // Fig. 20
        } else {
            None
        }
    } else {
        None
    }
}

/// Force waveform speeds: low 0.025 mm/s (Figs. 9–10 regime) and high 1 mm/s (Figs. 15–16).
const FORCE_SPEEDS: [(Real, &str); 2] = [(0.025, "low"), (1.0, "high")];

/// Steady time before the force window [s] (full length).
const FORCE_START_S: Real = 0.2;

/// Servo cycles recorded substep by substep.
const FORCE_CYCLES: u64 = 2;

/// Velocities of the sensitivity spread [mm/s] (the 10× rule applies there).
const SENSITIVITY_VELOCITIES_MM_S: [Real; 2] = [0.025, 0.1];

/// Bristle stiffness of the LuGre point [N/m]: 1e7, the stage example of DESIGN.md (stiff
/// alumina contact: 20 N × μs 0.3 is 6 N of friction at 0.6 µm of presliding).
const LUGRE_SIGMA0_N_PER_M: Real = 1e7;

/// Stribeck velocity of the Stribeck and LuGre points [m/s]: 1e-3, Canudas de Wit 1995,
/// Table I (MODEL.md §4).
const STRIBECK_VELOCITY_M_S: Real = 1e-3;

/// Mode Q spread when the stage's modes are ideal (Q = 0): 50 is the documented example
/// of `ModeResonance::q` (τ = 2Q/ω ≈ 0.1 ms, two servo cycles at 155 kHz), 100 twice that.
const DEFAULT_Q_SPREAD: [Real; 2] = [50.0, 100.0];

/// A constant-velocity point: per seed, one job per configuration of the comparison.
#[derive(Clone, Debug)]
pub(super) struct CvCase {
    axis: String,
    velocity_mm_s: Real,
    seeds: Vec<u64>,
    jobs: Vec<Vec<usize>>,
}

/// A sine: one job per configuration.
#[derive(Clone, Debug)]
pub(super) struct SineExp {
    axis: String,
    case: SineCase,
    jobs: Vec<usize>,
    reversals_s: Vec<Real>,
}

/// A noise velocity: one job per configuration.
#[derive(Clone, Debug)]
pub(super) struct NoiseExp {
    axis: String,
    velocity_mm_s: Real,
    paper_omega0: Real,
    jobs: Vec<usize>,
}

#[derive(Clone, Debug)]
pub(super) struct ForceExp {
    velocity_mm_s: Real,
    speed: &'static str,
    start_cycle: u64,
    jobs: [usize; 2],
}

#[derive(Clone, Debug)]
pub(super) struct SensPoint {
    parameter: String,
    label: String,
    overrides: Vec<String>,
    seed: u64,
    /// Per sensitivity velocity: its pair.
    jobs: Vec<(Real, [usize; 2])>,
}

/// How the experiments use the plan's jobs.
#[derive(Clone, Debug, Default)]
pub(super) struct Experiments {
    cv: Vec<CvCase>,
    sine: Vec<SineExp>,
    noise: Vec<NoiseExp>,
    force: Vec<ForceExp>,
    sensitivity: Vec<SensPoint>,
    motor_figures: Vec<MotorFigure>,
    eq15: Option<Eq15Params>,
}

/// Motor numbers eq. 15 needs.
#[derive(Clone, Copy, Debug)]
pub(super) struct Eq15Params {
    pub lever_m: Real,
    pub k_theta: Real,
    pub omega_n: Real,
}

/// Builds the jobs, loading each distinct override set once.
pub(super) struct Builder<'a> {
    options: &'a Options,
    base: &'a LoadedStage,
    source: &'a str,
    file: &'a str,
    axis: &'a str,
    /// The axis the next jobs move.
    moving: String,
    scale: Real,
    jobs: Vec<Job>,
    index: HashMap<String, usize>,
    stages: HashMap<Vec<String>, (Arc<StageConfig>, String)>,
    /// Per controller type of the comparison: the override that installs it on every axis.
    controllers: HashMap<String, Vec<String>>,
}

impl<'a> Builder<'a> {
    pub(super) fn new(
        options: &'a Options,
        base: &'a LoadedStage,
        source: &'a str,
        file: &'a str,
        axis: &'a str,
    ) -> Result<Self, Error> {
        let scale = options.duration_scale * if options.quick { 0.5 } else { 1.0 };
        let mut controllers = HashMap::new();
        for c in options.compare.iter().filter_map(|c| c.controller.as_ref()) {
            if !controllers.contains_key(c) {
                controllers.insert(c.clone(), super::compare::controller_overrides(base, c)?);
            }
        }
        Ok(Self {
            options,
            base,
            source,
            file,
            axis,
            moving: axis.to_string(),
            scale,
            jobs: Vec::new(),
            index: HashMap::new(),
            stages: HashMap::new(),
            controllers,
        })
    }

    pub(super) fn into_jobs(self) -> Vec<Job> {
        self.jobs
    }

    /// The overrides of a configuration: its drive type on every axis, then its
    /// controller's table (when it names one) on every axis.
    fn drive_overrides(&self, drive: &Drive) -> Vec<String> {
        let mut out: Vec<String> = self
            .base
            .config
            .axes
            .iter()
            .map(|a| format!("{}.drive.type={}", a.name, drive.drive))
            .collect();
        if let Some(c) = drive
            .controller
            .as_ref()
            .and_then(|c| self.controllers.get(c))
        {
            out.extend(c.iter().cloned());
        }
        out
    }

    /// The job for one run, shared with an identical one already planned.
    #[allow(clippy::too_many_arguments)]
    fn job(
        &mut self,
        used_by: &str,
        drive: Drive,
        experiment_overrides: &[String],
        seed: u64,
        trajectory: Trajectory,
        duration_s: Real,
        settle_s: Real,
        substep_cycles: Option<(u64, u64)>,
        keep_signal: bool,
    ) -> Result<usize, Error> {
        let mut overrides = self.options.sets.clone();
        overrides.extend_from_slice(experiment_overrides);
        overrides.extend(self.drive_overrides(&drive));
        let key = format!(
            "{}|{overrides:?}|{seed}|{trajectory:?}|{duration_s:e}|{settle_s:e}|{substep_cycles:?}",
            self.moving
        );
        if let Some(&i) = self.index.get(&key) {
            let job = &mut self.jobs[i];
            job.keep_signal |= keep_signal;
            if !job.used_by.iter().any(|u| u == used_by) {
                job.used_by.push(used_by.to_string());
            }
            return Ok(i);
        }
        let (stage, fingerprint) = match self.stages.get(&overrides) {
            Some(s) => s.clone(),
            None => {
                let loaded = parse_stage(self.source, self.file, &overrides)?;
                let fp = stage_fingerprint_without_drive(&loaded.config);
                let entry = (Arc::new(loaded.config), fp);
                self.stages.insert(overrides.clone(), entry.clone());
                entry
            }
        };
        let i = self.jobs.len();
        self.jobs.push(Job {
            used_by: vec![used_by.to_string()],
            axis: self.moving.clone(),
            drive,
            overrides,
            seed,
            trajectory,
            duration_s,
            settle_s,
            substep_cycles,
            keep_signal,
            stage_fingerprint: fingerprint,
            stage,
        });
        self.index.insert(key, i);
        Ok(i)
    }

    fn pair(
        &mut self,
        used_by: &str,
        experiment_overrides: &[String],
        seed: u64,
        trajectory: Trajectory,
        duration_s: Real,
        settle_s: Real,
        substep_cycles: Option<(u64, u64)>,
        keep_signal: bool,
    ) -> Result<[usize; 2], Error> {
        let a = self.job(
            used_by,
            Drive::single_source(),
            experiment_overrides,
            seed,
            trajectory.clone(),
            duration_s,
            settle_s,
            substep_cycles,
            keep_signal,
        )?;
        let b = self.job(
            used_by,
            Drive::dsdf(),
            experiment_overrides,
            seed,
            trajectory,
            duration_s,
            settle_s,
            substep_cycles,
            keep_signal,
        )?;
        Ok([a, b])
    }

    /// One job per configuration of the comparison, in its order.
    fn configurations(
        &mut self,
        used_by: &str,
        seed: u64,
        trajectory: Trajectory,
        duration_s: Real,
        settle_s: Real,
        keep_signal: bool,
    ) -> Result<Vec<usize>, Error> {
        let compare = self.options.compare.clone();
        compare
            .into_iter()
            .map(|c| {
                self.job(
                    used_by,
                    c,
                    &[],
                    seed,
                    trajectory.clone(),
                    duration_s,
                    settle_s,
                    None,
                    keep_signal,
                )
            })
            .collect()
    }

    fn ramp(velocity_mm_s: Real) -> (Trajectory, Real) {
        let v = velocity_mm_s * 1e-3;
        let t = Trajectory::Ramp {
            start_m: 0.0,
            velocity_m_s: v,
            acceleration_m_s2: RAMP_ACCELERATION_M_S2,
        };
        (t, v / RAMP_ACCELERATION_M_S2 + SETTLE_EXTRA_S)
    }

    /// A measured duration that leaves at least 10 ms after the settle time.
    fn duration(settle_s: Real, total_s: Real) -> Real {
        total_s.max(settle_s + 0.01)
    }

    /// The trajectory, duration and settle time of constant-velocity point `index`.
    fn cv_run(&self, index: usize) -> (Trajectory, Real, Real) {
        let v = CV_VELOCITIES_MM_S[index];
        let (traj, settle) = Self::ramp(v);
        let duration = Self::duration(settle, CV_DURATION_FULL_S[index] * self.scale);
        (traj, duration, settle)
    }

    fn cv_pair(
        &mut self,
        used_by: &str,
        overrides: &[String],
        seed: u64,
        index: usize,
    ) -> Result<[usize; 2], Error> {
        let (traj, duration, settle) = self.cv_run(index);
        self.pair(
            used_by, overrides, seed, traj, duration, settle, None, false,
        )
    }

    /// Every experiment's jobs: constant velocity, sines and noise on each of `axes` in
    /// turn (the others holding), force waveforms and the sensitivity spread on the first.
    pub(super) fn build(&mut self, axes: &[String]) -> Result<Experiments, Error> {
        let options = self.options;
        let seed = options.seed;
        let mut ex = Experiments::default();
        let base = &self.base.config;
        let axis_index = base.axis_index(self.axis).unwrap_or(0);
        let axis_cfg = &base.axes[axis_index];
        ex.motor_figures = axis_cfg
            .motor
            .figures(base.carried_mass_kg(axis_index), axis_cfg.friction.as_ref())
            .into_iter()
            .map(|f| MotorFigure {
                key: f.key.to_string(),
                value: f.value,
                doc: f.doc.to_string(),
            })
            .collect();
        let figure = |key: &str| {
            ex.motor_figures
                .iter()
                .find(|f| f.key == key)
                .map(|f| f.value)
        };
        let motor_json = serde_json::to_value(&axis_cfg.motor).unwrap_or_default();
        let lever = match (
            motor_json.get("cog_distance_m").and_then(|v| v.as_f64()),
            motor_json.get("vibrator_width_m").and_then(|v| v.as_f64()),
        ) {
            (Some(d), Some(w)) => Some(d - 0.5 * w),
            _ => None,
        };
        ex.eq15 = match (
            lever,
            figure("rocking_stiffness_n_m_per_rad"),
            figure("omega_n_rad_s"),
        ) {
            (Some(lever_m), Some(k_theta), Some(omega_n)) => Some(Eq15Params {
                lever_m,
                k_theta,
                omega_n,
            }),
            _ => None,
        };

        for moving in axes {
            self.moving = moving.clone();
            self.per_axis_experiments(&mut ex, moving)?;
        }
        self.moving = self.axis.to_string();
        if options.runs(ExperimentKind::ForceWaveforms) {
            let rate = base.servo_rate_hz;
            for (v, speed) in FORCE_SPEEDS {
                let (traj, settle) = Self::ramp(v);
                let start_s = (FORCE_START_S * options.duration_scale.min(1.0)).max(settle);
                let start_cycle = (start_s * rate).round() as u64;
                let end_cycle = start_cycle + FORCE_CYCLES;
                let duration = end_cycle as Real / rate;
                let jobs = self.pair(
                    "force_waveforms",
                    &[],
                    seed,
                    traj,
                    duration,
                    settle.min(0.5 * duration),
                    Some((start_cycle, end_cycle)),
                    false,
                )?;
                ex.force.push(ForceExp {
                    velocity_mm_s: v,
                    speed,
                    start_cycle,
                    jobs,
                });
            }
        }
        if options.runs(ExperimentKind::Sensitivity) {
            for point in self.sensitivity_points(axis_index, &motor_json)? {
                let mut jobs = Vec::new();
                for v in SENSITIVITY_VELOCITIES_MM_S {
                    let i = CV_VELOCITIES_MM_S.iter().position(|&c| c == v).unwrap_or(1);
                    jobs.push((
                        v,
                        self.cv_pair("sensitivity", &point.overrides, point.seed, i)?,
                    ));
                }
                ex.sensitivity.push(SensPoint { jobs, ..point });
            }
        }
        Ok(ex)
    }

    /// Constant velocity, sines and noise with `moving` the moving axis.
    fn per_axis_experiments(&mut self, ex: &mut Experiments, moving: &str) -> Result<(), Error> {
        let options = self.options;
        let seed = options.seed;
        if options.runs(ExperimentKind::ConstantVelocity) {
            let seeds = cv_seeds(seed, options.quick);
            for (i, &velocity_mm_s) in CV_VELOCITIES_MM_S.iter().enumerate() {
                let mut jobs = Vec::new();
                for &s in &seeds {
                    let (traj, duration, settle) = self.cv_run(i);
                    jobs.push(self.configurations(
                        "constant_velocity",
                        s,
                        traj,
                        duration,
                        settle,
                        false,
                    )?);
                }
                ex.cv.push(CvCase {
                    axis: moving.to_string(),
                    velocity_mm_s,
                    seeds: seeds.clone(),
                    jobs,
                });
            }
        }
        if options.runs(ExperimentKind::Sine) {
            let periods = if options.quick { 1.0 } else { 2.0 } * options.duration_scale;
            for case in SINES {
                let period = 1.0 / case.frequency_hz;
                let traj = Trajectory::Sine {
                    centre_m: 0.0,
                    amplitude_m: case.amplitude_mm * 1e-3,
                    frequency_hz: case.frequency_hz,
                    // Starts at rest at −A (a reversal, excluded with the settle time).
                    phase_rad: -FRAC_PI_2,
                };
                // A 5 ms margin past the last window so it is complete.
                let duration =
                    Self::duration(SINE_SETTLE_S, periods * period + REVERSAL_WINDOW_S + 0.005);
                let reversals_s = traj.reversals(
                    SINE_SETTLE_S + REVERSAL_WINDOW_S,
                    duration - REVERSAL_WINDOW_S,
                );
                let jobs =
                    self.configurations("sine", seed, traj, duration, SINE_SETTLE_S, false)?;
                ex.sine.push(SineExp {
                    axis: moving.to_string(),
                    case,
                    jobs,
                    reversals_s,
                });
            }
        }
        if options.runs(ExperimentKind::Noise) {
            for (v, w0) in NOISE_VELOCITIES_MM_S.into_iter().zip(PAPER_OMEGA0_RAD_S) {
                let (traj, settle) = Self::ramp(v);
                let duration = Self::duration(settle, NOISE_DURATION_FULL_S * self.scale);
                let jobs = self.configurations("noise", seed, traj, duration, settle, true)?;
                ex.noise.push(NoiseExp {
                    axis: moving.to_string(),
                    velocity_mm_s: v,
                    paper_omega0: w0,
                    jobs,
                });
            }
        }
        Ok(())
    }

    /// The spread: μs, moving mass, friction law, scatter, mode Q, encoder, seed. Each point is a set of
    /// overrides on the stage as given; an empty set with the base seed is the baseline.
    fn sensitivity_points(
        &self,
        axis_index: usize,
        motor_json: &serde_json::Value,
    ) -> Result<Vec<SensPoint>, Error> {
        let quick = self.options.quick;
        let seed = self.options.seed;
        let base = &self.base.config;
        let axis = &base.axes[axis_index];
        let name = &axis.name;
        fn point(parameter: &str, label: String, overrides: Vec<String>, seed: u64) -> SensPoint {
            SensPoint {
                parameter: parameter.to_string(),
                label,
                overrides,
                seed,
                jobs: Vec::new(),
            }
        }
        // One parameter's spread: its levels in order, each the overrides `set(level)`, or
        // none where `is_stage(level)` (the stage's own value: that point runs the stage as
        // given).
        fn spread<T: Copy>(
            out: &mut Vec<SensPoint>,
            parameter: &str,
            levels: &[T],
            is_stage: impl Fn(T) -> bool,
            set: impl Fn(T) -> Vec<String>,
            label: impl Fn(T) -> String,
            seed: u64,
        ) {
            for &level in levels {
                let overrides = if is_stage(level) { vec![] } else { set(level) };
                out.push(point(parameter, label(level), overrides, seed));
            }
        }
        // The quick run's levels or the full run's.
        fn pick<'a, T>(quick: bool, quick_levels: &'a [T], full: &'a [T]) -> &'a [T] {
            if quick { quick_levels } else { full }
        }
        let mut out = vec![point("baseline", "stage".into(), vec![], seed)];

        // μs of the drive contact: 0.25–0.35 (MODEL.md §2: alumina on alumina).
        let mu_s = axis.friction.mu_static();
        let mu_d = axis.friction.mu_dynamic();
        spread(
            &mut out,
            "mu_static",
            pick(quick, &[0.25, 0.35], &[0.25, 0.3, 0.35]),
            |m| (m - mu_s).abs() < 1e-12,
            |m| vec![format!("{name}.friction.mu_static={m}")],
            |m| format!("μs {m}"),
            seed,
        );

        // Moving mass ×0.5, ×2 (the carriage; the stage's payload, if any, stays).
        let mass = axis.carriage_mass_kg;
        spread(
            &mut out,
            "moving_mass",
            pick(quick, &[0.5, 2.0], &[0.5, 1.0, 2.0]),
            |f| f == 1.0,
            |f| vec![format!("{name}.carriage_mass_kg={}", mass * f)],
            |f| format!("mass ×{f}"),
            seed,
        );

        // Friction law, same μs and μd (and σ2 if the stage has one).
        let friction_json = serde_json::to_value(&axis.friction).unwrap_or_default();
        let base_law = friction_json
            .get("type")
            .and_then(|t| t.as_str())
            .unwrap_or("")
            .to_string();
        let sigma2 = friction_json
            .get("sigma2_n_s_per_m")
            .and_then(|v| v.as_f64())
            .unwrap_or(0.0);
        let moving_mass = base.carried_mass_kg(axis_index);
        // σ1 = 2√(σ0 m): the bristle on the moving mass critically damped (ζ = 1), so the
        // presliding mode (√(σ0/m)/2π ≈ 0.9 kHz at 0.3 kg) does not ring.
        let sigma1 = 2.0 * (LUGRE_SIGMA0_N_PER_M * moving_mass).sqrt();
        let law_table = |law: &str| match law {
            "coulomb" => format!(
                "{{ type = \"coulomb\", mu_static = {mu_s}, mu_dynamic = {mu_d}, sigma2_n_s_per_m = {sigma2} }}"
            ),
            "stribeck" => format!(
                "{{ type = \"stribeck\", mu_static = {mu_s}, mu_dynamic = {mu_d}, \
                 stribeck_velocity_m_s = {STRIBECK_VELOCITY_M_S}, sigma2_n_s_per_m = {sigma2} }}"
            ),
            _ => format!(
                "{{ type = \"lugre\", mu_static = {mu_s}, mu_dynamic = {mu_d}, \
                 sigma0_n_per_m = {LUGRE_SIGMA0_N_PER_M:e}, sigma1_n_s_per_m = {sigma1:.1}, \
                 stribeck_velocity_m_s = {STRIBECK_VELOCITY_M_S}, sigma2_n_s_per_m = {sigma2} }}"
            ),
        };
        spread(
            &mut out,
            "friction_law",
            pick(
                quick,
                &["stribeck", "lugre"],
                &["coulomb", "stribeck", "lugre"],
            ),
            |law| law == base_law,
            |law| vec![format!("{name}.friction={}", law_table(law))],
            |law| law.to_string(),
            seed,
        );

        // Friction scatter along the travel (the motor's seeded `scatter`): 0, 1 %, 3 %.
        if let Some(base_scatter) = motor_json.get("scatter").and_then(|v| v.as_f64()) {
            spread(
                &mut out,
                "scatter",
                pick(quick, &[0.0, 0.03], &[0.0, 0.01, 0.03]),
                |level| (level - base_scatter).abs() < 1e-12,
                |level| vec![format!("{name}.motor.scatter={level}")],
                |level| format!("scatter {} %", num(level * 100.0)),
                seed,
            );
        }

        // Mode Q of both excited modes.
        let q = |mode: &str| {
            motor_json
                .pointer(&format!("/modes/{mode}/q"))
                .and_then(|v| v.as_f64())
        };
        if let (Some(q_o), Some(q_t)) = (q("oblique"), q("tangential")) {
            let set = |qo: Real, qt: Real| {
                vec![
                    format!("{name}.motor.modes.oblique.q={qo}"),
                    format!("{name}.motor.modes.tangential.q={qt}"),
                ]
            };
            if q_o == 0.0 && q_t == 0.0 {
                if !quick {
                    out.push(point("mode_q", "Q 0 (stage)".into(), vec![], seed));
                }
                spread(
                    &mut out,
                    "mode_q",
                    pick(quick, &DEFAULT_Q_SPREAD[..1], &DEFAULT_Q_SPREAD),
                    |_| false,
                    |v| set(v, v),
                    |v| format!("Q {v}"),
                    seed,
                );
            } else {
                spread(
                    &mut out,
                    "mode_q",
                    pick(quick, &[0.0, 2.0], &[0.0, 1.0, 2.0]),
                    |f| f == 1.0,
                    |f| set(q_o * f, q_t * f),
                    |f| format!("Q ×{f}"),
                    seed,
                );
            }
        }

        // Encoder resolution 0.1, 1, 10 nm (the paper's PIOne: 1 nm, Sec. IV).
        let resolution = axis.encoder.resolution_m;
        spread(
            &mut out,
            "encoder",
            pick(quick, &[1e-10, 1e-8], &[1e-10, 1e-9, 1e-8]),
            |r| (r - resolution).abs() < 1e-15,
            |r| vec![format!("{name}.encoder.resolution_m={r:e}")],
            |r| format!("encoder {} nm", num(r * 1e9)),
            seed,
        );

        // Seed (friction scatter, encoder noise, whatever the stage seeds).
        let seeds: Vec<u64> = if quick {
            vec![seed + 1]
        } else {
            (0..5).map(|k| seed + k).collect()
        };
        for s in seeds {
            out.push(point("seed", format!("seed {s}"), vec![], s));
        }
        Ok(out)
    }
}

fn describe(t: &Trajectory) -> String {
    match t {
        Trajectory::Ramp {
            velocity_m_s,
            acceleration_m_s2,
            ..
        } => format!(
            "ramp from rest to {} mm/s at {} mm/s²",
            num(velocity_m_s * 1e3),
            num(acceleration_m_s2 * 1e3)
        ),
        Trajectory::Sine {
            amplitude_m,
            frequency_hz,
            phase_rad,
            ..
        } => format!(
            "sine x = A sin(2πft + φ), A = {} mm, f = {} Hz, φ = {:.4} rad (starts at rest at −A)",
            num(amplitude_m * 1e3),
            num(*frequency_hz),
            phase_rad
        ),
        other => format!("{other:?}"),
    }
}

fn quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "._-=/+".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn run_info(plan: &Plan, job: &Job) -> RunInfo {
    let command = match &job.trajectory {
        Trajectory::Ramp {
            velocity_m_s,
            acceleration_m_s2,
            ..
        } => {
            let mut c = format!(
                "resodrive run {} --trajectory ramp --velocity-mm-s {} --acceleration-mm-s2 {} --duration-s {} --settle-s {} --seed {}",
                quote(&plan.stage.file),
                num(velocity_m_s * 1e3),
                num(acceleration_m_s2 * 1e3),
                num(job.duration_s),
                num(job.settle_s),
                job.seed
            );
            for o in &job.overrides {
                c.push_str(" --set ");
                c.push_str(&quote(o));
            }
            Some(c)
        }
        _ => None,
    };
    RunInfo {
        overrides: job.overrides.clone(),
        seed: job.seed,
        duration_s: job.duration_s,
        settle_s: job.settle_s,
        trajectory: describe(&job.trajectory),
        command,
        stage_fingerprint: job.stage_fingerprint.clone(),
    }
}

/// The figure file names (the writer draws them under these names).
pub(super) fn cv_figure(v: Real, tag: &str) -> String {
    format!("cv_{}mm_s{tag}.png", num(v))
}
pub(super) fn sine_figure(a: Real, tag: &str) -> String {
    format!("sine_{}mm{tag}.png", num(a))
}
pub(super) fn sine_zoom_figure(a: Real, tag: &str) -> String {
    format!("sine_{}mm{tag}_reversal.png", num(a))
}
pub(super) fn noise_figure(v: Real, tag: &str) -> String {
    format!("noise_spectrum_{}mm_s{tag}.png", num(v))
}

/// The file-name tag of a moving axis: empty for the first (the single-axis names),
/// `_<axis>` for the others.
pub(super) fn axis_tag(plan: &Plan, axis: &str) -> String {
    if axis == plan.axis {
        String::new()
    } else {
        format!("_{axis}")
    }
}
/// Each `--compare` drive of a case with its job index and output, in `--compare` order
/// (`jobs` holds one job per compared drive).
fn compared<'a>(
    plan: &'a Plan,
    outputs: &'a [JobOutput],
    jobs: &'a [usize],
) -> impl Iterator<Item = (&'a Drive, usize, &'a JobOutput)> {
    plan.options
        .compare
        .iter()
        .zip(jobs)
        .map(|(d, &j)| (d, j, &outputs[j]))
}

/// The figure series of drive `d` from its job's output.
fn drive_trace(d: &Drive, out: &JobOutput) -> DriveTrace {
    DriveTrace {
        drive: d.clone(),
        trace: out.trace.clone(),
    }
}
pub(super) fn force_figure(speed: &str, drive: &Drive) -> String {
    format!("force_{speed}_{}.png", drive.as_str())
}

/// Turns the job outputs into the results document and the figure data.
pub(super) fn assemble(plan: &Plan, outputs: &[JobOutput], wall_s: Real) -> Reproduction {
    let ex = &plan.experiments;
    let mut plots = Plots::default();
    let mut cv_rows = Vec::new();
    for case in &ex.cv {
        let mut drives = Vec::new();
        let tag = axis_tag(plan, &case.axis);
        for (k, d) in plan.options.compare.iter().enumerate() {
            let outs: Vec<&JobOutput> = case.jobs.iter().map(|p| &outputs[p[k]]).collect();
            let first = outs[0];
            let j = case.jobs[0][k];
            let count = outs.len() as Real;
            let max: Vec<Real> = outs.iter().map(|o| o.summary.max_abs_error_nm).collect();
            let mean_max = max.iter().sum::<Real>() / count;
            let omegas: Vec<Real> = outs
                .iter()
                .filter_map(|o| o.steady.stick_slip_rad_s)
                .collect();
            let paper = paper_constant_velocity(case.velocity_mm_s, d);
            let (target, verdict) = targets::constant_velocity_rule(d, paper, mean_max);
            cv_rows.push(ConstantVelocityRow {
                axis: case.axis.clone(),
                velocity_mm_s: case.velocity_mm_s,
                drive: d.clone(),
                seeds: case.seeds.clone(),
                max_abs_error_nm: mean_max,
                max_abs_error_nm_min: max.iter().copied().fold(Real::INFINITY, Real::min),
                max_abs_error_nm_max: max.iter().copied().fold(0.0, Real::max),
                rms_error_nm: outs.iter().map(|o| o.summary.rms_error_nm).sum::<Real>() / count,
                paper_nm: paper.map(|p| p.0),
                paper_relation: paper.map(|p| p.1.to_string()),
                target,
                verdict,
                mean_velocity_mm_s: first.summary.mean_velocity_mm_s,
                distance_nm: first.distance_m * 1e9,
                velocity_ripple: first.summary.velocity_ripple,
                stick_slip_rad_s: (!omegas.is_empty())
                    .then(|| omegas.iter().sum::<Real>() / omegas.len() as Real),
                stick_slip_periods: first.steady.periods,
                friction_fundamental_rad_s: first.steady.friction_fundamental_rad_s,
                spectrum_peak_rad_s: first.summary.dominant_rad_s,
                steady_from_s: first.steady.from_s,
                startup: first.startup,
                figure: cv_figure(case.velocity_mm_s, &tag),
                run: run_info(plan, &plan.jobs[j]),
            });
            drives.push(drive_trace(d, first));
        }
        plots.constant_velocity.push(VelocityPlot {
            velocity_mm_s: case.velocity_mm_s,
            settle_s: outputs[case.jobs[0][0]].steady.from_s,
            figure: cv_figure(case.velocity_mm_s, &tag),
            drives,
        });
    }

    let mut sine_rows = Vec::new();
    for s in &ex.sine {
        let mut drives = Vec::new();
        let tag = axis_tag(plan, &s.axis);
        for (d, j, out) in compared(plan, outputs, &s.jobs) {
            let (rev, n) = out.reversal.unwrap_or_default();
            sine_rows.push(SineRow {
                axis: s.axis.clone(),
                amplitude_mm: s.case.amplitude_mm,
                frequency_hz: s.case.frequency_hz,
                peak_velocity_mm_s: s.case.peak_velocity_mm_s(),
                drive: d.clone(),
                reversal_error_nm: rev.max_abs_nm(),
                reversal_rms_nm: rev.rms_nm(),
                reversals: n,
                window_s: REVERSAL_WINDOW_S,
                max_abs_error_nm: out.summary.max_abs_error_nm,
                rms_error_nm: out.summary.rms_error_nm,
                figure: sine_figure(s.case.amplitude_mm, &tag),
                run: run_info(plan, &plan.jobs[j]),
            });
            drives.push(drive_trace(d, out));
        }
        plots.sine.push(SinePlot {
            case: s.case,
            reversals_s: s.reversals_s.clone(),
            window_s: REVERSAL_WINDOW_S,
            figure: sine_figure(s.case.amplitude_mm, &tag),
            zoom_figure: sine_zoom_figure(s.case.amplitude_mm, &tag),
            drives,
        });
    }

    let mut noise_rows = Vec::new();
    for n in &ex.noise {
        let mut drives = Vec::new();
        let tag = axis_tag(plan, &n.axis);
        for (d, j, out) in compared(plan, outputs, &n.jobs) {
            let forced = match (ex.eq15, out.steady.stick_slip_rad_s) {
                (Some(p), Some(w0)) => Some(forced_amplitude(
                    out.friction_variation_n,
                    p.lever_m,
                    p.k_theta,
                    p.omega_n,
                    w0,
                    out.rocking_amplitude_rad,
                )),
                _ => None,
            };
            noise_rows.push(NoiseRow {
                axis: n.axis.clone(),
                velocity_mm_s: n.velocity_mm_s,
                drive: d.clone(),
                noise_level_db: out.summary.noise_level_db,
                dominant_rad_s: out.summary.dominant_rad_s,
                stick_slip_rad_s: out.steady.stick_slip_rad_s,
                friction_fundamental_rad_s: out.steady.friction_fundamental_rad_s,
                steady_from_s: out.steady.from_s,
                paper_dominant_rad_s: Some(n.paper_omega0),
                forced_amplitude: forced,
                max_abs_error_nm: out.summary.max_abs_error_nm,
                wav_file: None,
                wav_gain_full_scale_per_m_s: None,
                figure: noise_figure(n.velocity_mm_s, &tag),
                run: run_info(plan, &plan.jobs[j]),
            });
            let spectrum = amplitude_spectrum_db(&out.signal_m_s, out.servo_rate_hz);
            drives.push((d.clone(), out.signal_m_s.clone(), spectrum));
        }
        plots.noise.push(NoisePlot {
            axis: n.axis.clone(),
            figure: noise_figure(n.velocity_mm_s, &tag),
            velocity_mm_s: n.velocity_mm_s,
            sample_rate_hz: outputs[n.jobs[0]].servo_rate_hz,
            drives,
            omega_n_rad_s: ex.eq15.map(|p| p.omega_n),
            paper_omega0_rad_s: Some(n.paper_omega0),
        });
    }

    let mut force_rows = Vec::new();
    for f in &ex.force {
        for (d, &j) in Drive::paper_pair().iter().zip(&f.jobs) {
            let out = &outputs[j];
            let job = &plan.jobs[j];
            let period = 1.0 / job.stage().servo_rate_hz;
            let t0 = f.start_cycle as Real * period;
            let frames: Vec<_> = out
                .substeps
                .iter()
                .map(|fr| resodrive_core::SubstepFrame {
                    t_s: fr.t_s - t0,
                    ..*fr
                })
                .collect();
            let stat = |g: fn(&resodrive_core::SubstepFrame) -> Real| frames.iter().map(g);
            let count = frames.len().max(1) as Real;
            force_rows.push(ForceRow {
                velocity_mm_s: f.velocity_mm_s,
                speed: f.speed.to_string(),
                drive: d.clone(),
                start_s: t0,
                cycles: FORCE_CYCLES,
                substeps: frames.len(),
                max_drive_force_n: stat(|x| x.drive_force_n).fold(0.0, Real::max),
                mean_drive_force_n: stat(|x| x.drive_force_n).sum::<Real>() / count,
                mean_friction_n: stat(|x| x.friction_n).sum::<Real>() / count,
                min_normal_load_n: if frames.is_empty() {
                    0.0
                } else {
                    stat(|x| x.normal_load_n).fold(Real::INFINITY, Real::min)
                },
                max_normal_load_n: stat(|x| x.normal_load_n).fold(0.0, Real::max),
                max_abs_acceleration_m_s2: stat(|x| x.acceleration_m_s2.abs()).fold(0.0, Real::max),
                stuck_fraction: stat(|x| {
                    if x.velocity_m_s.abs() < 1e-8 {
                        1.0
                    } else {
                        0.0
                    }
                })
                .sum::<Real>()
                    / count,
                figure: force_figure(f.speed, d),
                run: run_info(plan, job),
            });
            let axis_json = job
                .stage()
                .axes
                .iter()
                .find(|a| a.name == job.axis)
                .and_then(|a| serde_json::to_value(a).ok())
                .unwrap_or_default();
            plots.force.push(ForcePlot {
                carrier_hz: axis_json.pointer("/drive/f1_hz").and_then(|v| v.as_f64()),
                carrier_averaged: axis_json
                    .pointer("/motor/normal_load")
                    .and_then(|v| v.as_str())
                    == Some("averaged"),
                velocity_mm_s: f.velocity_mm_s,
                speed: f.speed.to_string(),
                drive: d.clone(),
                figure: force_figure(f.speed, d),
                servo_period_s: period,
                frames,
            });
        }
    }

    let mut sens_rows = Vec::new();
    for p in &ex.sensitivity {
        for &(v, [a, b]) in &p.jobs {
            let single = outputs[a].summary.max_abs_error_nm;
            let dsdf = outputs[b].summary.max_abs_error_nm;
            sens_rows.push(SensitivityRow {
                parameter: p.parameter.clone(),
                label: p.label.clone(),
                baseline: p.overrides.is_empty() && p.seed == plan.options.seed,
                overrides: p.overrides.clone(),
                seed: p.seed,
                velocity_mm_s: v,
                single_source_max_abs_error_nm: single,
                dsdf_max_abs_error_nm: dsdf,
                single_source_stick_slip_rad_s: outputs[a].steady.stick_slip_rad_s,
                advantage: targets::ratio(single, dsdf),
                meets_10x: targets::at_least_times(single, dsdf, 10.0),
            });
        }
    }

    let mut results = Results {
        constant_velocity: cv_rows,
        sine: sine_rows,
        noise: noise_rows,
        force_waveforms: force_rows,
        sensitivity: sens_rows,
        targets: Vec::new(),
        meta: Meta {
            stage: plan.stage.config.name.clone(),
            stage_file: plan.stage.file.clone(),
            axis: plan.axis.clone(),
            axes: plan.axes.clone(),
            seed: plan.options.seed,
            quick: plan.options.quick,
            duration_scale: plan.options.duration_scale,
            experiments: ExperimentKind::ALL
                .into_iter()
                .filter(|k| plan.options.runs(*k))
                .collect(),
            sets: plan.options.sets.clone(),
            compare: if plan.options.is_paper_pair() {
                Vec::new()
            } else {
                plan.options.compare.clone()
            },
            version: env!("CARGO_PKG_VERSION").to_string(),
            runs: plan.jobs.len(),
            servo_cycles: outputs
                .iter()
                .map(|o| (o.simulated_s * o.servo_rate_hz).round() as u64)
                .sum(),
            interrupted: outputs.iter().any(|o| o.interrupted),
            fitted_met: 0,
            fitted: 0,
            predictions_held: 0,
            predictions: 0,
            motor_figures: ex.motor_figures.clone(),
            wall_s,
            cpu_s: outputs.iter().map(|o| o.wall_s).sum(),
        },
    };
    results.targets = targets::evaluate(&results);
    let count = |role: targets::Role, pass: bool| {
        results
            .targets
            .iter()
            .filter(|t| t.role == role && (t.pass || !pass))
            .count()
    };
    results.meta.fitted = count(targets::Role::Fitted, false);
    results.meta.fitted_met = count(targets::Role::Fitted, true);
    results.meta.predictions = count(targets::Role::Predicted, false);
    results.meta.predictions_held = count(targets::Role::Predicted, true);
    Reproduction { results, plots }
}
