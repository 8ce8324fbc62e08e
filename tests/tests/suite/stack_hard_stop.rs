//! Hard stops stop: a carriage driven into the end of its travel stays exactly there
//! (the slider's perfectly plastic stop), and the rapier body sits at the stop too.

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::Trajectory;
use stack_support::{axis, one_moving, run, stage};

#[test]
fn a_driven_axis_stops_at_its_stop() {
    let st = stage("piline-single-axis.toml", &[]);
    let stop = 0.5 * st.axes[0].travel_m;
    let ramp = Trajectory::Ramp {
        start_m: stop - 0.05e-3,
        velocity_m_s: 1e-3,
        acceleration_m_s2: 1.0,
    };
    let mut engine = Engine::new(&st, vec![ramp], 0);
    let mut beyond = 0u64;
    let mut at_stop = 0u64;
    run(&mut engine, 4000, |e| {
        let x = e.axes()[0].state.position_m;
        if x > stop {
            beyond += 1;
        }
        if x == stop {
            at_stop += 1;
        }
    });
    assert_eq!(beyond, 0, "never beyond the stop");
    assert!(at_stop > 2000, "rests at the stop ({at_stop} cycles)");
    let s = engine.axes()[0].state;
    assert!(s.position_m == stop && s.velocity_m_s <= 0.0);
    assert!(
        engine.frames()[0].effort > 0.9,
        "still pushing into the stop"
    );
    let (pose, _) = engine.stack().unwrap().carriage_pose(0);
    assert_eq!(pose[0], stop, "rapier's carriage is at the stop");
}

#[test]
fn a_falling_axis_lands_on_its_lower_stop() {
    let st = stage(
        "xyz-stack.toml",
        &[
            "payload.mass_kg=1.0",
            "z.motor.max_amplitude_n=0.0",
            "z.motor.normal_load=rectified",
        ],
    );
    let z = axis(&st, "z");
    let lower = -0.5 * st.axes[z].travel_m;
    let mut engine = Engine::new(
        &st,
        one_moving(&st, z, Trajectory::Hold { position_m: 0.0 }),
        0,
    );
    run(&mut engine, 3000, |_| {});
    let s = engine.axes()[z].state;
    assert!(
        s.position_m == lower && s.velocity_m_s == 0.0,
        "on the stop: {s:?}"
    );
    let (pose, _) = engine.stack().unwrap().carriage_pose(z);
    let base_of_z = engine.stack().unwrap().carriage_pose(axis(&st, "y")).0[2];
    let offset = st.axes[z].offset_m[2];
    assert!((pose[2] - (base_of_z + offset + lower)).abs() < 1e-15);
}
