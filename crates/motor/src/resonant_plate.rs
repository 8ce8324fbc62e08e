//! `resonant_plate`: the PILine-type resonant-plate motor of the paper (MODEL.md §2–3).
//!
//! Per substep of a servo cycle (MODEL.md §1), in this order:
//!
//! 1. **Modes** ([`crate::modes`]): each tone's mode response `w_i(t)`, with its resonator
//!    envelope (Q = 0: the ideal amplitude-follows-command model); `w_x = Σ c_x w_i`,
//!    `w_y = Σ c_y w_i`.
//! 2. **Contact**, one of
//!    - `contact = "lumped"` (default, the paper's model, eqs. 2 and 6):
//!      `F_acx = s·max(0, w_x)`, `N = max(0, 2F_p − F_acy)`; the slider follows
//!      [`crate::Slider::step`] with the drive law at `N` and the guide law.
//!    - `contact = "tip"`: the tip follows the elliptical path
//!      `u_x = s·C·w_x(t)`, `u_y = C·Σ c_y a sin(θ + ψ)`; the contact force
//!      `N = max(0, k_c δ + c_c δ̇)` lifts off ([`crate::contact`]); the drive law acts on
//!      the slip `v − u̇_x`, with `applied = F_ext − F_guide − m ü_x` so that an exact stick
//!      moves the slider with the tip; between contacts the slider coasts. Where the tip's
//!      motion reverses the slip inside a substep, the substep is split at the reversal and
//!      the law is called twice (the second call starting from zero slip), so a Karnopp law
//!      sees a start from rest, sticking only if |applied| ≤ μs N, instead of a sign change
//!      under the huge inertial force m ü_x ~ 1e5 N that it would treat as a stick.
//! 3. **Friction variability**: the normal load the drive law sees is scaled by
//!    `(1 + T(x) + S(x))·(1 ± a)` (texture, seeded scatter, direction asymmetry).
//! 4. **Vibrator rocking** (eqs. 11–16, [`crate::rocking`]): exact ZOH step under
//!    `M = (force of the tip on the slider)·(d − w/2)`.
//!
//! # Evaluation order of the lumped contact (issue 7)
//!
//! In the lumped model the modes do not depend on the slider, so a cycle runs in three
//! passes: (1) the mode readings at all N_sub substeps at once, from per-slot power tables
//! (`ModeBank::grid_sums`: independent across substeps, vectorized, an AVX2 build where the
//! CPU has it), turned into `F_acx` and `N` in place; (2) the slider, substep by substep —
//! the only serial chain — where a run of substeps held from rest by a Karnopp drive contact
//! (`FrictionLaw::holding_capacity_n`) is taken without calling the laws; (3) the rocking
//! over the whole cycle as one linear map (`RockingCycle`). The values equal the
//! substep-by-substep recurrence within rounding (module tests), and the held runs equal
//! the substep path bit for bit (`perf_dispatch` test). docs/performance.md has the
//! figures.
//!
//! # Eq. 2: rectified or signed
//!
//! `normal_load = "rectified"` (default): `F_acx = s·max(0, w_x)`, `F_acy = max(0, w_y)`,
//! `N = max(0, 2F_p − F_acy)`: the pusher pushes once per carrier cycle and only unloads the
//! contact while it pushes, as the paper derives eq. 7 ("every time the pusher applies a
//! force onto the slider, the slider makes a microscopic movement", Sec. III-A); breakaway
//! at `F_acx = 2F_pμs/(1+μs)` (eqs. 2, 4). `normal_load = "signed"`: `F_acx = s·w_x`,
//! `N = max(0, 2F_p − w_y)`: the tip also pulls back while it presses (a ratchet: forward
//! breakaway `2F_pμs/(1+μs)`, backward `2F_pμs/(1−μs)`). The presets use `rectified`,
//! the reading under which the paper's eqs. 2–7 are derived.
//!
//! # Tip-contact sign convention
//!
//! `u_y > 0` lifts the tip (eq. 2's sign: positive w_y unloads the contact). With electrode A
//! (s = +1) and an oblique mode, the slider moves **forward (+x) for ψ < 0**
//! (`ellipse_phase_rad = −0.3`, the typical value): the tip then presses hardest while it
//! moves forward. ψ > 0 reverses the thrust; ψ = 0 (a straight oblique line) gives none.

use crate::contact::{NormalContact, TipBody};
use crate::lanes;
use crate::modes::{Cx, ModeBank, Modes};
use crate::rocking::{RockingCycle, RockingState, RockingZoh};
use crate::texture::{Texture, TextureCursor};
use crate::{Contacts, CycleInput, CycleOutput, Figure, MotorModel, Slider, SubstepProbe};
use resodrive_core::{AxisState, Electrode, ParamError, Real, ServoClock, SubstepFrame, Waveform};
use resodrive_friction::{ContactInput, Coulomb, FrictionLaw, LuGre, Stribeck};
use std::any::Any;
use std::f64::consts::{FRAC_1_PI, TAU};

/// Which reading of eq. 2 the lumped model uses (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalLoad {
    /// `F_acx = s·max(0, w_x)`, `N = max(0, 2F_p − max(0, w_y))` (default, the presets').
    #[default]
    Rectified,
    /// `F_acx = s·w_x`, `N = max(0, 2F_p − w_y)`: the ratchet.
    Signed,
    /// As `Rectified` while the pusher pushes (`w_y > 0`); otherwise the tip is lifted off
    /// the slider (`N = 0`, no push, no tip friction) and the slider coasts on its guide —
    /// the lift-off of the tip-contact model (MODEL.md §2) in lumped form, and the reading
    /// under which the slider's acceleration "increases in a stepwise manner in between two
    /// actuation forces" (paper, Fig. 10) instead of being braked between pulses.
    Gated,
    /// The contact averages the carrier: the slider and the compliant tip cannot follow the
    /// 156 kHz pulses, so the slider sees the carrier means of the rectified push and load,
    /// `F̄_acx = s·E_x/π`, `N̄ = 2F_p − E_y/π`, with `E` the envelope of the superposed tones
    /// (constant for a single tone at steady amplitude; beating at f2 − f1 for DSDF). Stiction
    /// then holds across pulses: the slider starts at `F̄_acx = 2F_pμs/(1+μs)` (eqs. 2, 4) and
    /// keeps sliding down to `F̄_acx = 2F_pμd/(1+μd)`, the hysteresis of eq. 10's stick-slip.
    Averaged,
}

/// Contact model between the vibrator tip and the slider.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// The paper's lumped force model (eqs. 2 and 6).
    #[default]
    Lumped,
    /// Elliptical tip path, contact stiffness and damping with lift-off, friction on the slip.
    Tip,
}

/// Table I values and the derived defaults.
mod table1 {
    use resodrive_core::Real;
    /// Prestress force F_p [N] (Table I).
    pub const PRELOAD_N: Real = 10.0;
    /// Length of the piezo actuator l [m] (Table I: 25 mm).
    pub const LENGTH_M: Real = 25e-3;
    /// Width of the piezo actuator w [m] (Table I: 11 mm).
    pub const WIDTH_M: Real = 11e-3;
    /// Distance from the centre of gravity to the IC, d [m] (Table I: 12 mm).
    pub const COG_DISTANCE_M: Real = 12e-3;
    /// Mass of the vibrator m_v [kg] (Table I: 0.009 kg).
    pub const MASS_KG: Real = 0.009;
    /// Spring force from the side F_s [N] (Table I: 30 N).
    pub const SIDE_SPRING_N: Real = 30.0;
    /// Levers l_s = l_p [m]: not in the paper. Derived so that eq. 12 gives the paper's
    /// ω_n ≈ 413 rad/s (Sec. II-D) with I_IC ≈ 1.86e-6 kg m²: l = ω_n² I_IC / (2(F_s + F_p))
    /// ≈ 3.96 mm (MODEL.md §3).
    pub const LEVER_M: Real = 3.96e-3;
}

/// The resonant-plate (PILine type) motor: the paper's lumped model with the vibrator's
/// rocking mode, mode dynamics, friction variability and a tip-contact variant.
///
/// Every key has a default (Table I where the paper gives one); see the field docs.
/// Registered as `type = "resonant_plate"`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResonantPlate {
    /// Prestress force F_p of each of the two prestress springs [N] (Table I: 10 N; the tip
    /// is pressed with 2F_p, eq. 2).
    pub preload_n: Real,
    /// Tip-force amplitude a_max at full voltage [N]. Not in the paper: 20 N lets F_acy reach
    /// 2F_p at full drive (lift-off at the peak) and is ≈ 4× the breakaway force
    /// 2F_pμs/(1+μs) ≈ 4.6 N at μs = 0.3. Plausible range 15–30 N.
    pub max_amplitude_n: Real,
    /// Reading of eq. 2 for the lumped contact (`"rectified"` default, or `"signed"`).
    pub normal_load: NormalLoad,
    /// Contact model (`"lumped"` default, or `"tip"`).
    pub contact: ContactKind,

    /// Length of the piezo plate l [m] (Table I: 25 mm).
    pub vibrator_length_m: Real,
    /// Width of the piezo plate w [m] (Table I: 11 mm).
    pub vibrator_width_m: Real,
    /// Distance d from the centre of gravity to the instantaneous centre [m] (Table I: 12 mm).
    pub cog_distance_m: Real,
    /// Vibrator mass m_v [kg] (Table I: 9 g).
    pub vibrator_mass_kg: Real,
    /// Side (holder) spring force F_s [N] (Table I: 30 N).
    pub side_spring_force_n: Real,
    /// Lever l_s of the side spring about the IC [m] (not in the paper; 3.96 mm gives
    /// ω_n ≈ 413 rad/s, eq. 12).
    pub side_spring_lever_m: Real,
    /// Lever l_p of the prestress springs about the IC [m] (not in the paper; 3.96 mm, as l_s).
    pub preload_lever_m: Real,
    /// Damping ratio ζ of the rocking mode [-] (not in the paper, whose eq. 11 omits damping;
    /// 0.02, within MODEL.md's 0.01–0.05). c = 2ζ√(k_θ I_IC).
    pub rocking_damping_ratio: Real,

    /// Resonators of the excited modes (`modes = { oblique = { resonance_hz, q },
    /// tangential = { … } }`); Q = 0 (default) is ideal.
    pub modes: Modes,

    /// Relative amplitude of a sinusoidal surface texture along the travel [-] (0 default;
    /// e.g. 0.05).
    pub texture_amplitude: Real,
    /// Wavelength of the texture [m] (default 100 µm; e.g. 20–200 µm).
    pub texture_wavelength_m: Real,
    /// Relative standard deviation of a seeded, smooth random friction profile along the
    /// travel [-] (0 default).
    pub scatter: Real,
    /// Correlation length L of the scatter profile [m] (autocorrelation exp(−Δx²/L²);
    /// default 100 µm). The profile repeats every 1024 L.
    pub scatter_length_m: Real,
    /// Direction asymmetry a [-]: friction levels × (1 + a) when the slider moves (or is
    /// pushed) towards +x, × (1 − a) towards −x (0 default; within [−1, 1]).
    pub direction_asymmetry: Real,

    /// Tip compliance C: tip displacement per unit mode force [m/N] (tip contact only;
    /// default 3e-8: ≈ 0.5 µm at 15 N).
    pub tip_compliance_m_per_n: Real,
    /// Ellipse phase ψ of the normal tip motion against the tangential one [rad] (tip contact
    /// only; default −0.3: forward thrust for electrode A, see the module docs).
    pub ellipse_phase_rad: Real,
    /// Contact stiffness k_c [N/m] (tip contact only; default 2e7: 1 µm static penetration
    /// under 2F_p = 20 N).
    pub contact_stiffness_n_per_m: Real,
    /// Contact damping c_c [N s/m] (tip contact only; default 1.0: a loss factor
    /// c_c ω/k_c ≈ 0.05 at 155 kHz).
    pub contact_damping_n_s_per_m: Real,
    /// Damping ratio of the vibrator body's normal bounce on the contact stiffness, provided
    /// by its mounting [-] (tip contact only; default 0.1; the bounce is at
    /// √(k_c/m_v) ≈ 7.5 kHz). Not in the paper.
    pub body_damping_ratio: Real,

    #[serde(skip)]
    state: PlateState,
}

/// Run-time state (not configuration).
#[derive(Clone, Debug, Default)]
struct PlateState {
    modes: ModeBank,
    rocking: RockingState,
    zoh: RockingZoh,
    /// The rocking ZOH over a whole cycle (lumped contact).
    cycle: RockingCycle,
    /// Per-substep buffers of the lumped contact.
    grid: LumpedGrid,
    body: Option<TipBody>,
    texture: Texture,
    /// Guide friction of the last substep (tip contact: the drive law's estimate) [N].
    guide_friction_n: Real,
    /// Tip friction at the end of the last substep (tip contact) [N].
    tip_friction_n: Real,
    /// The last substep was held from rest by a Karnopp drive contact with the guide
    /// carrying nothing (the entry condition of a held run, `cycle_lumped`).
    held: bool,
    ready: bool,
}

impl Default for ResonantPlate {
    fn default() -> Self {
        Self {
            preload_n: table1::PRELOAD_N,
            max_amplitude_n: 20.0,
            normal_load: NormalLoad::Rectified,
            contact: ContactKind::Lumped,
            vibrator_length_m: table1::LENGTH_M,
            vibrator_width_m: table1::WIDTH_M,
            cog_distance_m: table1::COG_DISTANCE_M,
            vibrator_mass_kg: table1::MASS_KG,
            side_spring_force_n: table1::SIDE_SPRING_N,
            side_spring_lever_m: table1::LEVER_M,
            preload_lever_m: table1::LEVER_M,
            rocking_damping_ratio: 0.02,
            modes: Modes::default(),
            texture_amplitude: 0.0,
            texture_wavelength_m: 100e-6,
            scatter: 0.0,
            scatter_length_m: 100e-6,
            direction_asymmetry: 0.0,
            tip_compliance_m_per_n: 3e-8,
            ellipse_phase_rad: -0.3,
            contact_stiffness_n_per_m: 2e7,
            contact_damping_n_s_per_m: 1.0,
            body_damping_ratio: 0.1,
            state: PlateState::default(),
        }
    }
}

/// The direction-asymmetry factor `1 ± a` of the friction for motion (or push) `dir`.
#[inline(always)]
fn asymmetry_factor(dir: Real, asym: Real) -> Real {
    if dir > 0.0 {
        1.0 + asym
    } else if dir < 0.0 {
        1.0 - asym
    } else {
        1.0
    }
}

/// Per-substep buffers of the lumped contact (sized once for the substep count).
#[derive(Clone, Debug, Default, PartialEq)]
struct LumpedGrid {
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
    fn resize(&mut self, n: usize) {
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

/// Smallest fraction of a substep the tip contact splits off at a slip reversal.
const MIN_SPLIT: Real = 1e-6;

/// Largest `ω·h` the tip contact's explicit normal integration accepts.
const MAX_CONTACT_OMEGA_H: Real = 0.25;

impl ResonantPlate {
    /// Moment of inertia about the instantaneous centre I_IC = m_v(l² + w²)/12 + m_v d²
    /// [kg m²] (MODEL.md §3, plate; ≈ 1.86e-6 with Table I).
    pub fn moment_of_inertia_kg_m2(&self) -> Real {
        let (l, w, d, m) = (
            self.vibrator_length_m,
            self.vibrator_width_m,
            self.cog_distance_m,
            self.vibrator_mass_kg,
        );
        m * (l * l + w * w) / 12.0 + m * d * d
    }

    /// Rocking stiffness k_θ = 2(F_s l_s + F_p l_p) [N m/rad] (eq. 11; ≈ 0.317).
    pub fn rocking_stiffness_n_m_per_rad(&self) -> Real {
        2.0 * (self.side_spring_force_n * self.side_spring_lever_m
            + self.preload_n * self.preload_lever_m)
    }

    /// Natural angular frequency ω_n = √(k_θ/I_IC) [rad/s] (eq. 12; ≈ 413 with Table I).
    pub fn omega_n_rad_s(&self) -> Real {
        (self.rocking_stiffness_n_m_per_rad() / self.moment_of_inertia_kg_m2()).sqrt()
    }

    /// Rocking damping c = 2ζ√(k_θ I_IC) [N m s/rad].
    pub fn rocking_damping_n_m_s_per_rad(&self) -> Real {
        2.0 * self.rocking_damping_ratio
            * (self.rocking_stiffness_n_m_per_rad() * self.moment_of_inertia_kg_m2()).sqrt()
    }

    /// Lever of the tip force about the IC, d − w/2 [m] (eq. 11; 6.5 mm).
    pub fn rocking_lever_m(&self) -> Real {
        self.cog_distance_m - 0.5 * self.vibrator_width_m
    }

    /// Breakaway tip force 2F_pμs/(1+μs) [N] (eqs. 2 and 4).
    pub fn breakaway_force_n(&self, mu_static: Real) -> Real {
        2.0 * self.preload_n * mu_static / (1.0 + mu_static)
    }

    /// Slider acceleration right after breakaway a_fb = 2F_p(μs − μd)/((1 + μs) m) [m/s²]
    /// (eq. 7).
    pub fn breakaway_acceleration_m_s2(
        &self,
        mu_static: Real,
        mu_dynamic: Real,
        moving_mass_kg: Real,
    ) -> Real {
        2.0 * self.preload_n * (mu_static - mu_dynamic) / ((1.0 + mu_static) * moving_mass_kg)
    }

    /// Relative friction-level factor at `position_m` for motion (or push) direction
    /// `direction` (> 0 forward, < 0 backward, 0 none): `max(0, 1 + T(x) + S(x))·(1 ± a)`.
    /// Valid after [`MotorModel::reset`].
    pub fn friction_factor(&self, position_m: Real, direction: Real) -> Real {
        let asym = if direction > 0.0 {
            1.0 + self.direction_asymmetry
        } else if direction < 0.0 {
            1.0 - self.direction_asymmetry
        } else {
            1.0
        };
        (1.0 + self.state.texture.variation(position_m)).max(0.0) * asym
    }

    /// Magnitude |A| of the mode envelope [N] driven by tone `index` of `electrode`, at the
    /// end of the last cycle.
    pub fn mode_envelope_n(&self, electrode: Electrode, index: usize) -> Real {
        self.state.modes.envelope_n(electrode, index)
    }

    /// Rocking angle θ [rad] and rate θ̇ [rad/s] now.
    pub fn rocking_state(&self) -> (Real, Real) {
        (self.state.rocking.angle_rad, self.state.rocking.rate_rad_s)
    }

    fn normal_contact(&self) -> NormalContact {
        let k = self.contact_stiffness_n_per_m;
        let m = self.vibrator_mass_kg;
        NormalContact {
            stiffness_n_per_m: k,
            damping_n_s_per_m: self.contact_damping_n_s_per_m,
            body_mass_kg: m,
            body_damping_n_s_per_m: 2.0 * self.body_damping_ratio * (k * m).sqrt(),
            press_n: 2.0 * self.preload_n, // eq. 1: F_p1 + F_p2 = 2F_p
        }
    }

    /// Everything that depends on the clock, computed when the substep changes.
    fn prepare(&mut self, h: Real, n: usize) {
        if !self.state.ready {
            self.reset(0);
        }
        if self.state.zoh.h != h {
            self.state.zoh = RockingZoh::new(
                self.rocking_stiffness_n_m_per_rad(),
                self.rocking_damping_n_m_s_per_rad(),
                self.moment_of_inertia_kg_m2(),
                h,
            );
        }
        if self.contact == ContactKind::Lumped {
            if !self.state.cycle.matches(&self.state.zoh, n) {
                self.state.cycle = RockingCycle::new(self.state.zoh, n);
            }
            self.state.modes.size_grid(n);
            self.state.grid.resize(n);
        }
        if self.contact == ContactKind::Tip && self.state.body.is_none() {
            self.state.body = Some(self.normal_contact().rest());
        }
    }

    /// One cycle of the lumped contact: [`Self::cycle_lumped_body`] compiled for AVX2 and FMA
    /// where the CPU has them (checked at run time), else for the baseline. The laws' explicit
    /// `mul_add`s are single-rounded either way (a libm call without FMA hardware), and the
    /// compiler fuses nothing else, so both builds give the same bits. A contact without
    /// texture, scatter or direction asymmetry (the common case) runs a loop built without
    /// them.
    // The one `unsafe` here: calling the AVX2/FMA build after checking the CPU has both.
    #[allow(unsafe_code)]
    #[inline(always)]
    fn cycle_lumped<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized, const WANT: bool>(
        &mut self,
        input: &CycleInput,
        state: &mut AxisState,
        drive: &mut D,
        guide: &mut G,
        probe: &mut dyn SubstepProbe,
    ) -> Sums {
        let plain =
            self.texture_amplitude == 0.0 && self.scatter == 0.0 && self.direction_asymmetry == 0.0;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
        {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe {
                if plain {
                    self.cycle_lumped_fma::<D, G, WANT, true>(input, state, drive, guide, probe)
                } else {
                    self.cycle_lumped_fma::<D, G, WANT, false>(input, state, drive, guide, probe)
                }
            };
        }
        if plain {
            self.cycle_lumped_body::<D, G, WANT, true>(input, state, drive, guide, probe)
        } else {
            self.cycle_lumped_body::<D, G, WANT, false>(input, state, drive, guide, probe)
        }
    }

    /// [`Self::cycle_lumped_body`] compiled for AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn cycle_lumped_fma<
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
    #[inline(always)]
    fn cycle_lumped_body<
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
        let lever = self.rocking_lever_m();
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
        modes.grid_sums(reading == NormalLoad::Averaged, force, wb, normal);
        let (force, wb, normal) = (&mut force[..n], &wb[..n], &mut normal[..n]);
        match reading {
            // Carrier means of the rectified push and load: envelope/π each (eqs. 2, 6
            // averaged over one 156 kHz period).
            NormalLoad::Averaged => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f = (*f - b) * FRAC_1_PI;
                    *w = (press - *w * FRAC_1_PI).max(0.0);
                }
            }
            NormalLoad::Signed => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f -= b;
                    *w = (press - *w).max(0.0);
                }
            }
            NormalLoad::Rectified => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    *f = f.max(0.0) - b.max(0.0);
                    *w = (press - w.max(0.0)).max(0.0);
                }
            }
            // The pusher touches the slider only while it pushes (w_y ≥ 0; at rest it
            // presses and self-locks); between pushes it is lifted off and the slider
            // coasts on its guide.
            NormalLoad::Gated => {
                for ((f, b), w) in force.iter_mut().zip(wb).zip(normal.iter_mut()) {
                    if *w >= 0.0 {
                        *f = f.max(0.0) - b.max(0.0);
                        *w = (press - *w).max(0.0);
                    } else {
                        *f = 0.0;
                        *w = 0.0;
                    }
                }
            }
        }
        let mut sums = Sums {
            drive: lanes::sum(force),
            normal: lanes::sum(normal),
            ..Sums::default()
        };
        // 2. The slider, substep by substep (the only serial chain).
        //
        // Held runs (issue 7, "stuck intervals"): once a substep has been held from rest by a
        // drive law with Karnopp holding (`FrictionLaw::holding_capacity_n`) and the guide
        // carried nothing, every following substep whose push stays within the capacity is
        // known without calling the laws: friction = push, guide 0, the slider at rest. The
        // run takes exactly the values `Slider::step` would (perf_dispatch test: bit for bit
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
                let tex = if varies {
                    (1.0 + texture.variation_cached(&mut cursor, state.position_m)).max(0.0)
                } else {
                    1.0
                };
                let start = j;
                while j < n {
                    let f_acx = force[j];
                    let push = f_acx + input.external_force_n;
                    let mut factor = asymmetry_factor(push, asym);
                    if varies {
                        factor *= tex;
                    }
                    let load = normal[j] * factor;
                    match drive.holding_capacity_n(load) {
                        Some(capacity) if push.abs() <= capacity => {}
                        _ => break,
                    }
                    // As Slider::step: drive friction = applied − guide estimate (0), the
                    // guide sees applied − friction = 0 and holds 0.
                    let friction_n = push - 0.0;
                    moment[j] = friction_n;
                    guide_n[j] = push - friction_n;
                    if want {
                        zoh.step(&mut shown, (f_acx - friction_n) * lever);
                        probe.substep(&SubstepFrame {
                            t_s: t0 + (j + 1) as Real * h,
                            position_m: state.position_m + 0.0,
                            velocity_m_s: 0.0,
                            acceleration_m_s2: 0.0,
                            drive_force_n: f_acx,
                            normal_load_n: load,
                            friction_n,
                            guide_friction_n: guide_n[j],
                            vibrator_angle_rad: shown.angle_rad,
                        });
                    }
                    j += 1;
                }
                if j > start {
                    // Slider::step at rest: x + ½(0 + 0)h (turns −0 into +0), v = 0.
                    state.position_m += 0.5 * (0.0 + 0.0) * h;
                }
                if j == n {
                    break; // held to the end of the cycle
                }
            }
            let (f_acx, load) = (force[j], normal[j]);
            let v = state.velocity_m_s;
            let push = f_acx + input.external_force_n;
            // The direction matters only to an asymmetric contact (a constant of the run).
            let mut factor = if asym != 0.0 {
                asymmetry_factor(if v != 0.0 { v } else { push }, asym)
            } else {
                1.0
            };
            if varies {
                factor *= (1.0 + texture.variation_cached(&mut cursor, state.position_m)).max(0.0);
            }
            let step = slider.step(state, f_acx, load * factor, &mut *drive, &mut *guide, h);
            moment[j] = step.friction_n;
            guide_n[j] = step.guide_friction_n;
            held = guide_holds
                && v == 0.0
                && step.drive_stuck
                && state.velocity_m_s == 0.0
                && slider.guide_estimate_n.get().to_bits() == 0; // +0 exactly
            if want {
                zoh.step(&mut shown, (f_acx - step.friction_n) * lever);
                probe.substep(&SubstepFrame {
                    t_s: t0 + (j + 1) as Real * h,
                    position_m: state.position_m,
                    velocity_m_s: state.velocity_m_s,
                    acceleration_m_s2: step.acceleration_m_s2,
                    drive_force_n: f_acx,
                    normal_load_n: load,
                    friction_n: step.friction_n,
                    guide_friction_n: step.guide_friction_n,
                    vibrator_angle_rad: shown.angle_rad,
                });
            }
            j += 1;
        }
        *held_last = held;
        sums.friction = lanes::sum(moment);
        sums.guide = lanes::sum(guide_n);
        for (m, f) in moment.iter_mut().zip(&*force) {
            *m = (f - *m) * lever;
        }
        // 3. The rocking (eqs. 11–16) over the whole cycle under the substep moments.
        cycle.advance(rocking, moment);
        sums.tip_force = sums.drive - sums.friction;
        sums
    }

    fn cycle_tip<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        drive: &mut D,
        guide: &mut G,
        probe: &mut dyn SubstepProbe,
    ) -> Sums {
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
        let want = probe.wants_substeps();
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
            let dir = if v != 0.0 { v } else { push_dir };
            let mut factor = if dir > 0.0 { 1.0 + asym } else { 1.0 - asym };
            if varies {
                factor *=
                    (1.0 + st.texture.variation_cached(&mut cursor, state.position_m)).max(0.0);
            }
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
                let first = drive.step(&ContactInput {
                    velocity_m_s: slip,
                    normal_load_n: (normal_now + 0.5 * crossing * dn) * factor,
                    applied_force_n: applied,
                    mass_kg: m,
                    dt_s: dt1,
                });
                let second = drive.step(&ContactInput {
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
                let out = drive.step(&ContactInput {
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
            let guide_out = guide.step(&guide_in);
            guide_estimate = guide_out.friction_force_n;
            let mut v_new = if stuck {
                tip_velocity_next
            } else {
                guide_out.velocity_after(&guide_in)
            };
            let mut x_new = state.position_m + 0.5 * (v + v_new) * h;
            if x_new > travel.max_m {
                x_new = travel.max_m;
                v_new = v_new.min(0.0);
            } else if x_new < travel.min_m {
                x_new = travel.min_m;
                v_new = v_new.max(0.0);
            }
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
                probe.substep(&SubstepFrame {
                    t_s: t0 + (j + 1) as Real * h,
                    position_m: x_new,
                    velocity_m_s: v_new,
                    acceleration_m_s2: acceleration,
                    drive_force_n: tip_force,
                    normal_load_n: normal,
                    friction_n: friction,
                    guide_friction_n: guide_out.friction_force_n,
                    vibrator_angle_rad: st.rocking.angle_rad,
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

/// Per-cycle sums of the substep quantities.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    drive: Real,
    normal: Real,
    friction: Real,
    guide: Real,
    tip_force: Real,
}

impl ResonantPlate {
    /// [`MotorModel::integrate_cycle`] with the two friction laws as type parameters: one
    /// loop, instantiated for concrete laws (no virtual call per substep, the law's step
    /// inlined) or for `dyn FrictionLaw` (a plugin law from a stage file). Same arithmetic
    /// either way, so the results are bit-identical (`perf_dispatch` test).
    pub fn integrate_cycle_with<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        drive: &mut D,
        guide: &mut G,
        probe: &mut dyn SubstepProbe,
    ) -> CycleOutput {
        debug_assert!(input.moving_mass_kg > 0.0, "the moving mass must be > 0");
        if input.clock.substeps == 0
            || input.clock.servo_rate_hz.is_nan()
            || input.clock.servo_rate_hz <= 0.0
        {
            return CycleOutput::default();
        }
        let n = input.clock.substeps;
        let h = input.clock.substep_s();
        let period = input.clock.servo_period_s();
        let t0 = input.clock.cycle_start_s(input.cycle);
        self.prepare(h, n as usize);
        // Lumped: forces at substep midpoints (held over the substep); tip: kinematics at
        // substep boundaries (the slip frame needs u̇_x there).
        let offset = match self.contact {
            ContactKind::Lumped => 0.5 * h,
            ContactKind::Tip => 0.0,
        };
        self.state
            .modes
            .begin_cycle(waveform, &self.modes, t0, h, period, offset);
        let angle_start = self.state.rocking.angle_rad;
        let sums = match self.contact {
            ContactKind::Lumped if probe.wants_substeps() => {
                self.cycle_lumped::<D, G, true>(input, state, drive, guide, probe)
            }
            ContactKind::Lumped => {
                self.cycle_lumped::<D, G, false>(input, state, drive, guide, probe)
            }
            ContactKind::Tip => self.cycle_tip(input, waveform, state, drive, guide, probe),
        };
        let inv_n = 1.0 / n as Real;
        let angle_end = self.state.rocking.angle_rad;
        CycleOutput {
            drive_force_n: sums.drive * inv_n,
            normal_load_n: sums.normal * inv_n,
            friction_n: sums.friction * inv_n,
            guide_friction_n: sums.guide * inv_n,
            reaction_force_n: -sums.tip_force * inv_n,
            vibrator_angle_rad: angle_end,
            // Cycle mean of θ̇·l/2 is exactly Δθ/T·l/2.
            vibrator_tip_velocity_m_s: (angle_end - angle_start) / period
                * 0.5
                * self.vibrator_length_m,
        }
    }
}

#[typetag::serde(name = "resonant_plate")]
impl MotorModel for ResonantPlate {
    fn integrate_cycle(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        contacts: Contacts<'_>,
        probe: &mut dyn SubstepProbe,
    ) -> CycleOutput {
        // Dispatch (DESIGN.md, "the servo step"; issue 7). Through `dyn FrictionLaw` the
        // loop makes two virtual calls per substep; `resodrive bench` measured that at
        // 1.2–1.6× the same loop monomorphized (docs/performance.md), above the 25 %
        // DESIGN.md allows. Decision: recognise the built-in laws here, once per servo
        // cycle, and run the substep loop monomorphized for them; any other law (Dahl,
        // GMS, a plugin) runs the same loop through `dyn FrictionLaw`.
        let Contacts { drive, guide } = contacts;
        if let Some(g) = (&mut *guide as &mut dyn Any).downcast_mut::<Coulomb>() {
            let d = &mut *drive as &mut dyn Any;
            if let Some(d) = d.downcast_mut::<Coulomb>() {
                return self.integrate_cycle_with(input, waveform, state, d, g, probe);
            }
            if let Some(d) = d.downcast_mut::<Stribeck>() {
                return self.integrate_cycle_with(input, waveform, state, d, g, probe);
            }
            if let Some(d) = d.downcast_mut::<LuGre>() {
                return self.integrate_cycle_with(input, waveform, state, d, g, probe);
            }
        }
        self.integrate_cycle_with(input, waveform, state, drive, guide, probe)
    }

    fn max_amplitude_n(&self) -> Real {
        self.max_amplitude_n
    }

    fn validate(&self, clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("preload_n", self.preload_n)?;
        ParamError::non_negative("max_amplitude_n", self.max_amplitude_n)?;
        ParamError::positive("vibrator_length_m", self.vibrator_length_m)?;
        ParamError::positive("vibrator_width_m", self.vibrator_width_m)?;
        ParamError::non_negative("cog_distance_m", self.cog_distance_m)?;
        ParamError::positive("vibrator_mass_kg", self.vibrator_mass_kg)?;
        ParamError::non_negative("side_spring_force_n", self.side_spring_force_n)?;
        ParamError::non_negative("side_spring_lever_m", self.side_spring_lever_m)?;
        ParamError::non_negative("preload_lever_m", self.preload_lever_m)?;
        if self.rocking_stiffness_n_m_per_rad() <= 0.0 {
            return Err(ParamError::new(
                "side_spring_lever_m",
                "the rocking stiffness 2(F_s l_s + F_p l_p) must be > 0: give a lever > 0",
            ));
        }
        ParamError::non_negative("rocking_damping_ratio", self.rocking_damping_ratio)?;
        self.modes.validate().map_err(|e| e.within("modes"))?;
        for (key, mode) in [
            ("modes.oblique.resonance_hz", &self.modes.oblique),
            ("modes.tangential.resonance_hz", &self.modes.tangential),
        ] {
            if let Some(f) = mode.resonance_hz {
                let need = clock.min_substeps_for(f);
                if need > clock.substeps {
                    return Err(ParamError::new(
                        key,
                        format!(
                            "{f} Hz needs at least {need} substeps per servo cycle (16 per period), got {}",
                            clock.substeps
                        ),
                    ));
                }
            }
        }
        ParamError::non_negative("texture_amplitude", self.texture_amplitude)?;
        ParamError::positive("texture_wavelength_m", self.texture_wavelength_m)?;
        ParamError::non_negative("scatter", self.scatter)?;
        ParamError::positive("scatter_length_m", self.scatter_length_m)?;
        ParamError::in_range("direction_asymmetry", self.direction_asymmetry, -1.0, 1.0)?;
        ParamError::non_negative("tip_compliance_m_per_n", self.tip_compliance_m_per_n)?;
        ParamError::finite("ellipse_phase_rad", self.ellipse_phase_rad)?;
        ParamError::positive("contact_stiffness_n_per_m", self.contact_stiffness_n_per_m)?;
        ParamError::non_negative("contact_damping_n_s_per_m", self.contact_damping_n_s_per_m)?;
        ParamError::non_negative("body_damping_ratio", self.body_damping_ratio)?;
        if self.contact == ContactKind::Tip {
            let h = clock.substep_s();
            let nc = self.normal_contact();
            let omega_h = (nc.stiffness_n_per_m / nc.body_mass_kg).sqrt() * h;
            if omega_h > MAX_CONTACT_OMEGA_H {
                return Err(ParamError::new(
                    "contact_stiffness_n_per_m",
                    format!(
                        "too stiff for the substep: √(k_c/m_v)·h = {omega_h:.3} > {MAX_CONTACT_OMEGA_H}; use at most {:.3e} N/m or more substeps",
                        nc.body_mass_kg * (MAX_CONTACT_OMEGA_H / h).powi(2)
                    ),
                ));
            }
            let damping_h =
                (nc.damping_n_s_per_m + nc.body_damping_n_s_per_m) / nc.body_mass_kg * h;
            if damping_h > MAX_CONTACT_OMEGA_H {
                return Err(ParamError::new(
                    "contact_damping_n_s_per_m",
                    format!(
                        "too large for the substep: (c_c + c_b)·h/m_v = {damping_h:.3} > {MAX_CONTACT_OMEGA_H}"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn reset(&mut self, seed: u64) {
        let texture = Texture::build(
            self.texture_amplitude,
            self.texture_wavelength_m,
            self.scatter,
            self.scatter_length_m,
            seed,
        );
        self.state = PlateState {
            texture,
            ready: true,
            ..PlateState::default()
        };
        self.state.modes.reset();
        if self.contact == ContactKind::Tip {
            self.state.body = Some(self.normal_contact().rest());
        }
    }

    fn figures(&self, moving_mass_kg: Real, drive_friction: &dyn FrictionLaw) -> Vec<Figure> {
        let (mu_s, mu_d) = (drive_friction.mu_static(), drive_friction.mu_dynamic());
        let omega_n = self.omega_n_rad_s();
        let mut figures = vec![
            Figure {
                key: "omega_n_rad_s",
                value: omega_n,
                doc: "rocking natural frequency ω_n = √(2(F_s l_s + F_p l_p)/I_IC) (eq. 12)",
            },
            Figure {
                key: "natural_frequency_hz",
                value: omega_n / TAU,
                doc: "f_n = ω_n/2π (eq. 12; paper: 65.8 Hz)",
            },
            Figure {
                key: "preload_n",
                value: self.preload_n,
                doc: "prestress force F_p of each spring (Table I)",
            },
            Figure {
                key: "mu_static",
                value: mu_s,
                doc: "static friction coefficient of the drive contact",
            },
            Figure {
                key: "mu_dynamic",
                value: mu_d,
                doc: "dynamic friction coefficient of the drive contact (Table I: 0.2)",
            },
            Figure {
                key: "breakaway_force_n",
                value: self.breakaway_force_n(mu_s),
                doc: "tip force to break away 2F_pμs/(1+μs) (eqs. 2, 4)",
            },
            Figure {
                key: "breakaway_acceleration_m_s2",
                value: self.breakaway_acceleration_m_s2(mu_s, mu_d, moving_mass_kg),
                doc: "slider acceleration right after breakaway 2F_p(μs − μd)/((1+μs)m) (eq. 7)",
            },
            Figure {
                key: "moment_of_inertia_kg_m2",
                value: self.moment_of_inertia_kg_m2(),
                doc: "I_IC = m_v(l² + w²)/12 + m_v d² (eq. 11)",
            },
            Figure {
                key: "rocking_stiffness_n_m_per_rad",
                value: self.rocking_stiffness_n_m_per_rad(),
                doc: "k_θ = 2(F_s l_s + F_p l_p) (eq. 11)",
            },
            Figure {
                key: "rocking_damping_ratio",
                value: self.rocking_damping_ratio,
                doc: "ζ of the rocking mode (not in the paper)",
            },
            Figure {
                key: "max_amplitude_n",
                value: self.max_amplitude_n,
                doc: "tip-force amplitude a_max at full voltage",
            },
            Figure {
                key: "breakaway_effort",
                value: if self.max_amplitude_n > 0.0 {
                    self.breakaway_force_n(mu_s) / self.max_amplitude_n
                } else {
                    Real::INFINITY
                },
                doc: "effort at which a single oblique tone breaks away (rectified lumped model)",
            },
        ];
        if let (true, Some(f)) = (self.modes.oblique.q > 0.0, self.modes.oblique.resonance_hz) {
            figures.push(Figure {
                key: "main_mode_time_constant_s",
                value: self.modes.oblique.time_constant_s(f),
                doc: "envelope time constant of the oblique mode 2Q/ω_r",
            });
        }
        if self.contact == ContactKind::Tip {
            figures.push(Figure {
                key: "lift_off_amplitude_n",
                value: 2.0 * self.preload_n
                    / (self.contact_stiffness_n_per_m * self.tip_compliance_m_per_n),
                doc: "oblique tone amplitude at which the tip starts to lift off, 2F_p/(k_c C)",
            });
        }
        figures
    }

    fn clone_box(&self) -> Box<dyn MotorModel> {
        Box::new(self.clone())
    }
}
