//! The friction-compensating controller `lugre_compensated`: a PID core of
//! `resodrive-control` (`pid` or `adaptive_pid`, unchanged) plus a LuGre friction observer
//! after Canudas de Wit, Olsson, Åström and Lischinsky (1995, IEEE TAC 40(3)), whose
//! friction estimate is added as feed-forward.
//!
//! # The law (one evaluation per servo cycle k, period T)
//!
//! ```text
//! v_k  = measured: LP((x_k − x_{k−1})/T)  or  commanded: v_cmd,k       [m/s]
//! g(v) = F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)                          [N]
//! ẑ_k  = ẑ_ss + (ẑ_{k−1} − ẑ_ss) exp(−σ0 |v_k| T / g(v_k)),  ẑ_ss = sgn(v_k) g(v_k)/σ0
//! F̂_k  = σ0 ẑ_k + σ1 (ẑ_k − ẑ_{k−1})/T + σ2 v_k                       [N]
//! u_ff = compensation_gain · F̂_k / force_per_effort_n                 [effort]
//! u    = PID(e_k) with u_ff added before saturation                   (the PID's law)
//! ```
//!
//! **Effort units.** The observer estimates a force; the drive turns effort into force.
//! `force_per_effort_n` is that slope [N per unit effort]: the tip force at full effort for a
//! drive whose push is proportional to the effort above its dead zone (the resonant plate's
//! `max_amplitude_n`, or `breakaway_force_n / breakaway_effort` from `resodrive inspect`).
//! The feed-forward is linear in F̂; a drive whose push is not linear in effort gets the
//! slope at the operating point, and the PID corrects the rest.
//!
//! **Anti-windup.** u_ff enters the PID's sum before its saturation and conditional
//! integration ([`resodrive_control::PidState::step`]): the integral
//! freezes when P + I + D + FF + u_ff saturates, exactly as the plain PID's does with its own
//! feed-forward.
//!
//! **compensation_gain = 0** is the plain core: the observer still runs (so a gain switched
//! on later starts from a tracked state), but the core is called as the plain controller is,
//! so the efforts are bit-identical to the same `feedback` table used alone.
//!
//! **Allocation.** None: the observer is a few numbers, the core is the PID's.

#![warn(missing_docs)]

use resodrive_control::{AdaptivePid, Controller, Pid};
use resodrive_core::{ParamError, Real, Setpoint};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Makes sure this crate is linked (typetag registers the controller at link time).
pub fn link() {}

/// The PID core: a `pid` or `adaptive_pid` table, with its own `type` key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "type")]
pub enum Feedback {
    /// The plain PID (`type = "pid"`).
    #[serde(rename = "pid")]
    Pid(Pid),
    /// The speed-scheduled PID (`type = "adaptive_pid"`).
    #[serde(rename = "adaptive_pid")]
    AdaptivePid(AdaptivePid),
}

impl Feedback {
    /// The core's own effort, as if it were the stage's controller.
    #[inline]
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        match self {
            Feedback::Pid(c) => c.effort(setpoint, measured_m, period_s),
            Feedback::AdaptivePid(c) => c.effort(setpoint, measured_m, period_s),
        }
    }

    /// The core's effort with `extra` [effort] added before saturation and anti-windup.
    #[inline]
    fn effort_with(
        &mut self,
        setpoint: &Setpoint,
        measured_m: Real,
        period_s: Real,
        extra: Real,
    ) -> Real {
        match self {
            Feedback::Pid(c) => c.effort_with_feed_forward(setpoint, measured_m, period_s, extra),
            Feedback::AdaptivePid(c) => {
                c.effort_with_feed_forward(setpoint, measured_m, period_s, extra)
            }
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        match self {
            Feedback::Pid(c) => c.validate(),
            Feedback::AdaptivePid(c) => c.validate(),
        }
    }

    fn reset(&mut self) {
        match self {
            Feedback::Pid(c) => c.reset(),
            Feedback::AdaptivePid(c) => c.reset(),
        }
    }
}

/// Which velocity drives the observer.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum VelocitySource {
    /// The encoder's backward difference, optionally low-pass filtered (Canudas de Wit 1995's
    /// observer): follows the slider, including its stick-slip.
    #[default]
    Measured,
    /// The commanded velocity: a pure feed-forward of the trajectory, blind to the slider.
    Commanded,
}

/// The observer's LuGre parameters, in force units (the controller does not know the
/// normal load): its own, deliberately allowed to differ from the plant's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObserverParams {
    /// Static (breakaway) friction level F_s [N], ≥ F_c.
    pub static_friction_n: Real,
    /// Coulomb (sliding) friction level F_c [N], > 0.
    pub coulomb_friction_n: Real,
    /// Bristle stiffness σ0 [N/m], > 0; typical 1e4–1e8.
    pub sigma0_n_per_m: Real,
    /// Bristle damping σ1 [N s/m], ≥ 0; typical ≈ 2√(σ0 m). Default 0.
    #[serde(default)]
    pub sigma1_n_s_per_m: Real,
    /// Viscous coefficient σ2 [N s/m], ≥ 0. Default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Stribeck velocity v_s [m/s], > 0; typical 1e-4–1e-2.
    pub stribeck_velocity_m_s: Real,
    /// Stribeck exponent δ, > 0 (default 2, Canudas de Wit 1995 eq. 4).
    #[serde(default = "default_stribeck_exponent")]
    pub stribeck_exponent: Real,
}

fn default_stribeck_exponent() -> Real {
    2.0
}

impl ObserverParams {
    /// Checks every parameter; keys relative to the `observer` table.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("coulomb_friction_n", self.coulomb_friction_n)?;
        ParamError::positive("static_friction_n", self.static_friction_n)?;
        if self.static_friction_n < self.coulomb_friction_n {
            return Err(ParamError::new(
                "static_friction_n",
                format!(
                    "must be ≥ coulomb_friction_n ({}), got {}",
                    self.coulomb_friction_n, self.static_friction_n
                ),
            ));
        }
        ParamError::positive("sigma0_n_per_m", self.sigma0_n_per_m)?;
        ParamError::non_negative("sigma1_n_s_per_m", self.sigma1_n_s_per_m)?;
        ParamError::non_negative("sigma2_n_s_per_m", self.sigma2_n_s_per_m)?;
        ParamError::positive("stribeck_velocity_m_s", self.stribeck_velocity_m_s)?;
        ParamError::positive("stribeck_exponent", self.stribeck_exponent)
    }

    /// The Stribeck level g(|v|) [N].
    #[inline]
    pub fn level(&self, speed_m_s: Real) -> Real {
        let x = speed_m_s / self.stribeck_velocity_m_s;
        let shaped = if self.stribeck_exponent == 2.0 {
            x * x
        } else {
            x.powf(self.stribeck_exponent)
        };
        self.coulomb_friction_n
            + (self.static_friction_n - self.coulomb_friction_n) * (-shaped).exp()
    }
}

/// The LuGre friction observer: internal bristle state ẑ stepped once per servo cycle.
///
/// **Update: the exact exponential.** With v frozen over the servo period the bristle
/// equation ż = v − σ0|v|z/g(v) is linear in z with rate a = σ0|v|/g(v), solved exactly:
/// `ẑ⁺ = ẑ + (ẑ_ss − ẑ)(1 − e^{−aT})` (written with `exp_m1`, accurate for small aT). At
/// the servo period aT is large (σ0 = 1e7 N/m, g = 3 N, |v| = 1 mm/s, T = 50 µs: aT ≈ 170),
/// where an explicit Euler step (|1 − aT| > 1) diverges; the exponential is stable for every
/// aT and lands on ẑ_ss, the steady sliding deflection, so F̂ → g(v) + σ2 v. v = 0 leaves ẑ
/// alone (presliding holds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionObserver {
    z_m: Real,
    estimate_n: Real,
}

impl FrictionObserver {
    /// One servo cycle at velocity `velocity_m_s` [m/s] over `period_s` [s] (> 0); returns
    /// F̂ = σ0ẑ + σ1 dẑ/dt + σ2 v [N] with dẑ/dt the step's mean rate (ẑ⁺ − ẑ)/T. A
    /// non-finite velocity leaves the state alone and returns 0.
    #[inline]
    pub fn step(&mut self, params: &ObserverParams, velocity_m_s: Real, period_s: Real) -> Real {
        if !velocity_m_s.is_finite() || !(period_s > 0.0) {
            self.estimate_n = 0.0;
            return 0.0;
        }
        let z = self.z_m;
        let z_next = if velocity_m_s == 0.0 {
            z
        } else {
            let g = params.level(velocity_m_s.abs());
            let z_ss = velocity_m_s.signum() * g / params.sigma0_n_per_m;
            let decay = -(-params.sigma0_n_per_m * velocity_m_s.abs() * period_s / g).exp_m1();
            z + (z_ss - z) * decay
        };
        self.z_m = z_next;
        self.estimate_n = params.sigma0_n_per_m * z_next
            + params.sigma1_n_s_per_m * (z_next - z) / period_s
            + params.sigma2_n_s_per_m * velocity_m_s;
        self.estimate_n
    }

    /// The bristle state ẑ [m].
    pub fn z_m(&self) -> Real {
        self.z_m
    }

    /// The last estimate F̂ [N].
    pub fn estimate_n(&self) -> Real {
        self.estimate_n
    }

    /// Relaxed, at rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// `lugre_compensated`: a PID core plus a LuGre friction observer's feed-forward (module
/// docs give the law).
///
/// Stage file (the core is any `pid` or `adaptive_pid` table; the observer's levels in N):
///
/// ```toml
/// [axis.controller]
/// type = "lugre_compensated"
/// compensation_gain = 1.0        # 0 = the plain core
/// force_per_effort_n = 20.0      # drive force per unit effort [N]
/// velocity_source = "measured"   # or "commanded"
/// feedback = { type = "pid", kp_per_m = 2e5, ki_per_m_s = 2e8, kd_s_per_m = 20.0 }
/// observer = { static_friction_n = 4.6, coulomb_friction_n = 3.3, sigma0_n_per_m = 1e7,
///              sigma1_n_s_per_m = 3.5e3, stribeck_velocity_m_s = 1e-3 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LugreCompensated {
    /// The PID core (`pid` or `adaptive_pid` table).
    pub feedback: Feedback,
    /// The observer's LuGre parameters.
    pub observer: ObserverParams,
    /// Share of the estimate fed forward, in [0, 1] (default 1; 0 = the plain core).
    #[serde(default = "default_gain")]
    pub compensation_gain: Real,
    /// Drive force per unit effort [N], > 0: converts the estimate F̂ [N] to effort.
    pub force_per_effort_n: Real,
    /// Which velocity drives the observer (default `measured`).
    #[serde(default)]
    pub velocity_source: VelocitySource,
    /// Cut-off of a first-order low-pass on the measured velocity [Hz], > 0; absent =
    /// the raw backward difference (a 1 nm encoder count at 20 kHz is 20 µm/s of it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_filter_hz: Option<Real>,
    #[serde(skip)]
    state: CompensatorState,
}

fn default_gain() -> Real {
    1.0
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct CompensatorState {
    observer: FrictionObserver,
    previous_measured_m: Option<Real>,
    velocity_m_s: Real,
}

impl LugreCompensated {
    /// `feedback` compensated by an observer with `observer` parameters, full gain, measured
    /// velocity, `force_per_effort_n` [N].
    pub fn new(feedback: Feedback, observer: ObserverParams, force_per_effort_n: Real) -> Self {
        Self {
            feedback,
            observer,
            compensation_gain: default_gain(),
            force_per_effort_n,
            velocity_source: VelocitySource::Measured,
            velocity_filter_hz: None,
            state: CompensatorState::default(),
        }
    }

    /// The observer (its ẑ and last estimate).
    pub fn friction_observer(&self) -> &FrictionObserver {
        &self.state.observer
    }

    /// The velocity the observer saw last [m/s].
    pub fn observer_velocity_m_s(&self) -> Real {
        self.state.velocity_m_s
    }

    /// The observer's input this cycle.
    #[inline]
    fn observed_velocity(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        let s = &mut self.state;
        let raw = match s.previous_measured_m {
            Some(previous) if measured_m.is_finite() => (measured_m - previous) / period_s,
            _ => 0.0,
        };
        if measured_m.is_finite() {
            s.previous_measured_m = Some(measured_m);
        }
        s.velocity_m_s = match self.velocity_source {
            VelocitySource::Commanded => setpoint.velocity_m_s,
            VelocitySource::Measured => match self.velocity_filter_hz {
                Some(hz) => {
                    let keep = (-TAU * hz * period_s).exp();
                    keep * s.velocity_m_s + (1.0 - keep) * raw
                }
                None => raw,
            },
        };
        s.velocity_m_s
    }
}

resodrive_core::register_plugin_schema!("controller", "lugre_compensated", LugreCompensated);

#[typetag::serde(name = "lugre_compensated")]
impl Controller for LugreCompensated {
    fn effort(&mut self, setpoint: &Setpoint, measured_m: Real, period_s: Real) -> Real {
        let v = self.observed_velocity(setpoint, measured_m, period_s);
        let estimate = self.state.observer.step(&self.observer, v, period_s);
        if self.compensation_gain == 0.0 {
            return self.feedback.effort(setpoint, measured_m, period_s);
        }
        let extra = self.compensation_gain * estimate / self.force_per_effort_n;
        self.feedback
            .effort_with(setpoint, measured_m, period_s, extra)
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.feedback.validate().map_err(|e| e.within("feedback"))?;
        self.observer.validate().map_err(|e| e.within("observer"))?;
        ParamError::in_range("compensation_gain", self.compensation_gain, 0.0, 1.0)?;
        ParamError::positive("force_per_effort_n", self.force_per_effort_n)?;
        if let Some(hz) = self.velocity_filter_hz {
            ParamError::positive("velocity_filter_hz", hz)?;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.feedback.reset();
        self.state = CompensatorState::default();
    }
}

#[cfg(test)]
mod tests;
