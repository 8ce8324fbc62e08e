//! Coulomb block under a constant force: from rest, F > F_s gives x = (F − F_c) t²/2m
//! exactly; F ≤ F_s leaves it exactly at rest.
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::{Coulomb, FrictionLaw};

const MASS_KG: f64 = 0.25;
const LOAD_N: f64 = 10.0;

fn trace(force: f64) -> Vec<TracePoint> {
    (0..=200)
        .map(|i| TracePoint {
            t_s: i as f64 * 5e-3,
            value: force,
        })
        .collect()
}

#[test]
fn sliding_block_follows_the_parabola() {
    let mut law = Coulomb::new(0.3, 0.2, 0.0);
    law.validate().expect("valid");
    let (f_coulomb, force) = (0.2 * LOAD_N, 4.0);
    let run = lab::imposed_force(&mut law, LOAD_N, MASS_KG, &trace(force)).expect("run");
    let mut worst: f64 = 0.0;
    for row in &run.rows {
        let x = (force - f_coulomb) * row.t_s * row.t_s / (2.0 * MASS_KG);
        let v = (force - f_coulomb) * row.t_s / MASS_KG;
        worst = worst
            .max((row.x_m - x).abs() / x.max(1e-300))
            .max((row.v_m_s - v).abs() / v.max(1e-300));
        if row.t_s > 0.0 {
            assert!(
                (row.friction_n - f_coulomb).abs() < 1e-12,
                "friction {}",
                row.friction_n
            );
        }
    }
    println!("Coulomb block: max relative error in x and v {worst:.3e}");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn block_below_breakaway_stays_exactly_at_rest() {
    let mut law = Coulomb::new(0.3, 0.2, 0.0);
    for force in [0.0, 1.0, -2.9, 3.0] {
        let run = lab::imposed_force(&mut law, LOAD_N, MASS_KG, &trace(force)).expect("run");
        for row in &run.rows {
            assert_eq!((row.x_m, row.v_m_s), (0.0, 0.0), "F = {force}");
            assert_eq!(
                row.friction_n, force,
                "stuck friction balances the applied force"
            );
        }
    }
}
