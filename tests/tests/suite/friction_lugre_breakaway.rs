//! Break-away force against force rate (Canudas de Wit et al. 1995): a force rising at rate
//! r pushes the unit mass on the Table I LuGre contact. The break-away force (the applied
//! force when the velocity first reaches v_s) falls as r rises, the "dramatic loss of the
//! break-away force with an increasing rate" the 1995 paper reports (slow loading lets the
//! bristles approach F_s), and the laboratory's agrees with an independent RK4 integration
//! within 1 %.
use crate::friction_reference;

use friction_reference::{TABLE_I, TABLE_I_TOML, mass};
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::load::law_from_toml;

const ROWS: usize = 20_000;

/// The applied force when v first reaches v_s, from samples (t, v) of a run with F = r t.
fn breakaway_force(rate: f64, ts: &[f64], vs: &[f64]) -> Option<f64> {
    let i = vs.iter().position(|&v| v >= TABLE_I.vs)?;
    let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
    Some(rate * (t0 + (t1 - t0) * (TABLE_I.vs - v0) / (v1 - v0)))
}

#[test]
fn breakaway_force_falls_with_rate_and_matches_rk4() {
    let mut law = law_from_toml(TABLE_I_TOML, "lugre-canudas.toml").expect("Table I law");
    let mut previous = f64::INFINITY;
    for rate in [1.0, 3.0, 10.0, 30.0, 100.0] {
        // Up to 2.5 N, past F_s = 1.5 N.
        let end = 2.5 / rate;
        let dt = end / ROWS as f64;
        let ts: Vec<f64> = (0..=ROWS).map(|i| i as f64 * dt).collect();
        let trace: Vec<TracePoint> = ts
            .iter()
            .map(|&t| TracePoint {
                t_s: t,
                value: rate * t,
            })
            .collect();
        let run = lab::imposed_force(&mut *law, 1.0, TABLE_I.m, &trace).expect("force run");
        let lab_v: Vec<f64> = run.rows.iter().map(|r| r.v_m_s).collect();
        let lab_force = breakaway_force(rate, &ts, &lab_v).expect("lab: no break-away");

        let reference = |h: f64| {
            let (mut t_ref, mut v_ref) = (Vec::new(), Vec::new());
            mass(
                &TABLE_I,
                |t, _| rate * t,
                h,
                (end / h).round() as usize,
                |t, s| {
                    t_ref.push(t);
                    v_ref.push(s.v);
                },
            );
            breakaway_force(rate, &t_ref, &v_ref).expect("reference: no break-away")
        };
        let ref_force = reference(1e-6);
        let check = reference(2e-6);
        assert!(
            (ref_force - check).abs() < 1e-6 * ref_force,
            "reference not converged"
        );
        let error = (lab_force - ref_force).abs() / ref_force;
        println!(
            "break-away at {rate} N/s: lab {lab_force:.6} N, ref {ref_force:.6} N (error {error:.3e}); internal step {:.3e} s",
            run.step_s
        );
        assert!(error < 0.01, "rate {rate}: break-away error {error}");
        assert!(
            ref_force < previous,
            "break-away force does not fall with rate: {ref_force} after {previous}"
        );
        previous = ref_force;
    }
}
