//! Inertia drive: step size against sawtooth frequency, and the backward motion at high
//! frequency.

use crate::inertia_support;

use inertia_support::*;
use resodrive::core::{Real, WaveShape};
use resodrive::plugins::inertia_drive::OpenLoop;

/// Steady-state element velocity samples (uniform in time, one period) when the slider
/// slides at the constant velocity `slider_m_s` and the contact pushes the element with
/// `μd N sgn(v_s − v_e)`: independent RK4 with 4000 steps per period over 40 periods.
fn element_velocities_under_slip(
    k: Real,
    m_e: Real,
    zeta: Real,
    amplitude_n: Real,
    f: Real,
    r: Real,
    friction_n: Real,
    slider_m_s: Real,
) -> Vec<Real> {
    let c = 2.0 * zeta * (k * m_e).sqrt();
    let n = 4000;
    let dt = 1.0 / f / n as Real;
    let acc = |t: Real, x: Real, v: Real| {
        let p = f * t;
        let contact = if slider_m_s > v {
            friction_n
        } else if slider_m_s < v {
            -friction_n
        } else {
            0.0
        };
        (amplitude_n * WaveShape::sawtooth(p - p.floor(), r) - k * x - c * v + contact) / m_e
    };
    let (mut x, mut v) = (0.0, 0.0);
    let mut out = Vec::with_capacity(n);
    let periods = 40;
    for i in 0..periods * n {
        let t = i as Real * dt;
        let (k1x, k1v) = (v, acc(t, x, v));
        let (k2x, k2v) = (
            v + 0.5 * dt * k1v,
            acc(t + 0.5 * dt, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * dt * k2v,
            acc(t + 0.5 * dt, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
        );
        let (k4x, k4v) = (v + dt * k3v, acc(t + dt, x + dt * k3x, v + dt * k3v));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if i >= (periods - 1) * n {
            out.push(v);
        }
    }
    out
}

/// The full-slip balance point of the slider [m/s] for the open-loop axis `ol` at |u| = 1:
/// the slider velocity at which the element is faster for half of each period and slower
/// for the other half, from an independent integration of the element under a constant
/// slider velocity (bisection on the net push).
fn balance_velocity(ol: &OpenLoop) -> Real {
    let m = &ol.motor;
    let fr = ol.friction.mu_dynamic() * m.preload_n;
    let velocities = |vs: Real| {
        element_velocities_under_slip(
            m.stack_stiffness_n_per_m,
            m.element_mass_kg,
            m.stack_damping_ratio,
            0.5 * m.blocked_force(),
            ol.drive.frequency_hz,
            ol.drive.rise_fraction,
            fr,
            vs,
        )
    };
    // Net push on the slider (in units of μd N) at slider velocity vs.
    let push = |vs: Real| {
        let v = velocities(vs);
        v.iter()
            .map(|&ve| {
                if ve > vs {
                    1.0
                } else if ve < vs {
                    -1.0
                } else {
                    0.0
                }
            })
            .sum::<Real>()
            / v.len() as Real
    };
    let bound = velocities(0.0)
        .iter()
        .fold(0.0, |a: Real, b| a.max(b.abs()));
    let (mut lo, mut hi) = (-bound, bound);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if push(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// Above the loaded resonance the slider slips all the time and settles at the balance
/// point; the slider's own velocity swings by at most a_d/f within a period, which bounds
/// the difference. Settle 8000 periods: near the balance point the net friction force is
/// small and the slider approaches it with a time constant of ~20 ms.
fn assert_full_slip_at_balance(ol: &OpenLoop) -> Real {
    let f = ol.drive.frequency_hz;
    let s = ol.measure(1.0, 8000, 400);
    let balance = balance_velocity(ol);
    let tol = ol.friction.mu_dynamic() * ol.motor.preload_n / ol.slider_mass_kg / f;
    assert!(
        s.stuck_fraction < 0.05,
        "f = {f}: full slip expected, stuck {}",
        s.stuck_fraction
    );
    assert!(
        (s.mean_velocity_m_s - balance).abs() <= tol,
        "f = {f}: simulated {:e} m/s, balance point {balance:e} m/s, bound {tol:e}",
        s.mean_velocity_m_s
    );
    println!(
        "f = {f}: simulated {:.4} mm/s, balance {:.4} mm/s, bound {:.4}",
        s.mean_velocity_m_s * 1e3,
        balance * 1e3,
        tol * 1e3
    );
    balance
}

/// At 20 kHz the stage's element resonance (35.6 kHz) shapes the element's velocity so that
/// the full-slip balance point is negative: the slider moves against the sawtooth.
#[test]
fn backward_motion_at_high_frequency() {
    let ol = stage_open_loop(20_000.0);
    let balance = assert_full_slip_at_balance(&ol);
    let tol =
        ol.friction.mu_dynamic() * ol.motor.preload_n / ol.slider_mass_kg / ol.drive.frequency_hz;
    assert!(
        balance < -tol,
        "the balance point {balance:e} m/s must be clearly backward (bound {tol:e})"
    );
    // The same axis at 2 kHz steps forward.
    assert!(stage_open_loop(2000.0).measure(1.0, 5, 10).mean_step_m > 0.0);
}

/// `max_step_frequency_hz` is the loaded resonance f_c, a conservative limit: at f_c/2 the
/// slider sticks through most of the slow phase and steps nearly the full stroke, for a light
/// and a heavy slider; for the stage's 30 g slider, at 2 f_c it slips all the time, at the
/// full-slip balance point.
#[test]
fn the_max_step_frequency_keeps_the_slider_sticking() {
    resodrive::link_plugins();
    for &mass in &[0.03, 0.3] {
        let mut ol = stage_open_loop(1000.0);
        ol.slider_mass_kg = mass;
        let figures = resodrive::motor::MotorModel::figures(&ol.motor, mass, ol.friction.as_ref());
        let f_max = figures
            .iter()
            .find(|f| f.key == "max_step_frequency_hz")
            .expect("figure")
            .value;
        assert!((f_max - ol.motor.loaded_resonance_hz(mass)).abs() < 1e-9 * f_max);
        ol.drive.frequency_hz = 0.5 * f_max;
        // Settle long enough for the slider to reach the ramp speed (v_r m/(μd N) ≤ 5 ms).
        let settle = (0.02 * ol.drive.frequency_hz) as usize;
        let slow = ol.measure(1.0, settle, 20);
        assert!(
            slow.stuck_fraction > 0.5,
            "m = {mass}: stuck {} at f_c/2",
            slow.stuck_fraction
        );
        assert!(
            slow.mean_step_m > 0.9 * ol.motor.free_stroke(),
            "m = {mass}: step {:e} at f_c/2",
            slow.mean_step_m
        );
    }
    let mut ol = stage_open_loop(1000.0);
    ol.drive.frequency_hz = 2.0 * ol.motor.loaded_resonance_hz(ol.slider_mass_kg);
    assert_full_slip_at_balance(&ol);
}
