//! The servo step: `Engine::step` for a single axis of
//! `stages/piline-single-axis.toml` per friction law (coulomb, stribeck, lugre) × drive
//! (single_source, dsdf), overridden as `resodrive bench` does (`--set` through
//! `load_stage`), on a 1 µm/s ramp; the XY stage `stages/u781-xy.toml` with LuGre contacts
//! and DSDF on both axes and its rigid stack, on a 0.5 mm circle at 1 µm/s; and the
//! single-axis lugre/dsdf motor loop monomorphized against the same loop through
//! `dyn FrictionLaw` (the dispatch decision in `ResonantPlate::integrate_cycle`).
//! One iteration is one servo cycle: divide by 256 for ns per substep. Each friction law's
//! own evaluation is in `friction.rs`, the waveform maths in `waveform.rs`.
use criterion::{Criterion, criterion_group, criterion_main};
use resodrive::bench::cases::{DRIVES, LAWS, case_stage, case_trajectories, ramp};
use resodrive::bench::{MonoAxis, concrete};
use resodrive::core::Real;
use resodrive::friction::{Coulomb, FrictionLaw, LuGre};
use resodrive::sim::engine::Engine;
use resodrive::sim::stage::StageConfig;
use std::hint::black_box;
use std::path::{Path, PathBuf};

/// The slow experiment (0.001 mm/s) [m/s].
const VELOCITY_M_S: Real = 1e-6;

fn stage_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../stages")
        .join(name)
}

/// `file` with every axis on `law` and `drive` (the cases of `resodrive bench`).
fn case(file: &Path, law: &str, drive: &str) -> StageConfig {
    case_stage(file, law, drive).expect("case loads")
}

fn bench(c: &mut Criterion) {
    resodrive::link_plugins();
    let single = stage_file("piline-single-axis.toml");
    for law in LAWS {
        for drive in DRIVES {
            let stage = case(&single, law, drive);
            let mut engine =
                Engine::without_stack(&stage, case_trajectories(&stage, VELOCITY_M_S), 0);
            c.bench_function(&format!("single_axis/{law}/{drive}"), |b| {
                b.iter(|| engine.step(black_box(&mut ())))
            });
        }
    }

    let stage = case(&stage_file("u781-xy.toml"), "lugre", "dsdf");
    let mut xy = Engine::new(&stage, case_trajectories(&stage, VELOCITY_M_S), 0);
    c.bench_function("xy_stage/lugre/dsdf", |b| {
        b.iter(|| xy.step(black_box(&mut ())))
    });

    // Dispatch: the same axis through the stage file, monomorphized, and with a virtual
    // call per contact and substep.
    let stage = case(&single, "lugre", "dsdf");
    let lugre: LuGre = concrete(&stage.axes[0].friction).expect("lugre");
    let coulomb: Coulomb = concrete(&stage.axes[0].guide_friction).expect("coulomb");
    let mut mono = MonoAxis::new(
        &stage,
        ramp(VELOCITY_M_S),
        0,
        Box::new(lugre.clone()),
        Box::new(coulomb.clone()),
    )
    .expect("resonant_plate");
    c.bench_function("dispatch/lugre/dsdf/monomorphized", |b| {
        b.iter(|| black_box(&mut mono).step())
    });
    let d: Box<dyn FrictionLaw> = Box::new(lugre);
    let g: Box<dyn FrictionLaw> = Box::new(coulomb);
    let mut virtual_calls =
        MonoAxis::new(&stage, ramp(VELOCITY_M_S), 0, d, g).expect("resonant_plate");
    c.bench_function("dispatch/lugre/dsdf/dyn_per_substep", |b| {
        b.iter(|| black_box(&mut virtual_calls).step())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
