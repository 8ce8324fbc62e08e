use crate::{ParamError, Real};

/// The servo clock: the rate at which the controller runs and the number of substeps
/// the mechanics take per servo period (MODEL.md §1).
///
/// Servo cycle `k` starts at `t_k = k · T_servo`; every tone is a function of absolute
/// time so that its phase is continuous across cycles (DSDF depends on that).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoClock {
    /// Servo rate [Hz]; the paper's C-867.2U2 runs at 20 kHz.
    pub servo_rate_hz: Real,
    /// Mechanical substeps per servo period (256 by default: ≈ 33 samples per 155 kHz cycle).
    pub substeps: u32,
}

impl ServoClock {
    /// The smallest number of substeps per carrier period the integrator accepts.
    pub const MIN_SUBSTEPS_PER_CARRIER: Real = 16.0;

    /// The highest servo rate a stage may ask for [Hz]: 1 MHz, fifty times the paper's
    /// C-867 (20 kHz, Sec. IV). Buffers sized from the rate (the 1 ms ripple window of the
    /// metrics, a servo period's records) stay small below it.
    pub const MAX_SERVO_RATE_HZ: Real = 1e6;

    /// The most substeps per servo period: 65 536 (the kernel keeps a few per-substep
    /// arrays of this length, ≤ 2 MB in all).
    pub const MAX_SUBSTEPS: u32 = 1 << 16;

    /// The highest substep rate, substeps × servo rate [1/s]: 1e9, a substep of 1 ns
    /// (the presets take 5.12e6, 0.195 µs).
    pub const MAX_SUBSTEP_RATE_HZ: Real = 1e9;

    /// The most servo cycles one run may take: 2⁴² ≈ 4.4e12 (seven years at 20 kHz), so
    /// cycle counts and times stay exact in u64 and f64.
    pub const MAX_CYCLES: u64 = 1 << 42;

    /// A clock at `servo_rate_hz` with `substeps` substeps per servo period.
    pub fn new(servo_rate_hz: Real, substeps: u32) -> Self {
        Self {
            servo_rate_hz,
            substeps,
        }
    }

    /// Checks the rate and substeps against the documented limits ([`Self::MAX_SERVO_RATE_HZ`],
    /// [`Self::MAX_SUBSTEPS`], [`Self::MAX_SUBSTEP_RATE_HZ`]); the keys are the stage file's.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("servo_rate_hz", self.servo_rate_hz)?;
        if self.servo_rate_hz > Self::MAX_SERVO_RATE_HZ {
            return Err(ParamError::new(
                "servo_rate_hz",
                format!(
                    "must be at most {:e} Hz (the paper's controller runs at 2e4), got {:e}",
                    Self::MAX_SERVO_RATE_HZ,
                    self.servo_rate_hz
                ),
            ));
        }
        if self.substeps == 0 || self.substeps > Self::MAX_SUBSTEPS {
            return Err(ParamError::new(
                "substeps",
                format!(
                    "must be within 1..={} (the presets use 256), got {}",
                    Self::MAX_SUBSTEPS,
                    self.substeps
                ),
            ));
        }
        let rate = self.servo_rate_hz * self.substeps as Real;
        if rate > Self::MAX_SUBSTEP_RATE_HZ {
            return Err(ParamError::new(
                "substeps",
                format!(
                    "substeps × servo_rate_hz = {rate:e} substeps per second, more than the \
                     limit {:e} (a 1 ns substep): lower substeps or servo_rate_hz",
                    Self::MAX_SUBSTEP_RATE_HZ
                ),
            ));
        }
        Ok(())
    }

    /// The number of servo cycles in `duration_s` [s] (rounded), or `None` when the
    /// duration is not finite and positive or takes more than [`Self::MAX_CYCLES`].
    pub fn cycles_in(&self, duration_s: Real) -> Option<u64> {
        let cycles = (duration_s * self.servo_rate_hz).round();
        (duration_s.is_finite() && duration_s > 0.0 && cycles <= Self::MAX_CYCLES as Real)
            .then_some(cycles as u64)
    }

    /// The longest duration a run may take at this rate [s] ([`Self::MAX_CYCLES`] cycles).
    pub fn max_duration_s(&self) -> Real {
        Self::MAX_CYCLES as Real / self.servo_rate_hz
    }

    /// Servo period T_servo [s] (50 µs at 20 kHz).
    #[inline]
    pub fn servo_period_s(&self) -> Real {
        1.0 / self.servo_rate_hz
    }

    /// Substep h = T_servo / N_sub [s] (≈ 0.195 µs by default).
    #[inline]
    pub fn substep_s(&self) -> Real {
        self.servo_period_s() / self.substeps as Real
    }

    /// Start time t_k of servo cycle `k` [s].
    #[inline]
    pub fn cycle_start_s(&self, k: u64) -> Real {
        k as Real / self.servo_rate_hz
    }

    /// The smallest `substeps` that gives at least 16 substeps per period of a tone at
    /// `carrier_hz`.
    pub fn min_substeps_for(&self, carrier_hz: Real) -> u32 {
        (Self::MIN_SUBSTEPS_PER_CARRIER * carrier_hz / self.servo_rate_hz).ceil() as u32
    }
}
