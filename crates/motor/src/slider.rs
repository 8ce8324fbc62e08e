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
        let mut x_new = state.position_m + 0.5 * (v + v_new) * dt_s;
        let mut v_new = v_new;
        if x_new > self.travel.max_m {
            x_new = self.travel.max_m;
            v_new = v_new.min(0.0);
        } else if x_new < self.travel.min_m {
            x_new = self.travel.min_m;
            v_new = v_new.max(0.0);
        }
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
}
