//! The targets (the paper's measurements, MODEL.md §7) as rules over the rows of
//! [`super::Results`]. A target is decided only when its rows were run.
//!
//! Every error is the steady-state one (mean over the seeds for constant velocity). A target
//! is `fitted` when the controller was calibrated on its data (the paper's single-source
//! numbers, `tools/fit_controller.py`) and `predicted` otherwise: only predictions are
//! evidence.
//!
//! | target | role | rule |
//! |---|---|---|
//! | single-source ≈ 20 nm at 0.001, ≈ 500 nm at 0.025 mm/s | fitted | within a factor 3: p/3 ≤ e ≤ 3p |
//! | single-source > 1000 nm at 0.1 mm/s | fitted | within a factor 3 of "> 1000": e ≥ 1000/3 nm |
//! | single-source ω0 ≈ 150, ≈ 350 rad/s at 0.2, 0.6 mm/s | fitted | within a factor 1.5 |
//! | DSDF at 0.001, 0.025, 0.1, 1 mm/s | predicted | max error < 10 nm |
//! | single-source against DSDF at 0.025, 0.1 mm/s | predicted | e_single ≥ 10 × e_DSDF |
//! | sine reversal error, 1 mm and 0.1 mm | predicted | e_single ≥ 5 × e_DSDF (needs ≥ 1 reversal in both) |
//! | noise at 0.2 and 0.6 mm/s | predicted | L_single − L_DSDF ≥ 20 dB |
//! | the advantage over the sensitivity spread | predicted | ≥ 10× at ≥ 80 % of its points |
//! | the advantage under every friction law | predicted | ≥ 10× at every point of the `friction_law` rows |
//!
//! On a stage of several axes each axis is judged on its own rows; the first axis keeps the
//! plain ids, the others' ids end in `_on_<axis>`.

use super::{Drive, Numbers, Results, Verdict, num};
use resodrive_core::Real;
use serde::{Deserialize, Serialize};

/// Whether the controller was fitted to a target's data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The gains were calibrated on this number (single-source data): not evidence.
    Fitted,
    /// Nothing was tuned on it: a prediction.
    Predicted,
}

impl Role {
    /// `fitted` or `predicted`.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Fitted => "fitted",
            Role::Predicted => "predicted",
        }
    }
}

/// The ratio by which ω0 may miss the paper's and still count as matched (fitted targets).
pub const OMEGA0_FACTOR: Real = 1.5;

/// The share of the sensitivity points at which the advantage must be ≥ 10×.
pub const SENSITIVITY_SHARE: Real = 0.8;

/// One target, decided.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Stable identifier (`dsdf_below_10nm_at_0.025mm_s`).
    pub id: String,
    /// The axis whose rows decide it.
    pub axis: String,
    /// `fitted` or `predicted`.
    pub role: Role,
    /// What the paper reports, for people.
    pub paper: String,
    /// The rule, for people.
    pub rule: String,
    /// What the simulation gave, for people.
    pub simulation: String,
    /// Whether the numbers satisfy the rule.
    pub pass: bool,
    /// `meets` iff `pass`.
    pub verdict: Verdict,
    /// The numbers the rule was applied to.
    pub numbers: Numbers,
}

/// `a / b`, `None` when `b` is 0 (never inf or NaN).
pub fn ratio(a: Real, b: Real) -> Option<Real> {
    let r = a / b;
    (b != 0.0 && r.is_finite()).then_some(r)
}

/// `a ≥ factor × b` (true for `b` = 0 and `a` ≥ 0).
pub fn at_least_times(a: Real, b: Real, factor: Real) -> bool {
    a >= factor * b
}

/// The rule of one constant-velocity row and its verdict on `max_abs_error_nm`.
pub fn constant_velocity_rule(
    drive: &Drive,
    paper: Option<(Real, &str)>,
    max_abs_error_nm: Real,
) -> (String, Verdict) {
    match (drive, paper) {
        (_, None) => ("no paper value".into(), Verdict::NoTarget),
        (_, Some((p, "<"))) => (
            format!("< {} nm", num(p)),
            Verdict::of(max_abs_error_nm < p),
        ),
        (_, Some((p, ">"))) => (
            format!("> {} nm within a factor 3: ≥ {:.0} nm", num(p), p / 3.0),
            Verdict::of(max_abs_error_nm >= p / 3.0),
        ),
        (_, Some((p, _))) => (
            format!(
                "≈ {} nm within a factor 3: {:.1}–{:.0} nm",
                num(p),
                p / 3.0,
                3.0 * p
            ),
            Verdict::of(max_abs_error_nm >= p / 3.0 && max_abs_error_nm <= 3.0 * p),
        ),
    }
}

fn numbers(pairs: &[(&str, Real)]) -> Numbers {
    pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

/// A predicted target that single-source's error is at least `factor` × DSDF's:
/// `quantity` is its name in the rule and its key in the numbers (`single_source_KEY`,
/// `dsdf_KEY` [nm], and their `ratio`).
fn single_source_times_dsdf(
    axis: &str,
    id: String,
    paper: String,
    quantity: (&str, &str),
    single_nm: Real,
    dsdf_nm: Real,
    factor: Real,
) -> Target {
    let (name, key) = quantity;
    let mut n = numbers(&[
        (&format!("single_source_{key}"), single_nm),
        (&format!("dsdf_{key}"), dsdf_nm),
    ]);
    let r = ratio(single_nm, dsdf_nm);
    if let Some(r) = r {
        n.insert("ratio".into(), r);
    }
    target(
        axis,
        Role::Predicted,
        id,
        paper,
        format!("single-source {name} ≥ {factor} × DSDF {name}"),
        format!(
            "{single_nm:.1} nm against {dsdf_nm:.1} nm ({})",
            r.map_or("DSDF error 0".into(), |r| format!("×{r:.2}"))
        ),
        at_least_times(single_nm, dsdf_nm, factor),
        n,
    )
}

#[allow(clippy::too_many_arguments)]
fn target(
    axis: &str,
    role: Role,
    id: String,
    paper: String,
    rule: String,
    simulation: String,
    pass: bool,
    numbers: Numbers,
) -> Target {
    Target {
        id,
        axis: axis.to_string(),
        role,
        paper,
        rule,
        simulation,
        pass,
        verdict: Verdict::of(pass),
        numbers,
    }
}

/// Every target the rows of `results` can decide, in the order, axis by axis.
pub fn evaluate(results: &Results) -> Vec<Target> {
    let mut out = Vec::new();
    let mut axes = results.meta.axes.clone();
    if axes.is_empty() {
        axes.push(results.meta.axis.clone());
    }
    for axis in &axes {
        let first = *axis == results.meta.axis;
        let start = out.len();
        evaluate_axis(results, axis, &mut out);
        if !first {
            for t in &mut out[start..] {
                t.id = format!("{}_on_{axis}", t.id);
            }
        }
    }
    if let Some(t) = sensitivity_target(results) {
        out.push(t);
    }
    if let Some(t) = friction_law_target(results) {
        out.push(t);
    }
    out
}

/// The advantage ≥ 10× at every point of the sensitivity table's friction-law rows: the
/// claim a user who swaps the friction law relies on, judged apart from the share over the
/// whole spread (which a failing law can pass under).
fn friction_law_target(results: &Results) -> Option<Target> {
    let rows: Vec<_> = results
        .sensitivity
        .iter()
        .filter(|r| r.parameter == "friction_law")
        .collect();
    if rows.is_empty() {
        return None;
    }
    let held = rows.iter().filter(|r| r.meets_10x).count();
    let each: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{} at {} mm/s ×{}",
                r.label,
                num(r.velocity_mm_s),
                r.advantage.map_or("∞".to_string(), |a| format!("{a:.2}"))
            )
        })
        .collect();
    Some(target(
        &results.meta.axis,
        Role::Predicted,
        "dsdf_advantage_10x_under_every_friction_law".into(),
        "the DSDF advantage survives the friction law a user picks".into(),
        "single-source ≥ 10 × DSDF at every friction-law point of the sensitivity table".into(),
        format!("{held} of {} points: {}", rows.len(), each.join(", ")),
        held == rows.len(),
        numbers(&[
            ("points", rows.len() as Real),
            ("points_at_10x", held as Real),
        ]),
    ))
}

/// The advantage ≥ 10× at ≥ 80 % of the sensitivity points (every velocity of every point).
fn sensitivity_target(results: &Results) -> Option<Target> {
    let rows = &results.sensitivity;
    if rows.is_empty() {
        return None;
    }
    let held = rows.iter().filter(|r| r.meets_10x).count();
    let share = held as Real / rows.len() as Real;
    let failing: Vec<String> = rows
        .iter()
        .filter(|r| !r.meets_10x)
        .map(|r| format!("{} at {} mm/s", r.label, num(r.velocity_mm_s)))
        .collect();
    Some(target(
        &results.meta.axis,
        Role::Predicted,
        "dsdf_advantage_10x_at_80pct_of_the_spread".into(),
        "the DSDF advantage is a property of the drive, not of one parameter set".into(),
        format!(
            "single-source ≥ 10 × DSDF at ≥ {:.0} % of the sensitivity points",
            SENSITIVITY_SHARE * 100.0
        ),
        format!(
            "{held} of {} points ({:.0} %){}",
            rows.len(),
            share * 100.0,
            if failing.is_empty() {
                String::new()
            } else {
                format!("; below 10×: {}", failing.join(", "))
            }
        ),
        share >= SENSITIVITY_SHARE,
        numbers(&[
            ("points", rows.len() as Real),
            ("points_at_10x", held as Real),
            ("share", share),
        ]),
    ))
}

/// `value` of each row of `rows`, in row order with consecutive repeats dropped (each
/// experiment lists its rows case by case, one per drive).
fn case_values<R>(rows: impl Iterator<Item = R>, value: impl Fn(R) -> Real) -> Vec<Real> {
    let mut values: Vec<Real> = rows.map(value).collect();
    values.dedup();
    values
}

fn evaluate_axis(results: &Results, axis: &str, out: &mut Vec<Target>) {
    let cv = |v: Real, d: Drive| {
        results
            .constant_velocity
            .iter()
            .find(|r| r.axis == axis && r.velocity_mm_s == v && r.drive == d)
    };
    let velocities = case_values(
        results.constant_velocity.iter().filter(|r| r.axis == axis),
        |r| r.velocity_mm_s,
    );
    for &v in &velocities {
        if let Some(r) = cv(v, Drive::dsdf()) {
            out.push(target(
                axis,
                Role::Predicted,
                format!("dsdf_below_10nm_at_{}mm_s", num(v)),
                format!("DSDF < 10 nm at {} mm/s", num(v)),
                "DSDF max error < 10 nm".into(),
                format!("DSDF {:.1} nm", r.max_abs_error_nm),
                r.max_abs_error_nm < 10.0,
                numbers(&[("dsdf_max_abs_error_nm", r.max_abs_error_nm)]),
            ));
        }
    }
    for &v in &velocities {
        if let Some(r) = cv(v, Drive::single_source())
            && let (Some(p), Some(rel)) = (r.paper_nm, r.paper_relation.as_deref())
        {
            let (rule, verdict) =
                constant_velocity_rule(&Drive::single_source(), Some((p, rel)), r.max_abs_error_nm);
            out.push(target(
                axis,
                Role::Fitted,
                format!("single_source_matches_paper_at_{}mm_s", num(v)),
                format!("single-source {rel} {} nm at {} mm/s", num(p), num(v)),
                format!("single-source max error {rule}"),
                format!("single-source {:.1} nm", r.max_abs_error_nm),
                verdict == Verdict::Meets,
                numbers(&[
                    ("single_source_max_abs_error_nm", r.max_abs_error_nm),
                    ("paper_nm", p),
                ]),
            ));
        }
    }
    for v in [0.025, 0.1] {
        if let (Some(s), Some(d)) = (cv(v, Drive::single_source()), cv(v, Drive::dsdf())) {
            out.push(single_source_times_dsdf(
                axis,
                format!("single_source_10x_worse_at_{}mm_s", num(v)),
                format!(
                    "single-source one to two orders of magnitude worse than DSDF at {} mm/s",
                    num(v)
                ),
                ("max error", "max_abs_error_nm"),
                s.max_abs_error_nm,
                d.max_abs_error_nm,
                10.0,
            ));
        }
    }
    let amplitudes = case_values(results.sine.iter().filter(|r| r.axis == axis), |r| {
        r.amplitude_mm
    });
    for a in amplitudes {
        let row = |d: Drive| {
            results
                .sine
                .iter()
                .find(|r| r.axis == axis && r.amplitude_mm == a && r.drive == d)
        };
        if let (Some(s), Some(d)) = (row(Drive::single_source()), row(Drive::dsdf()))
            && s.reversals > 0
            && d.reversals > 0
        {
            out.push(single_source_times_dsdf(
                axis,
                format!("sine_reversal_5x_smaller_with_dsdf_at_{}mm", num(a)),
                format!(
                    "{} mm sine: single-source discontinuous at each reversal, DSDF continuous",
                    num(a)
                ),
                ("reversal error", "reversal_error_nm"),
                s.reversal_error_nm,
                d.reversal_error_nm,
                5.0,
            ));
        }
    }
    let noise_v = case_values(results.noise.iter().filter(|r| r.axis == axis), |r| {
        r.velocity_mm_s
    });
    let noise_row = |v: Real, d: Drive| {
        results
            .noise
            .iter()
            .find(|r| r.axis == axis && r.velocity_mm_s == v && r.drive == d)
    };
    // ω0 first: fitted.
    for &v in &noise_v {
        if let Some(s) = noise_row(v, Drive::single_source())
            && let Some(p) = s.paper_dominant_rad_s
        {
            let w = s.stick_slip_rad_s.unwrap_or(0.0);
            let pass = w >= p / OMEGA0_FACTOR && w <= p * OMEGA0_FACTOR;
            let mut n = numbers(&[("paper_rad_s", p)]);
            if let Some(w) = s.stick_slip_rad_s {
                n.insert("single_source_stick_slip_rad_s".into(), w);
            }
            if let Some(f) = s.friction_fundamental_rad_s {
                n.insert("single_source_friction_fundamental_rad_s".into(), f);
            }
            out.push(target(
                axis,
                Role::Fitted,
                format!("single_source_omega0_at_{}mm_s", num(v)),
                format!("ω0 ≈ {p:.0} rad/s at {} mm/s (Sec. II-D)", num(v)),
                format!(
                    "single-source stick→slip rate within a factor {OMEGA0_FACTOR} of {p:.0} rad/s"
                ),
                s.stick_slip_rad_s.map_or("no stick-slip".into(), |w| {
                    format!(
                        "{w:.0} rad/s (friction fundamental {})",
                        s.friction_fundamental_rad_s
                            .map_or("—".into(), |f| format!("{f:.0} rad/s"))
                    )
                }),
                pass,
                n,
            ));
        }
    }
    for v in noise_v {
        let row = |d: Drive| noise_row(v, d);
        if let (Some(s), Some(d)) = (row(Drive::single_source()), row(Drive::dsdf())) {
            let diff = s.noise_level_db - d.noise_level_db;
            out.push(target(
                axis,
                Role::Predicted,
                format!("single_source_20db_louder_at_{}mm_s", num(v)),
                format!(
                    "single-source audibly noisy at {} mm/s, DSDF silent",
                    num(v)
                ),
                "single-source A-weighted level ≥ DSDF + 20 dB".into(),
                format!(
                    "{:.1} dB against {:.1} dB ({diff:+.1} dB)",
                    s.noise_level_db, d.noise_level_db
                ),
                diff >= 20.0,
                numbers(&[
                    ("single_source_noise_level_db", s.noise_level_db),
                    ("dsdf_noise_level_db", d.noise_level_db),
                    ("difference_db", diff),
                ]),
            ));
        }
    }
}

/// What was tried against a target that misses, and why it still misses: the report prints
/// it under each missed target. The runs behind each sentence, with their commands and
/// numbers, are in docs/reproduction.md ("Model changes tried").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MissNote {
    /// The model changes and fits tried against it.
    pub tried: &'static str,
    /// The mechanism the runs show behind the miss.
    pub why: &'static str,
}

/// The model changes of the issue, by the stage keys that select them, for [`MissNote`]s.
const TRIED_ALL: &str = "the model changes (a) f2 as a tangential dither, (b) friction falling with slip speed, (c) the rocking feeding the normal load, (d) a dead-band feed-forward: each evaluated on the fitted preset, none kept (section \"Model changes tried\")";

/// The [`MissNote`] of a target id (a stacked axis' `_on_<axis>` suffix is ignored), `None`
/// for an id no rule of [`evaluate`] makes.
pub fn miss_note(id: &str) -> Option<MissNote> {
    let fit = "the controller fit (`tools/fit_controller.py`, single-source data only)";
    let note = if id.starts_with("dsdf_below_10nm_at_") {
        MissNote {
            tried: TRIED_ALL,
            why: "above ≈ 0.2 mm/s the fitted gains sit on their floor (`min_gain_scale`), a soft loop, and the tip's friction scatter passes under the carriage at v/L (1 mm/s over the 100 µm correlation length: 10 Hz), where that loop rejects it least (with scatter 0 DSDF tracks 1 mm/s to ≈ 1 nm); the floor is fixed by the single-source ω0 at 0.6 mm/s, a fitted target, so it cannot be stiffened for DSDF. (a) and (c) raise DSDF's error there (c: the rocking swings while the slider slips and modulates the load at ω_n). On a 0.7–0.8 kg moving mass DSDF at 0.025 mm/s has a limit cycle of the fitted loop instead (the XY preset's x axis)",
        }
    } else if id.starts_with("single_source_matches_paper_at_")
        || id.starts_with("single_source_omega0_at_")
    {
        MissNote {
            tried: fit,
            why: "a fitted target misses only on a stage other than the one fitted (another moving mass, friction or set of gains, or an override): refit there with `tools/fit_controller.py`",
        }
    } else if id.starts_with("single_source_10x_worse_at_") {
        MissNote {
            tried: TRIED_ALL,
            why: "the ratio falls where DSDF's own error rises (see the DSDF rows) or where single-source stops stick-slipping: in this model its stick-slip is the mode envelope's lag (τ = 2Q/ω) inside the Coulomb dead zone, gone with ideal modes, with LuGre's presliding spring or with a Stribeck v_s above the commanded speed",
        }
    } else if id.starts_with("sine_reversal_5x_smaller_with_dsdf_at_") {
        MissNote {
            tried: TRIED_ALL,
            why: "both drives lag the sine by 1–2 µm at its reversals: the fitted floor makes the loop soft at the sine's speeds, and in the carrier-averaged contact DSDF keeps a dead zone (breakaway at effort ≈ 0.41) that the integrator must swing through at every reversal. (a)'s dither averages to zero over each servo-rate beat, so the servo-scale breakaway stays; (c) acts only while the slider slips (stuck, the net tip force and so the rocking moment are zero), not in the stuck reversal; (d) near the breakaway effort makes DSDF limit-cycle at 0.1 mm/s. What the paper's continuous DSDF reversal needs is a contact in which the fast tangential dither lowers the servo-scale breakaway itself (friction averaged over the dither), which the averaged Coulomb contact lacks",
        }
    } else if id.starts_with("single_source_20db_louder_at_") {
        MissNote {
            tried: TRIED_ALL,
            why: "the hum is single-source's stick-slip rocking the vibrator near ω_n; the level gap closes where single-source stops stick-slipping or DSDF starts (see the constant-velocity rows)",
        }
    } else if id == "dsdf_advantage_10x_at_80pct_of_the_spread"
        || id == "dsdf_advantage_10x_under_every_friction_law"
    {
        MissNote {
            tried: TRIED_ALL,
            why: "the points below 10× are the friction-law and ideal-mode rows and the largest μs: with Stribeck's v_s = 1 mm/s the friction at 0.025 mm/s stays at the static level (no μs→μd jump: single-source does not stick-slip) and at 0.1 mm/s DSDF itself stick-slips on the falling curve through its dead zone; LuGre's bristle turns a stick into a 1e7 N/m spring the loop servoes through (single-source does not stick-slip); ideal modes (Q ×0) remove the envelope lag behind single-source's stick-slip; μs 0.35 widens DSDF's dead zone until it stick-slips at 0.1 mm/s. The advantage this model shows is a property of its Coulomb dead zone with mode lag, not yet of the drive under any friction law",
        }
    } else {
        return None;
    };
    Some(note)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::{CV_VELOCITIES_MM_S, SINES};

    /// Every target id the rules make, on the first axis and on a stacked one (the
    /// sensitivity target is decided once, without an axis suffix), has its note.
    #[test]
    fn every_target_has_a_miss_note() {
        let mut ids = Vec::new();
        for v in CV_VELOCITIES_MM_S {
            ids.push(format!("dsdf_below_10nm_at_{}mm_s", num(v)));
            ids.push(format!("single_source_matches_paper_at_{}mm_s", num(v)));
            ids.push(format!("single_source_10x_worse_at_{}mm_s", num(v)));
        }
        for s in SINES {
            ids.push(format!(
                "sine_reversal_5x_smaller_with_dsdf_at_{}mm",
                num(s.amplitude_mm)
            ));
        }
        for v in [0.2, 0.6] {
            ids.push(format!("single_source_omega0_at_{}mm_s", num(v)));
            ids.push(format!("single_source_20db_louder_at_{}mm_s", num(v)));
        }
        for id in ids.clone() {
            ids.push(format!("{id}_on_y"));
        }
        ids.push("dsdf_advantage_10x_at_80pct_of_the_spread".to_string());
        ids.push("dsdf_advantage_10x_under_every_friction_law".to_string());
        for id in &ids {
            let note = miss_note(id).unwrap_or_else(|| panic!("no note for {id}"));
            assert!(!note.tried.is_empty() && !note.why.is_empty(), "{id}");
        }
        assert_eq!(miss_note("not_a_target"), None);
    }
}
