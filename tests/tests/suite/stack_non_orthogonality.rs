//! MODEL.md §6: a non-orthogonality angle γ between x and y makes x motion disturb y in
//! proportion to γ: the coupling force on y (and the x acceleration that causes it) for
//! γ and 2γ, ratio ≈ 2; none at γ = 0.

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::Trajectory;
use stack_support::{axis, one_moving, run, stage};

/// RMS coupling force on y [N] and RMS of m_y·a_x·sin γ [N] while x runs a sine.
fn coupling(gamma: f64) -> (f64, f64) {
    let set = format!("y.non_orthogonality_rad={gamma}");
    let st = stage("u781-xy.toml", &[&set]);
    let (x, y) = (axis(&st, "x"), axis(&st, "y"));
    let sine = Trajectory::SineSpinUp {
        centre_m: 0.0,
        amplitude_m: 0.2e-3,
        frequency_hz: 5.0,
        phase_rad: 0.0,
        spin_up_s: 0.05,
    };
    let mut engine = Engine::new(&st, one_moving(&st, x, sine), 11);
    let m_y = st.carried_mass_kg(y);
    let period = 1.0 / st.servo_rate_hz;
    let (mut sum_f, mut sum_expected, mut n) = (0.0, 0.0, 0.0);
    let mut v_prev = 0.0;
    run(&mut engine, 4000, |e| {
        let v = e.axes()[x].state.velocity_m_s;
        let a_x = (v - v_prev) / period;
        v_prev = v;
        let f = e.axes()[y].load.external_force_n;
        sum_f += f * f;
        let expected = m_y * a_x * gamma.sin();
        sum_expected += expected * expected;
        n += 1.0;
    });
    ((sum_f / n).sqrt(), (sum_expected / n).sqrt())
}

#[test]
fn x_motion_disturbs_y_in_proportion_to_gamma() {
    let gamma = 1e-3;
    let (f1, e1) = coupling(gamma);
    let (f2, e2) = coupling(2.0 * gamma);
    let (f0, _) = coupling(0.0);
    assert!(f1 > 1e-4, "coupling at γ = {gamma}: {f1:e} N rms");
    assert!(
        (f1 - e1).abs() < 1e-6 * e1 && (f2 - e2).abs() < 1e-6 * e2,
        "coupling is m_y a_x sin γ: {f1:e} vs {e1:e}, {f2:e} vs {e2:e}"
    );
    let ratio = f2 / f1;
    assert!(
        (ratio - 2.0).abs() < 0.05,
        "doubling γ doubles the disturbance: ratio {ratio}"
    );
    assert!(f0 < 1e-12, "no coupling at γ = 0: {f0:e} N");
}
