//! The discrete PID position controller (`pid`) and the PID core it shares with
//! `adaptive_pid`.
//!
//! # The law (one evaluation per servo cycle k, period T)
//!
//! ```text
//! e_k   = x_cmd,k − x_k                                   following error [m]
//! v_k   = LP( (x_k − x_{k−1}) / T )                       measured velocity [m/s], first-order
//!                                                         low-pass at derivative_filter_hz
//! P     = kp · e_k
//! D     = −kd · v_k                                       derivative on the measurement:
//!                                                         a setpoint step gives no kick
//! I_k   = clamp(I_{k−1} + ki · e_k · T, ±integrator_limit)   (the integral is kept as effort)
//! FF    = kff · v_cmd + kaff · a_cmd + deadband_compensation · s
//! u     = clamp(P + I + D + FF, ±effort_limit)
//! ```
//!
//! Anti-windup, two layers: the integral never exceeds `integrator_limit` (default
//! `effort_limit`), and it is frozen (conditional integration) while the unclamped output is
//! beyond `effort_limit` and the error would push it further. It therefore resumes as soon
//! as the error changes sign, and the output leaves saturation within a cycle or two.
//!
//! `s` is the direction of the commanded velocity (±1), or when the command is at rest the
//! sign of the error if `|e| > deadband_error_m`, else 0: a static-friction offset that
//! lifts the effort over the motor's dead zone in the direction of motion.
//!
//! The derivative acts on the measurement only; `kd·(v_cmd − v)` is the same law with
//! `kd` added to `kff`. The integral is stored as effort (not as ∫e dt) so that gains that
//! change from cycle to cycle (`adaptive_pid`) do not make it jump (bumpless).

use resodrive_core::{ParamError, Real, Setpoint};
use std::f64::consts::TAU;

use crate::Controller;

/// The methods `pid` and `adaptive_pid` share over their common keys (`kff_s_per_m` …
/// `deadband_error_m`) and their `state`: `shaping()`, `state()` and
/// `effort_with_feed_forward()`, the latter with the gains `$gains(self, setpoint)` of the
/// cycle.
macro_rules! shaped_pid_methods {
    (|$pid:ident, $setpoint:ident| $gains:expr) => {
        /// The feed-forward, filter and limits with defaults filled in.
        pub fn shaping(&self) -> PidShaping {
            shaping_from(
                self.kff_s_per_m,
                self.kaff_s2_per_m,
                self.derivative_filter_hz,
                self.effort_limit,
                self.integrator_limit,
                self.deadband_compensation,
                self.deadband_error_m,
            )
        }

        /// The controller's memory (integral, last terms).
        pub fn state(&self) -> &PidState {
            &self.state
        }

        /// One cycle of the law with `extra_effort` [effort] added before saturation and
        /// anti-windup ([`PidState::step`]): how a controller built on
        /// this one adds its own feed-forward without copying the law.
        pub fn effort_with_feed_forward(
            &mut self,
            setpoint: &Setpoint,
            measured_m: Real,
            period_s: Real,
            extra_effort: Real,
        ) -> Real {
            let gains = {
                let ($pid, $setpoint) = (&*self, setpoint);
                $gains
            };
            let shaping = self.shaping();
            self.state.step(
                &gains,
                &shaping,
                setpoint,
                measured_m,
                period_s,
                Some(extra_effort),
            )
        }
    };
}
pub(crate) use shaped_pid_methods;

/// The three feedback gains of one PID evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidGains {
    /// Proportional gain [effort per m of error].
    pub kp_per_m: Real,
    /// Integral gain [effort per (m·s) of integrated error].
    pub ki_per_m_s: Real,
    /// Derivative gain [effort per m/s of measured velocity].
    pub kd_s_per_m: Real,
}

impl PidGains {
    /// All three gains multiplied by `scale` (gain scheduling).
    #[inline]
    pub fn scaled(self, scale: Real) -> Self {
        Self {
            kp_per_m: self.kp_per_m * scale,
            ki_per_m_s: self.ki_per_m_s * scale,
            kd_s_per_m: self.kd_s_per_m * scale,
        }
    }

    /// Every gain finite and ≥ 0 (keys `kp_per_m`, `ki_per_m_s`, `kd_s_per_m`).
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("kp_per_m", self.kp_per_m)?;
        ParamError::non_negative("ki_per_m_s", self.ki_per_m_s)?;
        ParamError::non_negative("kd_s_per_m", self.kd_s_per_m)
    }
}

/// Feed-forward, derivative filter and limits, shared by `pid` and `adaptive_pid` (the keys
/// of the same names; see [`Pid`] for their meaning, units and typical values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidShaping {
    /// Velocity feed-forward [effort per m/s of commanded velocity].
    pub kff_s_per_m: Real,
    /// Acceleration feed-forward [effort per m/s² of commanded acceleration].
    pub kaff_s2_per_m: Real,
    /// Cut-off of the first-order low-pass on the measured velocity [Hz]; 0 = unfiltered.
    pub derivative_filter_hz: Real,
    /// Output saturation |u| ≤ effort_limit, in (0, 1].
    pub effort_limit: Real,
    /// |I| ≤ integrator_limit [effort], ≥ 0.
    pub integrator_limit: Real,
    /// Static-friction offset [effort], in [0, effort_limit].
    pub deadband_compensation: Real,
    /// Error below which a setpoint at rest gets no offset [m], ≥ 0.
    pub deadband_error_m: Real,
}

impl PidShaping {
    /// Checks every field, naming the stage key.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("kff_s_per_m", self.kff_s_per_m)?;
        ParamError::non_negative("kaff_s2_per_m", self.kaff_s2_per_m)?;
        ParamError::non_negative("derivative_filter_hz", self.derivative_filter_hz)?;
        ParamError::in_range("effort_limit", self.effort_limit, 0.0, 1.0)?;
        if self.effort_limit <= 0.0 {
            return Err(ParamError::new(
                "effort_limit",
                "must be within (0, 1], got 0",
            ));
        }
        ParamError::non_negative("integrator_limit", self.integrator_limit)?;
        ParamError::in_range(
            "deadband_compensation",
            self.deadband_compensation,
            0.0,
            self.effort_limit,
        )
        .map_err(|e| ParamError::new(e.key, format!("{} (0 to effort_limit)", e.message)))?;
        ParamError::non_negative("deadband_error_m", self.deadband_error_m)
    }
}

/// The contributions to the last effort, for traces and tests (all in effort units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidTerms {
    /// Proportional term kp·e.
    pub proportional: Real,
    /// Integral term I (after this cycle's update or freeze).
    pub integral: Real,
    /// Derivative term −kd·v (derivative on the measurement).
    pub derivative: Real,
    /// Feed-forward kff·v_cmd + kaff·a_cmd, plus the extra effort of
    /// [`PidState::step`] when given.
    pub feed_forward: Real,
    /// Static-friction offset ±deadband_compensation or 0.
    pub deadband: Real,
    /// Sum before saturation.
    pub unsaturated: Real,
    /// The effort returned (saturated).
    pub effort: Real,
    /// Whether the integral was frozen this cycle (conditional integration).
    pub integrator_frozen: bool,
}

/// The memory of a PID: integral, previous measurement, filtered velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidState {
    integral_effort: Real,
    previous_measured_m: Option<Real>,
    velocity_m_s: Real,
    last: PidTerms,
}

impl PidState {
    /// One evaluation of the law in the module docs with `gains` and `shaping`.
    ///
    /// `extra_effort` [effort] (e.g. a friction observer's estimate) is a feed-forward added
    /// to the sum before saturation, so the anti-windup sees it: the integral freezes when
    /// P + I + D + FF + extra saturates. `None` adds nothing (not even a `+ 0.0`, which would
    /// turn a −0 sum into +0, so a plain PID keeps its exact bits).
    ///
    /// `period_s` must be > 0 (debug-asserted). Non-finite inputs, `extra_effort` included,
    /// give effort 0 and leave the memory untouched, so no NaN leaves the controller.
    pub fn step(
        &mut self,
        gains: &PidGains,
        shaping: &PidShaping,
        setpoint: &Setpoint,
        measured_m: Real,
        period_s: Real,
        extra_effort: Option<Real>,
    ) -> Real {
        debug_assert!(period_s > 0.0, "the servo period must be positive");
        let inputs_finite = measured_m.is_finite()
            && setpoint.position_m.is_finite()
            && setpoint.velocity_m_s.is_finite()
            && setpoint.acceleration_m_s2.is_finite()
            && period_s.is_finite()
            && period_s > 0.0
            && extra_effort.is_none_or(Real::is_finite);
        if !inputs_finite {
            self.last = PidTerms::default();
            return 0.0;
        }
        let error_m = setpoint.position_m - measured_m;

        // Velocity of the measurement (the first cycle has none: no derivative kick either).
        let raw_velocity = self
            .previous_measured_m
            .map_or(0.0, |previous| (measured_m - previous) / period_s);
        self.previous_measured_m = Some(measured_m);
        self.velocity_m_s = if shaping.derivative_filter_hz > 0.0 {
            let keep = (-TAU * shaping.derivative_filter_hz * period_s).exp();
            keep * self.velocity_m_s + (1.0 - keep) * raw_velocity
        } else {
            raw_velocity
        };

        let proportional = gains.kp_per_m * error_m;
        let derivative = -gains.kd_s_per_m * self.velocity_m_s;
        let feed_forward = shaping.kff_s_per_m * setpoint.velocity_m_s
            + shaping.kaff_s2_per_m * setpoint.acceleration_m_s2;
        let direction = if setpoint.velocity_m_s != 0.0 {
            setpoint.velocity_m_s.signum()
        } else if error_m.abs() > shaping.deadband_error_m {
            error_m.signum()
        } else {
            0.0
        };
        let deadband = shaping.deadband_compensation * direction;
        let fixed = proportional + derivative + feed_forward + deadband;
        let (fixed, feed_forward) = match extra_effort {
            Some(x) => (fixed + x, feed_forward + x),
            None => (fixed, feed_forward),
        };

        let limit = shaping.effort_limit;
        let integral_limit = shaping.integrator_limit;
        let candidate = (self.integral_effort + gains.ki_per_m_s * error_m * period_s)
            .clamp(-integral_limit, integral_limit);
        let candidate_output = fixed + candidate;
        let integrator_frozen = candidate_output.abs() > limit && error_m * candidate_output > 0.0;
        if !integrator_frozen {
            self.integral_effort = candidate;
        }
        let unsaturated = fixed + self.integral_effort;
        let effort = unsaturated.clamp(-limit, limit);
        self.last = PidTerms {
            proportional,
            integral: self.integral_effort,
            derivative,
            feed_forward,
            deadband,
            unsaturated,
            effort,
            integrator_frozen,
        };
        effort
    }

    /// Forgets the integral, the previous measurement and the filtered velocity.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The integral term [effort].
    pub fn integral_effort(&self) -> Real {
        self.integral_effort
    }

    /// The contributions to the last effort.
    pub fn last_terms(&self) -> PidTerms {
        self.last
    }
}

/// Discrete PID position controller at the servo rate (module docs give the law).
///
/// Stage file (typical values for a PILine axis at 20 kHz, where ~100 nm of error should
/// give a noticeable effort and a breakaway needs ~0.2–0.4 of full effort):
///
/// ```toml
/// controller = { type = "pid", kp_per_m = 2e5, ki_per_m_s = 2e8, kd_s_per_m = 20.0, kff_s_per_m = 300.0 }
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Pid {
    /// Proportional gain kp [effort per m of following error]; typical 1e4–1e6 /m
    /// (1e5 /m: 100 nm of error gives effort 0.01).
    pub kp_per_m: Real,
    /// Integral gain ki [effort per (m·s)]; typical kp·(2π·10–100 Hz), 1e6–1e9. Default 0.
    #[serde(default)]
    pub ki_per_m_s: Real,
    /// Derivative gain kd [effort per m/s of measured velocity]; typical kp/(2π·0.5–5 kHz),
    /// 1–300 s/m. Default 0.
    #[serde(default)]
    pub kd_s_per_m: Real,
    /// Velocity feed-forward kff [effort per m/s of commanded velocity]; roughly the effort
    /// that holds a speed divided by it, typical 100–1000 s/m. Default 0.
    #[serde(default)]
    pub kff_s_per_m: Real,
    /// Acceleration feed-forward [effort per m/s² of commanded acceleration]. Default 0.
    #[serde(default)]
    pub kaff_s2_per_m: Real,
    /// Cut-off of the first-order low-pass on the measured velocity for the D term [Hz];
    /// absent = unfiltered backward difference. Typical 1–5 kHz at a 20 kHz servo rate
    /// (a 1 nm encoder step is 20 µm/s of raw velocity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivative_filter_hz: Option<Real>,
    /// Output saturation |u| ≤ effort_limit, in (0, 1] (default 1: full voltage).
    #[serde(default = "default_effort_limit")]
    pub effort_limit: Real,
    /// Limit of the integral term |I| [effort] (default `effort_limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator_limit: Option<Real>,
    /// Static-friction feed-forward [effort], added in the direction of the commanded
    /// velocity (or of the error when the command is at rest), in [0, effort_limit];
    /// default 0. About the breakaway effort of the motor's dead zone, e.g. 0.1–0.3.
    #[serde(default)]
    pub deadband_compensation: Real,
    /// At rest, errors up to this get no static-friction offset [m] (default 0; a few
    /// encoder counts, e.g. 2e-9, stops the offset from chattering about the target).
    #[serde(default)]
    pub deadband_error_m: Real,
    #[serde(skip)]
    state: PidState,
}

pub(crate) fn default_effort_limit() -> Real {
    1.0
}

impl Pid {
    /// A P controller with gain `kp_per_m` [effort per m]; every other key at its default.
    pub fn new(kp_per_m: Real) -> Self {
        Self {
            kp_per_m,
            ki_per_m_s: 0.0,
            kd_s_per_m: 0.0,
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

    /// The feedback gains.
    pub fn gains(&self) -> PidGains {
        PidGains {
            kp_per_m: self.kp_per_m,
            ki_per_m_s: self.ki_per_m_s,
            kd_s_per_m: self.kd_s_per_m,
        }
    }

    shaped_pid_methods!(|pid, _setpoint| pid.gains());
}

/// Builds a [`PidShaping`] from the optional stage keys (absent filter → 0, absent
/// integrator limit → effort limit).
pub(crate) fn shaping_from(
    kff_s_per_m: Real,
    kaff_s2_per_m: Real,
    derivative_filter_hz: Option<Real>,
    effort_limit: Real,
    integrator_limit: Option<Real>,
    deadband_compensation: Real,
    deadband_error_m: Real,
) -> PidShaping {
    PidShaping {
        kff_s_per_m,
        kaff_s2_per_m,
        derivative_filter_hz: derivative_filter_hz.unwrap_or(0.0),
        effort_limit,
        integrator_limit: integrator_limit.unwrap_or(effort_limit),
        deadband_compensation,
        deadband_error_m,
    }
}

/// Validates optional keys that must be > 0 when present, then the rest of the shaping.
pub(crate) fn validate_shaping(
    shaping: &PidShaping,
    derivative_filter_hz: Option<Real>,
) -> Result<(), ParamError> {
    if let Some(hz) = derivative_filter_hz {
        ParamError::positive("derivative_filter_hz", hz)?;
    }
    shaping.validate()
}

resodrive_core::register_plugin_schema!("controller", "pid", Pid);

#[typetag::serde(name = "pid")]
impl Controller for Pid {
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        let gains = self.gains();
        let shaping = self.shaping();
        self.state
            .step(&gains, &shaping, setpoint, measured_m, period_s, None)
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.gains().validate()?;
        validate_shaping(&self.shaping(), self.derivative_filter_hz)
    }

    fn reset(&mut self) {
        self.state.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Real = 50e-6;

    fn at(position_m: Real) -> Setpoint {
        Setpoint {
            position_m,
            velocity_m_s: 0.0,
            acceleration_m_s2: 0.0,
        }
    }

    #[test]
    fn proportional_only() {
        let mut pid = Pid::new(1e5);
        let u = pid.effort(&at(1e-7), 0.0, T);
        assert!((u - 0.01).abs() < 1e-15);
    }

    #[test]
    fn non_finite_input_gives_zero() {
        let mut pid = Pid::new(1e5);
        assert_eq!(pid.effort(&at(1e-6), Real::NAN, T), 0.0);
        assert_eq!(pid.effort(&at(Real::INFINITY), 0.0, T), 0.0);
    }

    #[test]
    fn validation_names_keys() {
        let mut pid = Pid::new(1e5);
        assert!(pid.validate().is_ok());
        pid.effort_limit = 0.0;
        assert_eq!(pid.validate().unwrap_err().key, "effort_limit");
        pid.effort_limit = 0.5;
        pid.deadband_compensation = 0.6;
        assert_eq!(pid.validate().unwrap_err().key, "deadband_compensation");
        pid.deadband_compensation = 0.0;
        pid.derivative_filter_hz = Some(0.0);
        assert_eq!(pid.validate().unwrap_err().key, "derivative_filter_hz");
        pid.derivative_filter_hz = None;
        pid.ki_per_m_s = -1.0;
        assert_eq!(pid.validate().unwrap_err().key, "ki_per_m_s");
    }
}
