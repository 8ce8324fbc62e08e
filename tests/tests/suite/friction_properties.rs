//! Property tests of the five laws: never NaN; sliding friction never does positive work
//! (Coulomb, Stribeck: per step; bristle laws: the contact never gives back more energy than
//! it received); a stuck contact stays exactly stuck below breakaway.
use proptest::prelude::*;
use resodrive::friction::{
    ContactInput, Coulomb, Dahl, FrictionLaw, Gms, GmsParams, LuGre, Stribeck,
};

fn stick_slip_laws(mu_static: f64, mu_dynamic: f64, sigma2: f64) -> Vec<Box<dyn FrictionLaw>> {
    vec![
        Box::new(Coulomb::new(mu_static, mu_dynamic, sigma2)),
        Box::new(Stribeck::new(mu_static, mu_dynamic, 1e-3, 2.0, sigma2)),
        Box::new(Stribeck::new(mu_static, mu_dynamic, 3e-4, 0.7, sigma2)),
    ]
}

fn gms(sigma1: f64) -> Gms {
    Gms::new(GmsParams {
        mu_static: 1.5,
        mu_dynamic: 1.0,
        stribeck_velocity_m_s: 1e-3,
        stribeck_exponent: 2.0,
        sigma2_n_s_per_m: 0.0,
        element_stiffness_n_per_m: vec![6e4, 3e4, 1e4],
        element_capacity_fractions: vec![0.2, 0.3, 0.5],
        element_damping_n_s_per_m: vec![sigma1; 3],
        attraction_velocity_m_s: 1e-3,
    })
}

/// Every law, with micro-damping where it has one.
fn all_laws() -> Vec<Box<dyn FrictionLaw>> {
    let mut laws = stick_slip_laws(1.5, 1.0, 0.4);
    laws.push(Box::new(LuGre::canudas_de_wit_1995()));
    laws.push(Box::new(Dahl::new(1.0, 1e5, 1.0, 0.4)));
    laws.push(Box::new(Dahl::new(1.0, 1e5, 2.0, 0.0)));
    laws.push(Box::new(Dahl::new(1.0, 1e5, 0.5, 0.0)));
    laws.push(Box::new(gms(50.0)));
    laws
}

/// Bristle-type laws without micro-damping (σ1 makes LuGre non-passive in general).
fn passive_laws() -> Vec<Box<dyn FrictionLaw>> {
    let mut lugre = LuGre::canudas_de_wit_1995();
    lugre.sigma1_n_s_per_m = 0.0;
    vec![
        Box::new(lugre),
        Box::new(Dahl::new(1.0, 1e5, 1.0, 0.4)),
        Box::new(Dahl::new(1.0, 1e5, 2.0, 0.0)),
        Box::new(Dahl::new(1.0, 1e5, 0.5, 0.0)),
        Box::new(gms(0.0)),
    ]
}

fn signed(magnitude: f64, negative: bool) -> f64 {
    if negative { -magnitude } else { magnitude }
}

prop_compose! {
    fn contact_input()(
        speed_exp in -12.0f64..1.0, speed_zero in prop::bool::weighted(0.2), negative_v in any::<bool>(),
        load in prop_oneof![Just(0.0), 0.0f64..50.0],
        applied in -100.0f64..100.0,
        mass_exp in -4.0f64..2.0,
        dt_exp in -9.0f64..-2.0,
    ) -> ContactInput {
        let speed = if speed_zero { 0.0 } else { 10f64.powf(speed_exp) };
        ContactInput {
            velocity_m_s: signed(speed, negative_v),
            normal_load_n: load,
            applied_force_n: applied,
            mass_kg: 10f64.powf(mass_exp),
            dt_s: 10f64.powf(dt_exp),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn sliding_friction_never_does_positive_work(
        input in contact_input(), mu_dynamic in 0.0f64..1.0, extra in 0.0f64..1.0, sigma2 in 0.0f64..10.0,
    ) {
        let mu_static = mu_dynamic + extra;
        let (n, v, applied) = (input.normal_load_n, input.velocity_m_s, input.applied_force_n);
        let (f_static, f_coulomb) = (mu_static * n, mu_dynamic * n);
        // (v_s, δ) of each law's Stribeck curve; Coulomb has none.
        let shapes = [None, Some((1e-3, 2.0)), Some((3e-4, 0.7))];
        for (mut law, shape) in stick_slip_laws(mu_static, mu_dynamic, sigma2).into_iter().zip(shapes) {
            let out = law.step(&input);
            prop_assert!(out.friction_force_n.is_finite());
            let v_after = out.velocity_after(&input);
            if n == 0.0 {
                prop_assert_eq!(out.friction_force_n, 0.0, "lifted off: no friction");
                continue;
            }
            // The sliding force at v and the breakaway level from rest, written out here.
            let level = |speed: f64| match shape {
                None => f_coulomb,
                Some((vs, delta)) => f_coulomb + (f_static - f_coulomb) * (-(speed / vs).powf(delta)).exp(),
            };
            let sliding = level(v.abs()) * v.signum() + sigma2 * v;
            let breakaway = if shape.is_some() { f_static } else { f_coulomb };
            if out.stuck {
                prop_assert_eq!(v_after, 0.0);
                prop_assert!(applied.abs() <= f_static, "stuck beyond F_s: {law:?} {input:?} {out:?}");
            } else if v == 0.0 || (v_after > 0.0) == (v > 0.0) {
                // No reversal: the friction opposes the motion at both ends of the step.
                prop_assert!(out.friction_force_n * v >= 0.0, "{law:?} {input:?} {out:?}");
                prop_assert!(out.friction_force_n * v_after >= 0.0, "{law:?} {input:?} {out:?}");
            } else {
                // Through rest and on: only beyond F_s, towards the applied force, and the
                // force is a mix of one opposing the old motion and one opposing the new.
                prop_assert!(applied.abs() > f_static, "{law:?} {input:?} {out:?}");
                prop_assert!(v_after * applied > 0.0, "{law:?} {input:?} {out:?}");
                let reverse = breakaway.copysign(applied);
                let (lo, hi) = (sliding.min(reverse), sliding.max(reverse));
                let tol = 1e-12 * (lo.abs() + hi.abs());
                prop_assert!(out.friction_force_n >= lo - tol && out.friction_force_n <= hi + tol, "{law:?} {input:?} {out:?}");
            }
        }
    }

    #[test]
    fn a_stuck_contact_stays_stuck_below_breakaway(
        load in 0.01f64..50.0, mu_dynamic in 0.0f64..1.0, extra in 0.0f64..1.0,
        fractions in prop::collection::vec(-1.0f64..=1.0, 1..200),
        mass_exp in -4.0f64..2.0, dt_exp in -9.0f64..-2.0,
    ) {
        let mu_static = mu_dynamic + extra;
        for mut law in stick_slip_laws(mu_static, mu_dynamic, 0.4) {
            let mut v = 0.0;
            for &fraction in &fractions {
                let input = ContactInput {
                    velocity_m_s: v,
                    normal_load_n: load,
                    applied_force_n: fraction * mu_static * load,
                    mass_kg: 10f64.powf(mass_exp),
                    dt_s: 10f64.powf(dt_exp),
                };
                let out = law.step(&input);
                prop_assert!(out.stuck, "{law:?} {input:?}");
                prop_assert_eq!(out.friction_force_n, input.applied_force_n);
                v = out.velocity_after(&input);
                prop_assert_eq!(v, 0.0);
                prop_assert_eq!(law.state(), 1.0);
            }
        }
    }

    #[test]
    fn no_law_returns_nan(inputs in prop::collection::vec(contact_input(), 1..100)) {
        for mut law in all_laws() {
            for input in &inputs {
                let out = law.step(input);
                prop_assert!(out.friction_force_n.is_finite(), "{law:?} {input:?} {out:?}");
                prop_assert!(law.state().is_finite(), "{law:?} {input:?}");
            }
        }
    }

    #[test]
    fn bristle_contacts_never_give_back_more_energy_than_they_received(
        legs in prop::collection::vec((-3e-3f64..3e-3, 1e-6f64..5e-2, 1usize..50), 1..30),
        load in 0.1f64..3.0,
    ) {
        for mut law in passive_laws() {
            // Work done on the contact by the body, Σ F v h (exact for the frozen-v step means).
            let mut received = 0.0;
            for &(v, duration, n) in &legs {
                let h = duration / n as f64;
                for _ in 0..n {
                    let out = law.step(&ContactInput { velocity_m_s: v, normal_load_n: load, applied_force_n: 0.0, mass_kg: 1e30, dt_s: h });
                    received += out.friction_force_n * v * h;
                    prop_assert!(received >= -1e-15, "{law:?}: the contact returned {} J", -received);
                }
            }
        }
    }
}
