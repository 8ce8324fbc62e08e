//! The slider's equation of motion over one substep, shared by every motor family:
//! `m v̇ = F_drive + F_ext − F_f(drive contact) − F_guide` (paper eq. 6, with the guide
//! bearing and external load of MODEL.md §2), with exact stick from the friction laws and
//! hard stops at the travel limits.

use resodrive_core::{AxisState, Real};
use resodrive_friction::{ContactInput, FrictionLaw};
use std::cell::Cell;

/// Travel limits of an axis, modelled as hard stops (perfectly plastic: the slider stops
/// at the limit, its velocity into the stop is removed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TravelLimits {
    /// Lower stop [m].
    pub min_m: Real,
    /// Upper stop [m].
    pub max_m: Real,
}

impl TravelLimits {
    /// No stops.
    pub const UNLIMITED: Self = Self {
        min_m: Real::NEG_INFINITY,
        max_m: Real::INFINITY,
    };

    /// Symmetric travel `travel_m` centred on 0 (a U-781 axis has 25 mm: ±12.5 mm).
    pub fn centred(travel_m: Real) -> Self {
        Self {
            min_m: -0.5 * travel_m,
            max_m: 0.5 * travel_m,
        }
    }

    /// The hard stops applied to a step's end state `(x, v)` [m, m/s]: beyond a stop the
    /// slider sits at the stop with its velocity into the stop removed (perfectly plastic);
    /// within the travel both pass unchanged.
    #[inline(always)]
    pub fn stop(&self, position_m: Real, velocity_m_s: Real) -> (Real, Real) {
        if position_m > self.max_m {
            (self.max_m, velocity_m_s.min(0.0))
        } else if position_m < self.min_m {
            (self.min_m, velocity_m_s.max(0.0))
        } else {
            (position_m, velocity_m_s)
        }
    }
}

/// Forces of one slider substep, for traces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SliderStep {
    /// Drive-contact friction force F_f [N].
    pub friction_n: Real,
    /// Guide friction force [N].
    pub guide_friction_n: Real,
    /// Mean acceleration over the substep [m/s²].
    pub acceleration_m_s2: Real,
    /// Whether the drive-contact law reported a stick.
    pub drive_stuck: bool,
}

/// The slider integrator (stateless: the state is the [`AxisState`] passed in).
#[derive(Clone, Debug, PartialEq)]
pub struct Slider {
    /// Moving mass [kg].
    pub mass_kg: Real,
    /// External force along the axis [N] (gravity, coupling).
    pub external_force_n: Real,
    /// Guide normal load [N].
    pub guide_normal_load_n: Real,
    /// Hard stops.
    pub travel: TravelLimits,
    /// Guide friction of the last substep [N] (the drive contact's estimate of it); start at 0.
    pub guide_estimate_n: Cell<Real>,
}

impl Slider {
    /// Advances `state` by `dt_s` under the tangential drive force `drive_force_n` with
    /// the drive contact at `normal_load_n`.
    ///
    /// The drive-contact law sees the drive and external forces less the guide friction of
    /// the previous substep; the guide law then sees what the drive contact actually leaves.
    /// So each contact's stick decision includes the other contact's force (a bristle law
    /// at the tip holding the slider elastically is not mistaken by the guide for an
    /// unbalanced drive force). A law that reports `stuck` pins the velocity at exactly 0.
    /// Position uses the trapezoidal rule, exact for constant acceleration.
    ///
    /// Generic over the two laws (`dyn FrictionLaw` for trait objects), so a motor can run
    /// it monomorphized for concrete laws: same arithmetic, no virtual call.
    #[inline(always)]
    pub fn step<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
        &self,
        state: &mut AxisState,
        drive_force_n: Real,
        normal_load_n: Real,
        drive: &mut D,
        guide: &mut G,
        dt_s: Real,
    ) -> SliderStep {
        let v = state.velocity_m_s;
        let applied = drive_force_n + self.external_force_n;
        let drive_in = ContactInput {
            velocity_m_s: v,
            normal_load_n,
            applied_force_n: applied - self.guide_estimate_n.get(),
            mass_kg: self.mass_kg,
            dt_s,
        };
        let drive_out = drive.step(&drive_in);
        let guide_out = guide.step(&ContactInput {
            velocity_m_s: v,
            normal_load_n: self.guide_normal_load_n,
            applied_force_n: applied - drive_out.friction_force_n,
            mass_kg: self.mass_kg,
            dt_s,
        });
        self.guide_estimate_n.set(guide_out.friction_force_n);
        // `dt/m` hoisted by a substep loop. The drive friction enters last: the guide's force
        // is known early (it needs only `v` while sliding), the drive's ends the velocity →
        // friction → velocity chain, so it waits for one fused multiply-add.
        let dt_per_m = dt_s / self.mass_kg;
        let v_new = if guide_out.stuck || drive_out.stuck {
            0.0
        } else {
            (-drive_out.friction_force_n).mul_add(
                dt_per_m,
                (applied - guide_out.friction_force_n).mul_add(dt_per_m, v),
            )
        };
        let (x_new, v_new) = self
            .travel
            .stop(state.position_m + 0.5 * (v + v_new) * dt_s, v_new);
        let acceleration = (v_new - v) / dt_s;
        state.position_m = x_new;
        state.velocity_m_s = v_new;
        SliderStep {
            friction_n: drive_out.friction_force_n,
            guide_friction_n: guide_out.friction_force_n,
            acceleration_m_s2: acceleration,
            drive_stuck: drive_out.stuck,
        }
    }

    /// [`Slider::step`] for a substep that the drive law holds from rest (`state` at rest,
    /// the law sticking with a capacity its applied force stays within) while the guide
    /// estimate is +0: the drive friction balances the applied force, the guide carries
    /// what is left (+0), the slider stays where it is. The same values `step` computes
    /// there, without calling either law: a motor that knows a law holds (see
    /// `FrictionLaw::holding_capacity_n`) takes held substeps through this.
    #[inline(always)]
    pub fn hold(&self, state: &mut AxisState, drive_force_n: Real, dt_s: Real) -> SliderStep {
        let applied = drive_force_n + self.external_force_n;
        let friction_n = applied - self.guide_estimate_n.get();
        // As `step` at v = v_new = 0: x + ½(0 + 0)·dt (which turns −0 into +0).
        state.position_m += 0.5 * (0.0 + 0.0) * dt_s;
        state.velocity_m_s = 0.0;
        SliderStep {
            friction_n,
            guide_friction_n: applied - friction_n,
            acceleration_m_s2: 0.0,
            drive_stuck: true,
        }
    }
}
