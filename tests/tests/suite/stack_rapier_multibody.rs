//! The rigid stack's hand-written Newton–Euler recursion (`resodrive::sim::stack`) held to
//! rapier's own multibody dynamics.
//!
//! The stack poses rapier bodies kinematically and computes the loads by hand. Here the same
//! stack is built a second time in rapier3d-f64 as *dynamic* bodies on prismatic and revolute
//! multibody joints (reduced coordinates, rooted at a fixed ground turned by the stage's
//! mounting, gravity along the world's −z), and rapier's forward dynamics answers:
//!
//! - **Driving the joints.** One rapier step is affine in the actuator forces τ (one per
//!   joint: a force pair along the axis on the carriage and its parent, both at the
//!   carriage's centre of mass, or a torque pair about a revolute axis; either does work
//!   τ q̇ and nothing else): q̈ = A τ + b. From the integrators' state (q, q̇), one step with
//!   τ = 0 and one per unit τ_k give b and A = M⁻¹, rapier's inverse joint-space mass
//!   matrix; τ = A⁻¹ (q̈ − b) is the actuation that gives rapier the integrators' q̈, and a
//!   last step with it checks that rapier then moves that way. A vibrating base is one more
//!   rapier body on three prismatic degrees of freedom, driven the same way to the base
//!   acceleration.
//! - **Joint force**: rapier's τ_i against the recursion's s² m_i q̈_i − s F_ext,i (its
//!   external force is Q_i/s with Q_i = M_ii q̈_i − τ_i, s the joint scale).
//! - **Moving mass**: rapier's M_ii / s² against the recursion's.
//! - **Guide load**: a reduced-coordinate multibody never forms the reactions in its locked
//!   directions (rapier 0.36 has no impulse writeback for them), so the force the joint
//!   passes up is Newton's second law on what rides on it, with rapier's body accelerations
//!   (the change of J(q) q̇ over the step, J rapier's body Jacobians) and rapier's masses and
//!   world inertia tensors: F_i = Σ m_b (a_b − g), M_i = Σ (c_b − o_i) × f_b + I_b α_b +
//!   ω_b × I_b ω_b; then the guide's normal load by the stack's rule (the part of F_i across
//!   the travel, |M|/span, the preload). On a prismatic axis F_i · D_i must equal rapier's τ_i:
//!   rapier's joint-space dynamics and Newton's law on its bodies agree (checked).
//!
//! The joint motions are the integrators': each case runs the engine (motor, friction,
//! controller) and takes every joint's (q, q̇, q̈) of sampled servo cycles, q̈ the cycle's mean
//! (q̇_end − q̇_start)/T_servo. Because those rates are small (mm/s, mrad/s), one more test
//! draws random states with rates of 0.1 m/s and 2 rad/s, where the velocity terms
//! (Coriolis, centripetal, gyroscopic) are large. A hand calculation (a slider moving
//! radially on a spinning turntable) decides between the two if they ever disagree.
//!
//! Tolerance: rapier's step is semi-implicit (its mass matrix carries dt times the
//! gyroscopic and Coriolis derivatives) and the body accelerations are differences over one
//! step, so rapier's numbers are those of the continuous equations to O(dt · rate) relative,
//! plus the rounding of a velocity difference, ε |v| / (dt |a|). With the probe step
//! dt = 1 ns: on the integrators' motions (mm/s, mrad/s) both are below 1e-10 of the force
//! scale m_carried · 9.81 m/s² (· s for a revolute joint's torque); on the fast states
//! (rates 2v/ρ up to ~10 /s, |v| up to 0.1 m/s) about 1e-8. Measured: 1.0e-10 and 1.5e-8
//! (docs/architecture.md). The tolerances, 1e-9 and 1e-7, sit ten times above the measured
//! and far below any physical term they test (a Coriolis force of 1e-6 of the weight at
//! the integrators' rates; at the fast states, the inertial terms are of the weight's order).

use crate::stack_support::{axis, stage};

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::na::{DMatrix, DVector};
use rapier3d_f64::prelude::{
    GenericJointBuilder, JointAxesMask, MassProperties, MultibodyIndex, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};
use resodrive::core::Real;
use resodrive::sim::engine::Engine;
use resodrive::sim::stack::{JointMotion, Stack};
use resodrive::sim::stage::{AxisConfig, AxisKind, StageConfig};
use resodrive::sim::trajectory::Trajectory;
use std::f64::consts::TAU;

/// Rapier's step for the probes [s]: short, so the semi-implicit terms (dt · rate) vanish,
/// long enough that a velocity change over it is not rounding (see the module doc).
const PROBE_DT_S: Real = 1e-9;

fn vec3(v: [Real; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

/// The base frame in the world: R = R_y(pitch) R_x(roll) (the stage's `Mounting`).
fn mounting(stage: &StageConfig) -> Rotation {
    Rotation::from_axis_angle(Vector::Y, stage.mounting.pitch_rad)
        * Rotation::from_axis_angle(Vector::X, stage.mounting.roll_rad)
}

/// Principal moments of an axis' carriage along its frame axes [kg m²], as the stage file
/// defines them (AxisConfig::carriage_inertia_kg_m2): given, or a point mass (linear), or a
/// uniform disc of the ring radius about the rotation axis, ½ m r² about it, ¼ m r² across
/// (the polar moment on the frame axis closest to the direction).
fn carriage_inertia(stage: &StageConfig, i: usize) -> Vector {
    let a = &stage.axes[i];
    match (a.carriage_inertia_kg_m2, a.kind) {
        (Some(v), _) => vec3(v),
        (None, AxisKind::Linear) => Vector::ZERO,
        (None, AxisKind::Rotary) => {
            let r = a.joint_scale_m();
            let m = a.carriage_mass_kg;
            let d = vec3(stage.travel_direction(i));
            let mut v = Vector::splat(0.25 * m * r * r);
            v[d.abs().max_position()] = 0.5 * m * r * r;
            v
        }
    }
}

/// What one generalized coordinate of the rapier model is.
#[derive(Clone, Copy, Debug)]
enum Dof {
    /// The joint of stage axis `i`.
    Axis(usize),
    /// Base translation along base axis `k` (a vibrating base).
    Base(usize),
}

/// The stack as dynamic rapier bodies on multibody joints, at one state.
struct Model {
    world: PhysicsWorld,
    multibody: MultibodyIndex,
    ground: RigidBodyHandle,
    base: Option<RigidBodyHandle>,
    carriages: Vec<RigidBodyHandle>,
    /// Every moving body (carriages, then the payload) with the axis it rides on directly.
    bodies: Vec<(RigidBodyHandle, usize)>,
    /// The generalized coordinates, with their offset in rapier's generalized vectors.
    dofs: Vec<(Dof, usize)>,
}

/// Parents first.
fn order(stage: &StageConfig) -> Vec<usize> {
    let n = stage.axes.len();
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        for i in 0..n {
            let parent = stage.axis_index(&stage.axes[i].parent);
            if !order.contains(&i) && parent.is_none_or(|p| order.contains(&p)) {
                order.push(i);
            }
        }
    }
    order
}

impl Model {
    /// Builds the stack at joint positions and velocities `joints` (stage order, joint
    /// units), base at rest, with actuation `tau` (one per [`Model::dofs`] entry: the axes
    /// in stage order, then the base's x, y, z).
    fn new(stage: &StageConfig, joints: &[JointMotion], tau: &[Real]) -> Self {
        let r = mounting(stage);
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -stage.gravity_m_s2),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = PROBE_DT_S;
        let ground = world.bodies.insert(
            RigidBodyBuilder::fixed()
                .pose(Pose::from_parts(Vector::ZERO, r))
                .can_sleep(false),
        );
        let dynamic = |mass: Real, com: Vector, inertia: Vector| {
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(com, mass, inertia))
        };
        // A vibrating base: 1 kg on three prismatic degrees of freedom along the base axes.
        let base = stage.base_vibration.map(|_| {
            let b = world
                .bodies
                .insert(dynamic(1.0, Vector::ZERO, Vector::ZERO));
            let joint = GenericJointBuilder::new(JointAxesMask::ANG_AXES).build();
            world
                .multibody_joints
                .insert(ground, b, joint, true)
                .expect("base joint");
            b
        });
        let root = base.unwrap_or(ground);
        let n = stage.axes.len();
        let mut carriages = vec![root; n];
        for i in order(stage) {
            let a = &stage.axes[i];
            let parent = stage.axis_index(&a.parent).map_or(root, |p| carriages[p]);
            let d = vec3(stage.travel_direction(i));
            // Joint frames turn rapier's joint x axis onto d; the child frame keeps the
            // parent's orientation at q = 0 (the carriage frame of the stage).
            let q = Rotation::from_rotation_arc(Vector::X, d);
            let locked = match a.kind {
                AxisKind::Linear => JointAxesMask::LOCKED_PRISMATIC_AXES,
                AxisKind::Rotary => JointAxesMask::LOCKED_REVOLUTE_AXES,
            };
            let joint = GenericJointBuilder::new(locked)
                .local_frame1(Pose::from_parts(vec3(a.offset_m), q))
                .local_frame2(Pose::from_parts(Vector::ZERO, q))
                .build();
            let c = world.bodies.insert(dynamic(
                a.carriage_mass_kg,
                Vector::ZERO,
                carriage_inertia(stage, i),
            ));
            world
                .multibody_joints
                .insert(parent, c, joint, true)
                .expect("axis joint");
            carriages[i] = c;
        }
        let mut bodies: Vec<(RigidBodyHandle, usize)> =
            carriages.iter().copied().zip(0..n).collect();
        if let (Some(p), Some(top)) = (&stage.payload, stage.top_axis())
            && p.mass_kg > 0.0
        {
            let inertia = p.inertia_kg_m2.map(vec3).unwrap_or(Vector::ZERO);
            let h = world
                .bodies
                .insert(dynamic(p.mass_kg, vec3(p.offset_m), inertia));
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES).build();
            world
                .multibody_joints
                .insert(carriages[top], h, joint, true)
                .expect("payload joint");
            bodies.push((h, top));
        }
        for (h, _) in &bodies {
            let colliders = &world.colliders;
            world.bodies[*h].recompute_mass_properties_from_colliders(colliders);
        }
        let multibody = world
            .multibody_joints
            .rigid_body_link(carriages[0])
            .expect("in the multibody")
            .multibody;
        let mut model = Self {
            world,
            multibody,
            ground,
            base,
            carriages,
            bodies,
            dofs: Vec::new(),
        };
        model.set_state(stage, joints);
        model.actuate(stage, tau);
        model
    }

    /// Puts every joint at its (q, q̇); no joint damping (rapier defaults revolute joints
    /// to 0.1 N m s/rad, which the stack does not have).
    fn set_state(&mut self, stage: &StageConfig, joints: &[JointMotion]) {
        let w = &mut self.world;
        let mb = w
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .unwrap();
        // Settle the root's type (fixed ground) before the degrees of freedom are counted.
        mb.forward_kinematics(&w.bodies, true);
        mb.damping_mut().fill(0.0);
        let ndofs = mb.ndofs();
        let (mut q, mut v) = (vec![0.0; ndofs], vec![0.0; ndofs]);
        let mut offset = 0;
        let mut dofs = Vec::new();
        for link in mb.links() {
            let h = link.rigid_body_handle();
            let k = link.joint().ndofs();
            if let Some(i) = self.carriages.iter().position(|&c| c == h) {
                assert_eq!(k, 1);
                // The stack clamps at the hard stops; rapier has none, so stay inside them.
                let a = &stage.axes[i];
                let half = 0.5
                    * match a.kind {
                        AxisKind::Linear => a.travel_m,
                        AxisKind::Rotary => a.travel_rad,
                    };
                assert!(
                    half == 0.0 || joints[i].position.abs() <= half,
                    "inside the travel"
                );
                q[offset] = joints[i].position;
                v[offset] = joints[i].velocity;
                dofs.push((Dof::Axis(i), offset));
            } else if Some(h) == self.base {
                assert_eq!(k, 3);
                for c in 0..3 {
                    dofs.push((Dof::Base(c), offset + c));
                }
            } else {
                assert_eq!(k, 0, "ground and payload have no degree of freedom");
            }
            offset += k;
        }
        assert_eq!(offset, ndofs);
        mb.apply_displacements(&q);
        mb.generalized_velocity_mut().copy_from_slice(&v);
        mb.forward_kinematics(&w.bodies, false);
        mb.update_rigid_bodies(&mut w.bodies, true);
        dofs.sort_by_key(|(d, _)| match d {
            Dof::Axis(i) => *i,
            Dof::Base(k) => 100 + k,
        });
        self.dofs = dofs;
    }

    /// Applies the actuator forces: a force pair along a prismatic axis on the carriage and
    /// its parent at the carriage's centre of mass, a torque pair about a revolute axis, a
    /// force on the base body along a base axis.
    fn actuate(&mut self, stage: &StageConfig, tau: &[Real]) {
        assert_eq!(tau.len(), self.dofs.len());
        let root = self.base.unwrap_or(self.ground);
        for (&(dof, _), &t) in self.dofs.iter().zip(tau) {
            let bodies = &mut self.world.bodies;
            match dof {
                Dof::Axis(i) => {
                    let a = &stage.axes[i];
                    let parent = stage
                        .axis_index(&a.parent)
                        .map_or(root, |p| self.carriages[p]);
                    let c = self.carriages[i];
                    let d = bodies[parent].position().rotation * vec3(stage.travel_direction(i));
                    match a.kind {
                        AxisKind::Linear => {
                            let at = bodies[c].center_of_mass();
                            bodies[c].add_force(t * d, true);
                            bodies[parent].add_force_at_point(-t * d, at, true);
                        }
                        AxisKind::Rotary => {
                            bodies[c].add_torque(t * d, true);
                            bodies[parent].add_torque(-t * d, true);
                        }
                    }
                }
                Dof::Base(k) => {
                    let b = self.base.unwrap();
                    let mut e = Vector::ZERO;
                    e[k] = 1.0;
                    let axis = bodies[self.ground].position().rotation * e;
                    bodies[b].add_force(t * axis, true);
                }
            }
        }
    }

    /// (linear COM velocity, angular velocity) of every moving body, world frame, from
    /// rapier's body Jacobians and generalized velocities.
    fn body_velocities(&self) -> Vec<(Vector, Vector)> {
        let mbs = &self.world.multibody_joints;
        let mb = mbs.get_multibody(self.multibody).unwrap();
        let v = DVector::from_column_slice(mb.generalized_velocity().as_slice());
        self.bodies
            .iter()
            .map(|(h, _)| {
                let link = mbs.rigid_body_link(*h).unwrap().id;
                let jv = mb.body_jacobian(link) * &v;
                (
                    Vector::new(jv[0], jv[1], jv[2]),
                    Vector::new(jv[3], jv[4], jv[5]),
                )
            })
            .collect()
    }

    /// One rapier step; the generalized accelerations rapier used, per [`Model::dofs`].
    fn step(&mut self) -> Vec<Real> {
        self.world.step();
        let mb = self
            .world
            .multibody_joints
            .get_multibody(self.multibody)
            .unwrap();
        let a = mb.generalized_acceleration();
        self.dofs.iter().map(|&(_, o)| a[o]).collect()
    }
}

/// What rapier says about every axis at one state.
#[derive(Debug)]
struct RapierAnswer {
    /// Actuator force of each joint [N] or [N m].
    tau: Vec<Real>,
    /// M_ii [kg] or [kg m²].
    mass_diag: Vec<Real>,
    /// Force each joint passes up, base frame [N].
    joint_force: Vec<Vector>,
    /// Moment about each carriage origin, base frame [N m].
    joint_moment: Vec<Vector>,
    /// Guide normal load by the stack's rule [N].
    guide_load: Vec<Real>,
    /// Largest |q̈_rapier − q̈_target| after actuation [joint units/s²].
    residual: Real,
    /// Carriage poses (translation, rotation) in the base frame.
    poses: Vec<(Vector, Rotation)>,
}

fn dof_count(stage: &StageConfig) -> usize {
    stage.axes.len() + if stage.base_vibration.is_some() { 3 } else { 0 }
}

/// Base acceleration at `t_s` in the base frame, as the stage defines it.
fn base_acceleration(stage: &StageConfig, t_s: Real) -> Vector {
    stage.base_vibration.map_or(Vector::ZERO, |v| {
        vec3(v.amplitude_m_s2) * (TAU * v.frequency_hz * t_s).sin()
    })
}

/// Rapier's answer at the joints' (q, q̇) when they must accelerate at their q̈ and the base
/// at its vibration's acceleration at `t_s`.
fn rapier(stage: &StageConfig, t_s: Real, joints: &[JointMotion]) -> RapierAnswer {
    let n = dof_count(stage);
    let zero = vec![0.0; n];
    let b = Model::new(stage, joints, &zero).step();
    // A = M⁻¹ (rapier's, with its dt-terms: exact as dt → 0), column by column.
    let mut a = DMatrix::zeros(n, n);
    for k in 0..n {
        let mut e = zero.clone();
        e[k] = 1.0;
        let ak = Model::new(stage, joints, &e).step();
        for r in 0..n {
            a[(r, k)] = ak[r] - b[r];
        }
    }
    let model = Model::new(stage, joints, &zero);
    let base_a = base_acceleration(stage, t_s);
    let target: Vec<Real> = model
        .dofs
        .iter()
        .map(|&(d, _)| match d {
            Dof::Axis(i) => joints[i].acceleration,
            Dof::Base(k) => base_a[k],
        })
        .collect();
    let rhs = DVector::from_iterator(n, target.iter().zip(&b).map(|(t, b)| t - b));
    let tau = a.clone().lu().solve(&rhs).expect("M⁻¹ is invertible");
    let m = a.try_inverse().expect("M⁻¹ is invertible");
    let mut model = Model::new(stage, joints, tau.as_slice());
    let before = model.body_velocities();
    let com_before: Vec<Vector> = model
        .bodies
        .iter()
        .map(|(h, _)| model.world.bodies[*h].center_of_mass())
        .collect();
    let inertia_before: Vec<_> = model
        .bodies
        .iter()
        .map(|(h, _)| {
            model.world.bodies[*h]
                .mass_properties()
                .effective_angular_inertia()
        })
        .collect();
    let masses: Vec<Real> = model
        .bodies
        .iter()
        .map(|(h, _)| model.world.bodies[*h].mass())
        .collect();
    let poses: Vec<(Vector, Rotation)> = (0..stage.axes.len())
        .map(|i| {
            let p = model.world.bodies[model.carriages[i]].position();
            (p.translation, p.rotation)
        })
        .collect();
    let r = mounting(stage);
    let base_origin = model.base.map_or(Vector::ZERO, |b| {
        model.world.bodies[b].position().translation
    });
    let achieved = model.step();
    let after = model.body_velocities();
    let residual = achieved
        .iter()
        .zip(&target)
        .map(|(a, t)| (a - t).abs())
        .fold(0.0, Real::max);
    let g = model.world.gravity;
    let dt = PROBE_DT_S;
    let wrenches: Vec<(Vector, Vector, Vector)> = (0..model.bodies.len())
        .map(|b| {
            let (v0, w0) = before[b];
            let (v1, w1) = after[b];
            let acc = (v1 - v0) / dt;
            let alpha = (w1 - w0) / dt;
            let i = inertia_before[b];
            let force = masses[b] * (acc - g);
            let torque = i * alpha + w0.cross(i * w0);
            (com_before[b], force, torque)
        })
        .collect();
    let na = stage.axes.len();
    let mut joint_force = Vec::with_capacity(na);
    let mut joint_moment = Vec::with_capacity(na);
    let mut guide_load = Vec::with_capacity(na);
    let mut tau_axes = vec![0.0; na];
    let mut mass_diag = vec![0.0; na];
    for (k, &(d, _)) in model.dofs.iter().enumerate() {
        if let Dof::Axis(i) = d {
            tau_axes[i] = tau[k];
            mass_diag[i] = m[(k, k)];
        }
    }
    for i in 0..na {
        let a = &stage.axes[i];
        let origin = poses[i].0;
        let parent_rot = stage.axis_index(&a.parent).map_or(r, |p| poses[p].1);
        let d = parent_rot * vec3(stage.travel_direction(i));
        let (mut f, mut mo) = (Vector::ZERO, Vector::ZERO);
        for (b, &(_, on)) in model.bodies.iter().enumerate() {
            if on == i || stage.is_above(on, i) {
                let (c, fb, tb) = wrenches[b];
                f += fb;
                mo += (c - origin).cross(fb) + tb;
            }
        }
        let (across, moment_across) = match a.kind {
            AxisKind::Linear => ((f - d * f.dot(d)).length(), mo.length()),
            AxisKind::Rotary => (f.length(), (mo - d * mo.dot(d)).length()),
        };
        let span = if a.guide_span_m > 0.0 {
            moment_across / a.guide_span_m
        } else {
            0.0
        };
        joint_force.push(r.inverse() * f);
        joint_moment.push(r.inverse() * mo);
        guide_load.push(across + span + a.guide_preload_n);
    }
    RapierAnswer {
        tau: tau_axes,
        mass_diag,
        joint_force,
        joint_moment,
        guide_load,
        residual,
        poses: poses
            .iter()
            .map(|(t, q)| (r.inverse() * (*t - base_origin), r.inverse() * *q))
            .collect(),
    }
}

/// Largest deviations of one comparison, each relative to the axis' force scale.
#[derive(Clone, Copy, Debug, Default)]
struct Worst {
    moving_mass: Real,
    joint_force: Real,
    external_force: Real,
    guide_force: Real,
    guide_load: Real,
    newton: Real,
    pose_m: Real,
    residual: Real,
    samples: usize,
}

impl Worst {
    fn max(&mut self, other: Worst) {
        self.moving_mass = self.moving_mass.max(other.moving_mass);
        self.joint_force = self.joint_force.max(other.joint_force);
        self.external_force = self.external_force.max(other.external_force);
        self.guide_force = self.guide_force.max(other.guide_force);
        self.guide_load = self.guide_load.max(other.guide_load);
        self.newton = self.newton.max(other.newton);
        self.pose_m = self.pose_m.max(other.pose_m);
        self.residual = self.residual.max(other.residual);
        self.samples += other.samples;
    }

    fn largest(&self) -> Real {
        [
            self.moving_mass,
            self.joint_force,
            self.external_force,
            self.guide_force,
            self.guide_load,
            self.newton,
        ]
        .into_iter()
        .fold(0.0, Real::max)
    }
}

/// The recursion and rapier at one state; deviations relative to each axis' force scale
/// m_carried · 9.81 m/s² (· s for the joint force of a revolute axis, / s for its inertia).
fn compare(stage: &StageConfig, t_s: Real, joints: &[JointMotion]) -> Worst {
    let mut stack = Stack::new(stage, joints);
    stack.step(t_s, joints);
    let rapier = rapier(stage, t_s, joints);
    let mut worst = Worst {
        samples: 1,
        residual: rapier.residual,
        ..Worst::default()
    };
    for (i, load) in stack.loads().iter().enumerate() {
        let a = &stage.axes[i];
        let s = a.joint_scale_m();
        let q_dd = joints[i].acceleration;
        let carried = stage.carried_mass_kg(i);
        let force_scale = carried * 9.81;
        let tau_rec = load.moving_mass_kg * s * s * q_dd - s * load.external_force_n;
        let ext_rapier = (rapier.mass_diag[i] * q_dd - rapier.tau[i]) / s;
        let f_rec = vec3(stack.joint_force_n(i));
        // The joint's axis in the base frame (the parent's orientation times its direction).
        let d = stage
            .axis_index(&a.parent)
            .map_or(Rotation::IDENTITY, |p| rapier.poses[p].1)
            * vec3(stage.travel_direction(i));
        let newton = match a.kind {
            // Along a prismatic axis the joint passes up exactly the actuator force.
            AxisKind::Linear => (rapier.joint_force[i].dot(d) - rapier.tau[i]).abs() / force_scale,
            // About a revolute axis the moment it passes up is the actuator torque.
            AxisKind::Rotary => {
                (rapier.joint_moment[i].dot(d) - rapier.tau[i]).abs() / (force_scale * s)
            }
        };
        let (pose_t, pose_q) = stack.carriage_pose(i);
        let (rt, rq) = rapier.poses[i];
        let dq = Rotation::from_array(pose_q).inverse() * rq;
        let pose_err = (vec3(pose_t) - rt).length() + 2.0 * dq.xyz().length() * s;
        let dev = Worst {
            moving_mass: (load.moving_mass_kg - rapier.mass_diag[i] / (s * s)).abs() / carried,
            joint_force: (tau_rec - rapier.tau[i]).abs() / (force_scale * s),
            external_force: (load.external_force_n - ext_rapier).abs() / force_scale,
            guide_force: (f_rec - rapier.joint_force[i]).length() / force_scale,
            guide_load: (load.guide_normal_load_n - rapier.guide_load[i]).abs() / force_scale,
            newton,
            pose_m: pose_err,
            residual: 0.0,
            samples: 0,
        };
        worst.max(dev);
    }
    worst
}

/// Runs the engine on `stage` along `trajectories` for `cycles` servo cycles and compares
/// the recursion with rapier at every `every`-th cycle's joint motions.
fn along_the_integrators(
    stage: &StageConfig,
    trajectories: Vec<Trajectory>,
    cycles: u64,
    every: u64,
) -> Worst {
    let mut engine = Engine::new(stage, trajectories, 7);
    let period = 1.0 / stage.servo_rate_hz;
    let n = stage.axes.len();
    let mut v_prev = vec![0.0; n];
    let mut worst = Worst::default();
    let mut largest_acc: Real = 0.0;
    for k in 1..=cycles {
        engine.step(&mut ());
        let joints: Vec<JointMotion> = engine
            .frames()
            .iter()
            .zip(&v_prev)
            .map(|(f, v0)| JointMotion {
                position: f.position_m,
                velocity: f.velocity_m_s,
                acceleration: (f.velocity_m_s - v0) / period,
            })
            .collect();
        for (v, j) in v_prev.iter_mut().zip(&joints) {
            *v = j.velocity;
        }
        if k % every == 0 {
            largest_acc = joints
                .iter()
                .map(|j| j.acceleration.abs())
                .fold(largest_acc, Real::max);
            let t_next_mid = engine.time_s() + 0.5 * period;
            worst.max(compare(stage, t_next_mid, &joints));
        }
    }
    assert!(
        largest_acc > 0.01,
        "the integrators must move the joints (largest |q̈| {largest_acc})"
    );
    worst
}

fn ramp(velocity: Real, acceleration: Real) -> Trajectory {
    Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: velocity,
        acceleration_m_s2: acceleration,
    }
}

/// The U-781 XY pair with its payload at `offset_m` [m] with inertia `inertia_kg_m2`
/// [kg m²] (TOML arrays).
fn xy_with_payload(offset_m: &str, inertia_kg_m2: &str) -> StageConfig {
    let offset = format!("payload.offset_m={offset_m}");
    let inertia = format!("payload.inertia_kg_m2={inertia_kg_m2}");
    stage("u781-xy.toml", &[offset.as_str(), inertia.as_str()])
}

/// The rotary axis of rotary-stage.toml, named `r`.
fn rotor() -> AxisConfig {
    let mut r = stage("rotary-stage.toml", &[]).axes.remove(0);
    r.name = "r".into();
    r
}

/// A rotation stage under the U-781 XY pair: the rotary axis of rotary-stage.toml at the
/// bottom, x on its rotor 10 mm up and 5 mm off the axis, y on x, the XY payload on y.
fn rotary_under_xy() -> StageConfig {
    let mut st = xy_with_payload("[0.01, -0.005, 0.02]", "[1e-4, 2e-4, 3e-4]");
    let mut axes = vec![rotor()];
    axes.append(&mut st.axes);
    axes[1].parent = "r".into();
    axes[1].offset_m = [0.005, 0.0, 0.01];
    st.axes = axes;
    st.validate().expect("a valid stage");
    st
}

/// A rotation stage on top of the U-781 XY pair: the rotor on y, the payload off its axis.
fn rotary_on_xy() -> StageConfig {
    let mut st = xy_with_payload("[0.004, 0.003, 0.01]", "[2e-5, 2e-5, 4e-5]");
    let mut r = rotor();
    r.parent = "y".into();
    r.offset_m = [0.0, 0.0, 0.012];
    st.axes.push(r);
    st.validate().expect("a valid stage");
    st
}

fn report(case: &str, worst: &Worst, tolerance: Real) {
    eprintln!("{case}: {worst:?}");
    assert!(
        worst.largest() <= tolerance,
        "{case}: the recursion and rapier differ by {:.3e} of the force scale (tolerance {tolerance:e}): {worst:?}",
        worst.largest()
    );
    assert!(
        worst.pose_m < 1e-12,
        "{case}: poses differ by {} m",
        worst.pose_m
    );
    assert!(
        worst.residual < 1e-9,
        "{case}: rapier's q̈ misses by {}",
        worst.residual
    );
}

/// On the integrators' motions (see the module doc: measured 1.0e-10).
const ALONG_INTEGRATORS: Real = 1e-9;
/// On the fast random states (measured 1.5e-8).
const FAST_STATES: Real = 1e-7;

#[test]
fn gravity_on_the_xy_stage() {
    let st = stage("u781-xy.toml", &[]);
    let w = along_the_integrators(&st, vec![ramp(1e-3, 0.5), ramp(-1e-3, 0.5)], 400, 20);
    report("gravity", &w, ALONG_INTEGRATORS);
}

#[test]
fn an_inclined_base() {
    let st = stage(
        "u781-xy.toml",
        &["mounting.pitch_rad=0.35", "mounting.roll_rad=-0.2"],
    );
    let w = along_the_integrators(&st, vec![ramp(1e-3, 0.5), ramp(1e-3, 0.5)], 400, 20);
    report("inclined base", &w, ALONG_INTEGRATORS);
}

#[test]
fn a_vibrating_base() {
    let st = stage(
        "u781-xy.toml",
        &["base_vibration={amplitude_m_s2=[0.3, -0.2, 0.5], frequency_hz=120.0}"],
    );
    let w = along_the_integrators(&st, vec![ramp(5e-4, 0.5), ramp(5e-4, 0.5)], 400, 20);
    report("vibrating base", &w, ALONG_INTEGRATORS);
}

#[test]
fn an_offset_payload() {
    let st = stage(
        "u781-xy.toml",
        &[
            "payload.offset_m=[0.03, -0.02, 0.04]",
            "payload.inertia_kg_m2=[1e-4, 2e-4, 3e-4]",
        ],
    );
    let w = along_the_integrators(&st, vec![ramp(1e-3, 1.0), ramp(-1e-3, 1.0)], 400, 20);
    report("offset payload", &w, ALONG_INTEGRATORS);
}

#[test]
fn a_rotary_axis_under_an_xy_pair() {
    let st = rotary_under_xy();
    let r = st.axes[axis(&st, "r")].joint_scale_m();
    let w = along_the_integrators(
        &st,
        vec![ramp(2e-4 / r, 0.5 / r), ramp(1e-3, 0.5), ramp(1e-3, 0.5)],
        400,
        20,
    );
    report("rotary under XY", &w, ALONG_INTEGRATORS);
}

/// xorshift64*: a fixed, dependency-free sequence of uniform numbers in [−1, 1).
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> Real {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as Real / (1u64 << 52) as Real - 1.0
    }
}

/// Random states with fast rates: 0.1 m/s and 20 m/s² on the linear axes, 2 rad/s and
/// 50 rad/s² on the rotary ones, anywhere in the travel, on every stack shape above.
#[test]
fn fast_random_states() {
    let stages = [
        rotary_under_xy(),
        rotary_on_xy(),
        stage(
            "u781-xy.toml",
            &[
                "payload.offset_m=[0.03, -0.02, 0.04]",
                "payload.inertia_kg_m2=[1e-4, 2e-4, 3e-4]",
                "mounting.pitch_rad=0.35",
                "mounting.roll_rad=-0.2",
                "base_vibration={amplitude_m_s2=[0.3, -0.2, 0.5], frequency_hz=120.0}",
            ],
        ),
        stage("xyz-stack.toml", &[]),
    ];
    let mut draw = Draw(0x9e37_79b9_7f4a_7c15);
    let mut worst = Worst::default();
    for st in &stages {
        for _ in 0..12 {
            let joints: Vec<JointMotion> = st
                .axes
                .iter()
                .map(|a| match a.kind {
                    AxisKind::Linear => JointMotion {
                        position: 0.45 * a.travel_m * draw.next(),
                        velocity: 0.1 * draw.next(),
                        acceleration: 20.0 * draw.next(),
                    },
                    AxisKind::Rotary => JointMotion {
                        position: 3.0 * draw.next(),
                        velocity: 2.0 * draw.next(),
                        acceleration: 50.0 * draw.next(),
                    },
                })
                .collect();
            let t = 0.01 * (1.0 + draw.next());
            worst.max(compare(st, t, &joints));
        }
    }
    report("fast random states", &worst, FAST_STATES);
}

/// A hand calculation both must meet: on a turntable spinning at ω about the vertical, a
/// slider (point mass m) at radius ρ moves outwards at v, no acceleration along its guide.
/// In the turntable's frame its acceleration is (−ω²ρ, 2ωv, 0) (centripetal, Coriolis), so
/// its guide passes up F = m (−ω²ρ, 2ωv, g): the motor holds −mω²ρ along the travel (the
/// external force is the centrifugal +mω²ρ), the guide bears m √((2ωv)² + g²) across it.
/// The turntable's moment of inertia I = I_rotor + mρ² grows at 2mρv, so keeping ω takes
/// the torque 2mρvω: its external force at the ring is −2mρvω/r.
#[test]
fn a_slider_on_a_turntable_by_hand() {
    let rot = stage("rotary-stage.toml", &["payload.mass_kg=0.0"]);
    let xy = stage("u781-xy.toml", &["x.guide_span_m=0.0"]);
    let mut st = xy.clone();
    let mut r = rot.axes[0].clone();
    r.name = "r".into();
    let mut x = xy.axes[0].clone();
    x.parent = "r".into();
    x.travel_m = 0.0;
    st.axes = vec![r, x];
    st.payload = None;
    st.validate().expect("a valid stage");
    let (m, ring) = (st.axes[1].carriage_mass_kg, st.axes[0].joint_scale_m());
    let (omega, rho, v, g) = (3.0, 0.04, 0.2, st.gravity_m_s2);
    let joints = [
        JointMotion {
            position: 0.7,
            velocity: omega,
            acceleration: 0.0,
        },
        JointMotion {
            position: rho,
            velocity: v,
            acceleration: 0.0,
        },
    ];
    let mut stack = Stack::new(&st, &joints);
    stack.step(0.0, &joints);
    let rapier = rapier(&st, 0.0, &joints);
    let loads = stack.loads();
    let i_rotor = 0.5 * st.axes[0].carriage_mass_kg * ring * ring;
    let hand_x_ext = m * omega * omega * rho;
    let hand_x_guide = m * ((2.0 * omega * v).powi(2) + g * g).sqrt() + st.axes[1].guide_preload_n;
    let hand_r_mass = (i_rotor + m * rho * rho) / (ring * ring);
    let hand_r_ext = -2.0 * m * rho * v * omega / ring;
    let close = |what: &str, got: Real, want: Real, tol: Real| {
        assert!(
            (got - want).abs() <= tol * want.abs(),
            "{what}: {got} vs the hand calculation's {want}"
        );
    };
    // The recursion, to rounding.
    close(
        "recursion x external",
        loads[1].external_force_n,
        hand_x_ext,
        1e-12,
    );
    close(
        "recursion x guide",
        loads[1].guide_normal_load_n,
        hand_x_guide,
        1e-12,
    );
    close(
        "recursion r moving mass",
        loads[0].moving_mass_kg,
        hand_r_mass,
        1e-12,
    );
    close(
        "recursion r external",
        loads[0].external_force_n,
        hand_r_ext,
        1e-12,
    );
    // Rapier, to O(dt · rate) (1e-8 at dt = 1 ns, rates 2v/ρ = 10 /s).
    // Q = M_ii q̈ − τ with q̈ = 0.
    let rapier_x_ext = -rapier.tau[1];
    let rapier_r_ext = -rapier.tau[0] / ring;
    close("rapier x external", rapier_x_ext, hand_x_ext, FAST_STATES);
    close(
        "rapier x guide",
        rapier.guide_load[1],
        hand_x_guide,
        FAST_STATES,
    );
    close(
        "rapier r moving mass",
        rapier.mass_diag[0] / (ring * ring),
        hand_r_mass,
        FAST_STATES,
    );
    close("rapier r external", rapier_r_ext, hand_r_ext, FAST_STATES);
}
