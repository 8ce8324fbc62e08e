//! The tip contact's substep loop (`contact = "tip"`, after Wallaschek's contact mechanics,
//! the paper's ref. [10]; see the parent module's docs for the model).

use super::{ResonantPlate, Run, Sums, friction_variation};
use crate::modes::Cx;
use crate::texture::TextureCursor;
use resodrive_core::{Real, SubstepFrame};
use resodrive_friction::{ContactInput, FrictionLaw};

/// Smallest fraction of a substep the tip contact splits off at a slip reversal.
const MIN_SPLIT: Real = 1e-6;

/// Largest `ω·h` the tip contact's explicit normal integration accepts.
pub(super) const MAX_CONTACT_OMEGA_H: Real = 0.25;

impl ResonantPlate {
    pub(super) fn cycle_tip<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
        &mut self,
        run: Run<'_, D, G>,
    ) -> Sums {
        let Run {
            input,
            waveform,
            state,
            ..
        } = run;
        let n = input.clock.substeps as usize;
        let h = input.clock.substep_s();
        let t0 = input.clock.cycle_start_s(input.cycle);
        let m = input.moving_mass_kg;
        let f_ext = input.external_force_n;
        let travel = input.travel;
        let normal_contact = self.normal_contact();
        let compliance = self.tip_compliance_m_per_n;
        let shift = Cx::expi(self.ellipse_phase_rad);
        let lever = self.rocking_lever_m();
        let varies = self.texture_amplitude != 0.0 || self.scatter != 0.0;
        let asym = self.direction_asymmetry;
        let push_dir = waveform.electrode.sign();
        let want = run.probe.wants_substeps();
        let st = &mut self.state;
        let mut body = st.body.unwrap_or_else(|| normal_contact.rest());
        let mut now = st.modes.tip(shift);
        let mut normal_now =
            normal_contact.force(&body, compliance * now.y, compliance * now.y_dot);
        let mut cursor = TextureCursor::default();
        let mut guide_estimate = st.guide_friction_n;
        let mut last_friction = st.tip_friction_n;
        let mut sums = Sums::default();
        for j in 0..n {
            st.modes.advance();
            let next = st.modes.tip(shift);
            normal_contact.step_body(&mut body, normal_now, h);
            let normal_next =
                normal_contact.force(&body, compliance * next.y, compliance * next.y_dot);
            let normal = 0.5 * (normal_now + normal_next);

            let v = state.velocity_m_s;
            let tip_velocity = compliance * now.x_dot;
            let tip_velocity_next = compliance * next.x_dot;
            let tip_acceleration = (tip_velocity_next - tip_velocity) / h;
            let level = if varies {
                st.texture.level_cached(&mut cursor, state.position_m)
            } else {
                1.0
            };
            let factor = friction_variation(level, if v != 0.0 { v } else { push_dir }, asym);
            // Slip frame: m d(v − u̇_x)/dt = F_ext − F_guide − m ü_x − F_f.
            let slip = v - tip_velocity;
            let applied = f_ext - guide_estimate - m * tip_acceleration;
            let slip_end = slip + (applied - last_friction) * h / m;
            let crossing = if slip != 0.0 && (slip > 0.0) != (slip_end > 0.0) {
                slip / (slip - slip_end)
            } else {
                1.0
            };
            let (friction, stuck) = if crossing > MIN_SPLIT && crossing < 1.0 - MIN_SPLIT {
                // The tip's motion reverses the slip inside the substep: split it there, so
                // the law sees the reversal as a start from rest (it sticks only if the
                // applied force stays within the static level) instead of a crossing.
                let dt1 = crossing * h;
                let dt2 = h - dt1;
                let dn = normal_next - normal_now;
                let first = run.drive.step(&ContactInput {
                    velocity_m_s: slip,
                    normal_load_n: (normal_now + 0.5 * crossing * dn) * factor,
                    applied_force_n: applied,
                    mass_kg: m,
                    dt_s: dt1,
                });
                let second = run.drive.step(&ContactInput {
                    velocity_m_s: 0.0,
                    normal_load_n: (normal_now + 0.5 * (1.0 + crossing) * dn) * factor,
                    applied_force_n: applied,
                    mass_kg: m,
                    dt_s: dt2,
                });
                last_friction = second.friction_force_n;
                (
                    (first.friction_force_n * dt1 + second.friction_force_n * dt2) / h,
                    second.stuck,
                )
            } else {
                let out = run.drive.step(&ContactInput {
                    velocity_m_s: slip,
                    normal_load_n: normal * factor,
                    applied_force_n: applied,
                    mass_kg: m,
                    dt_s: h,
                });
                last_friction = out.friction_force_n;
                (out.friction_force_n, out.stuck)
            };
            let tip_force = -friction; // force of the tip on the slider
            let guide_in = ContactInput {
                velocity_m_s: v,
                normal_load_n: input.guide_normal_load_n,
                applied_force_n: f_ext + tip_force,
                mass_kg: m,
                dt_s: h,
            };
            let guide_out = run.guide.step(&guide_in);
            guide_estimate = guide_out.friction_force_n;
            let v_new = if stuck {
                tip_velocity_next
            } else {
                guide_out.velocity_after(&guide_in)
            };
            let (x_new, v_new) = travel.stop(state.position_m + 0.5 * (v + v_new) * h, v_new);
            let acceleration = (v_new - v) / h;
            state.position_m = x_new;
            state.velocity_m_s = v_new;
            st.zoh.step(&mut st.rocking, tip_force * lever);

            sums.drive += tip_force;
            sums.normal += normal;
            sums.friction += friction;
            sums.guide += guide_out.friction_force_n;
            sums.tip_force += tip_force;
            if want {
                run.probe.substep(&SubstepFrame {
                    t_s: t0 + (j + 1) as Real * h,
                    position_m: x_new,
                    velocity_m_s: v_new,
                    acceleration_m_s2: acceleration,
                    drive_force_n: tip_force,
                    normal_load_n: normal,
                    friction_n: friction,
                    guide_friction_n: guide_out.friction_force_n,
                    channels: ResonantPlate::substep_channels(st.rocking.angle_rad),
                });
            }
            now = next;
            normal_now = normal_next;
        }
        st.body = Some(body);
        st.guide_friction_n = guide_estimate;
        st.tip_friction_n = last_friction;
        sums
    }
}
