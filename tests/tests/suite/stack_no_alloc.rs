//! Allocation in the servo step. The XY servo step allocates nothing after warm-up, with
//! or without the rigid stack: the stack's own arrays are sized at construction, and rapier
//! steps only when a pose is read. Its `PhysicsPipeline::step` (0.36) takes its
//! modified-bodies list with `mem::take` every step, so setting the next kinematic poses
//! allocates it afresh: rapier allocates in a read after servo steps, nothing in a
//! second read. The test counts with a global allocator.

use crate::alloc_support;
use crate::stack_support;

use alloc_support::count;
use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::circle_smooth;

#[test]
fn the_xy_servo_step_allocates_nothing_and_a_pose_read_steps_rapier_once() {
    alloc_support::assert_counting();
    let st = stack_support::stage("u781-xy.toml", &[]);
    let [x, y] = circle_smooth(0.5e-3, 0.5, [0.0, 0.0], 0.5);
    let mut alone = Engine::without_stack(&st, vec![x.clone(), y.clone()], 0);
    let mut stacked = Engine::new(&st, vec![x, y], 0);
    for _ in 0..200 {
        alone.step(&mut ());
        stacked.step(&mut ());
    }
    let n = count(&mut alone, &mut (), 2000);
    assert_eq!(
        n, 0,
        "{n} allocations in 2000 servo steps without the stack"
    );
    // Rapier steps only when a pose is read, so a run with the stack allocates nothing.
    let n = count(&mut stacked, &mut (), 2000);
    assert_eq!(n, 0, "{n} allocations in 2000 servo steps with the stack");
    // Reading a pose takes rapier's one step to the latest poses (it allocates: 29 for the
    // first step of a run here, its buffers), and a second read without a servo step in
    // between steps nothing.
    let stack = stacked.stack().expect("the stack");
    let mut pose = Default::default();
    let first = alloc_support::count_in(|| pose = stack.carriage_pose(0));
    let mut again = Default::default();
    let second = alloc_support::count_in(|| again = stack.carriage_pose(0));
    assert!(
        first >= 1,
        "a pose read after servo steps steps rapier: {first}"
    );
    assert_eq!(second, 0, "a second read steps nothing");
    assert_eq!(pose, again);
}
