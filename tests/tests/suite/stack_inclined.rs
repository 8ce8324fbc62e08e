//! An axis whose travel is not horizontal carries gravity along it: the vertical z of the
//! XYZ stack holds its weight while its controller moves it up, and, unpowered, the tip's
//! static friction holds it while the weight is below the holding force μs·2F_p (plus the
//! guide's stiction) and lets it sag when the weight is above. A tilted mounting puts the
//! weight's component m g sin(pitch) along a horizontal axis.

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::Trajectory;
use stack_support::{axis, one_moving, run, stage};

const G: f64 = 9.81;

/// Holding force of the unpowered z axis [N]: tip stiction at N = 2F_p (no voltage, eq. 2)
/// plus guide stiction at its preload (a vertical guide bears no weight), from the stage as
/// loaded (its tables come from the single-axis preset by reference).
fn holding_force_n() -> f64 {
    fn key<T: serde::Serialize>(table: &T, k: &str) -> f64 {
        serde_json::to_value(table).unwrap()[k].as_f64().unwrap()
    }
    let st = stage("xyz-stack.toml", &[]);
    let z = &st.axes[axis(&st, "z")];
    key(&z.friction, "mu_static") * 2.0 * key(&z.motor, "preload_n")
        + key(&z.guide_friction, "mu_static") * z.guide_preload_n
}

/// Payload mass that makes the z axis' weight `fraction` of its holding force [kg].
fn payload_for(fraction: f64) -> f64 {
    let st = stage("xyz-stack.toml", &[]);
    fraction * holding_force_n() / G - st.axes[axis(&st, "z")].carriage_mass_kg
}

/// z position change [m] and final velocity [m/s] of the unpowered z axis after `cycles`.
fn unpowered(fraction: f64, cycles: u64) -> (f64, f64) {
    let payload = format!("payload.mass_kg={}", payload_for(fraction));
    let st = stage(
        "xyz-stack.toml",
        &[
            &payload,
            "gravity_m_s2=9.81",
            "z.motor.max_amplitude_n=0.0",
            // With no voltage the tip rests on the slider at 2F_p (eq. 2 with w = 0); the
            // `gated` reading also lifts it off at w_y = 0, so it would hold nothing.
            "z.motor.normal_load=rectified",
        ],
    );
    let z = axis(&st, "z");
    let weight = st.carried_mass_kg(z) * G;
    assert!((weight - fraction * holding_force_n()).abs() < 1e-9);
    let mut engine = Engine::new(
        &st,
        one_moving(&st, z, Trajectory::Hold { position_m: 0.0 }),
        1,
    );
    assert!(
        (engine.axes()[z].load.external_force_n + weight).abs() < 1e-9,
        "gravity acts down along z: {} N",
        engine.axes()[z].load.external_force_n
    );
    run(&mut engine, cycles, |_| {});
    let s = engine.axes()[z].state;
    (s.position_m, s.velocity_m_s)
}

#[test]
fn unpowered_z_holds_below_its_holding_force() {
    let (dz, v) = unpowered(0.8, 1000);
    assert!(
        dz.abs() < 1e-9 && v == 0.0,
        "held: moved {dz:e} m, v = {v:e}"
    );
}

#[test]
fn unpowered_z_sags_beyond_its_holding_force() {
    let (dz, v) = unpowered(1.3, 600);
    assert!(dz < -1e-3, "sagged: moved {dz:e} m in 30 ms");
    assert!(v < 0.0, "still falling: v = {v:e}");
}

#[test]
fn powered_z_moves_up_against_gravity() {
    let st = stage("xyz-stack.toml", &[]);
    let z = axis(&st, "z");
    let v = 1e-4;
    let ramp = Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: v,
        acceleration_m_s2: 0.1,
    };
    let mut engine = Engine::new(&st, one_moving(&st, z, ramp), 2);
    assert!(
        engine.axes()[z].load.external_force_n < -2.0,
        "the weight is on z"
    );
    let settle = 2000;
    let mut worst: f64 = 0.0;
    let mut k = 0;
    run(&mut engine, 6000, |e| {
        k += 1;
        if k > settle {
            worst = worst.max(e.frames()[z].error_m.abs());
        }
    });
    assert!(
        worst < 1e-6,
        "z follows upwards within 1 µm (worst {:.1} nm)",
        worst * 1e9
    );
    let t = engine.time_s();
    let expected = v * (t - 0.5 * v / 0.1);
    let got = engine.axes()[z].state.position_m;
    assert!(
        (got - expected).abs() < 1e-6,
        "z at {got:e} m, command {expected:e} m"
    );
}

#[test]
fn a_pitched_mounting_puts_gravity_along_a_horizontal_axis() {
    let pitch: f64 = 0.2;
    let set = format!("mounting.pitch_rad={pitch}");
    let st = stage("piline-single-axis.toml", &[&set]);
    let engine = Engine::new(&st, vec![Trajectory::Hold { position_m: 0.0 }], 0);
    let load = engine.axes()[0].load;
    let m = st.carried_mass_kg(0);
    let g = st.gravity_m_s2;
    // A positive pitch about y turns base x towards −z: the +x end is downhill, so the
    // weight pulls along +x.
    assert!((load.external_force_n - m * g * pitch.sin()).abs() < 1e-12);
    let across = m * g * pitch.cos() + st.axes[0].guide_preload_n;
    assert!((load.guide_normal_load_n - across).abs() < 1e-12);
}
