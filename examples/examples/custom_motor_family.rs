//! A motor family written outside the motor crate, registered by typetag, used from a stage
//! file in place of the resonant plate, driven and controlled by the stage's own plugins.
//!
//! `voice_coil` is a Lorentz-force linear motor: no friction drive, the coil pushes the
//! carriage directly with F = k_f i. Its amplifier reads the held waveform's envelope as
//! the force command, F_cmd = s Σ a_k (s the electrode's sign, a_k the tone amplitudes in
//! N: with the single-source drive, F_cmd = u·`max_force_n`), and the coil's current
//! follows it with the electrical time constant τ = L/R. The slider integrates with the
//! shared [`Slider::step`] (guide friction, hard stops); the drive contact carries no load.
//! It declares one channel of its own, `coil_force_n`, which records (MCAP, CSV) carry under
//! that name; it has no noise signal.
//!
//! ```text
//! cargo run -p resodrive-examples --release --example custom_motor_family
//! ```

use resodrive::core::{Channel, Error, ParamError, Real, ServoClock, Signals};
use resodrive::friction::FrictionLaw;
use resodrive::motor::{Contacts, Cycle, CycleOutput, Figure, MotorModel, Slider};
use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::load_stage;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::path::Path;

/// A voice-coil motor, registered as `type = "voice_coil"`.
///
/// ```toml
/// motor = { type = "voice_coil", max_force_n = 5.0, time_constant_s = 5e-5 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VoiceCoil {
    /// Force at full command [N] (a small linear voice coil: 2–20 N peak).
    pub max_force_n: Real,
    /// Electrical time constant L/R [s] (typical 2e-5–5e-4 s); 0: the force follows at once.
    #[serde(default)]
    pub time_constant_s: Real,
    /// The coil's force now [N]: run-time state, not configuration.
    #[serde(skip)]
    force_n: Real,
}

/// The coil's channels: its force at the end of the cycle (slot 0), no noise signal.
const SIGNALS: Signals = Signals {
    channels: &[Channel {
        name: "coil_force_n",
        unit: "N",
        description: "Coil force at the end of the cycle",
        substep: None,
    }],
    noise: None,
};

// Its keys in `resodrive schema` and `resodrive plugins --keys voice_coil`.
resodrive::core::register_plugin_schema!("motor", "voice_coil", VoiceCoil);

#[typetag::serde(name = "voice_coil")]
impl MotorModel for VoiceCoil {
    fn integrate(&mut self, cycle: Cycle<'_>) -> CycleOutput {
        let Cycle {
            input,
            waveform,
            state,
            contacts: Contacts { drive, guide },
            ..
        } = cycle;
        let clock = &input.clock;
        let h = clock.substep_s();
        let n = clock.substeps.max(1);
        let command = (waveform.electrode.sign()
            * waveform.tones().iter().map(|t| t.amplitude_n).sum::<Real>())
        .clamp(-self.max_force_n, self.max_force_n);
        // First-order lag of the current over one substep, exact for a held command.
        let keep = if self.time_constant_s > 0.0 {
            (-h / self.time_constant_s).exp()
        } else {
            0.0
        };
        let slider = Slider {
            mass_kg: input.moving_mass_kg,
            external_force_n: input.external_force_n,
            guide_normal_load_n: input.guide_normal_load_n,
            travel: input.travel,
            guide_estimate_n: Cell::new(0.0),
        };
        let (mut sum_force, mut sum_guide) = (0.0, 0.0);
        for _ in 0..n {
            self.force_n = command + (self.force_n - command) * keep;
            // No drive contact: its law sees no normal load and exerts nothing.
            let step = slider.step(state, self.force_n, 0.0, drive, guide, h);
            sum_force += self.force_n;
            sum_guide += step.guide_friction_n;
        }
        let mean = |s: Real| s / n as Real;
        CycleOutput {
            drive_force_n: mean(sum_force),
            guide_friction_n: mean(sum_guide),
            // The magnet sits on the parent: it takes the coil's force back.
            reaction_force_n: -mean(sum_force),
            channels: [self.force_n, 0.0, 0.0, 0.0],
            ..CycleOutput::default()
        }
    }

    fn signals(&self) -> &'static Signals {
        &SIGNALS
    }

    fn max_amplitude_n(&self) -> Real {
        self.max_force_n
    }

    fn validate(&self, _clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("max_force_n", self.max_force_n)?;
        ParamError::non_negative("time_constant_s", self.time_constant_s)
    }

    fn reset(&mut self, _seed: u64) {
        self.force_n = 0.0;
    }

    fn figures(&self, moving_mass_kg: Real, _drive_friction: &dyn FrictionLaw) -> Vec<Figure> {
        vec![Figure {
            key: "max_acceleration_m_s2",
            value: self.max_force_n / moving_mass_kg,
            doc: "acceleration at full force, F_max / m",
        }]
    }
}

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../stages/piline-single-axis.toml");
    // The PILine axis with its motor replaced; drive, friction, controller stay the file's
    // but for the drive, which is set to single source (one tone: F_cmd = u·F_max).
    let overrides = [
        "x.motor={ type = \"voice_coil\", max_force_n = 5.0, time_constant_s = 5e-5 }".to_string(),
        "x.drive={ type = \"single_source\", f1_hz = 156000.0 }".to_string(),
    ];
    let stage = load_stage(&file, &overrides)?;
    println!(
        "{:<12} {:>10} {:>14} {:>14} {:>16}",
        "motor", "v mm/s", "max error nm", "rms error nm", "mean v mm/s"
    );
    for velocity_mm_s in [0.01, 0.1, 1.0] {
        let velocity_m_s = velocity_mm_s * 1e-3;
        let spec = RunSpec::ramp(velocity_m_s, 0.1, 0.1, 0.02 + velocity_m_s / 0.1);
        let outcome = experiment::run_quietly(&stage.config, &spec);
        let s = outcome.axis_summary(0);
        println!(
            "{:<12} {velocity_mm_s:>10} {:>14.1} {:>14.1} {:>16.6}",
            "voice_coil", s.max_abs_error_nm, s.rms_error_nm, s.mean_velocity_mm_s
        );
        assert!(
            (s.mean_velocity_mm_s - velocity_mm_s).abs() < 0.2 * velocity_mm_s,
            "the voice coil does not follow at {velocity_mm_s} mm/s"
        );
    }
    Ok(())
}
