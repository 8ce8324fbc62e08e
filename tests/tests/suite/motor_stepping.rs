//! `stepping = "envelope"` (the averaged contact on the grid its envelopes need: 16 or 32
//! substeps a cycle here) against `stepping = "fixed"` (the stage's 256), one servo cycle at a
//! time from the same state, over the random stages of `motor_reference` with the averaged
//! reading: one or two tones (DSDF's pair, or two sources), amplitude steps and electrode
//! switches between cycles, mode Q and detuning, the five friction laws at the tip, texture,
//! scatter and asymmetry, the rocking feeding the load, moving mass, external force, guide
//! load and hard stops.
//!
//! # What differs, and the bounds
//!
//! The modes, the rocking and LuGre's bristle relaxation are advanced exactly whatever the
//! substep, and the carrier envelopes are smooth, so the coarse grid's forces are the fine
//! grid's sampled more sparsely: the cycle-mean drive force and normal load differ by the
//! midpoint rule's error on a smooth periodic envelope. What the grid does change is where
//! within a cycle the slider's stick and slip begin and end: each is found at the substep it
//! falls in, so an event moves by up to one coarse substep `h_c`. Under a net force of at most
//! `F/m` (F the force scale `a_max + 2F_p + |F_ext|`) that shifts the velocity by up to
//! `(F/m)·h_c` and, over the rest of the cycle, the position by up to `(F/m)·h_c·T`. The
//! test holds each cycle's end velocity and position to `EVENT_FRACTION` of those, and the
//! cycle means to `MEAN_REL` of the force scale.
//!
//! Measured (`PROPTEST_CASES=2000 MOTOR_STEPPING_WORST=1 tools/test --test suite --
//! motor_stepping --nocapture`, the worst ratio to each bound): see docs/performance.md,
//! "Envelope stepping".

use super::motor_reference::{CYCLES, Case, case, drive_law, guide_law, motor, waveform};
use proptest::prelude::*;
use resodrive::core::{AxisState, Real, ServoClock};
use resodrive::motor::{
    Contacts, CycleInput, MotorModel, NormalLoad, ResonantPlate, Stepping, TravelLimits,
};

/// Fraction of the one-substep event shift `(F/m)·h_c` (velocity) and `(F/m)·h_c·T`
/// (position) that one cycle's difference may reach (see the module docs).
const EVENT_FRACTION: Real = 1.0;
/// Bound on the cycle-mean forces' difference, relative to the force scale.
const MEAN_REL: Real = 1e-3;

/// The worst ratio |difference|/bound per quantity, and the largest position difference
/// relative to the cycle's displacement (reported, not bounded).
#[derive(Default, Debug)]
struct Worst {
    velocity: Real,
    position: Real,
    means: Real,
    /// max |δx| / max(|Δx|, 1e-12 m) over cycles that moved.
    relative_to_travel: Real,
    /// max |δx| [m].
    position_m: Real,
}

fn compare(c: &Case) -> Result<Worst, String> {
    let clock = ServoClock::new(20_000.0, 256);
    let mut fixed: ResonantPlate = motor(c);
    fixed
        .validate(&clock)
        .map_err(|e| format!("invalid motor: {e:?}"))?;
    let (mut d, mut g) = (drive_law(c), guide_law(c));
    let travel = c
        .travel_m
        .map_or(TravelLimits::UNLIMITED, TravelLimits::centred);
    let mut s = AxisState {
        position_m: c.travel_m.map_or(c.start_m * 1e-6, |t| 0.5 * t * c.start_m),
        velocity_m_s: 0.0,
    };
    let a_max = fixed.max_amplitude_n;
    let scale_f = a_max + 2.0 * fixed.preload_n + c.external_n.abs();
    let period = clock.servo_period_s();
    let mut worst = Worst::default();
    for k in 0..CYCLES {
        let w = waveform(c, k, a_max);
        let input = CycleInput {
            clock,
            cycle: k as u64,
            moving_mass_kg: c.mass_kg,
            external_force_n: c.external_n,
            guide_normal_load_n: c.guide_load_n,
            travel,
        };
        let mut coarse = fixed.clone();
        coarse.stepping = Stepping::Envelope;
        let (mut dc, mut gc) = (d.clone(), g.clone());
        let (start, mut sc) = (s, s);
        let of = fixed.integrate_cycle(
            &input,
            &w,
            &mut s,
            Contacts {
                drive: d.as_mut(),
                guide: g.as_mut(),
            },
            &mut (),
        );
        let oc = coarse.integrate_cycle(
            &input,
            &w,
            &mut sc,
            Contacts {
                drive: dc.as_mut(),
                guide: gc.as_mut(),
            },
            &mut (),
        );
        if of.substeps != 256 || !(16..=32).contains(&oc.substeps) {
            return Err(format!(
                "cycle {k}: {} fixed and {} envelope substeps (want 256, and 16 to 32)",
                of.substeps, oc.substeps
            ));
        }
        let h_c = period / Real::from(oc.substeps);
        let kick = scale_f / c.mass_kg * h_c; // (F/m)·h_c [m/s]
        let ratio = |got: Real, want: Real, bound: Real| (got - want).abs() / bound;
        let rv = ratio(sc.velocity_m_s, s.velocity_m_s, EVENT_FRACTION * kick);
        let rx = ratio(sc.position_m, s.position_m, EVENT_FRACTION * kick * period);
        if !(rv <= 1.0 && rx <= 1.0) {
            return Err(format!(
                "cycle {k}: envelope x {:e} v {:e}, fixed x {:e} v {:e} (bounds {:e} m, {:e} m/s)",
                sc.position_m,
                sc.velocity_m_s,
                s.position_m,
                s.velocity_m_s,
                EVENT_FRACTION * kick * period,
                EVENT_FRACTION * kick
            ));
        }
        worst.velocity = worst.velocity.max(rv);
        worst.position = worst.position.max(rx);
        let dx = (sc.position_m - s.position_m).abs();
        worst.position_m = worst.position_m.max(dx);
        let moved = (s.position_m - start.position_m).abs();
        if moved > 1e-12 {
            worst.relative_to_travel = worst.relative_to_travel.max(dx / moved);
        }
        for (what, a, b) in [
            ("mean drive force", oc.drive_force_n, of.drive_force_n),
            ("mean normal load", oc.normal_load_n, of.normal_load_n),
        ] {
            let r = ratio(a, b, MEAN_REL * scale_f);
            if !(r <= 1.0) {
                return Err(format!("cycle {k}: {what} envelope {a:e} fixed {b:e}"));
            }
            worst.means = worst.means.max(r);
        }
    }
    Ok(worst)
}

fn averaged() -> impl Strategy<Value = Case> {
    (case(), any::<bool>()).prop_map(|(mut c, dither)| {
        c.reading = NormalLoad::Averaged;
        c.dither = dither;
        c.substeps = 256;
        c
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn envelope_stepping_stays_within_one_coarse_substep_of_the_fixed_grid(c in averaged()) {
        match compare(&c) {
            Ok(worst) => {
                if std::env::var_os("MOTOR_STEPPING_WORST").is_some() {
                    eprintln!("worst {worst:?} law {} q {} two {} both {}", c.law, c.q_oblique, c.two_tones, c.both_electrodes);
                }
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}
