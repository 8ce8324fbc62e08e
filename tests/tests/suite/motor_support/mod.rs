//! Shared rig for the `motor_*` integration tests: one resonant-plate axis driven open loop
//! cycle by cycle, with a 20 kHz × 256 servo clock.
#![allow(dead_code)]

use resodrive::core::{
    AxisState, Electrode, ModeDirection, Real, ServoClock, SubstepFrame, Tone, Waveform,
};
use resodrive::friction::{Coulomb, FrictionLaw};
use resodrive::motor::{
    Contacts, CycleInput, CycleOutput, MotorModel, ResonantPlate, SubstepProbe, TravelLimits,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// The paper's servo rate (20 kHz) with the default 256 substeps.
pub fn clock() -> ServoClock {
    ServoClock::new(20_000.0, 256)
}

/// A carrier that puts exactly 8 periods in a servo cycle (32 substeps per period), so the
/// substep midpoints sample every cycle at the same phases.
pub const ALIGNED_HZ: Real = 160_000.0;

/// Phase that puts the first substep midpoint of every cycle on a crest of a tone at
/// [`ALIGNED_HZ`] (the midpoint of substep 0 is at phase 2π·0.5/32).
pub const CREST_PHASE_RAD: Real = FRAC_PI_2 - PI / 32.0;

/// A waveform of one tone.
pub fn one_tone(
    amplitude_n: Real,
    frequency_hz: Real,
    phase_rad: Real,
    mode: ModeDirection,
    electrode: Electrode,
) -> Waveform {
    let mut w = Waveform::silent();
    w.electrode = electrode;
    w.push(Tone {
        amplitude_n,
        frequency_hz,
        phase_rad,
        mode,
    });
    w
}

/// An oblique tone on electrode A at [`ALIGNED_HZ`], crest-aligned.
pub fn oblique(amplitude_n: Real) -> Waveform {
    one_tone(
        amplitude_n,
        ALIGNED_HZ,
        CREST_PHASE_RAD,
        ModeDirection::OBLIQUE,
        Electrode::Forward,
    )
}

/// Records every substep frame.
#[derive(Default)]
pub struct Frames(pub Vec<SubstepFrame>);

impl SubstepProbe for Frames {
    fn wants_substeps(&self) -> bool {
        true
    }
    fn substep(&mut self, frame: &SubstepFrame) {
        self.0.push(*frame);
    }
}

/// One axis: motor, drive and guide laws, slider state.
pub struct Rig {
    pub motor: ResonantPlate,
    pub drive: Box<dyn FrictionLaw>,
    pub guide: Box<dyn FrictionLaw>,
    pub state: AxisState,
    pub cycle: u64,
    pub mass_kg: Real,
    pub guide_load_n: Real,
    pub external_force_n: Real,
    pub clock: ServoClock,
}

impl Rig {
    /// `motor` (validated and reset with `seed`), Coulomb drive contact μs/μd, frictionless
    /// guide, 0.3 kg moving mass (a few hundred grams: the top axis of an XY stage).
    pub fn new(motor: ResonantPlate, mu_static: Real, mu_dynamic: Real, seed: u64) -> Self {
        let clock = clock();
        let mut motor = motor;
        motor.validate(&clock).expect("valid motor");
        motor.reset(seed);
        Self {
            motor,
            drive: Box::new(Coulomb::new(mu_static, mu_dynamic, 0.0)),
            guide: Box::new(Coulomb::new(0.0, 0.0, 0.0)),
            state: AxisState::default(),
            cycle: 0,
            mass_kg: 0.3,
            guide_load_n: 0.0,
            external_force_n: 0.0,
            clock,
        }
    }

    /// One servo cycle under `waveform`, recording into `probe`.
    pub fn cycle_with(&mut self, waveform: &Waveform, probe: &mut dyn SubstepProbe) -> CycleOutput {
        let input = CycleInput {
            clock: self.clock,
            cycle: self.cycle,
            moving_mass_kg: self.mass_kg,
            external_force_n: self.external_force_n,
            guide_normal_load_n: self.guide_load_n,
            travel: TravelLimits::UNLIMITED,
        };
        let out = self.motor.integrate_cycle(
            &input,
            waveform,
            &mut self.state,
            Contacts {
                drive: self.drive.as_mut(),
                guide: self.guide.as_mut(),
            },
            probe,
        );
        self.cycle += 1;
        out
    }

    /// One servo cycle, no recording.
    pub fn cycle(&mut self, waveform: &Waveform) -> CycleOutput {
        self.cycle_with(waveform, &mut ())
    }

    /// Start time of the next cycle [s].
    pub fn time_s(&self) -> Real {
        self.clock.cycle_start_s(self.cycle)
    }
}

/// Table I, eq. 12: ω_n = √(2(F_s l_s + F_p l_p)/I_IC) with l_s = l_p = 3.96 mm, computed
/// here from the numbers, independently of the motor code.
pub fn omega_n_eq12() -> Real {
    let (l, w, d, m_v, f_s, f_p, lever): (Real, Real, Real, Real, Real, Real, Real) =
        (25e-3, 11e-3, 12e-3, 0.009, 30.0, 10.0, 3.96e-3);
    let inertia = m_v * (l * l + w * w) / 12.0 + m_v * d * d;
    (2.0 * (f_s * lever + f_p * lever) / inertia).sqrt()
}
