//! Allocation in the servo step. Without the rigid stack the XY servo step allocates
//! nothing after warm-up. With it, the stack's own arrays are sized at construction, and
//! what remains is rapier 0.36's `PhysicsPipeline::step`: it takes its modified-bodies list
//! with `mem::take` every step, so the next `bodies[handle]` access (setting the next
//! kinematic pose) allocates it afresh, a few small allocations per step and no growth.
//! The test counts with a global allocator: zero without the stack; with it, the same small
//! number in every window (nothing accumulates).

use crate::alloc_support;
use crate::stack_support;

use alloc_support::count;
use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::circle_smooth;

#[test]
fn the_xy_servo_step_allocates_only_inside_rapier() {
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
    let first = count(&mut stacked, &mut (), 1000);
    let second = count(&mut stacked, &mut (), 1000);
    assert_eq!(
        first, second,
        "rapier's allocations do not grow: {first} then {second}"
    );
    assert!(first <= 4 * 1000, "a few per step: {first} in 1000 steps");
}
