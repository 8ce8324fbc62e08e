//! Friction laws (MODEL.md §4), one trait and five laws, chosen per contact in a stage
//! file by `type`: `coulomb`, `stribeck`, `lugre`, `dahl`, `gms`.
//!
//! Sign convention (the paper's eq. 6): the law returns the friction force `F_f` that
//! *opposes* the motion, so the body obeys `m v̇ = F_applied − F_f`. Static and Coulomb
//! levels scale with the normal load passed at every call: `F_s = μs N`, `F_c = μd N`.
#![warn(missing_docs)]

use resodrive_core::{ParamError, Real};

mod common;
mod coulomb;
mod dahl;
mod gms;
pub mod lab;
mod lugre;
mod stribeck;

pub use coulomb::Coulomb;
pub use dahl::Dahl;
pub use gms::{Gms, GmsParams, MAX_GMS_ELEMENTS};
pub use lugre::LuGre;
pub use stribeck::Stribeck;

/// The names the five built-in laws are registered under (the `type` key of a law table).
pub const LAW_NAMES: [&str; 5] = ["coulomb", "stribeck", "lugre", "dahl", "gms"];

/// What a contact sees during one integration step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactInput {
    /// Relative sliding velocity at the start of the step [m/s] (body minus counter-surface).
    pub velocity_m_s: Real,
    /// Normal load N over the step [N] (≥ 0; 0 means lifted off: no friction).
    pub normal_load_n: Real,
    /// Net non-friction force on the body along the contact over the step [N].
    pub applied_force_n: Real,
    /// Mass of the body whose velocity this is [kg] (used by the exact stick logic).
    pub mass_kg: Real,
    /// Step length [s] (> 0).
    pub dt_s: Real,
}

/// Result of one step of a friction law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactOutput {
    /// Friction force F_f opposing motion over the step [N]; the body obeys
    /// `v⁺ = v + (F_applied − F_f)·dt/m`.
    pub friction_force_n: Real,
    /// True when the law holds the contact stuck: then `v⁺ = 0` exactly with the force above.
    pub stuck: bool,
}

impl ContactOutput {
    /// A friction force [N] with the contact not held stuck (`stuck = false`): sliding, or
    /// at rest with a presliding force.
    #[inline(always)]
    pub fn unstuck(friction_force_n: Real) -> Self {
        Self {
            friction_force_n,
            stuck: false,
        }
    }

    /// The velocity at the end of the step implied by this output for `input`
    /// (exactly 0 when stuck).
    #[inline]
    pub fn velocity_after(&self, input: &ContactInput) -> Real {
        if self.stuck {
            0.0
        } else {
            input.velocity_m_s
                + (input.applied_force_n - self.friction_force_n) * input.dt_s / input.mass_kg
        }
    }
}

/// A friction law with its own internal state.
///
/// Contract: [`FrictionLaw::step`] never returns NaN for finite input; a stuck contact
/// (`stuck = true`) stays exactly at rest; sliding friction never does positive work on the body.
/// Implementations are registered by typetag under an explicit name
/// (`#[typetag::serde(name = "lugre")]`), so stage files stay valid when a type is renamed.
/// `Any` lets a motor model recognise the built-in laws behind a `&mut dyn FrictionLaw`
/// and run its substep loop monomorphized for them (no virtual call per substep).
#[typetag::serde(tag = "type")]
pub trait FrictionLaw: resodrive_core::Plugin + std::any::Any {
    /// Advances the law's state over one step and returns the friction force.
    ///
    /// The caller guarantees `dt_s > 0`, `mass_kg > 0`, `normal_load_n ≥ 0`.
    fn step(&mut self, input: &ContactInput) -> ContactOutput;

    /// Steady-state friction at constant sliding velocity `v` [m/s] under `normal_load_n`
    /// [N] (the Stribeck curve of this law), in closed form.
    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real;

    /// Static (breakaway) friction coefficient μs (what `F_s = μs N` uses).
    fn mu_static(&self) -> Real;

    /// Dynamic (Coulomb) friction coefficient μd.
    fn mu_dynamic(&self) -> Real;

    /// Checks every parameter; the error's key is relative to the law's table.
    fn validate(&self) -> Result<(), ParamError>;

    /// Returns the internal state to its initial value (relaxed, at rest).
    fn reset(&mut self);

    /// Internal state for traces (LuGre/Dahl: bristle deflection z [m]; GMS: mean element
    /// deflection; Coulomb/Stribeck: 1 when stuck, 0 when sliding).
    fn state(&self) -> Real;

    /// Karnopp holding at rest: `Some(F_s)` [N] if, from rest (`v = 0`) under
    /// `normal_load_n`, [`FrictionLaw::step`] returns `friction = applied` with `stuck = true`
    /// whenever `|applied| ≤ F_s`, and such a step after another leaves the law as it was;
    /// `None` (the default) for laws whose force at rest follows an internal state (LuGre,
    /// Dahl, GMS). A motor may then take a run of held substeps without calling `step`
    /// (docs/performance.md, "stuck intervals"); it calls `step` for the first substep of every run, so
    /// each change of state still goes through `step`. Coulomb and Stribeck: `μs·N` for
    /// `N > 0`.
    #[inline]
    fn holding_capacity_n(&self, normal_load_n: Real) -> Option<Real> {
        let _ = normal_load_n;
        None
    }
}

// A `friction` table in the stage schema: one of the registered plugins, by `type`.
resodrive_core::plugin_family_json_schema!(FrictionLaw, "friction");

resodrive_core::dyn_clone::clone_trait_object!(FrictionLaw);
