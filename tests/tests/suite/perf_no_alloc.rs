//! No allocation inside the servo step (DESIGN.md "the servo step"): a counting
//! global allocator around 2000 servo steps of every single-axis case of `resodrive bench`
//! (both speeds, quiet and with a sink that takes every substep frame) and of the XY stage,
//! on the engine without the rigid stack (rapier's own per-step allocations are the
//! `stack_no_alloc` test's). The counter counts this test's thread only.

use crate::alloc_support;
use crate::perf_support;

use alloc_support::count;
use perf_support::case_stage;
use resodrive::bench::cases::{DRIVES, LAWS, ramp};
use resodrive::core::{AxisFrame, Real, SubstepFrame, TraceSink};
use resodrive::sim::engine::Engine;
use resodrive::sim::trajectory::circle_smooth;

/// Takes every frame, keeps a running sum (so nothing is optimized away).
#[derive(Default)]
struct Frames(Real);

impl TraceSink for Frames {
    fn servo(&mut self, _cycle: u64, _t_s: Real, axes: &[AxisFrame]) {
        self.0 += axes[0].position_m;
    }
    fn wants_substeps(&self) -> bool {
        true
    }
    fn substep(&mut self, _axis: usize, frame: &SubstepFrame) {
        self.0 += frame.velocity_m_s;
    }
}

#[test]
fn no_servo_step_allocates() {
    alloc_support::assert_counting();
    let mut checked = 0;
    for law in LAWS {
        for drive in DRIVES {
            let stage = case_stage("piline-single-axis.toml", law, drive);
            for velocity in [1e-6, 1e-3] {
                let mut quiet = Engine::without_stack(&stage, vec![ramp(velocity)], 1);
                let mut traced = Engine::without_stack(&stage, vec![ramp(velocity)], 1);
                let mut frames = Frames::default();
                for _ in 0..200 {
                    quiet.step(&mut ());
                    traced.step(&mut frames);
                }
                let n = count(&mut quiet, &mut (), 2000);
                assert_eq!(n, 0, "{law}/{drive} at {velocity} m/s: {n} allocations");
                let n = count(&mut traced, &mut frames, 2000);
                assert_eq!(
                    n, 0,
                    "{law}/{drive} at {velocity} m/s, traced: {n} allocations"
                );
                assert!(
                    quiet.axes()[0].state.position_m != 0.0,
                    "{law}/{drive} moved"
                );
                checked += 1;
            }
        }
    }
    let stage = case_stage("u781-xy.toml", "lugre", "dsdf");
    let [x, y] = circle_smooth(0.5e-3, 0.5, [0.0, 0.0], 0.5);
    let mut xy = Engine::without_stack(&stage, vec![x, y], 1);
    for _ in 0..200 {
        xy.step(&mut ());
    }
    let n = count(&mut xy, &mut (), 2000);
    assert_eq!(n, 0, "xy_stage/lugre/dsdf: {n} allocations");
    assert_eq!(checked, 12);
}
