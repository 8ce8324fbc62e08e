//! Presliding (Canudas de Wit et al. 1995): the Table I LuGre contact under a force ramped
//! to 0.95 F_s and back (then to −0.95 F_s and back). The mass never breaks away, its
//! displacement is hysteretic, and the laboratory's positions agree with an independent RK4
//! integration within 2 %.
use crate::friction_reference;

use friction_reference::{TABLE_I, TABLE_I_TOML, mass};
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::load::law_from_toml;

const PEAK_FRACTION: f64 = 0.95; // of F_s (Canudas de Wit 1995, presliding experiment)
const RAMP_S: f64 = 2.0;
const ROW_S: f64 = 1e-3;

/// 0 → +0.95 F_s → 0 → −0.95 F_s → 0, each leg RAMP_S long.
fn applied(t: f64) -> f64 {
    let peak = PEAK_FRACTION * TABLE_I.fs;
    let leg = (t / RAMP_S).floor() as i64;
    let s = t / RAMP_S - leg as f64;
    match leg {
        0 => peak * s,
        1 => peak * (1.0 - s),
        2 => -peak * s,
        3 => -peak * (1.0 - s),
        _ => 0.0,
    }
}

#[test]
fn presliding_positions_match_rk4_within_two_percent() {
    let rows = (4.0 * RAMP_S / ROW_S).round() as usize;
    let trace: Vec<TracePoint> = (0..=rows)
        .map(|i| i as f64 * ROW_S)
        .map(|t| TracePoint {
            t_s: t,
            value: applied(t),
        })
        .collect();
    let mut law = law_from_toml(TABLE_I_TOML, "lugre-canudas.toml").expect("Table I law");
    let run = lab::imposed_force(&mut *law, 1.0, TABLE_I.m, &trace).expect("force run");

    let reference = |h: f64| {
        let per_row = (ROW_S / h).round() as usize;
        let mut xs = Vec::new();
        let mut step = 0usize;
        mass(
            &TABLE_I,
            |t, _| applied(t),
            h,
            rows * per_row,
            |_, s| {
                if step.is_multiple_of(per_row) {
                    xs.push(s.x);
                }
                step += 1;
            },
        );
        xs
    };
    let x_ref = reference(1e-6);
    let x_check = reference(2e-6);
    let scale = x_ref.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let reference_error = x_ref
        .iter()
        .zip(&x_check)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    assert!(
        reference_error < 1e-6,
        "reference not converged: {reference_error}"
    );

    let worst = run
        .rows
        .iter()
        .zip(&x_ref)
        .fold(0.0f64, |m, (row, x)| m.max((row.x_m - x).abs()))
        / scale;
    let at = |t: f64| (t / ROW_S).round() as usize;
    println!(
        "presliding: peak |x| {scale:.4e} m, x at +0.95 F_s {:.4e} m (ref {:.4e}), after the first return {:.4e} m (ref {:.4e}); max |dx| / peak = {worst:.3e}; internal step {:.3e} s",
        run.rows[at(RAMP_S)].x_m,
        x_ref[at(RAMP_S)],
        run.rows[at(2.0 * RAMP_S)].x_m,
        x_ref[at(2.0 * RAMP_S)],
        run.step_s
    );
    assert!(
        worst < 0.02,
        "position error {worst} of the peak displacement"
    );
    // Presliding, not sliding: the displacement stays within a few bristle deflections
    // (F_s/σ0 = 15 µm) and a permanent offset remains after the first return (hysteresis).
    assert!(
        scale < 5.0 * TABLE_I.fs / TABLE_I.sigma0,
        "broke away: peak {scale} m"
    );
    assert!(x_ref[at(2.0 * RAMP_S)] > 0.05 * scale, "no hysteresis");
}
