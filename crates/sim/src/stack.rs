//! The rigid stack of a stage on rapier3d-f64: carriages on carriages, a payload on top,
//! and what they impose on each other (MODEL.md §6).
//!
//! # One owner per quantity
//!
//! - Each **axis integrator** (the motor's `integrate_cycle`, substepped) owns its joint
//!   position q, velocity q̇ and, over a servo cycle, its mean acceleration
//!   q̈ = (q̇_end − q̇_start)/T_servo. Nobody else writes them.
//! - The **stack** owns the rest: the bodies' 3-D poses, their mass properties, and the
//!   forces the bodies exert on each other. Once per servo cycle it is told every joint's
//!   (q, q̇, q̈), and it answers, for the *next* cycle, each axis' [`AxisLoad`]: moving mass,
//!   external force along the axis (gravity along an inclined axis, coupling from the motion
//!   of the other axes and of the base), and guide normal load.
//!
//! # The scheme
//!
//! Every carriage (and the payload) is a rapier `KinematicPositionBased` body without
//! colliders, its mass properties given exactly (`additional_mass_properties`). Each cycle:
//!
//! 1. **Kinematics** (parents first): from the base and each joint's (q, q̇, q̈), the world
//!    pose, angular velocity ω and acceleration α, and the linear acceleration of every
//!    carriage origin and centre of mass, by the usual recursion (prismatic:
//!    a = a_p + α_p×r + ω_p×(ω_p×r) + 2ω_p×q̇D + q̈D; revolute: ω = ω_p + q̇D,
//!    α = α_p + q̈D + ω_p×q̇D). The base may vibrate ([`crate::stage::BaseVibration`]).
//! 2. **Rapier's poses**: the poses become the bodies' next kinematic positions and the
//!    pipeline steps; rapier moves the bodies, their world centres of mass and inertia
//!    frames, which [`Stack::carriage_pose`], [`Stack::payload_com_m`] and [`Stack::world`]
//!    read back. Nothing in a run reads them (the loads below take each centre of mass as
//!    parry does, pose × local COM, from the same poses; the records' `/tf` comes from the
//!    record's own chain), so the step is taken when a pose is read, with the latest poses:
//!    a kinematic body's position is its next kinematic position after any step, so the
//!    values are the same as stepping every cycle, and a run does not pay rapier's pipeline
//!    (it was 60 % of a single-axis run's instructions).
//! 3. **Loads** (d'Alembert, Newton–Euler on the subtree): body b needs the net force
//!    f_b = m_b (a_b − g) and torque τ_b = I_b α_b + ω_b × I_b ω_b. What the joint of axis
//!    i transmits to everything above it is F_i = Σ_{b above i} f_b and, about its carriage
//!    origin o_i, M_i = Σ (c_b − o_i) × f_b + τ_b. Then, with D_i the joint's world axis:
//!    - **external force** (the generalized force of everything but the axis' own
//!      acceleration, divided by the joint scale): prismatic
//!      Q_i = −F_i·D_i + m_i q̈_i, revolute Q_i = −M_i·D_i + I_i q̈_i, F_ext = Q_i / r_i;
//!    - **moving mass**: prismatic m_i = Σ m_b; revolute I_i/r², with the moment of
//!      inertia about the joint axis I_i = Σ (m_b |D×(c_b − o)|² + D·I_b D) and r the
//!      friction ring radius (the motor pushes tangentially at r, so the slider it drives
//!      moves s = rθ and feels I/r²);
//!    - **guide normal load**: prismatic |F_i − (F_i·D_i)D_i| (what the guide bears across
//!      its travel: weight, the lateral reactions of the motors above, inertial forces),
//!      revolute |F_i| (the bearing takes all of it), plus |M_i⊥|/`guide_span_m` when a span
//!      is given, plus `guide_preload_n`.
//!
//!    The reaction of a motor on its parent needs no term of its own: it is internal to
//!    the parent's subtree and reaches the parent's guide through the accelerations it
//!    causes (a stuck carriage's motor reaction is cancelled by its own friction on the
//!    same parent; one that accelerates loads the guide below by m a).
//!
//! The loads of cycle k feed cycle k + 1 (explicit coupling, one servo period of lag:
//! 50 µs, far below the stack's mechanical time scales). For a lone horizontal axis along
//! a base axis the coupling is exactly 0 and the guide load exactly m g + preload, bit for
//! bit the numbers a single axis uses without the stack ([`static_load`]).
//!
//! Hard stops: the integrator's slider stops at [`TravelLimits`] (perfectly plastic); the
//! stack poses rapier's bodies from the integrators' (clamped) positions, so rapier never
//! sees a carriage beyond a stop.
//!
//! Allocation: the stack's own arrays are sized at construction and its code allocates
//! nothing per cycle. Rapier 0.36's `PhysicsPipeline::step` does: it takes its
//! modified-bodies list with `mem::take` each step, so setting the next kinematic poses
//! allocates that list afresh, a few small allocations per step that never grow; they
//! happen only when a pose is read (the `stack_no_alloc` test counts them with a global
//! allocator).

use crate::engine::AxisLoad;
use crate::stage::{AxisKind, StageConfig};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{MassProperties, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};
use resodrive_core::Real;
use resodrive_motor::TravelLimits;
use std::cell::{Cell, Ref, RefCell};
use std::f64::consts::TAU;

/// Motion of one joint over the last servo cycle, in joint units (m or rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointMotion {
    /// Position at the cycle end [m] or [rad].
    pub position: Real,
    /// Velocity at the cycle end [m/s] or [rad/s].
    pub velocity: Real,
    /// Mean acceleration over the cycle [m/s²] or [rad/s²].
    pub acceleration: Real,
}

/// One axis' joint in the stack.
#[derive(Clone, Debug)]
struct Link {
    parent: Option<usize>,
    kind: AxisKind,
    /// Unit axis in the parent's frame (non-orthogonality applied).
    direction: Vector,
    /// Carriage origin in the parent's frame at q = 0 [m].
    offset: Vector,
    /// Metres at the slider per joint unit (1, or the ring radius).
    scale_m: Real,
    guide_span_m: Real,
    guide_preload_n: Real,
    travel: TravelLimits,
    handle: RigidBodyHandle,
}

/// A rigid body riding on one link (a carriage, or the payload on the top carriage).
#[derive(Clone, Debug)]
struct Body {
    link: usize,
    local_com: Vector,
    mass_kg: Real,
    principal_inertia: Vector,
    handle: RigidBodyHandle,
}

/// Kinematic state of a carriage frame in the base frame.
#[derive(Clone, Copy, Debug)]
struct Frame {
    rotation: Rotation,
    origin: Vector,
    omega: Vector,
    alpha: Vector,
    acceleration: Vector,
    axis: Vector,
}

impl Frame {
    const BASE: Self = Self {
        rotation: Rotation::IDENTITY,
        origin: Vector::ZERO,
        omega: Vector::ZERO,
        alpha: Vector::ZERO,
        acceleration: Vector::ZERO,
        axis: Vector::X,
    };
}

/// Per-body scratch: world centre of mass, net force and torque.
#[derive(Clone, Copy, Debug)]
struct Wrench {
    com: Vector,
    force: Vector,
    torque: Vector,
}

/// The rigid stack of a stage (see the module doc for the scheme).
pub struct Stack {
    /// Rapier's bodies, stepped to the latest poses when one is read ([`Stack::synced`]).
    world: RefCell<PhysicsWorld>,
    /// Whether the poses moved since rapier's last step.
    stale: Cell<bool>,
    links: Vec<Link>,
    bodies: Vec<Body>,
    /// Axis indices, parents first.
    order: Vec<usize>,
    /// `carries[i * bodies.len() + b]`: body b rides on axis i (or is its carriage).
    carries: Vec<bool>,
    frames: Vec<Frame>,
    wrenches: Vec<Wrench>,
    loads: Vec<AxisLoad>,
    guide_forces: Vec<Vector>,
    joint_accelerations: Vec<Real>,
    gravity: Vector,
    base_vibration: Option<(Vector, Real)>,
}

impl std::fmt::Debug for Stack {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stack")
            .field("links", &self.links)
            .field("bodies", &self.bodies)
            .field("loads", &self.loads)
            .finish_non_exhaustive()
    }
}

fn vec3(v: [Real; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

/// Hard stops of axis `i` at its slider [m] (a rotary axis' stops at the ring: ±θ/2·r).
pub fn travel_limits(stage: &StageConfig, i: usize) -> TravelLimits {
    let axis = &stage.axes[i];
    match axis.kind {
        AxisKind::Linear if axis.travel_m > 0.0 => TravelLimits::centred(axis.travel_m),
        AxisKind::Rotary if axis.travel_rad > 0.0 => {
            TravelLimits::centred(axis.travel_rad * axis.joint_scale_m())
        }
        _ => TravelLimits::UNLIMITED,
    }
}

/// The load of axis `i` of a stage standing still, without the stack: the weight of what
/// it carries split into the part along the (inclined) axis and the part across it, plus
/// the bearing preload. A rotary axis gets its moment of inertia about a disc-shaped rotor
/// only through the stack; here it gets I/r² of its own carriage (see [`Stack`]).
/// This is what a single axis uses when it runs without the rigid stack.
pub fn static_load(stage: &StageConfig, i: usize) -> AxisLoad {
    let config = &stage.axes[i];
    let moving_mass_kg = stage.carried_mass_kg(i);
    let dir = config.unit_direction();
    let g = stage.gravity_m_s2;
    let along = -dir[2];
    let across = (1.0 - along * along).max(0.0).sqrt();
    AxisLoad {
        moving_mass_kg,
        external_force_n: moving_mass_kg * g * along,
        guide_normal_load_n: moving_mass_kg * g * across + config.guide_preload_n,
        travel: travel_limits(stage, i),
    }
}

impl Stack {
    /// Builds the stack of a validated stage with every joint at `initial` (joint units,
    /// stage order) and computes the loads at that state.
    pub fn new(stage: &StageConfig, initial: &[JointMotion]) -> Self {
        let n = stage.axes.len();
        assert_eq!(initial.len(), n, "one joint motion per axis");
        let gravity = vec3(stage.gravity_in_base());
        let mut world = PhysicsWorld {
            gravity,
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = 1.0 / stage.servo_rate_hz;
        let mut links = Vec::with_capacity(n);
        let mut bodies = Vec::with_capacity(n + 1);
        for (i, axis) in stage.axes.iter().enumerate() {
            let direction = vec3(stage.travel_direction(i));
            let scale_m = axis.joint_scale_m();
            let inertia = match (axis.carriage_inertia_kg_m2, axis.kind) {
                (Some(i), _) => vec3(i),
                (None, AxisKind::Linear) => Vector::ZERO,
                (None, AxisKind::Rotary) => {
                    // Uniform disc of the ring radius about the axis: ½ m r² about it,
                    // ¼ m r² about any diameter (in the carriage frame, axis = direction).
                    let m = axis.carriage_mass_kg;
                    let r2 = scale_m * scale_m;
                    let d = direction;
                    let (a, c) = (0.5 * m * r2, 0.25 * m * r2);
                    // Principal axes are not the frame axes unless d is one of them;
                    // the closest frame axis takes the polar moment.
                    let k = d.abs().max_position();
                    let mut v = Vector::splat(c);
                    v[k] = a;
                    v
                }
            };
            let handle = world.bodies.insert(
                RigidBodyBuilder::kinematic_position_based()
                    .can_sleep(false)
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        axis.carriage_mass_kg,
                        inertia,
                    )),
            );
            links.push(Link {
                parent: stage.axis_index(&axis.parent),
                kind: axis.kind,
                direction,
                offset: vec3(axis.offset_m),
                scale_m,
                guide_span_m: axis.guide_span_m,
                guide_preload_n: axis.guide_preload_n,
                travel: travel_limits(stage, i),
                handle,
            });
            bodies.push(Body {
                link: i,
                local_com: Vector::ZERO,
                mass_kg: axis.carriage_mass_kg,
                principal_inertia: inertia,
                handle,
            });
        }
        if let (Some(p), Some(top)) = (&stage.payload, stage.top_axis())
            && p.mass_kg > 0.0
        {
            let local_com = vec3(p.offset_m);
            let inertia = p.inertia_kg_m2.map(vec3).unwrap_or(Vector::ZERO);
            let handle = world.bodies.insert(
                RigidBodyBuilder::kinematic_position_based()
                    .can_sleep(false)
                    .additional_mass_properties(MassProperties::new(local_com, p.mass_kg, inertia)),
            );
            bodies.push(Body {
                link: top,
                local_com,
                mass_kg: p.mass_kg,
                principal_inertia: inertia,
                handle,
            });
        }
        // Parents first: repeatedly take axes whose parent is placed.
        let mut order = Vec::with_capacity(n);
        while order.len() < n {
            let before = order.len();
            for (i, link) in links.iter().enumerate() {
                if !order.contains(&i) && link.parent.is_none_or(|p| order.contains(&p)) {
                    order.push(i);
                }
            }
            assert!(
                order.len() > before,
                "a cycle of parents (validation catches it)"
            );
        }
        let nb = bodies.len();
        let mut carries = vec![false; n * nb];
        for i in 0..n {
            for (b, body) in bodies.iter().enumerate() {
                carries[i * nb + b] = body.link == i || stage.is_above(body.link, i);
            }
        }
        let base_vibration = stage
            .base_vibration
            .map(|v| (vec3(v.amplitude_m_s2), TAU * v.frequency_hz));
        let mut stack = Self {
            world: RefCell::new(world),
            stale: Cell::new(false),
            links,
            bodies,
            order,
            carries,
            frames: vec![Frame::BASE; n],
            wrenches: vec![
                Wrench {
                    com: Vector::ZERO,
                    force: Vector::ZERO,
                    torque: Vector::ZERO,
                };
                nb
            ],
            loads: (0..n).map(|i| static_load(stage, i)).collect(),
            guide_forces: vec![Vector::ZERO; n],
            joint_accelerations: vec![0.0; n],
            gravity,
            base_vibration,
        };
        // Place the bodies where they start (no motion yet), then compute the loads.
        stack.kinematics(0.0, initial, false);
        for b in 0..stack.bodies.len() {
            let frame = stack.frames[stack.bodies[b].link];
            let pose = Pose::from_parts(frame.origin, frame.rotation);
            let world = stack.world.get_mut();
            let body = &mut world.bodies[stack.bodies[b].handle];
            body.set_position(pose, true);
            body.set_next_kinematic_position(pose);
            // Rapier folds the additional mass properties in at its next step; do it now
            // so masses and centres of mass are there before the first one.
            body.recompute_mass_properties_from_colliders(&world.colliders);
        }
        stack.loads_from_kinematics();
        stack
    }

    /// Advances the stack by one servo cycle: `joints` (stage order, joint units) is the
    /// motion the integrators made over the cycle that just ended, `t_next_s` [s] the
    /// middle of the next cycle (where the base vibration is evaluated). Then
    /// [`Stack::loads`] holds the loads for the next cycle. Allocates only inside rapier's
    /// step (see the module doc).
    pub fn step(&mut self, t_next_s: Real, joints: &[JointMotion]) {
        debug_assert_eq!(joints.len(), self.links.len());
        // 1. Kinematics from the integrators' joints.
        self.kinematics(t_next_s, joints, true);
        // 2. Rapier's bodies move to the new poses when one is next read.
        self.stale.set(true);
        // 3. Loads for the next cycle.
        self.loads_from_kinematics();
    }

    /// Rapier's world with its bodies at the latest poses: if they moved since the last
    /// step, they become the bodies' next kinematic positions and the pipeline steps once.
    fn synced(&self) -> Ref<'_, PhysicsWorld> {
        if self.stale.replace(false) {
            let mut world = self.world.borrow_mut();
            for body in &self.bodies {
                let frame = self.frames[body.link];
                world.bodies[body.handle]
                    .set_next_kinematic_position(Pose::from_parts(frame.origin, frame.rotation));
            }
            world.step();
        }
        self.world.borrow()
    }

    fn kinematics(&mut self, t_s: Real, joints: &[JointMotion], with_base_motion: bool) {
        let mut base = Frame::BASE;
        if let (Some((amplitude, omega)), true) = (self.base_vibration, with_base_motion) {
            base.acceleration = amplitude * (omega * t_s).sin();
        }
        for &i in &self.order {
            let link = &self.links[i];
            let p = link.parent.map_or(base, |p| self.frames[p]);
            let j = joints[i];
            let q = link.travel_clamp(j.position);
            let axis = p.rotation * link.direction;
            let frame = match link.kind {
                AxisKind::Linear => {
                    let r = p.rotation * (link.offset + link.direction * q);
                    let v_rel = axis * j.velocity;
                    Frame {
                        rotation: p.rotation,
                        origin: p.origin + r,
                        omega: p.omega,
                        alpha: p.alpha,
                        acceleration: p.acceleration
                            + p.alpha.cross(r)
                            + p.omega.cross(p.omega.cross(r))
                            + 2.0 * p.omega.cross(v_rel)
                            + axis * j.acceleration,
                        axis,
                    }
                }
                AxisKind::Rotary => {
                    let r = p.rotation * link.offset;
                    let spin = axis * j.velocity;
                    Frame {
                        rotation: (p.rotation * Rotation::from_axis_angle(link.direction, q))
                            .normalize(),
                        origin: p.origin + r,
                        omega: p.omega + spin,
                        alpha: p.alpha + axis * j.acceleration + p.omega.cross(spin),
                        acceleration: p.acceleration
                            + p.alpha.cross(r)
                            + p.omega.cross(p.omega.cross(r)),
                        axis,
                    }
                }
            };
            self.frames[i] = frame;
        }
        // Joint accelerations, for adding back each axis' own inertia term.
        for (a, j) in self.joint_accelerations.iter_mut().zip(joints) {
            *a = j.acceleration;
        }
    }

    fn loads_from_kinematics(&mut self) {
        let g = self.gravity;
        for (b, body) in self.bodies.iter().enumerate() {
            let frame = self.frames[body.link];
            // The world centre of mass as rapier computes it at its step, pose × local COM
            // (parry's `MassProperties::world_com`): rotation·c + origin.
            let com = frame.rotation * body.local_com + frame.origin;
            let rel = com - frame.origin;
            let a = if body.local_com == Vector::ZERO {
                frame.acceleration
            } else {
                frame.acceleration
                    + frame.alpha.cross(rel)
                    + frame.omega.cross(frame.omega.cross(rel))
            };
            let torque = if body.principal_inertia == Vector::ZERO {
                Vector::ZERO
            } else {
                let iw = |v: Vector| {
                    let local = frame.rotation.inverse() * v;
                    frame.rotation * (local * body.principal_inertia)
                };
                iw(frame.alpha) + frame.omega.cross(iw(frame.omega))
            };
            self.wrenches[b] = Wrench {
                com,
                force: body.mass_kg * (a - g),
                torque,
            };
        }
        let nb = self.bodies.len();
        for i in 0..self.links.len() {
            let link = &self.links[i];
            let frame = self.frames[i];
            let d = frame.axis;
            let own_acceleration = self.joint_accelerations[i];
            let mut force = Vector::ZERO;
            let mut moment = Vector::ZERO;
            let mut inertia = 0.0;
            for b in 0..nb {
                if !self.carries[i * nb + b] {
                    continue;
                }
                let w = self.wrenches[b];
                let body = &self.bodies[b];
                force += w.force;
                match link.kind {
                    AxisKind::Linear => {
                        inertia += body.mass_kg;
                        if link.guide_span_m > 0.0 {
                            moment += (w.com - frame.origin).cross(w.force) + w.torque;
                        }
                    }
                    AxisKind::Rotary => {
                        let arm = w.com - frame.origin;
                        moment += arm.cross(w.force) + w.torque;
                        let lever = d.cross(arm);
                        let rot = self.frames[body.link].rotation;
                        let local = rot.inverse() * d;
                        inertia += body.mass_kg * lever.length_squared()
                            + local.dot(local * body.principal_inertia);
                    }
                }
            }
            let (q_force, across, moment_across) = match link.kind {
                AxisKind::Linear => {
                    let along = force.dot(d);
                    let q = -along + inertia * own_acceleration;
                    (q, (force - d * along).length(), moment.length())
                }
                AxisKind::Rotary => {
                    let about = moment.dot(d);
                    let q = -about + inertia * own_acceleration;
                    (q, force.length(), (moment - d * about).length())
                }
            };
            let span = if link.guide_span_m > 0.0 {
                moment_across / link.guide_span_m
            } else {
                0.0
            };
            let s = link.scale_m;
            self.guide_forces[i] = force;
            self.loads[i] = AxisLoad {
                moving_mass_kg: inertia / (s * s),
                external_force_n: q_force / s,
                guide_normal_load_n: across + span + link.guide_preload_n,
                travel: link.travel,
            };
        }
    }

    /// The loads for the next cycle, one per axis (stage order).
    pub fn loads(&self) -> &[AxisLoad] {
        &self.loads
    }

    /// Force the joint of axis `i` transmits to everything above it, in the base frame [N]
    /// (F_i of the module doc: weight, inertial forces; its part across the travel is what
    /// the guide bears).
    pub fn joint_force_n(&self, i: usize) -> [Real; 3] {
        self.guide_forces[i].into()
    }

    /// Mass the stack moves with axis `i` [kg]: its carriage and all that rides on it, from
    /// the masses the stack gave rapier (equal to [`StageConfig::carried_mass_kg`]).
    pub fn carried_mass_kg(&self, i: usize) -> Real {
        let nb = self.bodies.len();
        (0..nb)
            .filter(|&b| self.carries[i * nb + b])
            .map(|b| self.bodies[b].mass_kg)
            .sum()
    }

    /// The same sum over rapier's bodies' masses (rapier keeps 1/m, so this may differ from
    /// [`Stack::carried_mass_kg`] in the last bit).
    pub fn rapier_carried_mass_kg(&self, i: usize) -> Real {
        let nb = self.bodies.len();
        (0..nb)
            .filter(|&b| self.carries[i * nb + b])
            .map(|b| self.synced().bodies[self.bodies[b].handle].mass())
            .sum()
    }

    /// Pose of axis `i`'s carriage frame in the base frame, as rapier holds it:
    /// (translation [m], rotation quaternion [x, y, z, w]).
    pub fn carriage_pose(&self, i: usize) -> ([Real; 3], [Real; 4]) {
        let pose = *self.synced().bodies[self.links[i].handle].position();
        (pose.translation.into(), pose.rotation.to_array())
    }

    /// World centre of mass of the payload, as rapier holds it [m], if there is one.
    pub fn payload_com_m(&self) -> Option<[Real; 3]> {
        let n = self.links.len();
        self.bodies
            .get(n)
            .map(|b| self.synced().bodies[b.handle].center_of_mass().into())
    }

    /// The joint axis of axis `i` in the base frame (unit).
    pub fn axis_direction(&self, i: usize) -> [Real; 3] {
        self.frames[i].axis.into()
    }

    /// The rapier world (bodies, parameters) at the latest poses, for inspection.
    pub fn world(&self) -> Ref<'_, PhysicsWorld> {
        self.synced()
    }
}

impl Link {
    #[inline]
    fn travel_clamp(&self, q: Real) -> Real {
        let s = q * self.scale_m;
        if s > self.travel.max_m {
            self.travel.max_m / self.scale_m
        } else if s < self.travel.min_m {
            self.travel.min_m / self.scale_m
        } else {
            q
        }
    }
}
