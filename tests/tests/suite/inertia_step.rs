//! Inertia drive: the step against the stroke, the friction coefficient and the slider mass.

use crate::inertia_support;

use inertia_support::*;

/// With the slider stuck through the slow phase, the step is the stroke minus the slip of
/// the fast phase, `S/r − μd N T_f²/m` (the slider's momentum carries it through the fall).
#[test]
fn step_is_stroke_minus_fast_phase_slip() {
    for &f in &[500.0, 1000.0, 2000.0] {
        let (mu_d, m) = (0.2, 0.03);
        let s = stiff_open_loop(f, mu_d, m).measure(1.0, 3, 8);
        let ideal = ideal_step_m(STROKE_M, RISE, f, mu_d, PRELOAD_N, m);
        let tol = ideal_step_tolerance_m(f, mu_d, m);
        assert!(
            (s.mean_step_m - ideal).abs() <= tol,
            "f = {f} Hz: step {:.2} nm, ideal {:.2} nm, tolerance {:.2} nm",
            s.mean_step_m * 1e9,
            ideal * 1e9,
            tol * 1e9
        );
        // Every period alike (no sub-harmonic), within the same bound.
        assert!(
            s.max_step_m - s.min_step_m <= tol,
            "f = {f}: steps spread {:e}",
            s.max_step_m - s.min_step_m
        );
        // The element makes the full stroke at |u| = 1.
        assert!(
            (s.element_stroke_m - STROKE_M).abs() <= 0.01 * STROKE_M,
            "stroke {:e}",
            s.element_stroke_m
        );
        // Stuck for the slow phase less the 2 T_f of slip, i.e. 1 − 2(1 − r) of the period,
        // to within the element's settling (≈ 4.6/(ζ ω_e)) at the two ends of the fall.
        let omega_e = (STIFF_K_N_PER_M / STIFF_ELEMENT_KG).sqrt();
        let settle = 4.6 / (STIFF_ZETA * omega_e);
        let expected = 1.0 - 2.0 * (1.0 - RISE);
        assert!(
            (s.stuck_fraction - expected).abs() <= 2.0 * settle * f,
            "f = {f}: stuck {:.4}, expected {expected:.4}",
            s.stuck_fraction
        );
    }
}

/// A slower fall lets friction drag the slider back with the element: no step at all.
#[test]
fn a_fall_slower_than_the_slip_time_gives_no_step() {
    // f = 100 Hz: T_f = 1 ms, a_d T_f = 13 mm/s > S/T_r + S/T_f = 1.7 mm/s.
    let f = 100.0;
    assert_eq!(ideal_step_m(STROKE_M, RISE, f, 0.2, PRELOAD_N, 0.03), 0.0);
    let s = stiff_open_loop(f, 0.2, 0.03).measure(1.0, 1, 3);
    // What is left is the slip of the two corners of the fall, h-limited: far below 1 % of S.
    assert!(
        s.mean_step_m.abs() < 0.01 * STROKE_M,
        "step {:e}",
        s.mean_step_m
    );
}

/// The step falls with the friction coefficient, by N T_f²/m per unit μd.
#[test]
fn step_falls_with_friction_coefficient() {
    let (f, m) = (500.0, 0.03);
    let mut last = f64::INFINITY;
    for &mu_d in &[0.1, 0.2, 0.3] {
        let s = stiff_open_loop(f, mu_d, m).measure(1.0, 3, 6);
        let ideal = ideal_step_m(STROKE_M, RISE, f, mu_d, PRELOAD_N, m);
        assert!(
            (s.mean_step_m - ideal).abs() <= ideal_step_tolerance_m(f, mu_d, m),
            "μd = {mu_d}: {:e} vs {ideal:e}",
            s.mean_step_m
        );
        assert!(s.mean_step_m < last, "μd = {mu_d}: the step must fall");
        last = s.mean_step_m;
    }
}

/// While the slider sticks through the slow phase the step *rises* with its mass (the fall
/// drags a heavy slider back less, a_d = μd N/m).
#[test]
fn step_rises_with_mass_while_the_slider_sticks() {
    let (f, mu_d) = (500.0, 0.2);
    let mut last = f64::NEG_INFINITY;
    for &m in &[0.02, 0.03, 0.05, 0.1] {
        let s = stiff_open_loop(f, mu_d, m).measure(1.0, 3, 6);
        let ideal = ideal_step_m(STROKE_M, RISE, f, mu_d, PRELOAD_N, m);
        assert!(
            (s.mean_step_m - ideal).abs() <= ideal_step_tolerance_m(f, mu_d, m),
            "m = {m}: {:e} vs {ideal:e}",
            s.mean_step_m
        );
        assert!(s.mean_step_m > last, "m = {m}: the step must rise");
        last = s.mean_step_m;
    }
}

/// From rest the slider first has to be dragged up to the ramp speed v_r = S f/r by kinetic
/// friction (a_d = μd N/m): it lags the element by v_r²/(2 a_d) when it catches up, so the
/// first step is the steady one minus v_r² m/(2 μd N) and falls with mass (valid while
/// the catch-up v_r/a_d ends within the first half-rise r/(2f)).
#[test]
fn first_step_falls_with_mass() {
    let (f, mu_d) = (1000.0, 0.2);
    let v_r = STROKE_M * f / RISE;
    let omega_e = (STIFF_K_N_PER_M / STIFF_ELEMENT_KG).sqrt();
    let tau = 2.0 * STIFF_ZETA / omega_e;
    let mut last = f64::INFINITY;
    for &m in &[0.03, 0.06, 0.1] {
        let a_d = mu_d * PRELOAD_N / m;
        assert!(
            v_r / a_d < RISE / (2.0 * f),
            "catch-up must end within the first half-rise"
        );
        let s = stiff_open_loop(f, mu_d, m).measure(1.0, 0, 3);
        let expected =
            ideal_step_m(STROKE_M, RISE, f, mu_d, PRELOAD_N, m) - v_r * v_r / (2.0 * a_d);
        // The steady-step bound, plus the element's start-up lag τ at the ramp speed.
        let tol = ideal_step_tolerance_m(f, mu_d, m) + v_r * tau;
        assert!(
            (s.first_step_m - expected).abs() <= tol,
            "m = {m}: first step {:.2} nm, expected {:.2} nm ± {:.2}",
            s.first_step_m * 1e9,
            expected * 1e9,
            tol * 1e9
        );
        assert!(
            s.first_step_m < last,
            "m = {m}: the first step must fall with mass"
        );
        last = s.first_step_m;
    }
}

/// The inverted sawtooth of a negative effort steps the other way, by the same amount (the
/// model is symmetric: Coulomb contact, no guide, no gravity).
#[test]
fn negative_effort_reverses_the_step() {
    let ol = stage_open_loop(2000.0);
    for &u in &[0.3, 1.0] {
        let fwd = ol.measure(u, 3, 6).mean_step_m;
        let back = ol.measure(-u, 3, 6).mean_step_m;
        assert!(fwd > 0.0);
        assert!(
            (fwd + back).abs() <= 1e-9 * fwd.abs() + 1e-15,
            "u = {u}: {fwd:e} vs {back:e}"
        );
    }
}

/// Steps grow with the effort above the dead zone |u| S/r > a_d T_f² (no step below it).
#[test]
fn step_grows_with_effort_above_the_dead_zone() {
    let (f, mu_d, m) = (500.0, 0.2, 0.03);
    let ol = stiff_open_loop(f, mu_d, m);
    let a_d = mu_d * PRELOAD_N / m;
    let t_f = (1.0 - RISE) / f;
    let dead = a_d * t_f * t_f * RISE / STROKE_M;
    let below = ol.measure(0.5 * dead, 2, 4).mean_step_m;
    assert!(
        below.abs() < 0.01 * 0.5 * dead * STROKE_M,
        "below the dead zone: {below:e}"
    );
    let mut last = 0.0;
    for &u in &[0.5, 0.75, 1.0] {
        let s = ol.measure(u, 3, 6).mean_step_m;
        let ideal = ideal_step_m(u * STROKE_M, RISE, f, mu_d, PRELOAD_N, m);
        assert!(
            (s - ideal).abs() <= ideal_step_tolerance_m(f, mu_d, m),
            "u = {u}: {s:e} vs {ideal:e}"
        );
        assert!(s > last);
        last = s;
    }
}
