//! MODEL.md §6: the top motor's reaction shows in the bottom guide's load. The y motor
//! pushes along y; its reaction on the x carriage, less what y's own guide friction takes
//! back, is across x's travel, so x's guide normal load rises by that (zero
//! gravity, so nothing else loads the guide; x holds still).

use crate::stack_support;

use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::Trajectory;
use stack_support::{axis, one_moving, run, stage};

#[test]
fn the_y_motor_reaction_loads_the_x_guide() {
    let st = stage(
        "u781-xy.toml",
        &[
            "gravity_m_s2=0.0",
            "y.non_orthogonality_rad=0.0",
            "x.guide_span_m=0.0",
        ],
    );
    let (x, y) = (axis(&st, "x"), axis(&st, "y"));
    let preload = st.axes[x].guide_preload_n;
    let trajectories = one_moving(
        &st,
        y,
        Trajectory::Ramp {
            start_m: 0.0,
            velocity_m_s: 1e-3,
            acceleration_m_s2: 0.05,
        },
    );
    let mut engine = Engine::new(&st, trajectories, 3);
    assert_eq!(
        engine.axes()[x].load.guide_normal_load_n,
        preload,
        "at rest"
    );
    let m_y = st.carried_mass_kg(y);
    let period = 1.0 / st.servo_rate_hz;
    let (mut worst_inertial, mut worst_reaction, mut largest_n) = (0.0f64, 0.0f64, 0.0f64);
    let mut v_prev = 0.0;
    run(&mut engine, 4000, |e| {
        let load = e.axes()[x].load.guide_normal_load_n - preload;
        // What the stack computes: the y subtree's inertial force m_y a_y, across x.
        let v = e.axes()[y].state.velocity_m_s;
        let inertial = (m_y * (v - v_prev) / period).abs();
        v_prev = v;
        worst_inertial = worst_inertial.max((load - inertial).abs());
        // What causes it: the y motor's reaction on x less y's guide friction (Newton's
        // second law for y over the cycle, with the motor's reported cycle means).
        let out = e.axes()[y].output;
        let lateral = (out.reaction_force_n + out.guide_friction_n).abs();
        worst_reaction = worst_reaction.max((load - lateral).abs());
        largest_n = largest_n.max(load);
    });
    assert!(
        largest_n > 0.1,
        "the y motor's reaction must load the x guide (largest {largest_n} N)"
    );
    assert!(
        worst_inertial < 1e-9 * largest_n,
        "x guide load is m_y a_y across x: off by {worst_inertial:e} N"
    );
    assert!(
        worst_reaction < 1e-3 * largest_n,
        "x guide load follows the y motor's reaction: off by {worst_reaction:e} N \
         (largest load {largest_n} N)"
    );
    assert!(engine.axes()[y].state.position_m > 1e-5, "y moved");
}
