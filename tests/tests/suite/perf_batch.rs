//! `sim::batch`: a batch runs its members in parallel and gives the same results whatever
//! the number of threads, in input order, each member equal to the same run made alone.

use crate::perf_support;

use perf_support::case_stage;
use resodrive::bench::cases::ramp;
use resodrive::sim::batch::{run_batch, run_members, with_threads};
use resodrive::sim::experiment::{self, RunOutcome, RunSpec};
use std::sync::atomic::AtomicBool;

fn specs() -> Vec<RunSpec> {
    [1e-6, 1e-5, 1e-4, 1e-3, 3e-4]
        .iter()
        .enumerate()
        .map(|(i, &v)| RunSpec {
            trajectories: vec![ramp(v)],
            duration_s: 0.01,
            settle_s: 0.0,
            seed: 11 + i as u64,
        })
        .collect()
}

/// Every per-cycle series and figure of two outcomes, bit for bit (not the wall time).
fn assert_same(a: &RunOutcome, b: &RunOutcome, what: &str) {
    assert_eq!(a.servo_steps, b.servo_steps, "{what}");
    assert_eq!(a.simulated_s.to_bits(), b.simulated_s.to_bits(), "{what}");
    assert_eq!(a.failure, b.failure, "{what}");
    assert_eq!(a.series.len(), b.series.len(), "{what}");
    for (sa, sb) in a.series.iter().zip(&b.series) {
        for (name, xa, xb) in [
            ("error", &sa.error_m, &sb.error_m),
            ("position", &sa.position_m, &sb.position_m),
            ("velocity", &sa.velocity_m_s, &sb.velocity_m_s),
            ("effort", &sa.effort, &sb.effort),
            ("noise", &sa.noise_m_s, &sb.noise_m_s),
        ] {
            let ba: Vec<u64> = xa.iter().map(|x| x.to_bits()).collect();
            let bb: Vec<u64> = xb.iter().map(|x| x.to_bits()).collect();
            assert_eq!(ba, bb, "{what}: {name} series");
        }
    }
}

fn on<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    with_threads(threads, f).expect("thread pool")
}

#[test]
fn one_thread_and_two_threads_give_the_same_batch() {
    let stage = case_stage("piline-single-axis.toml", "lugre", "dsdf");
    let specs = specs();
    let one = on(1, || run_batch(&stage, &specs));
    let two = on(2, || run_batch(&stage, &specs));
    assert_eq!(one.len(), specs.len());
    assert_eq!(two.len(), specs.len());
    let stop = AtomicBool::new(false);
    for (i, spec) in specs.iter().enumerate() {
        assert_same(&one[i], &two[i], &format!("member {i}: 1 vs 2 threads"));
        let alone = experiment::run(&stage, spec, &mut (), &mut |_, _| {}, &stop);
        assert_same(&one[i], &alone, &format!("member {i}: batch vs alone"));
    }
    // The members differ from each other (the order is really kept).
    let last = |o: &RunOutcome| *o.series[0].position_m.last().expect("cycles");
    assert!(last(&one[0]) < last(&one[3]), "1 µm/s ends behind 1 mm/s");
}

#[test]
fn a_parameter_list_keeps_its_order_on_any_pool() {
    let members: Vec<_> = ["coulomb", "stribeck", "lugre"]
        .iter()
        .zip(specs())
        .map(|(law, spec)| (case_stage("piline-single-axis.toml", law, "dsdf"), spec))
        .collect();
    let one = on(1, || run_members(&members));
    let two = on(2, || run_members(&members));
    let stop = AtomicBool::new(false);
    for (i, (stage, spec)) in members.iter().enumerate() {
        assert_same(&one[i], &two[i], &format!("member {i}: 1 vs 2 threads"));
        let alone = experiment::run(stage, spec, &mut (), &mut |_, _| {}, &stop);
        assert_same(&two[i], &alone, &format!("member {i}: batch vs alone"));
    }
}
