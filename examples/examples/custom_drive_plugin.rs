//! A third drive scheme written outside the engine, registered by typetag, used from a
//! stage file, and compared with the single-source drive.
//!
//! `burst` is a pulse-density drive: below `burst_effort` it does not scale the tone with
//! the effort (where small amplitudes sit in the motor's dead zone, below the breakaway
//! force 2F_pμs/(1+μs)) but drives whole servo cycles at the fixed effort `burst_effort`
//! and leaves the others silent, so that the share of driven cycles is |u|/burst_effort
//! (first-order sigma-delta modulation of the effort, one decision per servo cycle). At
//! and above `burst_effort` it is the single-source drive. A waveform is held for a whole
//! servo cycle (MODEL.md §1), so a burst is one or more whole cycles; a gate inside the
//! cycle would need two tones beating, which is what DSDF does.
//!
//! ```text
//! cargo run -p resodrive-examples --release --example custom_drive_plugin
//! ```

use resodrive::core::{Error, ParamError, Real};
use resodrive::drive::{
    DriveScheme, Electrode, ModeDirection, ServoClock, Tone, Waveform, sanitize_amplitude,
    sanitize_effort,
};
use resodrive::sim::experiment::{self, RunSpec};
use resodrive::sim::stage::parse_stage;
use serde::{Deserialize, Serialize};

/// Pulse-density ("burst") drive of a resonant-plate motor: one oblique tone at f1 whose
/// amplitude is either 0 or `burst_effort·a_max` below `burst_effort`, `|u|·a_max` above.
///
/// ```toml
/// drive = { type = "burst", f1_hz = 156000.0, burst_effort = 0.35 }
/// ```
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Burst {
    /// Drive frequency f1 [Hz]: the motor's main (oblique) resonance, 155e3–160e3 Hz.
    pub f1_hz: Real,
    /// Effort of one driven cycle, in (0, 1] (default 0.35: above the PILine stage's
    /// breakaway effort 2F_pμs/((1+μs)a_max) ≈ 0.23, so each burst moves the slider).
    #[serde(default = "default_burst_effort")]
    pub burst_effort: Real,
    /// Sigma-delta accumulator [effort/burst_effort]: run-time state, not configuration.
    #[serde(skip)]
    accumulator: Real,
}

fn default_burst_effort() -> Real {
    0.35
}

// Its keys in `resodrive schema` and `resodrive plugins --keys burst`.
resodrive::core::register_plugin_schema!("drive", "burst", Burst);

#[typetag::serde(name = "burst")]
impl DriveScheme for Burst {
    fn waveform(
        &mut self,
        effort: Real,
        _cycle: u64,
        _clock: &ServoClock,
        max_amplitude_n: Real,
    ) -> Waveform {
        let u = sanitize_effort(effort);
        let a_max = sanitize_amplitude(max_amplitude_n);
        // Below the burst level: add u/burst_effort to the accumulator and fire a burst in
        // the accumulator's direction whenever it holds a whole one.
        let drive = if u.abs() >= self.burst_effort {
            self.accumulator = 0.0;
            u
        } else {
            self.accumulator += u / self.burst_effort;
            if self.accumulator >= 1.0 {
                self.accumulator -= 1.0;
                self.burst_effort
            } else if self.accumulator <= -1.0 {
                self.accumulator += 1.0;
                -self.burst_effort
            } else {
                0.0
            }
        };
        let mut waveform = Waveform::silent();
        waveform.electrode = if drive > 0.0 || (drive == 0.0 && u >= 0.0) {
            Electrode::Forward
        } else {
            Electrode::Reverse
        };
        // Always one tone (amplitude 0 when silent): a fixed layout for the mode resonators.
        waveform.push(Tone {
            amplitude_n: drive.abs() * a_max,
            frequency_hz: self.f1_hz,
            phase_rad: 0.0,
            mode: ModeDirection::OBLIQUE,
        });
        waveform
    }

    fn max_frequency_hz(&self, _clock: &ServoClock) -> Real {
        self.f1_hz
    }

    fn validate(&self, _clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("f1_hz", self.f1_hz)?;
        if !(self.burst_effort > 0.0 && self.burst_effort <= 1.0) {
            return Err(ParamError::new(
                "burst_effort",
                format!("must be within (0, 1], got {}", self.burst_effort),
            ));
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.accumulator = 0.0;
    }
}

/// The stage: one PILine axis (the values of `stages/piline-single-axis.toml`: Table I
/// motor, μs = 0.3, μd = 0.2, 0.3 kg) driven by `burst`.
const STAGE: &str = r#"
name = "PILine single axis, burst drive"
servo_rate_hz = 20000
substeps = 256

[[axis]]
name = "x"
travel_m = 0.025
carriage_mass_kg = 0.3
guide_preload_n = 20.0
drive = { type = "burst", f1_hz = 156000.0, burst_effort = 0.35 }
friction = { type = "coulomb", mu_static = 0.3, mu_dynamic = 0.2, sigma2_n_s_per_m = 20.0 }
guide_friction = { type = "coulomb", mu_static = 0.004, mu_dynamic = 0.003 }
controller = { type = "adaptive_pid", kp_per_m = 3.0e5, ki_per_m_s = 3.0e8, kd_s_per_m = 300.0, speed_ref_m_s = 1.0e-3 }

[axis.motor]
type = "resonant_plate"
preload_n = 10.0
max_amplitude_n = 20.0
normal_load = "gated"
modes = { oblique = { q = 200.0 }, tangential = { q = 200.0 } }
"#;

/// The same stage with the single-source drive (a `--set` of the whole drive table).
const SINGLE_SOURCE: &str = "x.drive={ type = \"single_source\", f1_hz = 156000.0 }";

fn main() -> Result<(), Error> {
    resodrive::link_plugins();
    // The loader lists `burst` with the built-in schemes: typetag registered it at link time.
    match parse_stage(
        STAGE,
        "burst.toml",
        &["x.drive.type=no_such_drive".to_string()],
    ) {
        Err(e) => println!(
            "registered drive schemes: {}\n",
            e.to_string().split("expected").nth(1).unwrap_or("?").trim()
        ),
        Ok(_) => println!("(unexpected: an unknown drive type was accepted)\n"),
    }
    println!(
        "{:<14} {:>10} {:>14} {:>14} {:>16} {:>8}",
        "drive", "v mm/s", "max error nm", "rms error nm", "mean v mm/s", "ripple"
    );
    for velocity_mm_s in [0.01, 0.025, 0.1] {
        for (label, overrides) in [
            ("burst", vec![]),
            ("single_source", vec![SINGLE_SOURCE.to_string()]),
        ] {
            let stage = parse_stage(STAGE, "burst.toml", &overrides)?;
            let velocity_m_s = velocity_mm_s * 1e-3;
            let spec = RunSpec::ramp(velocity_m_s, 0.1, 0.5, 0.02 + velocity_m_s / 0.1);
            let outcome = experiment::run_quietly(&stage.config, &spec);
            assert_eq!(outcome.drive, label);
            let s = outcome.axis_summary(0);
            println!(
                "{label:<14} {velocity_mm_s:>10} {:>14.1} {:>14.1} {:>16.6} {:>8.3}",
                s.max_abs_error_nm, s.rms_error_nm, s.mean_velocity_mm_s, s.velocity_ripple
            );
        }
    }
    Ok(())
}
