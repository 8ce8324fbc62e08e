//! The rotary axis turns: a rotation stage commanded at 0.1 mm/s at its friction ring
//! (5 mrad/s on a 20 mm ring) follows in angle, with the moving mass I/r² at the ring, and
//! rapier's rotor turns by the same angle about its axis.

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::Trajectory;
use stack_support::{run, stage};

#[test]
fn the_rotary_axis_turns() {
    let st = stage("rotary-stage.toml", &[]);
    let r = st.axes[0].friction_ring_radius_m.unwrap();
    let omega = 1e-4 / r;
    let alpha = 0.1 / r;
    let ramp = Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: omega,
        acceleration_m_s2: alpha,
    };
    let mut engine = Engine::new(&st, vec![ramp], 4);
    // I = ½ m_rotor r² + I_payload,z (the payload is centred on the axis).
    let payload = st.payload.as_ref().unwrap();
    let inertia = 0.5 * st.axes[0].carriage_mass_kg * r * r + payload.inertia_kg_m2.unwrap()[2];
    let moving = engine.axes()[0].load.moving_mass_kg;
    assert!(
        (moving - inertia / (r * r)).abs() < 1e-12,
        "I/r² = {moving}"
    );
    run(&mut engine, 10_000, |_| {});
    let t = engine.time_s();
    let command = omega * (t - 0.5 * omega / alpha);
    let theta = engine.frames()[0].position_m;
    assert!(
        theta > 0.0 && (theta - command).abs() < 0.01 * command,
        "θ = {theta}, command {command}"
    );
    let (_, q) = engine.stack().unwrap().carriage_pose(0);
    // Rotation about z by θ: q = (0, 0, sin θ/2, cos θ/2).
    let rapier_theta = 2.0 * q[2].atan2(q[3]);
    assert!(
        (rapier_theta - theta).abs() < 1e-12,
        "rapier {rapier_theta} vs {theta}"
    );
    assert!(q[0].abs() < 1e-15 && q[1].abs() < 1e-15);
}
