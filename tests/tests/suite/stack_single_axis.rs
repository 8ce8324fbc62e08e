//! MODEL.md §6: one axis on the rapier stack runs the same as the axis alone: a ramp at
//! 0.1 mm/s for 1 s on the PILine single-axis stage, with the stack stepped every servo
//! cycle and without it, positions within 0.1 nm at every cycle.

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::stack::static_load;
use resodrive::sim::trajectory::Trajectory;
use stack_support::stage;

#[test]
fn one_axis_on_rapier_equals_the_axis_alone() {
    let st = stage("piline-single-axis.toml", &[]);
    let ramp = vec![Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: 1e-4,
        acceleration_m_s2: 0.1,
    }];
    let mut with_stack = Engine::new(&st, ramp.clone(), 7);
    let mut alone = Engine::without_stack(&st, ramp, 7);
    assert!(with_stack.stack().is_some() && alone.stack().is_none());
    // The stack's loads at rest are the axis' own.
    assert_eq!(with_stack.axes()[0].load, static_load(&st, 0));
    let cycles = (1.0 * st.servo_rate_hz) as u64;
    let mut worst_m: f64 = 0.0;
    let mut loads_differ = 0u64;
    for _ in 0..cycles {
        with_stack.step(&mut ());
        alone.step(&mut ());
        let (a, b) = (&with_stack.axes()[0], &alone.axes()[0]);
        worst_m = worst_m.max((a.state.position_m - b.state.position_m).abs());
        if a.load != b.load {
            loads_differ += 1;
        }
    }
    let travelled = with_stack.axes()[0].state.position_m;
    assert!(
        travelled > 0.9e-4,
        "the axis moved ({travelled:e} m over 1 s at 0.1 mm/s)"
    );
    assert!(
        worst_m < 0.1e-9,
        "rapier path and single axis differ by {:.3e} nm",
        worst_m * 1e9
    );
    assert_eq!(
        loads_differ, 0,
        "the stack changed a lone horizontal axis' load"
    );
}
