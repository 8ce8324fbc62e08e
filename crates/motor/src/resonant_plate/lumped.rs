//! The lumped contact's fast kernel (`contact = "lumped"`, eqs. 2 and 6).
//!
//! In the lumped model the modes do not depend on the slider, so a cycle runs in three
//! passes: (1) the mode readings at all N_sub substeps at once, from per-slot power tables
//! (`ModeBank::grid_sums`: independent across substeps, vectorized, an AVX2 build where the
//! CPU has it), turned into `F_acx` and `N` in place; (2) the slider, substep by substep —
//! the only serial chain — where a run of substeps held from rest by a Karnopp drive contact
//! (`FrictionLaw::holding_capacity_n`) is taken through [`Slider::hold`] without calling the
//! laws; (3) the rocking over the whole cycle as one linear map (`RockingCycle`). The
//! values equal the plain substep loop of `reference.rs` within stated bounds (the
//! `motor_reference` property test), and the held runs equal the substep path bit for bit
//! (`perf_dispatch` test). docs/performance.md has the figures.

use super::{AveragedTangential, NormalLoad, PlateState, ResonantPlate, Sums, friction_variation};
use crate::lanes;
use crate::modes::{GridOut, GridReading};
use crate::rocking::RockingState;
use crate::texture::TextureCursor;
use crate::{CycleInput, Slider, SliderStep, SubstepProbe};
use resodrive_core::{AxisState, Real, SubstepFrame};
use resodrive_friction::FrictionLaw;
use std::f64::consts::FRAC_1_PI;

/// Per-substep buffers of the lumped contact (sized once for the substep count).
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct LumpedGrid {
    /// Electrode A's reading, then the tangential force F_acx [N].
    wa: Vec<Real>,
    /// Electrode B's reading [N].
    wb: Vec<Real>,
    /// The normal reading, then the normal load N [N].
    wy: Vec<Real>,
    /// Drive friction of each substep [N] during the slider pass, then the moment on the
    /// vibrator [N m].
    moment: Vec<Real>,
    /// Guide friction of each substep [N].
    guide: Vec<Real>,
}

impl LumpedGrid {
    pub(super) fn resize(&mut self, n: usize) {
        if self.wa.len() != n {
            for v in [
                &mut self.wa,
                &mut self.wb,
                &mut self.wy,
                &mut self.moment,
                &mut self.guide,
            ] {
                *v = vec![0.0; n];
            }
        }
    }
}

/// Whether the CPU has AVX2 and FMA (the lumped kernel's fast build; checked at run time).
#[inline(always)]
pub(super) fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The substep frame after a lumped slider substep.
#[inline(always)]
fn frame(
    t_s: Real,
    state: &AxisState,
    step: &SliderStep,
    f_acx: Real,
    load: Real,
    rocking: RockingState,
) -> SubstepFrame {
    SubstepFrame {
        t_s,
        position_m: state.position_m,
        velocity_m_s: state.velocity_m_s,
        acceleration_m_s2: step.acceleration_m_s2,
        drive_force_n: f_acx,
        normal_load_n: load,
        friction_n: step.friction_n,
        guide_friction_n: step.guide_friction_n,
        channels: ResonantPlate::substep_channels(rocking.angle_rad),
    }
}

impl ResonantPlate {
    /// [`Self::cycle_lumped_body`] compiled for AVX2 and FMA. Without x86-64 there is no
    /// such build; [`has_avx2_fma`] is false there and this is never called.
    ///
    /// # Safety
    /// On x86-64 the CPU must have AVX2 and FMA ([`has_avx2_fma`]).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
    #[allow(unsafe_code)]
    pub(super) unsafe fn cycle_lumped_fma<
        D: FrictionLaw + ?Sized,
        G: FrictionLaw + ?Sized,
        const WANT: bool,
        const PLAIN: bool,
    >(
        &mut self,
        input: &CycleInput,
        state: &mut AxisState,
        drive: &mut D,
        guide: &mut G,
        probe: &mut dyn SubstepProbe,
    ) -> Sums {
        self.cycle_lumped_body::<D, G, WANT, PLAIN>(input, state, drive, guide, probe)
    }

    /// The lumped cycle; `PLAIN`: no texture, no scatter, no direction asymmetry.
    ///
    /// The slider state and the two laws come as separate `&mut` arguments, not in a
    /// [`Run`]: the compiler knows only function arguments not to alias, and with the laws'
    /// state behind a struct field it reloads and stores it at every substep (a LuGre cycle
    /// cost 31 % more instructions that way).
    #[inline(always)]
    pub(super) fn cycle_lumped_body<
        D: FrictionLaw + ?Sized,
        G: FrictionLaw + ?Sized,
        const WANT: bool,
        const PLAIN: bool,
    >(
        &mut self,
        input: &CycleInput,
        state: &mut AxisState,
        drive: &mut D,
        guide: &mut G,
        probe: &mut dyn SubstepProbe,
    ) -> Sums {
        let n = input.clock.substeps as usize;
        let h = input.clock.substep_s();
        let t0 = input.clock.cycle_start_s(input.cycle);
        let slider = Slider {
            mass_kg: input.moving_mass_kg,
            external_force_n: input.external_force_n,
            guide_normal_load_n: input.guide_normal_load_n,
            travel: input.travel,
            guide_estimate_n: Default::default(),
        };
        let press = 2.0 * self.preload_n; // eq. 2: N = 2F_p − F_acy
        let reading = self.normal_load;
        let dither = self.averaged_tangential == AveragedTangential::Dither;
        let lever = self.rocking_lever_m();
        // Eq. 1 with the prestress springs' rate, ΔN(θ) = ∓2k_p l_p θ (`RockingNormalLoad`):
        // the load then depends on the rocking, which depends on the slider, so pass 1 leaves
        // the normal load unclamped (`floor` −∞; a lifted tip −∞) and pass 2 adds ΔN(θ) at
        // each substep's start and clamps, stepping the rocking substep by substep. Off, the
        // passes are the plain three.
        let load_slope = self.rocking_load_slope_n_per_rad();
        let coupled = load_slope != 0.0;
        let floor = if coupled { Real::NEG_INFINITY } else { 0.0 };
        let varies = !PLAIN && (self.texture_amplitude != 0.0 || self.scatter != 0.0);
        let asym = if PLAIN { 0.0 } else { self.direction_asymmetry };
        let want = WANT;
        let PlateState {
            modes,
            rocking,
            zoh,
            cycle,
            grid,
            texture,
            held: held_last,
            ..
        } = &mut self.state;
        let LumpedGrid {
            wa: force,
            wb,
            wy: normal,
            moment,
            guide: guide_n,
        } = grid;
        // 1. The modes at every substep (independent of the slider in the lumped model):
        // then wa becomes F_acx and wy the normal load N, in place.
        let grid_reading = match reading {
            NormalLoad::Averaged if dither => GridReading::Window,
            NormalLoad::Averaged => GridReading::Envelopes,
            _ => GridReading::Instant,
        };
        modes.grid_sums(
            grid_reading,
            GridOut {
                wa: force,
                wb,
                wy: normal,
            },
        );
        let (force, wb, normal) = (&mut force[..n], &wb[..n], &mut normal[..n]);
        match reading {
            // The tangential motion's carrier mean over the f1 push window, Re(X Ȳ)/(π|Y|),
            // and the load's, 2F_p − |Y|/π (`AveragedTangential::Dither`).
            NormalLoad::Averaged if dither => {
                for (f, w) in force.iter_mut().zip(normal.iter_mut()) {
                    let y = *w;
                    *f = if y > 0.0 { *f / y * FRAC_1_PI } else { 0.0 };
                    *w = (press - y * FRAC_1_PI).max(floor);
                }
            }
            // Carrier means of the rectified push and load: envelope/π each (eqs. 2, 6
            // averaged over one 156 kHz period).
            NormalLoad::Averaged => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f = (*f - b) * FRAC_1_PI;
                    *w = (press - *w * FRAC_1_PI).max(floor);
                }
            }
            NormalLoad::Signed => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f -= b;
                    *w = (press - *w).max(floor);
                }
            }
            NormalLoad::Rectified => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f = f.max(0.0) - b.max(0.0);
                    *w = (press - w.max(0.0)).max(floor);
                }
            }
            // The pusher touches the slider only while it pushes (w_y ≥ 0; at rest it
            // presses and self-locks); between pushes it is lifted off and the slider
            // coasts on its guide.
            NormalLoad::Gated => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    if *w >= 0.0 {
                        *f = f.max(0.0) - b.max(0.0);
                        *w = (press - *w).max(floor);
                    } else {
                        *f = 0.0;
                        *w = floor; // 0, or −∞: lifted whatever ΔN
                    }
                }
            }
        }
        let mut sums = Sums {
            drive: lanes::sum(force),
            normal: if coupled { 0.0 } else { lanes::sum(normal) },
            ..Sums::default()
        };
        // 2. The slider, substep by substep (the only serial chain).
        //
        // Held runs: once a substep has been held from rest by a drive law with Karnopp
        // holding (`FrictionLaw::holding_capacity_n`) and the guide carried nothing, every
        // following substep whose push stays within the capacity is known without calling
        // the laws: friction = push, guide 0, the slider at rest. The run takes exactly the
        // values `Slider::step` would (`Slider::hold`; perf_dispatch test: bit for bit
        // against a law that declines the shortcut), at a fraction of the cost.
        // The loop stores each substep's drive friction (in `moment`) and guide friction; their
        // sums and the moments follow in vectorized passes after it.
        let (moment, guide_n) = (&mut moment[..n], &mut guide_n[..n]);
        let mut shown = *rocking;
        let mut cursor = TextureCursor::default();
        let guide_holds = guide
            .holding_capacity_n(input.guide_normal_load_n)
            .is_some();
        let mut held = *held_last && guide_holds;
        let mut j = 0;
        while j < n {
            if held {
                // The slider does not move in a held run: one friction level for all of it.
                let level = if varies {
                    texture.level_cached(&mut cursor, state.position_m)
                } else {
                    1.0
                };
                while j < n {
                    let normal_j = if coupled {
                        (normal[j] + load_slope * shown.angle_rad).max(0.0)
                    } else {
                        normal[j]
                    };
                    let f_acx = force[j];
                    let push = f_acx + input.external_force_n;
                    let load = normal_j * friction_variation(level, push, asym);
                    match drive.holding_capacity_n(load) {
                        Some(capacity) if push.abs() <= capacity => {}
                        _ => break, // the substep path below takes it, from the raw load
                    }
                    normal[j] = normal_j;
                    let step = slider.hold(state, f_acx, h);
                    moment[j] = step.friction_n;
                    guide_n[j] = step.guide_friction_n;
                    if want || coupled {
                        zoh.step(&mut shown, (f_acx - step.friction_n) * lever);
                    }
                    if want {
                        probe.substep(&frame(
                            t0 + (j + 1) as Real * h,
                            state,
                            &step,
                            f_acx,
                            normal[j],
                            shown,
                        ));
                    }
                    j += 1;
                }
                if j == n {
                    break; // held to the end of the cycle
                }
            }
            if coupled {
                normal[j] = (normal[j] + load_slope * shown.angle_rad).max(0.0);
            }
            let (f_acx, load) = (force[j], normal[j]);
            let v = state.velocity_m_s;
            let push = f_acx + input.external_force_n;
            let level = if varies {
                texture.level_cached(&mut cursor, state.position_m)
            } else {
                1.0
            };
            let factor = friction_variation(level, if v != 0.0 { v } else { push }, asym);
            let step = slider.step(state, f_acx, load * factor, &mut *drive, &mut *guide, h);
            moment[j] = step.friction_n;
            guide_n[j] = step.guide_friction_n;
            held = guide_holds
                && v == 0.0
                && step.drive_stuck
                && state.velocity_m_s == 0.0
                && slider.guide_estimate_n.get().to_bits() == 0; // +0 exactly
            if want || coupled {
                zoh.step(&mut shown, (f_acx - step.friction_n) * lever);
            }
            if want {
                probe.substep(&frame(
                    t0 + (j + 1) as Real * h,
                    state,
                    &step,
                    f_acx,
                    load,
                    shown,
                ));
            }
            j += 1;
        }
        *held_last = held;
        sums.friction = lanes::sum(moment);
        sums.guide = lanes::sum(guide_n);
        if coupled {
            // The rocking was stepped with the slider (the load needed it substep by substep).
            sums.normal = lanes::sum(normal);
            *rocking = shown;
        } else {
            for (m, f) in moment.iter_mut().zip(&*force) {
                *m = (f - *m) * lever;
            }
            // 3. The rocking (eqs. 11–16) over the whole cycle under the substep moments.
            cycle.advance(rocking, moment);
        }
        sums.tip_force = sums.drive - sums.friction;
        sums
    }
}
