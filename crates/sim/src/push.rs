//! A drive's push against effort, measured on one axis' motor alone: what `resodrive
//! inspect` reports as the drive's breakaway effort and its push curve.
//!
//! For one effort u, the axis' motor, drive scheme and both friction laws are copied and
//! reset (seed given), the slider starts at rest at position 0 under the axis' load, and the
//! drive's waveform for u is applied until the modes have built up (the cycle's mean push
//! changes by at most [`PushProbe::settle_tolerance`]·a_max from one cycle to the next, after
//! at least [`PushProbe::min_settle_cycles`] and at most [`PushProbe::max_settle_cycles`]) and
//! then [`PushProbe::window_cycles`] more, over which the motor's mean
//! tangential force on the slider (`CycleOutput::drive_force_n`, the carrier- and
//! cycle-mean push F_acx of the lumped contact) and its mean normal load are averaged. No
//! controller, no stack: the motor and its contacts only. The breakaway effort is the
//! smallest |u| at which the slider, from rest, has moved more than
//! [`PushProbe::moved_threshold_m`] by the end, found by bisection.

use crate::engine::AxisLoad;
use crate::stage::StageConfig;
use resodrive_core::{AxisState, Real};
use resodrive_motor::{Contacts, SubstepProbe};

/// The measurement's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PushProbe {
    /// Servo cycles applied at least before the averaging window.
    pub min_settle_cycles: u64,
    /// Servo cycles applied at most before the window (a push that never settles, e.g. a
    /// tip contact whose push depends on the slider's motion).
    pub max_settle_cycles: u64,
    /// Settled when the cycle-mean push changes by at most this share of a_max per cycle.
    pub settle_tolerance: Real,
    /// Servo cycles averaged.
    pub window_cycles: u64,
    /// Displacement from rest that counts as breaking away [m].
    pub moved_threshold_m: Real,
    /// Bisection steps of the breakaway search (resolution 2^-steps in effort).
    pub bisection_steps: u32,
    /// Seed of the motor's seeded variability.
    pub seed: u64,
}

impl Default for PushProbe {
    /// What `inspect` uses: 20 to 20 000 settle cycles (1 ms to 1 s at 20 kHz) to 1e-7·a_max
    /// per cycle (a mode of Q = 200 at 156 kHz, τ = 0.41 ms, gets there in ≈ 9 ms), a window
    /// of 40 cycles (2 ms at 20 kHz), 1 nm counts as moving, 20 bisection steps (≈ 1e-6 in
    /// effort), seed 0.
    fn default() -> Self {
        Self {
            min_settle_cycles: 20,
            max_settle_cycles: 20_000,
            settle_tolerance: 1e-7,
            window_cycles: 40,
            moved_threshold_m: 1e-9,
            bisection_steps: 20,
            seed: 0,
        }
    }
}

/// What one effort does.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PushPoint {
    /// The effort u ∈ [−1, 1].
    pub effort: Real,
    /// Mean tangential motor force on the slider over the window [N].
    pub push_n: Real,
    /// Mean normal load at the drive contact over the window [N].
    pub normal_load_n: Real,
    /// Slider displacement from rest at the end [m].
    pub displacement_m: Real,
}

/// Applies effort `effort` to axis `axis` of `stage` under `load` (see the module docs).
pub fn push_at(
    stage: &StageConfig,
    axis: usize,
    load: &AxisLoad,
    effort: Real,
    probe: &PushProbe,
) -> PushPoint {
    let a = &stage.axes[axis];
    let clock = stage.clock();
    let mut motor = a.motor.clone();
    let mut drive = a.drive.clone();
    let mut friction = a.friction.clone();
    let mut guide = a.guide_friction.clone();
    motor.reset(probe.seed);
    drive.reset();
    friction.reset();
    guide.reset();
    let a_max = motor.max_amplitude_n();
    let mut state = AxisState::default();
    let (mut push, mut normal) = (0.0, 0.0);
    let tolerance = probe.settle_tolerance * a_max;
    let (mut cycle, mut settled_at, mut last) = (0_u64, None, Real::NAN);
    loop {
        let waveform = drive.waveform(effort, cycle, &clock, a_max);
        let input = load.cycle_input(clock, cycle);
        let out = motor.integrate_cycle(
            &input,
            &waveform,
            &mut state,
            Contacts {
                drive: friction.as_mut(),
                guide: guide.as_mut(),
            },
            &mut () as &mut dyn SubstepProbe,
        );
        cycle += 1;
        match settled_at {
            None => {
                let steady = (out.drive_force_n - last).abs() <= tolerance;
                last = out.drive_force_n;
                if cycle >= probe.max_settle_cycles || (cycle >= probe.min_settle_cycles && steady)
                {
                    settled_at = Some(cycle);
                }
            }
            Some(start) => {
                push += out.drive_force_n;
                normal += out.normal_load_n;
                if cycle - start >= probe.window_cycles.max(1) {
                    break;
                }
            }
        }
    }
    let window = probe.window_cycles.max(1) as Real;
    PushPoint {
        effort,
        push_n: push / window,
        normal_load_n: normal / window,
        displacement_m: state.position_m,
    }
}

/// [`push_at`] for every effort of `efforts`.
pub fn push_curve(
    stage: &StageConfig,
    axis: usize,
    load: &AxisLoad,
    efforts: &[Real],
    probe: &PushProbe,
) -> Vec<PushPoint> {
    efforts
        .iter()
        .map(|&u| push_at(stage, axis, load, u, probe))
        .collect()
}

/// The smallest effort magnitude in (0, 1] at which the slider breaks away in direction
/// `direction` (its sign: forward > 0, backward < 0; the effort carries that sign), or
/// `None` if it does not at full effort. Bisection on "moved more than the threshold".
pub fn breakaway_effort(
    stage: &StageConfig,
    axis: usize,
    load: &AxisLoad,
    direction: Real,
    probe: &PushProbe,
) -> Option<Real> {
    let sign = if direction < 0.0 { -1.0 } else { 1.0 };
    let moves = |m: Real| {
        let p = push_at(stage, axis, load, sign * m, probe);
        p.displacement_m * sign > probe.moved_threshold_m
    };
    if !moves(1.0) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..probe.bisection_steps {
        let mid = 0.5 * (lo + hi);
        if moves(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}
