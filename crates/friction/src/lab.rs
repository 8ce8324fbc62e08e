//! The friction laboratory: one law driven at constant velocity, along an imposed velocity
//! trace, by an imposed force on a mass, or through a spring pulled at constant velocity
//! (the classic stick-slip rig). Pure computation: the functions take data and return rows.
//!
//! # The internal step
//!
//! The step is the laboratory's business; it is chosen from the law's own time scales so
//! that results converge (see [`STEP_RULES`]). The law's presliding stiffness `k` and
//! velocity-proportional damping `c` are measured on a copy of the law with two tiny probes
//! through [`FrictionLaw::step`] ([`probe_scales`]), so any law, built-in or not, gets a step
//! that resolves it.
//!
//! # Output sampling
//!
//! A law returns the mean friction over each internal step; the `friction_n` of a row at
//! time `t` is the average of the means of the steps just before and just after `t` (a
//! second-order estimate of the force at `t`). Positions and velocities are those at `t`.

use crate::{ContactInput, FrictionLaw};
use resodrive_core::{Error, ParamError, Real};
use std::f64::consts::TAU;

/// Mass used to impose a velocity [kg]: over any step the law's force changes its velocity
/// by a negligible amount, so the contact moves as the trace says.
pub const KINEMATIC_MASS_KG: Real = 1e30;
/// Internal steps per presliding period `2π√(m/k)` of the mass on the law's stiffness.
pub const STEPS_PER_PRESLIDING_PERIOD: Real = 500.0;
/// Internal steps per period `2π√(m/K)` of the mass on the drag spring.
pub const STEPS_PER_SPRING_PERIOD: Real = 2000.0;
/// Largest step as a fraction of the damping time `m/c`.
pub const DAMPING_TIME_FRACTION: Real = 0.01;
/// Internal steps per presliding time `(F_s/k)/|v|max` under an imposed velocity.
pub const STEPS_PER_PRESLIDING_TIME: Real = 500.0;
/// Fewest internal steps over a whole force-driven run (resolves slow events of
/// stiffness-free laws such as Coulomb).
pub const MIN_STEPS_PER_RUN: Real = 20_000.0;
/// Most internal steps one run may take (about a minute of computing).
pub const MAX_STEPS: u64 = 2_000_000_000;
/// A drag slip onset is counted only after the velocity fell below this fraction of the pull
/// velocity (the mass was stuck, or creeping in presliding) since the previous onset.
pub const STICK_VELOCITY_FRACTION: Real = 0.01;

/// How the laboratory chooses its internal step (quoted by `resodrive friction --help`).
pub const STEP_RULES: &str = "\
The internal step is chosen by the laboratory, never by the user. It first measures the \
law's presliding stiffness k and velocity damping c on a copy of the law with two tiny \
probes (1e-15 m of travel), then takes the largest step that satisfies every rule that applies: \
velocity mode: h <= (F_s/k)/|v|max / 500 (the time to cross the presliding zone), and at \
least one step per input interval (v is linear between input rows, the law sees its mean); \
force and drag modes: h <= 2*pi*sqrt(m/k)/500 (presliding oscillation of the mass), \
h <= 0.01 m/c, h <= 2*pi*sqrt(m/K)/2000 (drag spring K), h <= run length/20000, and an \
integer number of steps per input interval or output interval; \
stribeck mode: the law is driven at each velocity with steps growing by 1.2x from a \
hundredth of the presliding time until its force stops changing (3 steps within 1e-13). \
Bristle states are updated exactly (exponential) by the laws, so a step that resolves the \
mechanics converges; friction_n at a row is the average of the mean forces of the steps \
either side of it.";

/// One input sample: time [s] and value (velocity [m/s] or force [N]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Time [s].
    pub t_s: Real,
    /// Value at `t_s` (velocity [m/s] or force [N]); linear in between.
    pub value: Real,
}

/// Time scales of a law measured through its `step` ([`probe_scales`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawScales {
    /// Presliding stiffness k [N/m] (LuGre σ0, Dahl σ0, GMS Σk_i; 0 for Coulomb/Stribeck).
    pub stiffness_n_per_m: Real,
    /// Velocity damping c [N s/m] near rest (LuGre σ1 + σ2; Coulomb σ2).
    pub damping_n_s_per_m: Real,
}

fn kinematic_input(velocity_m_s: Real, normal_load_n: Real, dt_s: Real) -> ContactInput {
    ContactInput {
        velocity_m_s,
        normal_load_n,
        applied_force_n: 0.0,
        mass_kg: KINEMATIC_MASS_KG,
        dt_s,
    }
}

/// Measures a law's presliding stiffness and damping on a copy of it, at `normal_load_n`.
///
/// Stiffness: move 1e-15 m (1e-9 m/s for 1 µs) from rest, then hold still: `k = F/x`.
/// Damping: one 1 µs step from rest at 1e-9 and 2e-9 m/s: `c = ΔF/Δv − k·dt/2`.
pub fn probe_scales(law: &dyn FrictionLaw, normal_load_n: Real) -> LawScales {
    const PROBE_VELOCITY_M_S: Real = 1e-9;
    const PROBE_STEP_S: Real = 1e-6;
    let mut probe = resodrive_core::dyn_clone::clone_box(law);
    probe.reset();
    probe.step(&kinematic_input(
        PROBE_VELOCITY_M_S,
        normal_load_n,
        PROBE_STEP_S,
    ));
    let held = probe
        .step(&kinematic_input(0.0, normal_load_n, PROBE_STEP_S))
        .friction_force_n;
    let stiffness = (held / (PROBE_VELOCITY_M_S * PROBE_STEP_S)).max(0.0);
    probe.reset();
    let slow = probe
        .step(&kinematic_input(
            PROBE_VELOCITY_M_S,
            normal_load_n,
            PROBE_STEP_S,
        ))
        .friction_force_n;
    probe.reset();
    let fast = probe
        .step(&kinematic_input(
            2.0 * PROBE_VELOCITY_M_S,
            normal_load_n,
            PROBE_STEP_S,
        ))
        .friction_force_n;
    let damping = ((fast - slow) / PROBE_VELOCITY_M_S - 0.5 * stiffness * PROBE_STEP_S).max(0.0);
    LawScales {
        stiffness_n_per_m: if stiffness.is_finite() {
            stiffness
        } else {
            0.0
        },
        damping_n_s_per_m: if damping.is_finite() { damping } else { 0.0 },
    }
}

/// Largest internal step [s] for a mass `mass_kg` on the law (and a spring `spring_n_per_m`,
/// 0 for none); `Real::INFINITY` when nothing limits it.
pub fn dynamic_step_limit(scales: &LawScales, mass_kg: Real, spring_n_per_m: Real) -> Real {
    let mut h = Real::INFINITY;
    if scales.stiffness_n_per_m > 0.0 {
        h = h.min(TAU * (mass_kg / scales.stiffness_n_per_m).sqrt() / STEPS_PER_PRESLIDING_PERIOD);
    }
    if scales.damping_n_s_per_m > 0.0 {
        h = h.min(DAMPING_TIME_FRACTION * mass_kg / scales.damping_n_s_per_m);
    }
    if spring_n_per_m > 0.0 {
        h = h.min(TAU * (mass_kg / spring_n_per_m).sqrt() / STEPS_PER_SPRING_PERIOD);
    }
    h
}

/// Largest internal step [s] under an imposed velocity up to `max_speed_m_s`.
pub fn kinematic_step_limit(
    scales: &LawScales,
    law: &dyn FrictionLaw,
    normal_load_n: Real,
    max_speed_m_s: Real,
) -> Real {
    let level = law.mu_static().max(law.mu_dynamic()) * normal_load_n;
    if scales.stiffness_n_per_m > 0.0 && level > 0.0 && max_speed_m_s > 0.0 {
        level / scales.stiffness_n_per_m / max_speed_m_s / STEPS_PER_PRESLIDING_TIME
    } else {
        Real::INFINITY
    }
}

fn check_load(normal_load_n: Real) -> Result<(), Error> {
    Ok(ParamError::non_negative("normal_load_n", normal_load_n)?)
}

fn check_finite(what: &str, t_s: Real, values: &[Real]) -> Result<(), Error> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::Run(format!(
            "{what} became non-finite at t = {t_s} s: {values:?}"
        )))
    }
}

/// Substeps per input interval for a largest step `h_max`, checked against [`MAX_STEPS`].
fn substeps(trace: &[TracePoint], h_max: Real) -> Result<Vec<u64>, Error> {
    let mut total: u64 = 0;
    let mut counts = Vec::with_capacity(trace.len().saturating_sub(1));
    for pair in trace.windows(2) {
        let dt = pair[1].t_s - pair[0].t_s;
        let n = if dt > 0.0 {
            ((dt / h_max).ceil() as u64).max(1)
        } else {
            0
        };
        total = total.saturating_add(n);
        counts.push(n);
    }
    if total > MAX_STEPS {
        return Err(ParamError::new(
            "trace",
            format!("would need {total} internal steps (at most {MAX_STEPS}): shorten the trace"),
        )
        .into());
    }
    Ok(counts)
}

fn check_trace(trace: &[TracePoint]) -> Result<(), Error> {
    if trace.is_empty() {
        return Err(ParamError::new("trace", "has no rows").into());
    }
    for (i, p) in trace.iter().enumerate() {
        if !p.t_s.is_finite() || !p.value.is_finite() {
            return Err(ParamError::new(format!("trace[{i}]"), "must be finite").into());
        }
        if i > 0 && p.t_s < trace[i - 1].t_s {
            return Err(ParamError::new(format!("trace[{i}]"), "time runs backwards").into());
        }
    }
    Ok(())
}

/// The first internal step of a trace run [s] (1 µs if there is none).
fn first_step(trace: &[TracePoint], counts: &[u64]) -> Real {
    segments(trace, counts)
        .find(|segment| segment.substeps > 0)
        .map_or(1e-6, |segment| segment.step_s)
}

/// One interval of a trace between consecutive rows, cut into `substeps` equal steps.
#[derive(Clone, Copy, Debug)]
struct Segment {
    /// The row it starts at.
    start: TracePoint,
    /// The row it ends at.
    end: TracePoint,
    /// Internal steps across it (0 for an interval of zero length).
    substeps: u64,
    /// Length of each internal step [s].
    step_s: Real,
}

impl Segment {
    /// The step length [s] this segment used (0 if it took none).
    fn used_step_s(&self) -> Real {
        if self.substeps > 0 { self.step_s } else { 0.0 }
    }
    /// The midpoint of each internal step, as a fraction of the segment in (0, 1).
    fn midpoints(&self) -> impl Iterator<Item = Real> {
        let n = self.substeps;
        (0..n).map(move |j| (j as Real + 0.5) / n as Real)
    }
    /// The time [s] at fraction `s` of the segment.
    fn time_at(&self, s: Real) -> Real {
        self.start.t_s + s * (self.end.t_s - self.start.t_s)
    }
    /// The trace's value at fraction `s` of the segment (linear between the rows).
    fn value_at(&self, s: Real) -> Real {
        self.start.value + (self.end.value - self.start.value) * s
    }
}

/// The trace's segments, with `counts` internal steps each (from [`substeps`]).
fn segments<'a>(trace: &'a [TracePoint], counts: &'a [u64]) -> impl Iterator<Item = Segment> + 'a {
    trace.windows(2).zip(counts).map(|(pair, &n)| Segment {
        start: pair[0],
        end: pair[1],
        substeps: n,
        step_s: (pair[1].t_s - pair[0].t_s) / n.max(1) as Real,
    })
}

/// Rows waiting for the mean force of the step after them: (row, mean of the step before).
struct Centering {
    pending: Vec<(usize, Option<Real>)>,
    last_mean: Option<Real>,
}

impl Centering {
    fn new() -> Self {
        Self {
            pending: Vec::new(),
            last_mean: None,
        }
    }
    /// A row was emitted at index `row`; `now` gives the instantaneous force, used when no
    /// step has been taken yet.
    fn row(&mut self, row: usize, now: impl FnOnce() -> Real, mut set: impl FnMut(usize, Real)) {
        if self.last_mean.is_some() {
            self.pending.push((row, self.last_mean));
        } else {
            set(row, now());
        }
    }
    /// A step with mean force `mean` was taken; returns the finished rows' forces.
    fn step(&mut self, mean: Real, mut set: impl FnMut(usize, Real)) {
        for (row, before) in self.pending.drain(..) {
            set(row, before.map_or(mean, |b| 0.5 * (b + mean)));
        }
        self.last_mean = Some(mean);
    }
    /// The run ended; rows still waiting get `at_end`, the force at the end of the run.
    fn finish(&mut self, at_end: Real, mut set: impl FnMut(usize, Real)) {
        for (row, _) in self.pending.drain(..) {
            set(row, at_end);
        }
    }
}

/// The force the law exerts at the instant described by `input` (its state unchanged): the
/// mean over a step a millionth of `input.dt_s` long, on a copy. Used for the first and
/// last rows, which have no step on one side.
fn instantaneous(law: &dyn FrictionLaw, input: &ContactInput) -> Real {
    let mut copy = resodrive_core::dyn_clone::clone_box(law);
    copy.step(&ContactInput {
        dt_s: input.dt_s * 1e-6,
        ..*input
    })
    .friction_force_n
}

/// One row of the steady-state (Stribeck) curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyStateRow {
    /// Sliding velocity [m/s].
    pub v_m_s: Real,
    /// Converged friction force [N].
    pub friction_n: Real,
}

/// Most steps spent converging at one velocity.
const MAX_STEADY_STEPS: usize = 5000;

/// The steady-state friction of `law` at each velocity: the law is reset and driven at that
/// constant velocity until its force stops changing (it does not call
/// [`FrictionLaw::steady_state`], so the two can be compared).
pub fn steady_state_curve(
    law: &mut dyn FrictionLaw,
    normal_load_n: Real,
    velocities_m_s: &[Real],
) -> Result<Vec<SteadyStateRow>, Error> {
    check_load(normal_load_n)?;
    for (i, &v) in velocities_m_s.iter().enumerate() {
        ParamError::finite(&format!("velocities_m_s[{i}]"), v)?;
    }
    let scales = probe_scales(law, normal_load_n);
    let level = law.mu_static().max(law.mu_dynamic()) * normal_load_n;
    let mut rows = Vec::with_capacity(velocities_m_s.len());
    for &v in velocities_m_s {
        law.reset();
        if v == 0.0 {
            let f = law
                .step(&kinematic_input(0.0, normal_load_n, 1e-3))
                .friction_force_n;
            rows.push(SteadyStateRow {
                v_m_s: v,
                friction_n: f,
            });
            continue;
        }
        let presliding_time = if scales.stiffness_n_per_m > 0.0 && level > 0.0 {
            level / scales.stiffness_n_per_m / v.abs()
        } else {
            0.0
        };
        let mut dt = if presliding_time > 0.0 {
            presliding_time / 100.0
        } else {
            1e-3
        };
        let mut previous = Real::NAN;
        let mut calm = 0;
        let mut converged = None;
        for _ in 0..MAX_STEADY_STEPS {
            let f = law
                .step(&kinematic_input(v, normal_load_n, dt))
                .friction_force_n;
            check_finite("friction", dt, &[f])?;
            if (f - previous).abs() <= 1e-13 * f.abs().max(level).max(Real::MIN_POSITIVE) {
                calm += 1;
                if calm >= 3 {
                    converged = Some(f);
                    break;
                }
            } else {
                calm = 0;
            }
            previous = f;
            dt *= 1.2;
        }
        let Some(f) = converged else {
            return Err(Error::Run(format!(
                "friction at {v} m/s did not converge in {MAX_STEADY_STEPS} steps"
            )));
        };
        rows.push(SteadyStateRow {
            v_m_s: v,
            friction_n: f,
        });
    }
    Ok(rows)
}

/// One row of an imposed-velocity run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityRow {
    /// Time [s] (the input row's).
    pub t_s: Real,
    /// Imposed velocity [m/s] (the input row's).
    pub v_m_s: Real,
    /// Friction force at `t_s` [N].
    pub friction_n: Real,
    /// The law's state at `t_s` ([`FrictionLaw::state`]).
    pub state: Real,
}

/// An imposed-velocity run.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityRun {
    /// One row per input row.
    pub rows: Vec<VelocityRow>,
    /// Largest internal step used [s].
    pub step_s: Real,
    /// Internal steps taken.
    pub steps: u64,
}

/// Drives `law` (reset first) along the velocity trace (`value` = v [m/s], linear between
/// rows) at `normal_load_n`; one row per input row.
pub fn imposed_velocity(
    law: &mut dyn FrictionLaw,
    normal_load_n: Real,
    trace: &[TracePoint],
) -> Result<VelocityRun, Error> {
    check_load(normal_load_n)?;
    check_trace(trace)?;
    let scales = probe_scales(law, normal_load_n);
    let max_speed = trace.iter().fold(0.0, |m: Real, p| m.max(p.value.abs()));
    let h_max = kinematic_step_limit(&scales, law, normal_load_n, max_speed);
    let counts = substeps(trace, h_max)?;
    law.reset();
    let mut rows = Vec::with_capacity(trace.len());
    let mut centering = Centering::new();
    let (mut steps, mut step_s) = (0u64, 0.0);
    rows.push(VelocityRow {
        t_s: trace[0].t_s,
        v_m_s: trace[0].value,
        friction_n: 0.0,
        state: law.state(),
    });
    let first_step = first_step(trace, &counts);
    centering.row(
        0,
        || {
            instantaneous(
                law,
                &kinematic_input(trace[0].value, normal_load_n, first_step),
            )
        },
        |r, f| rows[r].friction_n = f,
    );
    for segment in segments(trace, &counts) {
        let (b, h) = (segment.end, segment.step_s);
        step_s = Real::max(step_s, segment.used_step_s());
        for s in segment.midpoints() {
            let v = segment.value_at(s);
            let f = law
                .step(&kinematic_input(v, normal_load_n, h))
                .friction_force_n;
            check_finite("friction", segment.time_at(s), &[f])?;
            centering.step(f, |r, f| rows[r].friction_n = f);
            steps += 1;
        }
        rows.push(VelocityRow {
            t_s: b.t_s,
            v_m_s: b.value,
            friction_n: 0.0,
            state: law.state(),
        });
        let index = rows.len() - 1;
        centering.row(
            index,
            || instantaneous(law, &kinematic_input(b.value, normal_load_n, first_step)),
            |r, f| rows[r].friction_n = f,
        );
    }
    let last = trace[trace.len() - 1];
    let at_end = instantaneous(
        law,
        &kinematic_input(last.value, normal_load_n, step_s.max(first_step)),
    );
    centering.finish(at_end, |r, f| rows[r].friction_n = f);
    Ok(VelocityRun {
        rows,
        step_s,
        steps,
    })
}

/// One row of an imposed-force run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceRow {
    /// Time [s] (the input row's).
    pub t_s: Real,
    /// Position of the mass [m] (starts at 0).
    pub x_m: Real,
    /// Velocity of the mass [m/s] (starts at rest).
    pub v_m_s: Real,
    /// Friction force at `t_s` [N].
    pub friction_n: Real,
    /// Applied force at `t_s` [N] (the input row's).
    pub force_n: Real,
    /// The law's state at `t_s`.
    pub state: Real,
}

/// An imposed-force run.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceRun {
    /// One row per input row.
    pub rows: Vec<ForceRow>,
    /// Largest internal step used [s].
    pub step_s: Real,
    /// Internal steps taken.
    pub steps: u64,
}

/// A mass `mass_kg` at rest at `x = 0` on the contact (law reset first), pushed by the force
/// trace (`value` = F [N], linear between rows): `m v̇ = F − F_f`. One row per input row.
pub fn imposed_force(
    law: &mut dyn FrictionLaw,
    normal_load_n: Real,
    mass_kg: Real,
    trace: &[TracePoint],
) -> Result<ForceRun, Error> {
    check_load(normal_load_n)?;
    ParamError::positive("mass_kg", mass_kg)?;
    check_trace(trace)?;
    let scales = probe_scales(law, normal_load_n);
    let duration = trace[trace.len() - 1].t_s - trace[0].t_s;
    let h_max = dynamic_step_limit(&scales, mass_kg, 0.0).min(duration / MIN_STEPS_PER_RUN);
    let counts = substeps(trace, h_max)?;
    law.reset();
    let (mut x, mut v) = (0.0, 0.0);
    let mut rows = Vec::with_capacity(trace.len());
    let mut centering = Centering::new();
    let (mut steps, mut step_s) = (0u64, 0.0);
    let row = |p: &TracePoint, x: Real, v: Real, state: Real| ForceRow {
        t_s: p.t_s,
        x_m: x,
        v_m_s: v,
        friction_n: 0.0,
        force_n: p.value,
        state,
    };
    rows.push(row(&trace[0], x, v, law.state()));
    let first_step = first_step(trace, &counts);
    let at_rest = |force: Real| ContactInput {
        velocity_m_s: 0.0,
        normal_load_n,
        applied_force_n: force,
        mass_kg,
        dt_s: first_step,
    };
    centering.row(
        0,
        || instantaneous(law, &at_rest(trace[0].value)),
        |r, f| rows[r].friction_n = f,
    );
    for segment in segments(trace, &counts) {
        let (b, h) = (segment.end, segment.step_s);
        step_s = Real::max(step_s, segment.used_step_s());
        for s in segment.midpoints() {
            let input = ContactInput {
                velocity_m_s: v,
                normal_load_n,
                applied_force_n: segment.value_at(s),
                mass_kg,
                dt_s: h,
            };
            let out = law.step(&input);
            let v_next = out.velocity_after(&input);
            x += 0.5 * (v + v_next) * h;
            v = v_next;
            check_finite("state", segment.time_at(s), &[x, v, out.friction_force_n])?;
            centering.step(out.friction_force_n, |r, f| rows[r].friction_n = f);
            steps += 1;
        }
        rows.push(row(&b, x, v, law.state()));
        let index = rows.len() - 1;
        centering.row(
            index,
            || instantaneous(law, &at_rest(b.value)),
            |r, f| rows[r].friction_n = f,
        );
    }
    let end = ContactInput {
        velocity_m_s: v,
        normal_load_n,
        applied_force_n: trace[trace.len() - 1].value,
        mass_kg,
        dt_s: step_s.max(first_step),
    };
    centering.finish(instantaneous(law, &end), |r, f| rows[r].friction_n = f);
    Ok(ForceRun {
        rows,
        step_s,
        steps,
    })
}

/// The spring-drag rig: a mass on the contact pulled through a spring whose far end moves
/// at constant velocity from `t = 0` (mass at rest at `x = 0`, spring relaxed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragSetup {
    /// Normal load N [N].
    pub normal_load_n: Real,
    /// Mass m [kg] (Canudas de Wit 1995: 1 kg).
    pub mass_kg: Real,
    /// Spring stiffness K [N/m] (Canudas de Wit 1995: 2 N/m).
    pub stiffness_n_per_m: Real,
    /// Pull velocity V of the spring's far end [m/s] (Canudas de Wit 1995: 0.1 m/s).
    pub pull_velocity_m_s: Real,
    /// Duration T [s].
    pub duration_s: Real,
    /// Output rows per second R [Hz] (default 1000).
    pub output_rate_hz: Real,
}

impl DragSetup {
    /// Checks every field; the key is the field's name.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("normal_load_n", self.normal_load_n)?;
        ParamError::positive("mass_kg", self.mass_kg)?;
        ParamError::positive("stiffness_n_per_m", self.stiffness_n_per_m)?;
        ParamError::finite("pull_velocity_m_s", self.pull_velocity_m_s)?;
        ParamError::positive("duration_s", self.duration_s)?;
        ParamError::positive("output_rate_hz", self.output_rate_hz)?;
        let rows = self.duration_s * self.output_rate_hz;
        if rows > MAX_DRAG_ROWS {
            return Err(ParamError::new(
                "output_rate_hz",
                format!(
                    "{} Hz over {} s is {rows:e} rows, more than {MAX_DRAG_ROWS:e}: lower the rate or the duration",
                    self.output_rate_hz, self.duration_s
                ),
            ));
        }
        Ok(())
    }
}

/// Most rows a drag run may produce (duration × output rate): 1e7 rows are 480 MB held and
/// about 1 GB of CSV text, the most a laboratory run should take.
pub const MAX_DRAG_ROWS: Real = 1e7;

/// Rows reserved up front at most (more grow as the run produces them).
const RESERVED_DRAG_ROWS: u64 = 1 << 16;

/// One row of a drag run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragRow {
    /// Time [s].
    pub t_s: Real,
    /// Position of the mass [m].
    pub x_m: Real,
    /// Velocity of the mass [m/s].
    pub v_m_s: Real,
    /// Spring force `K (V t − x)` on the mass [N].
    pub spring_n: Real,
    /// Friction force at `t_s` [N].
    pub friction_n: Real,
    /// The law's state at `t_s`.
    pub state: Real,
}

/// What a drag run did.
#[derive(Clone, Debug, PartialEq)]
pub struct DragSummary {
    /// Slip onsets [s]: the instants the mass overtakes the puller (its velocity rises through
    /// V, which is also where the spring force peaks), each after a stick (velocity below
    /// [`STICK_VELOCITY_FRACTION`]·V); located inside the internal step by linear interpolation.
    pub slip_onsets_s: Vec<Real>,
    /// Stick-slip period [s]: the mean spacing of the onsets after the first one (the first
    /// stick, from a relaxed spring, is longer); with two onsets their spacing; else `None`.
    pub period_s: Option<Real>,
    /// Largest spring force magnitude over the run [N].
    pub peak_spring_force_n: Real,
    /// Internal step [s].
    pub step_s: Real,
    /// Internal steps taken.
    pub steps: u64,
}

/// A drag run: rows at the output rate (from `t = 0` to the last multiple of 1/R ≤ T) and
/// its summary.
#[derive(Clone, Debug, PartialEq)]
pub struct DragRun {
    /// Rows at the output rate.
    pub rows: Vec<DragRow>,
    /// Slip onsets, period, peak spring force.
    pub summary: DragSummary,
}

/// Runs the spring-drag rig with `law` (reset first).
pub fn spring_drag(law: &mut dyn FrictionLaw, setup: &DragSetup) -> Result<DragRun, Error> {
    setup.validate()?;
    let DragSetup {
        normal_load_n,
        mass_kg,
        stiffness_n_per_m: spring,
        pull_velocity_m_s: pull,
        duration_s,
        output_rate_hz,
    } = *setup;
    let scales = probe_scales(law, normal_load_n);
    let h_max = dynamic_step_limit(&scales, mass_kg, spring).min(duration_s / MIN_STEPS_PER_RUN);
    let interval = 1.0 / output_rate_hz;
    let per_row = ((interval / h_max).ceil() as u64).max(1);
    let h = interval / per_row as Real;
    let intervals = (duration_s * output_rate_hz * (1.0 + 1e-12)).floor() as u64;
    let total = intervals.saturating_mul(per_row);
    if total > MAX_STEPS {
        return Err(ParamError::new(
            "duration_s",
            format!("would need {total} internal steps of {h:e} s (at most {MAX_STEPS}): shorten the run"),
        )
        .into());
    }
    law.reset();
    let direction = if pull >= 0.0 { 1.0 } else { -1.0 };
    let speed = pull.abs();
    let (mut x, mut v) = (0.0, 0.0);
    let mut rows = Vec::with_capacity(intervals.min(RESERVED_DRAG_ROWS) as usize + 1);
    let mut centering = Centering::new();
    let mut onsets = Vec::new();
    let mut armed = true;
    let mut peak: Real = 0.0;
    rows.push(DragRow {
        t_s: 0.0,
        x_m: 0.0,
        v_m_s: 0.0,
        spring_n: 0.0,
        friction_n: 0.0,
        state: law.state(),
    });
    let at_start = ContactInput {
        velocity_m_s: 0.0,
        normal_load_n,
        applied_force_n: 0.0,
        mass_kg,
        dt_s: h,
    };
    centering.row(
        0,
        || instantaneous(law, &at_start),
        |r, f| rows[r].friction_n = f,
    );
    let mut step_index: u64 = 0;
    for k in 1..=intervals {
        for _ in 0..per_row {
            let t = step_index as Real * h;
            let applied = spring * (pull * (t + 0.5 * h) - x - 0.5 * v * h);
            let input = ContactInput {
                velocity_m_s: v,
                normal_load_n,
                applied_force_n: applied,
                mass_kg,
                dt_s: h,
            };
            let out = law.step(&input);
            let v_next = out.velocity_after(&input);
            x += 0.5 * (v + v_next) * h;
            check_finite("state", t, &[x, v_next, out.friction_force_n])?;
            let (u, u_next) = (direction * v, direction * v_next);
            if armed && speed > 0.0 && u < speed && u_next >= speed {
                onsets.push(t + h * (speed - u) / (u_next - u));
                armed = false;
            }
            if u_next.abs() < STICK_VELOCITY_FRACTION * speed {
                armed = true;
            }
            v = v_next;
            step_index += 1;
            peak = peak.max((spring * (pull * step_index as Real * h - x)).abs());
            centering.step(out.friction_force_n, |r, f| rows[r].friction_n = f);
        }
        let t = k as Real * interval;
        rows.push(DragRow {
            t_s: t,
            x_m: x,
            v_m_s: v,
            spring_n: spring * (pull * t - x),
            friction_n: 0.0,
            state: law.state(),
        });
        let index = rows.len() - 1;
        centering.row(index, || 0.0, |r, f| rows[r].friction_n = f);
    }
    let end = ContactInput {
        velocity_m_s: v,
        normal_load_n,
        applied_force_n: spring * (pull * step_index as Real * h - x),
        mass_kg,
        dt_s: h,
    };
    centering.finish(instantaneous(law, &end), |r, f| rows[r].friction_n = f);
    let period_s = match onsets.len() {
        0 | 1 => None,
        2 => Some(onsets[1] - onsets[0]),
        n => Some((onsets[n - 1] - onsets[1]) / (n - 2) as Real),
    };
    Ok(DragRun {
        rows,
        summary: DragSummary {
            slip_onsets_s: onsets,
            period_s,
            peak_spring_force_n: peak,
            step_s: h,
            steps: step_index,
        },
    })
}
