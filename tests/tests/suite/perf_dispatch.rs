//! The monomorphized substep loop equals the one through `dyn FrictionLaw`, bit for bit
//! (docs/performance.md). `ResonantPlate::integrate_cycle` recognises the built-in laws and runs the
//! loop monomorphized for them; `MonoAxis` runs it with concrete laws or with `dyn` ones,
//! outside the engine. Every path must give the same bits as the engine, for every case of
//! `resodrive bench`, for a law combination the engine cannot monomorphize (a Stribeck
//! guide), and with a trace sink that asks for substep frames (the probe instantiation).
//! The held-run shortcut for Karnopp laws equals the substep-by-substep path bit for bit.

use crate::perf_support;

use perf_support::case_stage;
use resodrive::bench::cases::{DRIVES, LAWS, ramp};
use resodrive::bench::{MonoAxis, concrete};
use resodrive::core::ParamError;
use resodrive::core::{AxisFrame, Real, SubstepFrame, TraceSink};
use resodrive::friction::{ContactInput, ContactOutput, Coulomb, FrictionLaw, LuGre, Stribeck};
use resodrive::motor::CycleOutput;
use resodrive::sim::engine::Engine;
use resodrive::sim::stage::{StageConfig, load_stage};
use resodrive::sim::trajectory::Trajectory;

const CYCLES: u64 = 1500;

fn bits(o: &CycleOutput) -> [u64; 7] {
    [
        o.drive_force_n.to_bits(),
        o.normal_load_n.to_bits(),
        o.friction_n.to_bits(),
        o.guide_friction_n.to_bits(),
        o.reaction_force_n.to_bits(),
        o.channels[0].to_bits(),
        o.channels[1].to_bits(),
    ]
}

/// Runs the engine and `mono` side by side, comparing position, velocity and the motor's
/// cycle output bit for bit every cycle; returns how many cycles the slider was moving.
fn same_as_engine<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
    label: &str,
    stage: &StageConfig,
    trajectory: Trajectory,
    mut mono: MonoAxis<D, G>,
) -> u64 {
    let mut engine = Engine::without_stack(stage, vec![trajectory], 7);
    let mut moving = 0;
    for k in 0..CYCLES {
        engine.step(&mut ());
        mono.step();
        let axis = &engine.axes()[0];
        assert_eq!(
            (
                axis.state.position_m.to_bits(),
                axis.state.velocity_m_s.to_bits()
            ),
            (
                mono.axis().state.position_m.to_bits(),
                mono.axis().state.velocity_m_s.to_bits()
            ),
            "{label}: state differs at cycle {k}"
        );
        assert_eq!(
            bits(&axis.output),
            bits(&mono.axis().output),
            "{label}: cycle output differs at cycle {k}"
        );
        if axis.state.velocity_m_s != 0.0 {
            moving += 1;
        }
    }
    moving
}

fn laws_of(stage: &StageConfig) -> (Box<dyn FrictionLaw>, Box<dyn FrictionLaw>) {
    (
        stage.axes[0].friction.clone(),
        stage.axes[0].guide_friction.clone(),
    )
}

#[test]
fn every_bench_case_is_the_same_monomorphized_and_through_dyn() {
    for law in LAWS {
        for drive in DRIVES {
            for velocity in [1e-6, 1e-4] {
                let label = format!("{law}/{drive} at {velocity} m/s");
                let stage = case_stage("piline-single-axis.toml", law, drive);
                let traj = ramp(velocity);
                // Through `dyn` per substep.
                let (d, g) = laws_of(&stage);
                let dyn_axis = MonoAxis::new(&stage, traj.clone(), 7, d, g).expect("plate");
                let moving =
                    same_as_engine(&format!("{label}, dyn"), &stage, traj.clone(), dyn_axis);
                // Slow ramps stick most of the time (stick-slip): some cycles must move.
                assert!(moving > 0, "{label}: the slider never moves");
                // Concrete laws.
                let guide: Box<Coulomb> =
                    Box::new(concrete(&stage.axes[0].guide_friction).expect("coulomb guide"));
                let f = &stage.axes[0].friction;
                let label = format!("{label}, monomorphized");
                match law {
                    "coulomb" => {
                        let d: Box<Coulomb> = Box::new(concrete(f).expect("coulomb"));
                        let m = MonoAxis::new(&stage, traj.clone(), 7, d, guide).expect("plate");
                        same_as_engine(&label, &stage, traj, m);
                    }
                    "stribeck" => {
                        let d: Box<Stribeck> = Box::new(concrete(f).expect("stribeck"));
                        let m = MonoAxis::new(&stage, traj.clone(), 7, d, guide).expect("plate");
                        same_as_engine(&label, &stage, traj, m);
                    }
                    _ => {
                        let d: Box<LuGre> = Box::new(concrete(f).expect("lugre"));
                        let m = MonoAxis::new(&stage, traj.clone(), 7, d, guide).expect("plate");
                        same_as_engine(&label, &stage, traj, m);
                    }
                }
            }
        }
    }
}

/// A Stribeck guide: the engine's motor cannot monomorphize it and runs the `dyn` loop;
/// the concrete instantiation must agree with it.
#[test]
fn a_combination_left_to_dyn_agrees_with_its_monomorphized_twin() {
    let mut stage = case_stage("piline-single-axis.toml", "lugre", "dsdf");
    let guide = Stribeck::new(0.004, 0.003, 1e-3, 2.0, 0.0);
    stage.axes[0].guide_friction = Box::new(guide.clone());
    let traj = ramp(1e-4);
    let d: Box<LuGre> = Box::new(concrete(&stage.axes[0].friction).expect("lugre"));
    let m = MonoAxis::new(&stage, traj.clone(), 7, d, Box::new(guide)).expect("plate");
    let moving = same_as_engine("lugre + stribeck guide", &stage, traj, m);
    assert!(moving > CYCLES / 2);
}

/// Counts substep frames (and so makes the engine run the probe instantiation).
#[derive(Default)]
struct Frames(u64);

impl TraceSink for Frames {
    fn servo(&mut self, _cycle: u64, _t_s: Real, _axes: &[AxisFrame]) {}
    fn wants_substeps(&self) -> bool {
        true
    }
    fn substep(&mut self, _axis: usize, _frame: &SubstepFrame) {
        self.0 += 1;
    }
}

#[test]
fn asking_for_substep_frames_changes_nothing() {
    for law in LAWS {
        let stage = case_stage("piline-single-axis.toml", law, "dsdf");
        let mut quiet = Engine::without_stack(&stage, vec![ramp(1e-4)], 3);
        let mut traced = Engine::without_stack(&stage, vec![ramp(1e-4)], 3);
        let mut frames = Frames::default();
        for k in 0..CYCLES {
            quiet.step(&mut ());
            traced.step(&mut frames);
            let (a, b) = (&quiet.axes()[0], &traced.axes()[0]);
            assert_eq!(
                (a.state.position_m.to_bits(), a.state.velocity_m_s.to_bits()),
                (b.state.position_m.to_bits(), b.state.velocity_m_s.to_bits()),
                "{law}: cycle {k}"
            );
            assert_eq!(bits(&a.output), bits(&b.output), "{law}: cycle {k}");
        }
        let substeps = u64::from(stage.substeps);
        assert_eq!(frames.0, CYCLES * substeps, "{law}: one frame per substep");
    }
}

/// A law that forwards to another but declines the held-run shortcut
/// (`holding_capacity_n` is the trait's `None`): every substep goes through `Slider::step`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct NoShortcut(Box<dyn FrictionLaw>);

// Listed in `common::TEST_PLUGINS` (the plugin tests leave it out of resodrive's registry).
#[typetag::serde(name = "test_no_shortcut")]
impl FrictionLaw for NoShortcut {
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        self.0.step(input)
    }
    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        self.0.steady_state(velocity_m_s, normal_load_n)
    }
    fn mu_static(&self) -> Real {
        self.0.mu_static()
    }
    fn mu_dynamic(&self) -> Real {
        self.0.mu_dynamic()
    }
    fn validate(&self) -> Result<(), ParamError> {
        self.0.validate()
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn state(&self) -> Real {
        self.0.state()
    }
}

/// Held runs (a Karnopp drive contact holding the slider from rest, the substeps taken
/// without calling the laws) against the same laws declining the shortcut: the same bits
/// every cycle, for Coulomb and Stribeck, both drives, with and without texture, scatter and
/// direction asymmetry.
#[test]
fn held_runs_equal_the_substep_path() {
    let variants: [&[&str]; 2] = [
        &[],
        &[
            "x.motor.texture_amplitude=0.05",
            "x.motor.scatter=0.03",
            "x.motor.direction_asymmetry=0.1",
        ],
    ];
    for law in ["coulomb", "stribeck"] {
        for drive in DRIVES {
            for (i, extra) in variants.iter().enumerate() {
                let base = case_stage("piline-single-axis.toml", law, drive);
                let mut sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
                sets.push(format!("x.drive.type={drive}"));
                sets.push(format!("x.friction.type={law}"));
                if law == "stribeck" {
                    sets.push("x.friction.stribeck_velocity_m_s=1e-3".into());
                }
                let stage = if extra.is_empty() {
                    base
                } else {
                    let path = perf_support::stage_path("piline-single-axis.toml");
                    load_stage(&path, &sets).expect("stage loads").config
                };
                for velocity in [1e-6, 1e-4] {
                    let label = format!("{law}/{drive} variant {i} at {velocity} m/s, no shortcut");
                    let traj = ramp(velocity);
                    let (d, g) = laws_of(&stage);
                    let axis = MonoAxis::new(&stage, traj.clone(), 7, Box::new(NoShortcut(d)), g)
                        .expect("plate");
                    let moving = same_as_engine(&label, &stage, traj, axis);
                    assert!(moving > 0, "{label}: the slider never moves");
                    assert!(moving < CYCLES, "{label}: the slider never holds");
                }
            }
        }
    }
}
