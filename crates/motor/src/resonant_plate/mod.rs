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
//! # Files
//!
//! - `mod.rs`: the parameters and their validation, the derived figures (`inspect`), the
//!   dispatch (friction laws monomorphized, then one table of kernels), the cycle outputs.
//! - `reference.rs`: the substep loop written plainly in the order above (the reference the
//!   fast kernels are held to).
//! - `lumped.rs`: the lumped contact's fast kernel (three passes over the cycle).
//! - `tip.rs`: the tip contact's substep loop.
//!
//! # Eq. 2: rectified or signed
//!
//! `normal_load = "rectified"` (default): `F_acx = s·max(0, w_x)`, `F_acy = max(0, w_y)`,
//! `N = max(0, 2F_p − F_acy)`: the pusher pushes once per carrier cycle and only unloads the
//! contact while it pushes, as the paper derives eq. 7 ("every time the pusher applies a
//! force onto the slider, the slider makes a microscopic movement", Sec. III-A); breakaway
//! at `F_acx = 2F_pμs/(1+μs)` (eqs. 2, 4). `normal_load = "signed"`: `F_acx = s·w_x`,
//! `N = max(0, 2F_p − w_y)`: the tip also pulls back while it presses (a ratchet: forward
//! breakaway `2F_pμs/(1+μs)`, backward `2F_pμs/(1−μs)`). `rectified` is the reading under
//! which the paper's eqs. 2–7 are derived; each preset says which reading it uses and why.
//!
//! # Tip-contact sign convention
//!
//! `u_y > 0` lifts the tip (eq. 2's sign: positive w_y unloads the contact). With electrode A
//! (s = +1) and an oblique mode, the slider moves **forward (+x) for ψ < 0**
//! (`ellipse_phase_rad = −0.3`, the typical value): the tip then presses hardest while it
//! moves forward. ψ > 0 reverses the thrust; ψ = 0 (a straight oblique line) gives none.
//!
//! # Both electrodes at once
//!
//! A waveform may apply tones through both electrodes in the same cycle
//! (`Waveform::push_on`, a two-source drive). Each tone drives its own electrode's mode
//! (electrode B's oblique mode is electrode A's mirrored, `s = −1`), and every reading
//! superposes them as it already does while a switched-off electrode rings down. With
//! `A = Σ c_x p` over electrode A's tones, `B` the same over B's (`p` a mode's rotating
//! phasor, `w = Im p`) and `Y = Σ c_y p` over all:
//!
//! - `rectified`: `F_acx = max(0, Im A) − max(0, Im B)`, `N = max(0, 2F_p − max(0, Im Y))`
//!   (`gated`, `signed` likewise);
//! - `averaged` + `summed`: `F̄_acx = (|A| − |B|)/π`, `N̄ = 2F_p − |Y|/π`;
//! - `averaged` + `dither`: `F̄_acx = Re((A − B) Ȳ)/(π|Y|)`;
//! - `tip`: `u_x = C·Im(A − B)`, `u_y = C·Im(e^{iψ} Y)`.
//!
//! For one oblique tone per electrode at one frequency (amplitudes `a_A`, `a_B`, B's phase
//! `φ` ahead of A's) the force readings give `|A| − |B| = a_A − a_B` and
//! `Re((A − B)Ȳ) = a_A² − a_B²`: no push from the phase alone, which only sets the unloading
//! `|Y| = |a_A + a_B e^{iφ}|`. The ellipse's handedness `Im((A − B)Ȳ) = −2a_A a_B sin φ`
//! (ψ = 0), the tangential tip velocity at the deepest press, is what the tip contact turns
//! into thrust (docs/two-source-phase.md derives both).

mod lumped;
mod reference;
mod tip;

use crate::contact::{NormalContact, TipBody};
use crate::modes::{ModeBank, Modes};
use crate::rocking::{RockingCycle, RockingState, RockingZoh};
use crate::texture::Texture;
use crate::{Contacts, Cycle, CycleInput, CycleOutput, Figure, MotorModel, SubstepProbe};
use lumped::LumpedGrid;
use resodrive_core::{
    AxisState, Channel, ChannelValues, Electrode, ParamError, Real, ServoClock, Signals, WaveShape,
    Waveform, WaveformTraits,
};
use resodrive_friction::{Coulomb, FrictionLaw, LuGre, Stribeck};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::any::Any;
use std::f64::consts::TAU;
use tip::MAX_CONTACT_OMEGA_H;

/// Which reading of eq. 2 the lumped model uses (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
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

/// How the averaged contact (`normal_load = "averaged"`) reads a tangential-only tone (DSDF's
/// f2, `c_y = 0`), stage key `averaged_tangential`.
///
/// With `p1` the phasor of the oblique tones' tangential motion (whose normal part `Y` sets
/// the load) and `p2` that of the tangential-only tones:
///
/// - `summed` (default): the pusher cannot pull, so the two add before the rectification:
///   `F̄_acx = s·|p1 + p2|/π` (the envelope of the superposed tones, [`NormalLoad::Averaged`]).
/// - `dither`: the f2 tone moves the tip tangentially only, "and the displacement in the
///   y-axis direction remains constant" (paper, Sec. III-B): it makes no push window of its
///   own. The tip is engaged while the f1 motion pushes (the half carrier period where the
///   oblique motion is forward); there it carries the slider with the f2 motion too, in
///   either direction. Over one f1 period the mean of a sinusoid of amplitude `|p2|` and
///   relative phase `δ` over that half period is `|p2| cos δ/π` (`(1/2π)∫₀^π sin(θ + δ) dθ`),
///   so `F̄_acx = (|p1| + Re(p2 p̄1)/|p1|)/π`: the f1 push with a two-sided tangential dither
///   under it, beating at f2 − f1; the normal load stays `2F_p − |Y|/π` (f2 adds no normal
///   motion). In general `F̄_acx = Re(X Ȳ)/(π|Y|)`, `X` the signed tangential phasor of all
///   tones (electrode B's negative), `Y` the normal one, and 0 where no tone moves the tip
///   normally (`Y = 0`: no window). For a single tone with `c_x c_y > 0` this is the same
///   push as `summed` (`X = ±(c_x/c_y) Y`), within rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AveragedTangential {
    /// `F̄_acx = s·|p1 + p2|/π` (today's reading; the default).
    #[default]
    Summed,
    /// `F̄_acx = Re(X Ȳ)/(π|Y|)`: the tangential tone as a two-sided dither under the f1
    /// push window.
    Dither,
}

/// Whether the vibrator's rocking θ changes the normal load at the tip, stage key
/// `rocking_normal_load` (lumped contact only).
///
/// Eq. 11 gives the rocking stiffness as `k_θ = 2(F_s l_s + F_p l_p)`: the two prestress
/// springs act at the lever l_p about the instantaneous centre (IC) and the side spring at
/// l_s. A rocking θ moves each prestress spring's seat by `l_p θ` along its axis (small
/// angles). The paper gives the springs' forces (Table I: F_p = 10 N each), not their rates;
/// with a linear spring of rate `k_p` (`preload_spring_rate_n_per_m`) each prestress force
/// becomes `F_p ∓ k_p l_p θ`, and eq. 1 (`F_p1 + F_p2 − N − F_acy = 0`, quasi-static as the
/// paper writes it: the vibrator's inertia normal to the slider is neglected) turns into
///
/// ```text
/// N = F_p1 + F_p2 − F_acy = 2F_p + ΔN(θ) − F_acy,   ΔN(θ) = ∓2 k_p l_p θ
/// ```
///
/// clamped at 0 (lift-off) as eq. 2 is. Fig. 6 does not say on which side of the IC the
/// prestress springs sit, so the sign is a choice: [`RockingNormalLoad::Lever`] puts both on
/// the side that the forward tilt lifts off the slider (θ > 0, the tilt under a forward net
/// tip force `M = (F_acx − F_f)(d − w/2) > 0`, relaxes them: `ΔN = −2k_p l_p θ`, the tip
/// unloads while it drives the slider forward), [`RockingNormalLoad::LeverMirrored`] on the
/// other side (`ΔN = +2k_p l_p θ`). Two springs at ±l_p either side of the IC would cancel
/// to first order (no option: that is `off`).
///
/// The springs' rates also add `2k_p l_p²` to the rocking stiffness; the model keeps eq. 12's
/// k_θ, whose levers were derived from the paper's ω_n ≈ 413 rad/s (MODEL.md §3), so that
/// part is taken as already inside the paper's ω_n. θ is the rocking state at the start of
/// each substep (over one substep θ turns by ω_n h ≈ 8e-5 rad of its phase at 256 substeps
/// of a 20 kHz cycle).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RockingNormalLoad {
    /// The rocking does not touch the normal load (default; eq. 2 as written).
    #[default]
    Off,
    /// `N = max(0, 2F_p − 2k_p l_p θ − F_acy)`: the forward tilt relaxes the prestress
    /// springs.
    Lever,
    /// `N = max(0, 2F_p + 2k_p l_p θ − F_acy)`: the springs on the other side of the IC.
    LeverMirrored,
}

/// Contact model between the vibrator tip and the slider.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// The paper's lumped force model (eqs. 2 and 6).
    #[default]
    Lumped,
    /// Elliptical tip path, contact stiffness and damping with lift-off, friction on the slip.
    Tip,
}

/// How the lumped contact divides a servo cycle into substeps, stage key `stepping`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stepping {
    /// The stage's `substeps` every cycle (default): the reference path.
    #[default]
    Fixed,
    /// With `normal_load = "averaged"`, whose forces are carrier means and so smooth within
    /// a servo cycle: as few substeps as the envelopes need, `envelope_substeps_per_beat`
    /// per period of their fastest change over the cycle (`ModeBank::envelope_rate_rad_s`:
    /// DSDF's beat at the servo rate takes 32 by default), at least
    /// [`MIN_ENVELOPE_SUBSTEPS`] and at most `substeps`. The modes, the rocking and LuGre's
    /// bristles are advanced exactly whatever the substep, so what the coarser grid changes
    /// is where within a cycle the
    /// slider's stick and slip begin (docs/performance.md gives the error measured against
    /// `fixed`, and the `motor_stepping` test bounds it). The per-pulse readings and the tip
    /// contact resolve the carrier and keep `substeps`.
    Envelope,
}

/// The fewest substeps a cycle takes under [`Stepping::Envelope`] (a steady single tone's
/// envelope does not change within the cycle; the slider's events still want a grid).
pub const MIN_ENVELOPE_SUBSTEPS: u32 = 16;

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
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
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
    /// How the averaged contact reads a tangential-only tone ([`AveragedTangential`]:
    /// `"summed"` default, or `"dither"`; needs `normal_load = "averaged"` and the lumped
    /// contact).
    pub averaged_tangential: AveragedTangential,
    /// Substeps per servo cycle ([`Stepping`]: `"fixed"` default, the stage's `substeps`;
    /// or `"envelope"`, fewer where the averaged contact's forcing allows).
    pub stepping: Stepping,
    /// Under `stepping = "envelope"`: substeps per period of the envelopes' fastest change
    /// (default 32: DSDF's beat, one servo cycle, in 32 substeps; 8 to 4096). More is closer
    /// to the fixed grid and slower (docs/performance.md, "Envelope stepping").
    pub envelope_substeps_per_beat: u32,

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
    /// Whether the rocking changes the normal load through the prestress springs' lever
    /// ([`RockingNormalLoad`]: `"off"` default, `"lever"` or `"lever_mirrored"`; lumped
    /// contact only).
    pub rocking_normal_load: RockingNormalLoad,
    /// Rate k_p of each prestress spring [N/m], read only with `rocking_normal_load` on. Not
    /// in the paper (Table I gives the force F_p = 10 N): 5000 N/m, a compression spring
    /// that gives 10 N at 2 mm; plausible 2e3–2e4 N/m. `ΔN = ∓2k_p l_p θ`.
    pub preload_spring_rate_n_per_m: Real,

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
            averaged_tangential: AveragedTangential::Summed,
            stepping: Stepping::Fixed,
            envelope_substeps_per_beat: 32,
            vibrator_length_m: table1::LENGTH_M,
            vibrator_width_m: table1::WIDTH_M,
            cog_distance_m: table1::COG_DISTANCE_M,
            vibrator_mass_kg: table1::MASS_KG,
            side_spring_force_n: table1::SIDE_SPRING_N,
            side_spring_lever_m: table1::LEVER_M,
            preload_lever_m: table1::LEVER_M,
            rocking_damping_ratio: 0.02,
            rocking_normal_load: RockingNormalLoad::Off,
            preload_spring_rate_n_per_m: 5000.0,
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

/// The friction-level factor of the drive contact, `level·(1 ± a)` (MODEL.md §2, "friction
/// that is not one number"): `level = max(0, 1 + T(x) + S(x))` is the texture and scatter at
/// the slider's position (1 without either), `a` the direction asymmetry, `dir` the
/// direction of motion, or of the push while at rest (> 0 forward: `1 + a`; < 0: `1 − a`;
/// 0: 1). The drive law sees the normal load times this factor.
#[inline(always)]
fn friction_variation(level: Real, dir: Real, asym: Real) -> Real {
    let a = if dir > 0.0 {
        1.0 + asym
    } else if dir < 0.0 {
        1.0 - asym
    } else {
        1.0
    };
    level * a
}

/// One cycle's arguments on their way from [`ResonantPlate::integrate_cycle_with`] to the
/// loop the kernel table picks, generic over the two laws (concrete after the dispatch in
/// `integrate_cycle`, `dyn FrictionLaw` otherwise).
struct Run<'a, D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized> {
    /// The held load.
    input: &'a CycleInput,
    /// The held waveform.
    waveform: &'a Waveform,
    /// The slider, advanced.
    state: &'a mut AxisState,
    /// Drive-contact law.
    drive: &'a mut D,
    /// Guide law.
    guide: &'a mut G,
    /// Receives substep frames when it wants them.
    probe: &'a mut dyn SubstepProbe,
}

impl ResonantPlate {
    /// The plate's channels ([`MotorModel::signals`]): `vibrator_angle_rad` (slot 0), the
    /// rocking angle θ [rad], and `vibrator_tip_velocity_m_s` (slot 1), the cycle mean of
    /// the tip velocity θ̇·l/2 [m/s], its noise signal. The names are the records' keys as
    /// they have always been, so existing files compare.
    pub const SIGNALS: &'static Signals = &Signals {
        channels: &[
            Channel {
                name: "vibrator_angle_rad",
                unit: "rad",
                description: "Vibrator rocking angle at the end of the cycle",
                substep: Some("Vibrator rocking angle"),
            },
            Channel {
                name: "vibrator_tip_velocity_m_s",
                unit: "m/s",
                description: "Vibrator tip velocity, mean over the cycle (rocking angle change over the period times l/2)",
                substep: None,
            },
        ],
        noise: Some(1),
    };

    /// The per-cycle channel values: rocking angle `angle_rad` at the cycle end [rad] and
    /// the cycle-mean tip velocity `tip_velocity_m_s` [m/s].
    #[inline(always)]
    fn cycle_channels(angle_rad: Real, tip_velocity_m_s: Real) -> ChannelValues {
        [angle_rad, tip_velocity_m_s, 0.0, 0.0]
    }

    /// The per-substep channel values: the rocking angle `angle_rad` [rad] (the tip velocity
    /// is reported per cycle only).
    #[inline(always)]
    fn substep_channels(angle_rad: Real) -> ChannelValues {
        [angle_rad, 0.0, 0.0, 0.0]
    }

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

    /// The change of the normal load per rocking angle, dΔN/dθ [N/rad]: `∓2k_p l_p` with the
    /// rocking feeding the load ([`RockingNormalLoad`]; −2 × 5000 × 3.96e-3 ≈ −39.6 N/rad
    /// for `"lever"` with the defaults), 0 with it off.
    pub fn rocking_load_slope_n_per_rad(&self) -> Real {
        let slope = 2.0 * self.preload_spring_rate_n_per_m * self.preload_lever_m;
        match self.rocking_normal_load {
            RockingNormalLoad::Off => 0.0,
            RockingNormalLoad::Lever => -slope,
            RockingNormalLoad::LeverMirrored => slope,
        }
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
        let level = (1.0 + self.state.texture.variation(position_m)).max(0.0);
        friction_variation(level, direction, self.direction_asymmetry)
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
}

impl ResonantPlate {
    /// The substeps the coming cycle takes ([`Stepping`]): the clock's, or under
    /// [`Stepping::Envelope`] with the averaged lumped contact as many as the envelopes need.
    pub fn cycle_substeps(&self, clock: &ServoClock, waveform: &Waveform) -> u32 {
        if self.stepping == Stepping::Fixed
            || self.contact != ContactKind::Lumped
            || self.normal_load != NormalLoad::Averaged
        {
            return clock.substeps;
        }
        let mut rate = self.state.modes.envelope_rate_rad_s(waveform, &self.modes);
        if self.rocking_normal_load != RockingNormalLoad::Off {
            // The load then follows the rocking angle, read at each substep's start.
            rate = rate.max(self.omega_n_rad_s());
        }
        let per_radian = Real::from(self.envelope_substeps_per_beat) / TAU;
        let wanted = (per_radian * rate * clock.servo_period_s()).ceil();
        // `as` saturates (a NaN rate gives 0, then the floor).
        (wanted as u32).clamp(MIN_ENVELOPE_SUBSTEPS.min(clock.substeps), clock.substeps)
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
        let n = self.cycle_substeps(&input.clock, waveform);
        let coarse;
        let input = if n == input.clock.substeps {
            input
        } else {
            coarse = CycleInput {
                clock: ServoClock::new(input.clock.servo_rate_hz, n),
                ..*input
            };
            &coarse
        };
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
        let run = Run {
            input,
            waveform,
            state,
            drive,
            guide,
            probe,
        };
        let sums = self.run_kernel(run);
        let inv_n = 1.0 / n as Real;
        let angle_end = self.state.rocking.angle_rad;
        CycleOutput {
            drive_force_n: sums.drive * inv_n,
            normal_load_n: sums.normal * inv_n,
            friction_n: sums.friction * inv_n,
            guide_friction_n: sums.guide * inv_n,
            reaction_force_n: -sums.tip_force * inv_n,
            // Cycle mean of θ̇·l/2 is exactly Δθ/T·l/2.
            channels: Self::cycle_channels(
                angle_end,
                (angle_end - angle_start) / period * 0.5 * self.vibrator_length_m,
            ),
            substeps: n,
        }
    }
}

impl ResonantPlate {
    /// The kernel table: which substep loop runs this cycle, decided once per cycle from
    /// the contact model, whether substep frames are wanted (`WANT`), whether the drive
    /// contact is plain (`PLAIN`: no texture, no scatter, no direction asymmetry, so the
    /// loop is built without them) and whether the CPU has AVX2 and FMA (checked at run
    /// time; the lumped kernel is then compiled for them). The laws' explicit `mul_add`s are
    /// single-rounded in both builds (a libm call without FMA hardware) and the compiler
    /// fuses nothing else, so the two builds give the same bits.
    // The one `unsafe` here: the AVX2/FMA build, called only where `fma` says the CPU has both.
    #[allow(unsafe_code)]
    #[inline(always)]
    fn run_kernel<D: FrictionLaw + ?Sized, G: FrictionLaw + ?Sized>(
        &mut self,
        run: Run<'_, D, G>,
    ) -> Sums {
        if self.contact == ContactKind::Tip {
            return self.cycle_tip(run);
        }
        let Run {
            input,
            state,
            drive,
            guide,
            probe,
            ..
        } = run;
        let want = probe.wants_substeps();
        let plain =
            self.texture_amplitude == 0.0 && self.scatter == 0.0 && self.direction_asymmetry == 0.0;
        let fma = lumped::has_avx2_fma();
        let (i, s, d, g, p) = (input, state, drive, guide, probe);
        // SAFETY (every `fma = true` arm): the CPU has AVX2 and FMA.
        match (fma, want, plain) {
            (true, true, true) => unsafe {
                self.cycle_lumped_fma::<D, G, true, true>(i, s, d, g, p)
            },
            (true, true, false) => unsafe {
                self.cycle_lumped_fma::<D, G, true, false>(i, s, d, g, p)
            },
            (true, false, true) => unsafe {
                self.cycle_lumped_fma::<D, G, false, true>(i, s, d, g, p)
            },
            (true, false, false) => unsafe {
                self.cycle_lumped_fma::<D, G, false, false>(i, s, d, g, p)
            },
            (false, true, true) => self.cycle_lumped_body::<D, G, true, true>(i, s, d, g, p),
            (false, true, false) => self.cycle_lumped_body::<D, G, true, false>(i, s, d, g, p),
            (false, false, true) => self.cycle_lumped_body::<D, G, false, true>(i, s, d, g, p),
            (false, false, false) => self.cycle_lumped_body::<D, G, false, false>(i, s, d, g, p),
        }
    }
}

resodrive_core::register_plugin_schema!("motor", "resonant_plate", ResonantPlate);

#[typetag::serde(name = "resonant_plate")]
impl MotorModel for ResonantPlate {
    fn integrate(&mut self, cycle: Cycle<'_>) -> CycleOutput {
        let Cycle {
            input,
            waveform,
            state,
            contacts,
            probe,
        } = cycle;
        // Dispatch (DESIGN.md, "the servo step"). Through `dyn FrictionLaw` the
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

    /// Sine tones only: each tone drives a resonant mode of the plate (MODEL.md §2), whose
    /// response is the sine at the tone's frequency; the shape of another waveform would be
    /// ignored, not read. Both electrodes at once: each tone drives the mode slot of its own
    /// electrode, and every contact reading already superposes the two electrodes' modes
    /// (they overlap whenever a switch lets the old electrode ring down): see "Both
    /// electrodes at once" in the module docs.
    fn accepts(&self, traits: &WaveformTraits) -> bool {
        traits.shape == WaveShape::Sine
    }

    fn signals(&self) -> &'static Signals {
        Self::SIGNALS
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
        if !(8..=4096).contains(&self.envelope_substeps_per_beat) {
            return Err(ParamError::new(
                "envelope_substeps_per_beat",
                format!(
                    "must be within 8..=4096 (default 32), got {}",
                    self.envelope_substeps_per_beat
                ),
            ));
        }
        if self.averaged_tangential == AveragedTangential::Dither
            && (self.normal_load != NormalLoad::Averaged || self.contact != ContactKind::Lumped)
        {
            return Err(ParamError::new(
                "averaged_tangential",
                "\"dither\" is a reading of the averaged lumped contact: it needs normal_load = \"averaged\" and contact = \"lumped\" (or use averaged_tangential = \"summed\")",
            ));
        }
        ParamError::non_negative(
            "preload_spring_rate_n_per_m",
            self.preload_spring_rate_n_per_m,
        )?;
        if self.rocking_normal_load != RockingNormalLoad::Off && self.contact != ContactKind::Lumped
        {
            return Err(ParamError::new(
                "rocking_normal_load",
                "the rocking's change of the normal load is a reading of the lumped contact: it needs contact = \"lumped\" (or use rocking_normal_load = \"off\")",
            ));
        }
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
        if self.rocking_normal_load != RockingNormalLoad::Off {
            figures.push(Figure {
                key: "rocking_load_slope_n_per_rad",
                value: self.rocking_load_slope_n_per_rad(),
                doc: "change of the normal load per rocking angle ∓2k_p l_p (eq. 1 with spring rate k_p)",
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
}
