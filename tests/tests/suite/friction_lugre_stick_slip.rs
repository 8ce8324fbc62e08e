//! Stick-slip of a mass pulled through a 2 N/m spring at 0.1 m/s on the Table I LuGre
//! contact (Canudas de Wit et al. 1995): the laboratory's slip onsets, period, peak spring
//! force and positions agree within 1 % with an independent RK4 integration.
use crate::friction_reference;

use friction_reference::{TABLE_I, TABLE_I_TOML, mass};
use resodrive::friction::lab::{self, DragSetup, STICK_VELOCITY_FRACTION};
use resodrive::friction::load::law_from_toml;

const SPRING_N_PER_M: f64 = 2.0; // Canudas de Wit 1995, stick-slip experiment
const PULL_M_S: f64 = 0.1; // Canudas de Wit 1995, stick-slip experiment
const DURATION_S: f64 = 30.0; // four slips (onsets near 7.6, 14.0, 20.4, 26.7 s)
const ROW_S: f64 = 1e-3;

struct Reference {
    x_rows: Vec<f64>,
    onsets: Vec<f64>,
    peak_spring_n: f64,
}

/// RK4 at step `h`; rows every millisecond; onsets where v rises through V after a stick.
fn reference(h: f64) -> Reference {
    let per_row = (ROW_S / h).round() as usize;
    let n = (DURATION_S / h).round() as usize;
    let mut x_rows = Vec::new();
    let mut onsets = Vec::new();
    let (mut armed, mut last_v, mut last_t, mut peak) = (true, 0.0, 0.0, 0.0f64);
    let mut step = 0usize;
    mass(
        &TABLE_I,
        |t, x| SPRING_N_PER_M * (PULL_M_S * t - x),
        h,
        n,
        |t, s| {
            if step.is_multiple_of(per_row) {
                x_rows.push(s.x);
            }
            if armed && last_v < PULL_M_S && s.v >= PULL_M_S {
                onsets.push(last_t + (t - last_t) * (PULL_M_S - last_v) / (s.v - last_v));
                armed = false;
            }
            if s.v.abs() < STICK_VELOCITY_FRACTION * PULL_M_S {
                armed = true;
            }
            peak = peak.max((SPRING_N_PER_M * (PULL_M_S * t - s.x)).abs());
            last_v = s.v;
            last_t = t;
            step += 1;
        },
    );
    Reference {
        x_rows,
        onsets,
        peak_spring_n: peak,
    }
}

fn period(onsets: &[f64]) -> f64 {
    let n = onsets.len();
    (onsets[n - 1] - onsets[1]) / (n - 2) as f64
}

#[test]
fn stick_slip_matches_rk4_within_one_percent() {
    let reference_fine = reference(2.5e-6);
    let reference_coarse = reference(5e-6);
    // The reference is converged far below the tolerance.
    for (a, b) in reference_fine.onsets.iter().zip(&reference_coarse.onsets) {
        assert!(
            (a - b).abs() < 1e-5 * a,
            "reference not converged: onsets {a} vs {b}"
        );
    }
    let r = reference_fine;
    assert!(
        r.onsets.len() >= 4,
        "expected stick-slip, onsets {:?}",
        r.onsets
    );

    let mut law = law_from_toml(TABLE_I_TOML, "lugre-canudas.toml").expect("Table I law");
    let setup = DragSetup {
        normal_load_n: 1.0, // F_c = 1 N, F_s = 1.5 N (Table I)
        mass_kg: TABLE_I.m,
        stiffness_n_per_m: SPRING_N_PER_M,
        pull_velocity_m_s: PULL_M_S,
        duration_s: DURATION_S,
        output_rate_hz: 1.0 / ROW_S,
    };
    let run = lab::spring_drag(&mut *law, &setup).expect("drag run");
    let s = &run.summary;
    assert_eq!(
        s.slip_onsets_s.len(),
        r.onsets.len(),
        "onsets {:?} vs {:?}",
        s.slip_onsets_s,
        r.onsets
    );

    let mut worst_onset: f64 = 0.0;
    for (lab_t, ref_t) in s.slip_onsets_s.iter().zip(&r.onsets) {
        worst_onset = worst_onset.max((lab_t - ref_t).abs() / ref_t);
    }
    let period_ref = period(&r.onsets);
    let period_lab = s.period_s.expect("a period");
    let period_error = (period_lab - period_ref).abs() / period_ref;
    let peak_error = (s.peak_spring_force_n - r.peak_spring_n).abs() / r.peak_spring_n;

    assert_eq!(run.rows.len(), r.x_rows.len());
    let x_scale = r.x_rows.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let lag: Vec<f64> = r
        .x_rows
        .iter()
        .enumerate()
        .map(|(i, x)| x - PULL_M_S * i as f64 * ROW_S)
        .collect();
    let lag_span = lag.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
        - lag.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    let x_error = run
        .rows
        .iter()
        .zip(&r.x_rows)
        .fold(0.0f64, |m, (row, x)| m.max((row.x_m - x).abs()));

    println!(
        "stick-slip: onsets lab {:?} ref {:?}; worst onset error {worst_onset:.3e}; period lab {period_lab:.6} s ref {period_ref:.6} s (error {period_error:.3e}); \
         peak spring lab {:.6} N ref {:.6} N (error {peak_error:.3e}); positions: max |dx| {x_error:.3e} m = {:.3e} of max|x| {x_scale:.3} m, {:.3e} of the stick-slip span {lag_span:.4} m; internal step {:.3e} s",
        s.slip_onsets_s,
        r.onsets,
        s.peak_spring_force_n,
        r.peak_spring_n,
        x_error / x_scale,
        x_error / lag_span,
        s.step_s
    );
    assert!(worst_onset < 0.01, "slip onset error {worst_onset}");
    assert!(period_error < 0.01, "period error {period_error}");
    assert!(peak_error < 0.01, "peak spring force error {peak_error}");
    assert!(
        x_error < 0.01 * lag_span,
        "position error {x_error} m vs span {lag_span} m"
    );
}
