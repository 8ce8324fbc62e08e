//! The paper's adaptive PID (`adaptive_pid`): a [`PidState`] core whose gains are
//! scheduled against the commanded speed.
//!
//! The paper (Sec. II-C, Fig. 3): "The adaptive PID control algorithm uses the velocity
//! information when making a decision for the next step. An inverse correlation exists
//! between the velocity and PID parameter values." It gives neither the law nor numbers;
//! this module's law is our choice, the simplest that has that property:
//!
//! ```text
//! g(v) = max( min_gain_scale, 1 / (1 + (|v_cmd| / speed_ref_m_s)^speed_exponent) )
//! kp(v) = g(v)·kp_per_m,   ki(v) = g(v)·ki_per_m_s,   kd(v) = g(v)·kd_s_per_m
//! ```
//!
//! so the gains are the stage's values at rest, half of them at `|v_cmd| = speed_ref_m_s`,
//! and fall as `speed_ref/|v_cmd|` far above it. Alternatively a `schedule` table gives
//! g against |v_cmd| directly (piecewise linear, constant beyond its ends). The
//! feed-forward, filter, limits and anti-windup are those of `pid` (same keys, same code);
//! the integral is kept as effort, so changing gains do not make it jump.
//!
//! Why inverse: at low speed the motor sits in its dead zone most of the time and only a
//! stiff loop lifts it over breakaway quickly; at high speed the slider slides, the
//! feed-forward carries the effort, and high gains would turn every encoder count into
//! thrust ripple (the single-source ω0 forcing near ω_n, MODEL.md §3).

use resodrive_core::{ParamError, Real, Setpoint};

use crate::Controller;
use crate::pid::{
    PidGains, PidShaping, PidState, default_effort_limit, shaped_pid_methods, shaping_from,
    validate_shaping,
};

/// One point of a gain-schedule table.
#[derive(
    Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(deny_unknown_fields)]
pub struct GainPoint {
    /// Commanded speed |v_cmd| [m/s], ≥ 0; strictly increasing along the table.
    pub speed_m_s: Real,
    /// Gain scale g at that speed (multiplies kp, ki and kd), ≥ 0.
    pub scale: Real,
}

/// Adaptive PID: [`Pid`](crate::Pid)'s law with gains `g(|v_cmd|)·K_0` (module docs).
///
/// Stage file (typical values for a PILine axis at 20 kHz; the paper gives none):
///
/// ```toml
/// controller = { type = "adaptive_pid", kp_per_m = 5e5, ki_per_m_s = 5e8, kd_s_per_m = 40.0,
///                kff_s_per_m = 300.0, speed_ref_m_s = 1e-4 }
/// # or with a table instead of the 1/(1 + v/v_ref) law:
/// # schedule = [{ speed_m_s = 0.0, scale = 1.0 }, { speed_m_s = 1e-3, scale = 0.1 }]
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdaptivePid {
    /// Proportional gain at rest K_p,0 [effort per m]; typical 1e4–1e6 /m.
    pub kp_per_m: Real,
    /// Integral gain at rest K_i,0 [effort per (m·s)]; typical 1e6–1e9. Default 0.
    #[serde(default)]
    pub ki_per_m_s: Real,
    /// Derivative gain at rest K_d,0 [effort per m/s]; typical 1–300 s/m. Default 0.
    #[serde(default)]
    pub kd_s_per_m: Real,
    /// Reference speed v_ref of the law [m/s], > 0: the gains are halved at |v_cmd| = v_ref.
    /// Default 1e-4 m/s (0.1 mm/s, the middle of the paper's 0.001–1 mm/s range, Sec. IV).
    #[serde(default = "default_speed_ref")]
    pub speed_ref_m_s: Real,
    /// Exponent n of the law, > 0 (default 1; larger n: flatter at low speed, steeper fall).
    #[serde(default = "default_speed_exponent")]
    pub speed_exponent: Real,
    /// Floor of the gain scale g, in [0, 1] (default 0: no floor).
    #[serde(default)]
    pub min_gain_scale: Real,
    /// Optional table of g against |v_cmd|; when present it replaces the law above
    /// (`speed_ref_m_s` and `speed_exponent` are then unused; the floor still applies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<GainPoint>>,
    /// Velocity feed-forward [effort per m/s], as in `pid` (not scheduled). Default 0.
    #[serde(default)]
    pub kff_s_per_m: Real,
    /// Acceleration feed-forward [effort per m/s²], as in `pid`. Default 0.
    #[serde(default)]
    pub kaff_s2_per_m: Real,
    /// Derivative low-pass cut-off [Hz], as in `pid` (absent = unfiltered).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivative_filter_hz: Option<Real>,
    /// Output saturation, in (0, 1], as in `pid` (default 1).
    #[serde(default = "default_effort_limit")]
    pub effort_limit: Real,
    /// Limit of the integral term [effort], as in `pid` (default `effort_limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator_limit: Option<Real>,
    /// Static-friction offset [effort], as in `pid` (default 0).
    #[serde(default)]
    pub deadband_compensation: Real,
    /// Error band at rest without offset [m], as in `pid` (default 0).
    #[serde(default)]
    pub deadband_error_m: Real,
    #[serde(skip)]
    state: PidState,
}

fn default_speed_ref() -> Real {
    1e-4
}
fn default_speed_exponent() -> Real {
    1.0
}

impl AdaptivePid {
    /// An adaptive P controller with gain at rest `kp_per_m` and reference speed
    /// `speed_ref_m_s`; every other key at its default.
    pub fn new(kp_per_m: Real, speed_ref_m_s: Real) -> Self {
        Self {
            kp_per_m,
            ki_per_m_s: 0.0,
            kd_s_per_m: 0.0,
            speed_ref_m_s,
            speed_exponent: default_speed_exponent(),
            min_gain_scale: 0.0,
            schedule: None,
            kff_s_per_m: 0.0,
            kaff_s2_per_m: 0.0,
            derivative_filter_hz: None,
            effort_limit: default_effort_limit(),
            integrator_limit: None,
            deadband_compensation: 0.0,
            deadband_error_m: 0.0,
            state: PidState::default(),
        }
    }

    /// The gain scale g at commanded speed `speed_m_s` [m/s] (its magnitude is used).
    pub fn gain_scale(&self, speed_m_s: Real) -> Real {
        let speed = speed_m_s.abs();
        let scale = match &self.schedule {
            Some(table) => interpolate(table, speed),
            None => {
                let ratio = speed / self.speed_ref_m_s;
                // powf costs ~20 ns; the default exponent 1 needs none.
                let shaped = if self.speed_exponent == 1.0 {
                    ratio
                } else {
                    ratio.powf(self.speed_exponent)
                };
                1.0 / (1.0 + shaped)
            }
        };
        let scale = if scale.is_finite() { scale } else { 0.0 };
        scale.max(self.min_gain_scale)
    }

    /// The gains at rest K_0 (the stage's kp, ki, kd).
    pub fn gains_at_rest(&self) -> PidGains {
        PidGains {
            kp_per_m: self.kp_per_m,
            ki_per_m_s: self.ki_per_m_s,
            kd_s_per_m: self.kd_s_per_m,
        }
    }

    /// The scheduled gains at commanded speed `speed_m_s` [m/s].
    pub fn gains_at(&self, speed_m_s: Real) -> PidGains {
        self.gains_at_rest().scaled(self.gain_scale(speed_m_s))
    }

    shaped_pid_methods!(|pid, setpoint| pid.gains_at(setpoint.velocity_m_s));
}

/// Piecewise-linear g(speed) through `table` (validated: non-empty, speeds increasing),
/// constant beyond its ends.
fn interpolate(table: &[GainPoint], speed: Real) -> Real {
    let Some(first) = table.first() else {
        return 1.0;
    };
    if speed <= first.speed_m_s {
        return first.scale;
    }
    for pair in table.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if speed <= b.speed_m_s {
            let r = (speed - a.speed_m_s) / (b.speed_m_s - a.speed_m_s);
            return a.scale + r * (b.scale - a.scale);
        }
    }
    table[table.len() - 1].scale
}

resodrive_core::register_plugin_schema!("controller", "adaptive_pid", AdaptivePid);

#[typetag::serde(name = "adaptive_pid")]
impl Controller for AdaptivePid {
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        let gains = self.gains_at(setpoint.velocity_m_s);
        let shaping = self.shaping();
        self.state
            .step(&gains, &shaping, setpoint, measured_m, period_s, None)
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.gains_at_rest().validate()?;
        ParamError::positive("speed_ref_m_s", self.speed_ref_m_s)?;
        ParamError::positive("speed_exponent", self.speed_exponent)?;
        ParamError::in_range("min_gain_scale", self.min_gain_scale, 0.0, 1.0)?;
        if let Some(table) = &self.schedule {
            if table.is_empty() {
                return Err(ParamError::new(
                    "schedule",
                    "needs at least one { speed_m_s, scale } point",
                ));
            }
            for (i, point) in table.iter().enumerate() {
                ParamError::non_negative("speed_m_s", point.speed_m_s)
                    .map_err(|e| e.within(&format!("schedule[{i}]")))?;
                ParamError::non_negative("scale", point.scale)
                    .map_err(|e| e.within(&format!("schedule[{i}]")))?;
                if i > 0 && point.speed_m_s <= table[i - 1].speed_m_s {
                    return Err(ParamError::new(
                        format!("schedule[{i}].speed_m_s"),
                        format!(
                            "speeds must increase along the table: {} m/s follows {} m/s",
                            point.speed_m_s,
                            table[i - 1].speed_m_s
                        ),
                    ));
                }
            }
        }
        validate_shaping(&self.shaping(), self.derivative_filter_hz)
    }

    fn reset(&mut self) {
        self.state.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_halves_at_reference_speed() {
        let c = AdaptivePid::new(1e5, 1e-4);
        assert_eq!(c.gain_scale(0.0), 1.0);
        assert!((c.gain_scale(-1e-4) - 0.5).abs() < 1e-15);
        assert!((c.gains_at(9e-4).kp_per_m - 1e4).abs() < 1e-9);
    }

    #[test]
    fn table_interpolates_and_holds_ends() {
        let mut c = AdaptivePid::new(1e5, 1e-4);
        c.schedule = Some(vec![
            GainPoint {
                speed_m_s: 1e-5,
                scale: 1.0,
            },
            GainPoint {
                speed_m_s: 1e-3,
                scale: 0.2,
            },
        ]);
        assert!(c.validate().is_ok());
        assert_eq!(c.gain_scale(0.0), 1.0);
        assert!((c.gain_scale(5.05e-4) - 0.6).abs() < 1e-12);
        assert_eq!(c.gain_scale(1.0), 0.2);
        c.schedule = Some(vec![
            GainPoint {
                speed_m_s: 1e-3,
                scale: 1.0,
            },
            GainPoint {
                speed_m_s: 1e-3,
                scale: 0.2,
            },
        ]);
        assert_eq!(c.validate().unwrap_err().key, "schedule[1].speed_m_s");
        c.schedule = Some(vec![GainPoint {
            speed_m_s: -1.0,
            scale: 1.0,
        }]);
        assert_eq!(c.validate().unwrap_err().key, "schedule[0].speed_m_s");
    }
}
