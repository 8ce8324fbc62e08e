//! The steady state of LuGre is the Stribeck curve: driven at constant velocity by the
//! laboratory until its force converges, the Table I contact gives
//! g(v) sgn(v) + σ2 v within 1e-4 N (the `stribeck` law too, and both equal their
//! closed-form `steady_state`).
use crate::friction_reference;

use friction_reference::{TABLE_I, TABLE_I_TOML};
use resodrive::friction::lab;
use resodrive::friction::load::law_from_toml;

/// F_ss(v) = (F_c + (F_s − F_c) exp(−(v/v_s)²)) sgn(v) + σ2 v (Canudas de Wit 1995, eq. 8).
fn stribeck_curve(v: f64) -> f64 {
    let p = TABLE_I;
    (p.fc + (p.fs - p.fc) * (-(v / p.vs).powi(2)).exp()) * v.signum() + p.sigma2 * v
}

const STRIBECK_TOML: &str = include_str!("../../../stages/friction/stribeck.toml");
const GMS_TOML: &str = include_str!("../../../stages/friction/gms.toml");

#[test]
fn lugre_steady_state_is_the_stribeck_curve() {
    // ±1e-5 … 1e-1 m/s, 7 points a decade.
    let mut velocities: Vec<f64> = (0..=28)
        .map(|i| 10f64.powf(-5.0 + i as f64 / 7.0))
        .collect();
    velocities.extend(velocities.clone().iter().map(|v| -v));
    for (name, text) in [
        ("lugre-canudas.toml", TABLE_I_TOML),
        ("stribeck.toml", STRIBECK_TOML),
        ("gms.toml", GMS_TOML),
    ] {
        let mut law = law_from_toml(text, name).expect("law");
        let rows = lab::steady_state_curve(&mut *law, 1.0, &velocities).expect("steady state");
        let mut worst_curve: f64 = 0.0;
        let mut worst_closed: f64 = 0.0;
        for row in &rows {
            worst_curve = worst_curve.max((row.friction_n - stribeck_curve(row.v_m_s)).abs());
            worst_closed =
                worst_closed.max((row.friction_n - law.steady_state(row.v_m_s, 1.0)).abs());
        }
        println!(
            "{name}: steady state vs Stribeck curve max |dF| = {worst_curve:.3e} N, vs steady_state() {worst_closed:.3e} N"
        );
        assert!(worst_curve < 1e-4, "{name}: {worst_curve}");
        assert!(worst_closed < 1e-4, "{name}: {worst_closed}");
    }
}

#[test]
fn steady_state_scales_with_the_normal_load() {
    let mut law = law_from_toml(TABLE_I_TOML, "lugre-canudas.toml").expect("law");
    let v = 2e-3;
    let at_one = lab::steady_state_curve(&mut *law, 1.0, &[v]).expect("N = 1")[0].friction_n;
    let at_three = lab::steady_state_curve(&mut *law, 3.0, &[v]).expect("N = 3")[0].friction_n;
    // Levels scale with N, the viscous part σ2 v does not.
    let sigma2_v = TABLE_I.sigma2 * v;
    assert!(
        ((at_three - sigma2_v) - 3.0 * (at_one - sigma2_v)).abs() < 1e-9,
        "{at_one} {at_three}"
    );
    let lifted = lab::steady_state_curve(&mut *law, 0.0, &[v]).expect("N = 0")[0].friction_n;
    assert_eq!(lifted, 0.0);
}
