//! The lumped contact's fast kernel (`resonant_plate/lumped.rs`: grid tables, held runs, the
//! cycle's rocking map, lane sums, AVX2/FMA builds) against the plain substep loop of
//! `resonant_plate/reference.rs`, over random stages: waveforms (one or two tones, the second
//! tangential on the same electrode or oblique at f1 on the other, both electrodes at once;
//! amplitude steps, silent cycles, electrode switches), mode Q and detuning, the five friction laws at
//! the tip, a Coulomb or Stribeck guide, texture, scatter and direction asymmetry, the four
//! readings of eq. 2 (the averaged one with either reading of a tangential-only tone), the
//! rocking feeding the normal load or not (`rocking_normal_load`, either sign, spring rates
//! 1e3–5e4 N/m), moving mass, external force, guide load and hard stops.
//!
//! Every substep's position, velocity, drive force, normal load, tip and guide friction and
//! rocking angle, and every cycle's outputs, must agree within the bounds below. The fast
//! kernel runs through `MotorModel::integrate_cycle` (its law dispatch and kernel table),
//! with and without a substep probe; the two must be bit-identical.
//!
//! # The bounds, and why
//!
//! The two computations differ only in rounding: the mode readings come from power tables
//! re-anchored every 16 substeps in the kernel and from a 256-step recurrence in the
//! reference (≈ 1e-13 of the amplitude apart after a cycle; `grid_matches_the_recurrence`
//! allows 1.5e-11 N on 10 N), the carrier mean E·(1/π) against E/π (1 ulp), fused against
//! unfused velocity updates, the cycle's rocking map (expm3, then n products summed in
//! lanes) against a closed-form substep step, lane sums against running sums. So
//! - forces agree within `FORCE_REL` of the force scale `a_max + 2F_p + |F_ext|`; with the
//!   rocking feeding the load, the normal load in addition within `|dΔN/dθ|·δθ` (δθ the two
//!   loops' rocking difference at the substep's start) and the drive friction within
//!   `μ_max·level·|dΔN/dθ|·δθ` more; the drive
//!   law's friction in addition within its sensitivity to the state it reads, which differs
//!   between the loops by (δx, δv): `K_x δx + K_v δv` ([`law_sensitivity`]: bristle
//!   stiffness, the texture's and scatter's slope, damping, the Stribeck slope);
//! - the velocity is the integral of force over mass: within `FORCE_REL` of the velocity
//!   the force scale produces over the time elapsed, `scale·t/m`, plus `ULPS` ulp of |v|;
//! - the position within `FORCE_REL` of `scale·t²/(2m)` plus `ULPS` ulp of |x|;
//! - the rocking angle within `ANGLE_REL` of the static angle under the force scale,
//!   `scale·(d − w/2)/k_θ`, and the cycle-mean tip velocity within `ANGLE_REL` of that
//!   angle's change over one cycle, ·l/2/T.
//!
//! Measured over three runs of 3000 random cases (`PROPTEST_CASES=3000
//! MOTOR_REFERENCE_WORST=1`, `--nocapture`, printing the worst ratio to the bound per
//! quantity): drive force and normal load ≤ 2.4e-14 of the scale, guide friction ≤ 1e-12,
//! cycle means ≤ 1.3e-13, velocity ≤ 1.4e-14 and position ≤ 2.4e-13 of their scales,
//! angle ≤ 6e-14, tip velocity ≤ 1.1e-14; the drive friction reaches 0.97 of its bound
//! where the texture is steepest (a texture of 20 nm wavelength turns δx ≈ 6e-18 m into a
//! relative level change of 4e-10), 0.1 elsewhere. The bounds are far below any physical
//! effect (2e-11 of 40 N is 0.8 pN) and far above what an error in either loop gives: a
//! held run that checks the drive law's capacity against the push without the external
//! force fails at once (5.8 N against 2.2 N), as do a wrong sign, a missed factor or a
//! reordered substep (1e-3 to 1 of the scale).

use proptest::prelude::*;
use resodrive::core::{
    AxisState, Electrode, ModeDirection, Real, ServoClock, SubstepFrame, Tone, Waveform,
};
use resodrive::friction::FrictionLaw;
use resodrive::motor::{
    AveragedTangential, Contacts, CycleInput, CycleOutput, ModeResonance, Modes, MotorModel,
    NormalLoad, ResonantPlate, RockingNormalLoad, SubstepProbe, TravelLimits,
};

/// Relative bound on forces, velocity and position (see the module docs).
const FORCE_REL: Real = 2e-11;
/// Relative bound on the rocking angle and the tip velocity (see the module docs).
const ANGLE_REL: Real = 1e-10;
/// Rounding of the state itself [ulp].
const ULPS: Real = 8.0;

/// Texture wavelength and scatter correlation length [m]: short, so that both vary within
/// the short travels of a case.
const TEXTURE_WAVELENGTH_M: Real = 20e-9;
const SCATTER_LENGTH_M: Real = 30e-9;

/// Servo cycles per case.
pub(super) const CYCLES: usize = 12;

#[derive(Default)]
struct Frames(Vec<SubstepFrame>);

impl SubstepProbe for Frames {
    fn wants_substeps(&self) -> bool {
        true
    }
    fn substep(&mut self, frame: &SubstepFrame) {
        self.0.push(*frame);
    }
}

/// One random stage and drive history.
#[derive(Clone, Debug)]
pub(super) struct Case {
    pub(super) reading: NormalLoad,
    /// The averaged reading's `averaged_tangential = "dither"` (other readings: `summed`).
    pub(super) dither: bool,
    /// `rocking_normal_load` and the prestress springs' rate [N/m].
    pub(super) rocking_load: RockingNormalLoad,
    pub(super) spring_rate: Real,
    pub(super) law: usize,
    pub(super) stribeck_guide: bool,
    pub(super) mu_static: Real,
    pub(super) mu_ratio: Real,
    pub(super) q_oblique: Real,
    pub(super) detune_hz: Real,
    pub(super) q_tangential: Real,
    pub(super) texture: Real,
    pub(super) scatter: Real,
    pub(super) asymmetry: Real,
    pub(super) damping_ratio: Real,
    pub(super) mass_kg: Real,
    pub(super) external_n: Real,
    pub(super) guide_load_n: Real,
    pub(super) travel_m: Option<Real>,
    pub(super) start_m: Real,
    pub(super) substeps: u32,
    pub(super) f1_hz: Real,
    pub(super) phases: (Real, Real),
    pub(super) two_tones: bool,
    /// The second tone is oblique at f1 on the other electrode (a two-source waveform)
    /// instead of tangential at f1 + 20 kHz on the same one.
    pub(super) both_electrodes: bool,
    /// Per cycle: oblique amplitude, tangential amplitude (fractions of a_max), electrode B.
    pub(super) cycles: Vec<(Real, Real, bool)>,
    pub(super) seed: u64,
}

fn amplitude() -> impl Strategy<Value = Real> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0..1.0]
}

pub(super) fn case() -> impl Strategy<Value = Case> {
    let stage = (
        prop_oneof![
            Just(NormalLoad::Rectified),
            Just(NormalLoad::Signed),
            Just(NormalLoad::Gated),
            Just(NormalLoad::Averaged)
        ],
        0usize..5,
        any::<bool>(),
        0.15..0.45,
        0.4..0.95,
        prop_oneof![Just(0.0), 20.0..400.0],
        -2e3..2e3,
        prop_oneof![Just(0.0), 20.0..400.0],
        prop_oneof![Just(0.0), 0.0..0.2],
        prop_oneof![Just(0.0), 0.0..0.2],
        prop_oneof![Just(0.0), -0.3..0.3],
        0.0..0.3,
    );
    let load = (
        0.05..1.0,
        prop_oneof![Just(0.0), -4.0..4.0],
        prop_oneof![Just(0.0), 0.0..40.0],
        prop_oneof![Just(None), (50e-9..2e-6).prop_map(Some)],
        -1.0..1.0,
        prop_oneof![Just(256u32), Just(160u32)],
        150e3..160e3,
        (0.0..6.3, 0.0..6.3),
        any::<bool>(),
        prop::collection::vec(
            (amplitude(), amplitude(), prop::bool::weighted(0.2)),
            CYCLES,
        ),
        any::<u64>(),
    );
    let rocking = (
        prop_oneof![
            2 => Just(RockingNormalLoad::Off),
            1 => Just(RockingNormalLoad::Lever),
            1 => Just(RockingNormalLoad::LeverMirrored)
        ],
        1e3..5e4,
    );
    (stage, load, any::<bool>(), any::<bool>(), rocking).prop_map(|(s, l, dither, both, r)| Case {
        reading: s.0,
        dither: dither && s.0 == NormalLoad::Averaged,
        rocking_load: r.0,
        spring_rate: r.1,
        law: s.1,
        stribeck_guide: s.2,
        mu_static: s.3,
        mu_ratio: s.4,
        q_oblique: s.5,
        detune_hz: s.6,
        q_tangential: s.7,
        texture: s.8,
        scatter: s.9,
        asymmetry: s.10,
        damping_ratio: s.11,
        mass_kg: l.0,
        external_n: l.1,
        guide_load_n: l.2,
        travel_m: l.3,
        start_m: l.4,
        substeps: l.5,
        f1_hz: l.6,
        phases: l.7,
        two_tones: l.8,
        both_electrodes: both && l.8,
        cycles: l.9,
        seed: l.10,
    })
}

/// The drive-contact law of a case (levels from μs, μd = ratio·μs).
pub(super) fn drive_law(c: &Case) -> Box<dyn FrictionLaw> {
    let (ms, md) = (c.mu_static, c.mu_static * c.mu_ratio);
    let text = match c.law {
        0 => format!(
            "type = \"coulomb\"\nmu_static = {ms}\nmu_dynamic = {md}\nsigma2_n_s_per_m = 0.5"
        ),
        1 => format!(
            "type = \"stribeck\"\nmu_static = {ms}\nmu_dynamic = {md}\nstribeck_velocity_m_s = 1e-4\n\
             stribeck_exponent = 2.0\nsigma2_n_s_per_m = 0.5"
        ),
        2 => format!(
            "type = \"lugre\"\nmu_static = {ms}\nmu_dynamic = {md}\nsigma0_n_per_m = 1e7\n\
             sigma1_n_s_per_m = 50.0\nsigma2_n_s_per_m = 0.5\nstribeck_velocity_m_s = 1e-4\n\
             stribeck_exponent = 2.0"
        ),
        3 => format!(
            "type = \"dahl\"\nmu_dynamic = {md}\nsigma0_n_per_m = 1e7\ndahl_exponent = 1.0\n\
             sigma2_n_s_per_m = 0.5"
        ),
        _ => format!(
            "type = \"gms\"\nmu_static = {ms}\nmu_dynamic = {md}\nstribeck_velocity_m_s = 1e-4\n\
             stribeck_exponent = 2.0\nsigma2_n_s_per_m = 0.5\n\
             element_stiffness_n_per_m = [6e6, 3e6, 1e6]\n\
             element_capacity_fractions = [0.2, 0.3, 0.5]\n\
             element_damping_n_s_per_m = [30.0, 15.0, 5.0]\nattraction_velocity_m_s = 1e-4"
        ),
    };
    let law: Box<dyn FrictionLaw> = toml::from_str(&text).expect("a valid friction table");
    law.validate().expect("valid law");
    law
}

pub(super) fn guide_law(c: &Case) -> Box<dyn FrictionLaw> {
    let text = if c.stribeck_guide {
        "type = \"stribeck\"\nmu_static = 0.005\nmu_dynamic = 0.003\nstribeck_velocity_m_s = 1e-4\n\
         stribeck_exponent = 2.0\nsigma2_n_s_per_m = 0.1"
    } else {
        "type = \"coulomb\"\nmu_static = 0.004\nmu_dynamic = 0.003\nsigma2_n_s_per_m = 0.0"
    };
    toml::from_str(text).expect("a valid friction table")
}

pub(super) fn motor(c: &Case) -> ResonantPlate {
    let mut m = ResonantPlate::default();
    m.normal_load = c.reading;
    if c.dither {
        m.averaged_tangential = AveragedTangential::Dither;
    }
    m.rocking_normal_load = c.rocking_load;
    m.preload_spring_rate_n_per_m = c.spring_rate;
    m.modes = Modes {
        oblique: ModeResonance {
            resonance_hz: Some(c.f1_hz + c.detune_hz),
            q: c.q_oblique,
        },
        tangential: ModeResonance {
            resonance_hz: None,
            q: c.q_tangential,
        },
    };
    m.texture_amplitude = c.texture;
    m.texture_wavelength_m = TEXTURE_WAVELENGTH_M;
    m.scatter = c.scatter;
    m.scatter_length_m = SCATTER_LENGTH_M;
    m.direction_asymmetry = c.asymmetry;
    m.rocking_damping_ratio = c.damping_ratio;
    m.reset(c.seed);
    m
}

pub(super) fn waveform(c: &Case, k: usize, a_max: Real) -> Waveform {
    let (a1, a2, reverse) = c.cycles[k];
    let mut w = Waveform::silent();
    w.electrode = if reverse {
        Electrode::Reverse
    } else {
        Electrode::Forward
    };
    w.push(Tone {
        amplitude_n: a1 * a_max,
        frequency_hz: c.f1_hz,
        phase_rad: c.phases.0,
        mode: ModeDirection::OBLIQUE,
    });
    if c.two_tones && c.both_electrodes {
        let other = if reverse {
            Electrode::Forward
        } else {
            Electrode::Reverse
        };
        w.push_on(
            other,
            Tone {
                amplitude_n: a2 * a_max,
                frequency_hz: c.f1_hz,
                phase_rad: c.phases.1,
                mode: ModeDirection::OBLIQUE,
            },
        );
    } else if c.two_tones {
        w.push(Tone {
            amplitude_n: a2 * a_max,
            frequency_hz: c.f1_hz + 20e3,
            phase_rad: c.phases.1,
            mode: ModeDirection::TANGENTIAL,
        });
    }
    w
}

/// Cycle `k` of case `c` on `clock`: its mass, external force, guide load and travel.
pub(super) fn cycle_input(c: &Case, clock: ServoClock, k: usize) -> CycleInput {
    CycleInput {
        clock,
        cycle: k as u64,
        moving_mass_kg: c.mass_kg,
        external_force_n: c.external_n,
        guide_normal_load_n: c.guide_load_n,
        travel: c
            .travel_m
            .map_or(TravelLimits::UNLIMITED, TravelLimits::centred),
    }
}

/// The slider at rest where case `c` starts: within its travel, or near 0 without one.
pub(super) fn start_state(c: &Case) -> AxisState {
    AxisState {
        position_m: c.travel_m.map_or(c.start_m * 1e-6, |t| 0.5 * t * c.start_m),
        velocity_m_s: 0.0,
    }
}

/// Upper bounds on how much the drive law's force changes with the slider's position and
/// velocity at these parameters, `(K_x [N/m], K_v [N s/m])`, for normal loads up to
/// `load_n`: for K_x the bristle stiffness σ0 (LuGre, Dahl; Σk_i for GMS) and the friction
/// levels' slope along the texture and scatter; for K_v the
/// viscous σ2; the bristle damping σ1 (LuGre; Σc_i for GMS) times the largest |∂ż/∂v| of
/// `ż = v − σ0|v|z/g(v)`, `1 + F_s/F_c + (F_s/F_c)·(2/e)(F_s − F_c)/F_c < 7` for
/// μd/μs ≥ 0.4; and the Stribeck curve's steepest slope (Stribeck, GMS),
/// `(F_s − F_c)·max 2u e^{−u²}/v_s = (F_s − F_c)·√2 e^{−1/2}/v_s` (δ = 2).
fn law_sensitivity(c: &Case, load_n: Real) -> (Real, Real) {
    let levels = 1.0 + c.texture + 4.0 * c.scatter + c.asymmetry.abs(); // friction_factor's reach
    let n = load_n * levels;
    let (ms, md) = (c.mu_static, c.mu_static * c.mu_ratio);
    let stribeck = (ms - md) * n * 2.0_f64.sqrt() * (-0.5_f64).exp() / 1e-4;
    // The friction levels follow the texture and scatter along x: at most μs N times their
    // steepest slope, 2πA/λ for the sine, 4·√2 S/L for the scatter profile (its slope's
    // RMS is √2 S/L for the autocorrelation exp(−Δx²/L²); four of them).
    let levels_slope = ms
        * n
        * (std::f64::consts::TAU * c.texture / TEXTURE_WAVELENGTH_M
            + 4.0 * std::f64::consts::SQRT_2 * c.scatter / SCATTER_LENGTH_M);
    let (k_x, k_v) = match c.law {
        0 => (0.0, 0.5),
        1 => (0.0, 0.5 + stribeck),
        2 => (1e7, 0.5 + 50.0 * 7.0),
        3 => (1e7, 0.5),
        _ => (1e7, 0.5 + 50.0 * 7.0 + stribeck),
    };
    (k_x + levels_slope, k_v)
}

fn output_bits(o: &CycleOutput) -> [u64; 7] {
    [
        o.drive_force_n,
        o.normal_load_n,
        o.friction_n,
        o.guide_friction_n,
        o.reaction_force_n,
        o.channels[0],
        o.channels[1],
    ]
    .map(Real::to_bits)
}

/// The worst ratio |difference|/bound seen per quantity (for measuring; ≤ 1 passes).
#[derive(Default, Debug)]
struct Worst {
    drive: Real,
    normal: Real,
    friction: Real,
    guide: Real,
    means: Real,
    velocity: Real,
    position: Real,
    angle: Real,
    tip_velocity: Real,
}

/// Runs one case; returns the worst |difference| / (relative scale) per quantity, or the
/// first disagreement beyond the bounds.
fn compare(c: &Case) -> Result<Worst, String> {
    let clock = ServoClock::new(20_000.0, c.substeps);
    let mut fast = motor(c);
    fast.validate(&clock)
        .map_err(|e| format!("invalid motor: {e:?}"))?;
    let mut quiet = fast.clone();
    let mut reference = fast.clone();
    let (mut d_fast, mut g_fast) = (drive_law(c), guide_law(c));
    let (mut d_quiet, mut g_quiet) = (drive_law(c), guide_law(c));
    let (mut d_ref, mut g_ref) = (drive_law(c), guide_law(c));
    let start = start_state(c);
    let (mut s_fast, mut s_quiet, mut s_ref) = (start, start, start);
    let a_max = fast.max_amplitude_n;
    let scale_f = a_max + 2.0 * fast.preload_n + c.external_n.abs();
    let scale_angle = scale_f * fast.rocking_lever_m() / fast.rocking_stiffness_n_m_per_rad();
    let h = clock.substep_s();
    let sensitivity = law_sensitivity(c, scale_f);
    // The load's and the drive friction's sensitivity to the rocking angle [N/rad]: dΔN/dθ,
    // and that times the largest friction level μs·(1 + T + 4S + |a|) (GMS and Dahl: μs ≥ μd).
    let load_slope = fast.rocking_load_slope_n_per_rad().abs();
    let friction_slope =
        load_slope * c.mu_static * (1.0 + c.texture + 4.0 * c.scatter + c.asymmetry.abs());
    // m/h [N s/m]: the stopping force's sensitivity to v of the Karnopp laws (Coulomb,
    // Stribeck; the guide's too, whose Stribeck slope is (0.005 − 0.003)·N·√2e^{−1/2}/v_s).
    let mass_per_h = c.mass_kg / h;
    let karnopp = if c.law <= 1 { mass_per_h } else { 0.0 };
    let guide_slope = if c.stribeck_guide {
        0.1 + 0.002 * c.guide_load_n * 2.0_f64.sqrt() * (-0.5_f64).exp() / 1e-4
    } else {
        0.0
    };
    let mut worst = Worst::default();
    for k in 0..CYCLES {
        let w = waveform(c, k, a_max);
        let input = cycle_input(c, clock, k);
        let (mut f_fast, mut f_ref) = (Frames::default(), Frames::default());
        // Each substep's start state in the two loops (the last frame's end state), and the
        // guide friction's difference at the last substep (the drive law reads it; 0 at a
        // cycle start, where both loops start from 0).
        let (mut start_fast, mut start_ref) = (s_fast, s_ref);
        let mut guide_last: Real = 0.0;
        // The rocking angles at each substep's start, and the largest difference in the cycle.
        let (mut angle_fast, mut angle_ref) = (fast.rocking_state().0, reference.rocking_state().0);
        let mut cycle_dtheta: Real = (angle_fast - angle_ref).abs();
        let o_fast = fast.integrate_cycle(
            &input,
            &w,
            &mut s_fast,
            Contacts {
                drive: d_fast.as_mut(),
                guide: g_fast.as_mut(),
            },
            &mut f_fast,
        );
        let o_quiet = quiet.integrate_cycle(
            &input,
            &w,
            &mut s_quiet,
            Contacts {
                drive: d_quiet.as_mut(),
                guide: g_quiet.as_mut(),
            },
            &mut (),
        );
        let o_ref = reference.integrate_cycle_reference(
            &input,
            &w,
            &mut s_ref,
            Contacts {
                drive: d_ref.as_mut(),
                guide: g_ref.as_mut(),
            },
            &mut f_ref,
        );
        if output_bits(&o_fast) != output_bits(&o_quiet)
            || (s_fast.position_m, s_fast.velocity_m_s)
                != (s_quiet.position_m, s_quiet.velocity_m_s)
        {
            return Err(format!(
                "cycle {k}: the kernel with a probe differs from the one without"
            ));
        }
        let check = |what: &str, j: usize, got: Real, want: Real, bound: Real, slot: &mut Real| {
            let ratio = (got - want).abs() / bound;
            if !(ratio <= 1.0) {
                return Err(format!(
                    "cycle {k} substep {j}: {what} kernel {got:e} reference {want:e} (bound {bound:e})"
                ));
            }
            *slot = slot.max(ratio);
            Ok(())
        };
        let bound_f = FORCE_REL * scale_f;
        for (j, (a, b)) in f_fast.0.iter().zip(&f_ref.0).enumerate() {
            let t = (k * c.substeps as usize + j + 1) as Real * h;
            let bound_v =
                FORCE_REL * scale_f * t / c.mass_kg + ULPS * Real::EPSILON * b.velocity_m_s.abs();
            let bound_x = FORCE_REL * scale_f * t * t / (2.0 * c.mass_kg)
                + ULPS * Real::EPSILON * b.position_m.abs();
            if a.t_s != b.t_s {
                return Err(format!("cycle {k} substep {j}: frame times differ"));
            }
            check(
                "drive force",
                j,
                a.drive_force_n,
                b.drive_force_n,
                bound_f,
                &mut worst.drive,
            )?;
            let dtheta = (angle_fast - angle_ref).abs();
            cycle_dtheta = cycle_dtheta.max(dtheta);
            (angle_fast, angle_ref) = (a.channels[0], b.channels[0]);
            check(
                "normal load",
                j,
                a.normal_load_n,
                b.normal_load_n,
                bound_f + load_slope * dtheta,
                &mut worst.normal,
            )?;
            // The law reads the substep's start state, which differs between the loops by
            // (δx, δv): its force may differ by its sensitivity to them on top.
            let (dx, dv) = (
                (start_fast.position_m - start_ref.position_m).abs(),
                (start_fast.velocity_m_s - start_ref.velocity_m_s).abs(),
            );
            // A Karnopp law that stops the slider within the substep returns the force that
            // stops it, applied + m v/h (K_v holds m/h), and a stuck one the applied force,
            // which holds the other contact's last force: their differences pass on.
            check(
                "friction",
                j,
                a.friction_n,
                b.friction_n,
                bound_f
                    + sensitivity.0 * dx
                    + (sensitivity.1 + karnopp) * dv
                    + guide_last
                    + friction_slope * dtheta,
                &mut worst.friction,
            )?;
            let drive_diff = (a.friction_n - b.friction_n).abs();
            start_fast = AxisState {
                position_m: a.position_m,
                velocity_m_s: a.velocity_m_s,
            };
            start_ref = AxisState {
                position_m: b.position_m,
                velocity_m_s: b.velocity_m_s,
            };
            check(
                "guide friction",
                j,
                a.guide_friction_n,
                b.guide_friction_n,
                bound_f + (guide_slope + mass_per_h) * dv + drive_diff,
                &mut worst.guide,
            )?;
            guide_last = (a.guide_friction_n - b.guide_friction_n).abs();
            check(
                "velocity",
                j,
                a.velocity_m_s,
                b.velocity_m_s,
                bound_v,
                &mut worst.velocity,
            )?;
            check(
                "position",
                j,
                a.position_m,
                b.position_m,
                bound_x,
                &mut worst.position,
            )?;
            check(
                "rocking angle",
                j,
                a.channels[0],
                b.channels[0],
                ANGLE_REL * scale_angle,
                &mut worst.angle,
            )?;
        }
        if f_fast.0.len() != f_ref.0.len() || f_ref.0.len() != c.substeps as usize {
            return Err(format!(
                "cycle {k}: {} frames against {}",
                f_fast.0.len(),
                f_ref.0.len()
            ));
        }
        let n = c.substeps as usize;
        for (what, a, b) in [
            (
                "mean drive force",
                o_fast.drive_force_n,
                o_ref.drive_force_n,
            ),
            (
                "mean normal load",
                o_fast.normal_load_n,
                o_ref.normal_load_n,
            ),
            ("mean friction", o_fast.friction_n, o_ref.friction_n),
            (
                "mean guide friction",
                o_fast.guide_friction_n,
                o_ref.guide_friction_n,
            ),
            (
                "mean reaction",
                o_fast.reaction_force_n,
                o_ref.reaction_force_n,
            ),
        ] {
            let bound = bound_f + (load_slope + friction_slope) * cycle_dtheta;
            check(what, n, a, b, bound, &mut worst.means)?;
        }
        check(
            "end angle",
            n,
            o_fast.channels[0],
            o_ref.channels[0],
            ANGLE_REL * scale_angle,
            &mut worst.angle,
        )?;
        let period = clock.servo_period_s();
        check(
            "tip velocity",
            n,
            o_fast.channels[1],
            o_ref.channels[1],
            ANGLE_REL * scale_angle / period * 0.5 * fast.vibrator_length_m,
            &mut worst.tip_velocity,
        )?;
        let (rf, rr) = (fast.rocking_state(), reference.rocking_state());
        let scale_rate = scale_angle * fast.omega_n_rad_s();
        check(
            "end rate",
            n,
            rf.1,
            rr.1,
            ANGLE_REL * scale_rate,
            &mut worst.angle,
        )?;
    }
    Ok(worst)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn fast_kernel_agrees_with_the_plain_substep_loop(c in case()) {
        match compare(&c) {
            Ok(worst) => {
                if std::env::var_os("MOTOR_REFERENCE_WORST").is_some() {
                    eprintln!("worst {worst:?} law {} reading {:?} q {} tex {} asym {} two {}", c.law, c.reading, c.q_oblique, c.texture + c.scatter, c.asymmetry, c.two_tones);
                }
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

/// The drive force of one cycle's substeps under DSDF's two tones (ideal modes, electrode A:
/// `a1` oblique at f1, `a2` tangential at f1 + f_servo, both of phase 0), from the fast kernel
/// and from the reference loop, for `reading` of a tangential-only tone.
fn dsdf_forces(tangential: AveragedTangential, a1: Real, a2: Real) -> [Vec<Real>; 2] {
    let mut w = Waveform::silent();
    w.electrode = Electrode::Forward;
    w.push(Tone {
        amplitude_n: a1,
        frequency_hz: 155e3,
        phase_rad: 0.0,
        mode: ModeDirection::OBLIQUE,
    });
    w.push(Tone {
        amplitude_n: a2,
        frequency_hz: 155e3 + 20e3,
        phase_rad: 0.0,
        mode: ModeDirection::TANGENTIAL,
    });
    averaged_frames(tangential, &w).map(|f| f.iter().map(|s| s.drive_force_n).collect())
}

/// One cycle's substep frames of waveform `w` on the averaged contact (ideal modes, `reading`
/// of a tangential-only tone, cycle 3 at 20 kHz and 256 substeps), from the fast kernel and
/// from the reference loop.
fn averaged_frames(tangential: AveragedTangential, w: &Waveform) -> [Vec<SubstepFrame>; 2] {
    let clock = ServoClock::new(20_000.0, 256);
    let input = CycleInput {
        clock,
        cycle: 3,
        moving_mass_kg: 0.3,
        external_force_n: 0.0,
        guide_normal_load_n: 0.0,
        travel: TravelLimits::UNLIMITED,
    };
    let mut plate = ResonantPlate::default();
    plate.normal_load = NormalLoad::Averaged;
    plate.averaged_tangential = tangential;
    plate.validate(&clock).expect("a valid plate");
    plate.reset(0);
    let mut reference = plate.clone();
    let case = Case {
        law: 0,
        mu_static: 0.3,
        mu_ratio: 2.0 / 3.0,
        ..any_case()
    };
    let (mut d, mut g) = (drive_law(&case), guide_law(&case));
    let (mut fast, mut slow) = (Frames::default(), Frames::default());
    plate.integrate_cycle(
        &input,
        w,
        &mut AxisState::default(),
        Contacts {
            drive: d.as_mut(),
            guide: g.as_mut(),
        },
        &mut fast,
    );
    let (mut d, mut g) = (drive_law(&case), guide_law(&case));
    reference.integrate_cycle_reference(
        &input,
        w,
        &mut AxisState::default(),
        Contacts {
            drive: d.as_mut(),
            guide: g.as_mut(),
        },
        &mut slow,
    );
    [fast.0, slow.0]
}

/// A two-source waveform (one oblique tone at f1 on each electrode, B's phase φ ahead of A's,
/// ideal modes) on the averaged contact against the closed form of the resonant plate's
/// "both electrodes at once": with phasors `A = a_A e^{iθ}`, `B = a_B e^{i(θ+φ)}`,
/// `Y = A + B`, the summed push is `(|A| − |B|)/π = (a_A − a_B)/π`, the dither push
/// `Re((A − B)Ȳ)/(π|Y|) = (a_A² − a_B²)/(π|Y|)` and the load `2F_p − |Y|/π` with
/// `|Y| = √(a_A² + a_B² + 2a_A a_B cos φ)`, constant over the cycle (no beat: one
/// frequency). Kernel and reference within 1e-12 of a_A at every substep; the phase moves
/// the load and never the summed push.
#[test]
fn two_source_waveform_matches_its_closed_form() {
    let preload = ResonantPlate::default().preload_n;
    for (a_a, a_b, phi) in [
        (12.0, 5.0, -0.7),
        (5.0, 12.0, 0.7),
        (8.0, 8.0, 1.3),
        (9.0, 3.0, 0.0),
    ] {
        let mut w = Waveform::silent();
        w.push_on(
            Electrode::Forward,
            Tone {
                amplitude_n: a_a,
                frequency_hz: 155e3,
                phase_rad: 0.4,
                mode: ModeDirection::OBLIQUE,
            },
        );
        w.push_on(
            Electrode::Reverse,
            Tone {
                amplitude_n: a_b,
                frequency_hz: 155e3,
                phase_rad: 0.4 + phi,
                mode: ModeDirection::OBLIQUE,
            },
        );
        assert!(w.drives_both_electrodes());
        let y = (a_a * a_a + a_b * a_b + 2.0 * a_a * a_b * Real::cos(phi)).sqrt();
        let pi = std::f64::consts::PI;
        let load = 2.0 * preload - y / pi;
        for (tangential, push) in [
            (AveragedTangential::Summed, (a_a - a_b) / pi),
            (
                AveragedTangential::Dither,
                (a_a * a_a - a_b * a_b) / (pi * y),
            ),
        ] {
            let [fast, slow] = averaged_frames(tangential, &w);
            assert_eq!(fast.len(), 256);
            for (what, frames) in [("kernel", &fast), ("reference", &slow)] {
                for (j, f) in frames.iter().enumerate() {
                    assert!(
                        (f.drive_force_n - push).abs() <= 1e-12 * a_a,
                        "{tangential:?} {what} φ = {phi} substep {j}: push {} against {push}",
                        f.drive_force_n
                    );
                    assert!(
                        (f.normal_load_n - load).abs() <= 1e-12 * a_a,
                        "{tangential:?} {what} φ = {phi} substep {j}: load {} against {load}",
                        f.normal_load_n
                    );
                }
            }
        }
    }
}

/// A case with every random part at its neutral value (for the fixed tests below).
fn any_case() -> Case {
    Case {
        reading: NormalLoad::Averaged,
        dither: false,
        rocking_load: RockingNormalLoad::Off,
        spring_rate: 5000.0,
        law: 0,
        stribeck_guide: false,
        mu_static: 0.3,
        mu_ratio: 2.0 / 3.0,
        q_oblique: 0.0,
        detune_hz: 0.0,
        q_tangential: 0.0,
        texture: 0.0,
        scatter: 0.0,
        asymmetry: 0.0,
        damping_ratio: 0.02,
        mass_kg: 0.3,
        external_n: 0.0,
        guide_load_n: 0.0,
        travel_m: None,
        start_m: 0.0,
        substeps: 256,
        f1_hz: 155e3,
        phases: (0.0, 0.0),
        two_tones: true,
        both_electrodes: false,
        cycles: vec![(1.0, 1.0, false); CYCLES],
        seed: 0,
    }
}

/// The dither reading against its closed form: with ideal modes the f1 phasor is `a1 e^{iω1 t}`
/// and the f2 one `a2 e^{iω2 t}`, so `Re(p2 p̄1)/|p1| = a2 cos(2π f_servo t)` and the push is
/// `(a1 + a2 cos(2π f_servo t))/π` at each substep midpoint t (summed: `|a1 + a2 e^{iδ}|/π`).
/// Both loops within 1e-12 of a1. With a2 > a1 the dither push turns negative at the beat's
/// trough, `(a1 − a2)/π`: a two-sided dither, where the summed reading never pulls.
#[test]
fn dither_reading_matches_its_closed_form() {
    let (a1, a2) = (6.0, 9.0);
    let h = 1.0 / (20_000.0 * 256.0);
    let t0 = 3.0 / 20_000.0;
    for tangential in [AveragedTangential::Dither, AveragedTangential::Summed] {
        let [fast, slow] = dsdf_forces(tangential, a1, a2);
        assert_eq!(fast.len(), 256);
        for (j, (f, s)) in fast.iter().zip(&slow).enumerate() {
            let delta = std::f64::consts::TAU * 20e3 * (t0 + (j as Real + 0.5) * h);
            let want = match tangential {
                AveragedTangential::Dither => (a1 + a2 * delta.cos()) / std::f64::consts::PI,
                AveragedTangential::Summed => {
                    (a1 * a1 + a2 * a2 + 2.0 * a1 * a2 * delta.cos()).sqrt() / std::f64::consts::PI
                }
            };
            for (what, got) in [("kernel", f), ("reference", s)] {
                assert!(
                    (got - want).abs() <= 1e-12 * a1,
                    "{tangential:?} {what} substep {j}: {got} against {want}"
                );
            }
        }
        let least = fast.iter().copied().fold(Real::INFINITY, Real::min);
        match tangential {
            AveragedTangential::Dither => assert!(
                least < 0.99 * (a1 - a2) / std::f64::consts::PI,
                "pulls at the trough: {least}"
            ),
            AveragedTangential::Summed => assert!(least >= 0.0, "never pulls: {least}"),
        }
    }
}

/// One oblique tone (single source): the dither reading gives the summed reading's push
/// within rounding (the tangential phasor is the normal one), the kernel against the kernel
/// and the reference against the reference:
/// `Re(X Ȳ)/|Y|` with `X = Y` is `|Y|²/|Y|` against `|Y|`: on the dither side the squared
/// modulus (two products and a sum, ≤ 3 ulp of |Y|²), its root, the quotient and the 1/π
/// (≤ 6 ulp), on the summed side the modulus and the 1/π (≤ 3 ulp), both from the same
/// phasor sums: within 16 ulp (9 measured).
#[test]
fn dither_reading_of_a_single_tone_is_the_summed_one() {
    let [dither, dither_ref] = dsdf_forces(AveragedTangential::Dither, 7.0, 0.0);
    let [summed, summed_ref] = dsdf_forces(AveragedTangential::Summed, 7.0, 0.0);
    for (((d, r), s), t) in dither.iter().zip(&dither_ref).zip(&summed).zip(&summed_ref) {
        assert!(
            (d - s).abs() <= 16.0 * Real::EPSILON * s.abs(),
            "{d} against {s}"
        );
        assert!(
            (r - t).abs() <= 16.0 * Real::EPSILON * t.abs(),
            "{r} against {t}"
        );
    }
}

/// The rocking feeding the normal load against its closed form. Silent drive (no tone:
/// F_acx = F_acy = 0), the slider held by the tip against an external force F_ext
/// (|F_ext| < μs N throughout), no guide load: the tip's force on the slider is −F_ext, so
/// eq. 11 sees the constant moment `M = −F_ext (d − w/2)` from rest and θ follows its step
/// response `θ(t) = θ_s [1 − e^{−ζω_n t}(cos ω_d t + ζω_n/ω_d sin ω_d t)]`, `θ_s = M/k_θ`.
/// Each substep's normal load is eq. 1 at the tilt of its start, `N = 2F_p + ΔN(θ(jh))` with
/// `ΔN = ∓2k_p l_p θ` (`"lever"`: −, `"lever_mirrored"`: +; `"off"`: exactly 2F_p), in the
/// kernel and in the reference, within 1e-9 of |ΔN|'s swing. With F_ext < 0 the tip pushes
/// the slider forward (M > 0, θ > 0), and `"lever"` unloads the tip.
#[test]
fn rocking_load_follows_the_held_tilt() {
    let clock = ServoClock::new(20_000.0, 256);
    let cycles = 100; // 5 ms: ω_n t ≈ 2.1 rad, past the first quarter swing
    let f_ext = -2.0;
    for setting in [
        RockingNormalLoad::Off,
        RockingNormalLoad::Lever,
        RockingNormalLoad::LeverMirrored,
    ] {
        let mut plate = ResonantPlate::default();
        plate.normal_load = NormalLoad::Averaged;
        plate.rocking_normal_load = setting;
        plate.validate(&clock).expect("a valid plate");
        plate.reset(0);
        let k = plate.rocking_stiffness_n_m_per_rad();
        let omega_n = plate.omega_n_rad_s();
        let zeta = plate.rocking_damping_ratio;
        let omega_d = omega_n * (1.0 - zeta * zeta).sqrt();
        let theta_s = -f_ext * plate.rocking_lever_m() / k;
        let theta = |t: Real| {
            theta_s
                * (1.0
                    - (-zeta * omega_n * t).exp()
                        * ((omega_d * t).cos() + zeta * omega_n / omega_d * (omega_d * t).sin()))
        };
        let slope = 2.0 * plate.preload_spring_rate_n_per_m * plate.preload_lever_m;
        let sign = match setting {
            RockingNormalLoad::Off => 0.0,
            RockingNormalLoad::Lever => -1.0,
            RockingNormalLoad::LeverMirrored => 1.0,
        };
        assert_eq!(plate.rocking_load_slope_n_per_rad(), sign * slope);
        let press = 2.0 * plate.preload_n;
        let swing = 2.0 * slope * theta_s.abs();
        let h = clock.substep_s();
        let case = Case {
            law: 0,
            ..any_case()
        };
        for (what, reference_loop) in [("kernel", false), ("reference", true)] {
            let mut plate = plate.clone();
            let (mut d, mut g) = (drive_law(&case), guide_law(&case));
            let mut state = AxisState::default();
            let mut lowest: Real = Real::INFINITY;
            for cycle in 0..cycles {
                let input = CycleInput {
                    clock,
                    cycle: cycle as u64,
                    moving_mass_kg: 0.3,
                    external_force_n: f_ext,
                    guide_normal_load_n: 0.0,
                    travel: TravelLimits::UNLIMITED,
                };
                let mut frames = Frames::default();
                let contacts = Contacts {
                    drive: d.as_mut(),
                    guide: g.as_mut(),
                };
                let silent = Waveform::silent();
                if reference_loop {
                    plate.integrate_cycle_reference(
                        &input,
                        &silent,
                        &mut state,
                        contacts,
                        &mut frames,
                    );
                } else {
                    plate.integrate_cycle(&input, &silent, &mut state, contacts, &mut frames);
                }
                assert_eq!(
                    state.velocity_m_s, 0.0,
                    "{what} {setting:?}: the slider is held"
                );
                for (j, f) in frames.0.iter().enumerate() {
                    let start = (cycle * 256 + j) as Real * h;
                    let want = press + sign * slope * theta(start);
                    lowest = lowest.min(f.normal_load_n);
                    if setting == RockingNormalLoad::Off {
                        assert_eq!(f.normal_load_n, press, "{what}: off is eq. 2 as written");
                    }
                    assert!(
                        (f.normal_load_n - want).abs() <= 1e-9 * swing.max(press),
                        "{what} {setting:?} cycle {cycle} substep {j}: N {} against {want}",
                        f.normal_load_n
                    );
                    assert!(
                        (f.channels[0] - theta(start + h)).abs() <= 1e-9 * theta_s.abs(),
                        "{what} {setting:?}: θ {} against {}",
                        f.channels[0],
                        theta(start + h)
                    );
                }
            }
            // The tilt is forward (θ > 0) and large enough to matter: by 5 ms `"lever"` has
            // unloaded the tip by more than 1 N (2k_p l_p θ ≈ 2.4 N at θ ≈ 1.5 θ_s).
            match setting {
                RockingNormalLoad::Lever => assert!(lowest < press - 1.0, "{what}: {lowest}"),
                _ => assert!(lowest >= press - 1e-9, "{what} {setting:?}: {lowest}"),
            }
        }
    }
}
