//! Frictional lag (Canudas de Wit et al. 1995): the Table I LuGre contact driven at
//! v(t) = 1e-3 (cos ωt + 1.5) m/s, ω = 1, 10, 25 rad/s. The laboratory's forces agree with an
//! independent RK4 integration within 0.2 %, and the width between the rising- and the
//! falling-velocity branches within 5 %.
use crate::friction_reference;

use friction_reference::{TABLE_I, TABLE_I_TOML, imposed_velocity};
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::load::law_from_toml;
use std::f64::consts::{PI, TAU};

const SAMPLES_PER_PERIOD: usize = 4000;

/// v(t) = 1e-3 (cos ωt + 1.5) m/s (Canudas de Wit 1995, frictional-lag experiment).
fn velocity(omega: f64, t: f64) -> f64 {
    1e-3 * ((omega * t).cos() + 1.5)
}

#[test]
fn frictional_lag_matches_rk4() {
    let mut law = law_from_toml(TABLE_I_TOML, "lugre-canudas.toml").expect("Table I law");
    for omega in [1.0, 10.0, 25.0] {
        let period = TAU / omega;
        let dt = period / SAMPLES_PER_PERIOD as f64;
        // Two periods: the first lets the bristles forget the relaxed start.
        let times: Vec<f64> = (0..=2 * SAMPLES_PER_PERIOD)
            .map(|i| i as f64 * dt)
            .collect();
        let trace: Vec<TracePoint> = times
            .iter()
            .map(|&t| TracePoint {
                t_s: t,
                value: velocity(omega, t),
            })
            .collect();
        let run = lab::imposed_velocity(&mut *law, 1.0, &trace).expect("velocity run");

        let reference =
            imposed_velocity(&TABLE_I, |t| velocity(omega, t), &times, period / 40_000.0);
        let check = imposed_velocity(&TABLE_I, |t| velocity(omega, t), &times, period / 20_000.0);
        let reference_error = reference
            .iter()
            .zip(&check)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / a.abs()));
        assert!(
            reference_error < 1e-7,
            "reference not converged: {reference_error}"
        );

        // Second period only.
        let worst = run.rows[SAMPLES_PER_PERIOD..]
            .iter()
            .zip(&reference[SAMPLES_PER_PERIOD..])
            .fold(0.0f64, |m, (row, f)| {
                m.max((row.friction_n - f).abs() / f.abs())
            });

        // Branch width at the mid velocity 1.5e-3 m/s: falling at ωt = 2π + π/2, rising at 2π + 3π/2.
        let falling = SAMPLES_PER_PERIOD + SAMPLES_PER_PERIOD / 4;
        let rising = SAMPLES_PER_PERIOD + 3 * SAMPLES_PER_PERIOD / 4;
        assert!((omega * times[falling] - (TAU + PI / 2.0)).abs() < 1e-9);
        let width_lab = run.rows[rising].friction_n - run.rows[falling].friction_n;
        let width_ref = reference[rising] - reference[falling];
        let width_error = (width_lab - width_ref).abs() / width_ref.abs();
        println!(
            "frictional lag ω = {omega} rad/s: max force error {:.3e} (relative); branch width at 1.5 mm/s lab {width_lab:.6} N ref {width_ref:.6} N (error {:.3e}); internal step {:.3e} s",
            worst, width_error, run.step_s
        );
        assert!(worst < 2e-3, "ω = {omega}: force error {worst}");
        assert!(width_error < 0.05, "ω = {omega}: width error {width_error}");
        // The lag is real: the branches differ (increasing with ω in Canudas de Wit's Fig. 3).
        assert!(
            width_ref.abs() > 1e-3,
            "ω = {omega}: no hysteresis, width {width_ref}"
        );
    }
}
