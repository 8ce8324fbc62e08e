//! Setpoint generators: where each axis should be at every servo instant.
//!
//! A [`Trajectory`] maps absolute simulated time `t_s` [s] to a [`Setpoint`] (position [m],
//! velocity [m/s], acceleration [m/s²]) through [`Trajectory::setpoint`], which the servo
//! loop calls once per servo cycle: it never allocates (the table variant uses a binary
//! search).
//!
//! | variant | what it commands |
//! |---|---|
//! | [`Trajectory::Hold`] | a fixed position |
//! | [`Trajectory::Ramp`] | from rest at t = 0, accelerate at the limit to a velocity, then constant velocity (the paper's constant-velocity runs, Figs. 18–23) |
//! | [`Trajectory::Sine`] | x = centre + A sin(2πft + φ) for all t (Figs. 24–27) |
//! | [`Trajectory::SineSpinUp`] | the same sine with its phase rate ramped up from zero, so it starts at rest |
//! | [`Trajectory::PointToPoint`] | a trapezoidal velocity profile (triangular when the move is short) |
//! | [`Trajectory::Table`] | a recorded `t_s,position_m` table (CSV), linearly interpolated |
//!
//! [`circle`] and [`circle_smooth`] give the two axis trajectories of an XY circle, and
//! [`Trajectory::reversals`] the times at which the commanded velocity changes sign (where
//! the paper's Figs. 24–27 show single-source's discontinuity).
//!
//! Units: SI throughout (m, s, m/s, m/s², Hz, rad). Rotary axes use the same variants in
//! rad, rad/s and rad/s².

use resodrive_core::{Error, ParamError, Real, Setpoint, Validate};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

mod table;

/// A commanded motion of one axis as a function of absolute time (SI units).
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// Stay at `position_m` [m] forever (velocity and acceleration zero).
    Hold {
        /// Commanded position [m].
        position_m: Real,
    },
    /// Start at rest at `start_m` at t = 0, accelerate with `acceleration_m_s2` towards
    /// `velocity_m_s`, then move at that constant velocity.
    ///
    /// For t < 0 the command holds `start_m` at rest. The acceleration phase lasts
    /// |v|/a; during it the setpoint reports the acceleration ±a (the jerk is infinite at
    /// t = 0 and at the end of the phase). `acceleration_m_s2 = +inf` commands a velocity
    /// step at t = 0 (a pure ramp x = start + v·t).
    Ramp {
        /// Position at t ≤ 0 [m].
        start_m: Real,
        /// Cruise velocity [m/s], signed (the paper: 1e-6 to 1e-3 m/s, i.e. 0.001–1 mm/s).
        velocity_m_s: Real,
        /// Magnitude of the acceleration limit [m/s²], > 0 (e.g. 0.01–1 m/s²; +inf allowed).
        acceleration_m_s2: Real,
    },
    /// x = centre + A sin(2πft + φ), defined for every t (also t < 0).
    ///
    /// At t = 0 the command is at centre + A sin φ with velocity 2πfA cos φ: a stage that
    /// starts at rest sees a velocity step unless cos φ = 0 (use [`Trajectory::SineSpinUp`]
    /// for a start at rest).
    Sine {
        /// Centre of the oscillation [m].
        centre_m: Real,
        /// Amplitude A [m] (the paper's Figs. 24–27: 1 mm and 0.1 mm).
        amplitude_m: Real,
        /// Frequency f [Hz], ≥ 0.
        frequency_hz: Real,
        /// Phase φ at t = 0 [rad].
        phase_rad: Real,
    },
    /// x = centre + A sin(θ(t) + φ) with a phase θ that spins up from rest: θ = 0 for
    /// t ≤ 0, θ = ω t²/(2 T) for 0 < t < T, θ = ω (t − T/2) after, with ω = 2πf and
    /// T = `spin_up_s`.
    ///
    /// The phase rate rises linearly from 0 to ω over T, so the commanded velocity is
    /// continuous at t = 0 (zero) and the command stays on the same path (the same
    /// sine, or the same circle for [`circle_smooth`]); only its speed ramps up. The
    /// acceleration jumps at t = 0 and at t = T by at most A·ω/T. `spin_up_s = 0` is
    /// [`Trajectory::Sine`].
    SineSpinUp {
        /// Centre of the oscillation [m].
        centre_m: Real,
        /// Amplitude A [m].
        amplitude_m: Real,
        /// Final frequency f [Hz], ≥ 0.
        frequency_hz: Real,
        /// Phase φ [rad]: the command rests at centre + A sin φ for t ≤ 0.
        phase_rad: Real,
        /// Spin-up time T [s], ≥ 0.
        spin_up_s: Real,
    },
    /// A move from `start_m` to `end_m` starting at `start_time_s`, with a trapezoidal
    /// velocity profile: accelerate at `max_acceleration_m_s2` to `max_velocity_m_s`,
    /// cruise, decelerate to rest exactly at `end_m`. When the move is too short to reach
    /// the velocity limit (|end − start| < v²/a) the profile is triangular with peak
    /// velocity sqrt(a·|end − start|).
    ///
    /// Before `start_time_s` the command holds `start_m`, after the move it holds `end_m`
    /// (see [`Trajectory::end_time_s`]).
    PointToPoint {
        /// Start position [m].
        start_m: Real,
        /// End position [m].
        end_m: Real,
        /// Velocity limit [m/s], > 0 (+inf allowed if the acceleration is finite).
        max_velocity_m_s: Real,
        /// Acceleration limit [m/s²], > 0 (+inf allowed if the velocity is finite).
        max_acceleration_m_s2: Real,
        /// When the move starts [s].
        start_time_s: Real,
    },
    /// A table of samples (usually from CSV, see [`Trajectory::from_csv_str`]), linearly
    /// interpolated between samples.
    ///
    /// Build it with [`Trajectory::from_samples`] (which checks it and fills missing
    /// derivatives). Before the first sample the command holds the first position at
    /// rest, at and after the last sample it holds the last position at rest (velocity
    /// and acceleration zero).
    Table {
        /// Sample times [s], strictly increasing, at least one.
        times_s: Vec<Real>,
        /// Positions [m] at `times_s`.
        positions_m: Vec<Real>,
        /// Velocities [m/s] at `times_s` (given, or from finite differences).
        velocities_m_s: Vec<Real>,
        /// Accelerations [m/s²] at `times_s` (given, or from finite differences).
        accelerations_m_s2: Vec<Real>,
    },
}

/// A move of one axis from rest at 0, given at the slider in mm as the `run` and `sweep`
/// flags give it (the one-axis moves of [`SliderMove::joint_trajectories`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SliderMove {
    /// Hold at 0.
    Hold,
    /// Accelerate from rest at `acceleration_mm_s2` [mm/s², > 0] to `velocity_mm_s` [mm/s]
    /// (the paper's constant-velocity runs: 0.001–1 mm/s), then cruise.
    Ramp {
        /// Cruise velocity [mm/s] (either sign).
        velocity_mm_s: Real,
        /// Ramp acceleration [mm/s²] (> 0; 100 in the presets' runs).
        acceleration_mm_s2: Real,
    },
    /// `amplitude_mm` · sin(2π `frequency_hz` t) about 0 (the paper's sine runs: 0.1 and
    /// 1 mm at 1 Hz).
    Sine {
        /// Amplitude [mm].
        amplitude_mm: Real,
        /// Frequency [Hz].
        frequency_hz: Real,
    },
}

impl SliderMove {
    /// The joint trajectories of a stage of `n_axes` axes in which axis `moving` makes this
    /// move and every other axis holds 0, and the default settle time [s]: 20 ms, plus the
    /// ramp's duration for a ramp. `joint_scale_m` is the moving axis' joint-to-slider scale
    /// (1 for a linear axis, its friction-ring radius [m] for a rotary one): the move is at
    /// the slider, so a rotary axis' mm are arc length at its ring and its joint trajectory,
    /// in rad, is the move over the radius.
    pub fn joint_trajectories(
        &self,
        n_axes: usize,
        moving: usize,
        joint_scale_m: Real,
    ) -> (Vec<Trajectory>, Real) {
        let mut out = vec![Trajectory::Hold { position_m: 0.0 }; n_axes];
        let to_joint = |mm: Real| mm * 1e-3 / joint_scale_m;
        let mut settle_s = 0.02;
        match *self {
            SliderMove::Hold => {}
            SliderMove::Ramp {
                velocity_mm_s,
                acceleration_mm_s2,
            } => {
                let velocity = to_joint(velocity_mm_s);
                let acceleration = to_joint(acceleration_mm_s2);
                out[moving] = Trajectory::Ramp {
                    start_m: 0.0,
                    velocity_m_s: velocity,
                    acceleration_m_s2: acceleration,
                };
                settle_s += velocity.abs() / acceleration;
            }
            SliderMove::Sine {
                amplitude_mm,
                frequency_hz,
            } => {
                out[moving] = Trajectory::Sine {
                    centre_m: 0.0,
                    amplitude_m: to_joint(amplitude_mm),
                    frequency_hz,
                    phase_rad: 0.0,
                };
            }
        }
        (out, settle_s)
    }
}

/// The two axis trajectories of a circle of `radius_m` [m] about `centre_m` = (x, y) [m],
/// run counter-clockwise at `frequency_hz` [Hz] revolutions per second:
/// x = cx + r cos(2πft), y = cy + r sin(2πft), for every t.
///
/// At t = 0 the command is at (cx + r, cy) moving at (0, 2πfr): the axes must start
/// there, and the y axis sees a velocity step of 2πfr (1.57 mm/s for r = 0.5 mm at
/// 0.5 Hz) unless it is already moving. [`circle_smooth`] starts at rest instead.
pub fn circle(radius_m: Real, frequency_hz: Real, centre_m: [Real; 2]) -> [Trajectory; 2] {
    circle_smooth(radius_m, frequency_hz, centre_m, 0.0)
}

/// The circle of [`circle`] with its angular speed ramped up from rest over `spin_up_s`
/// [s] ([`Trajectory::SineSpinUp`]): the command rests at (cx + r, cy) for t ≤ 0, then
/// follows the same circle with the angular rate rising linearly to 2πf at
/// t = `spin_up_s`, after which it runs at 2πf (half a spin-up behind [`circle`] in phase).
///
/// The commanded point is on the circle at every instant, so the contour error
/// ([`crate::metrics::circle_contour_error`]) measures tracking during the spin-up too.
/// A spin-up of a quarter period, `0.25 / frequency_hz`, keeps the tangential
/// acceleration at 8πf²r (3.1 mm/s² for r = 0.5 mm at 0.5 Hz).
pub fn circle_smooth(
    radius_m: Real,
    frequency_hz: Real,
    centre_m: [Real; 2],
    spin_up_s: Real,
) -> [Trajectory; 2] {
    let axis = |centre_m: Real, phase_rad: Real| {
        if spin_up_s == 0.0 {
            Trajectory::Sine {
                centre_m,
                amplitude_m: radius_m,
                frequency_hz,
                phase_rad,
            }
        } else {
            Trajectory::SineSpinUp {
                centre_m,
                amplitude_m: radius_m,
                frequency_hz,
                phase_rad,
                spin_up_s,
            }
        }
    };
    // cos(θ) = sin(θ + π/2).
    [axis(centre_m[0], FRAC_PI_2), axis(centre_m[1], 0.0)]
}

impl Trajectory {
    /// The setpoint at absolute time `t_s` [s]. Never allocates; O(log n) for a table.
    ///
    /// The caller must pass a finite time and a trajectory that passed
    /// [`Validate::validate`] (then the result is finite).
    pub fn setpoint(&self, t_s: Real) -> Setpoint {
        debug_assert!(t_s.is_finite(), "setpoint at a non-finite time {t_s}");
        match *self {
            Trajectory::Hold { position_m } => rest(position_m),
            Trajectory::Ramp {
                start_m,
                velocity_m_s,
                acceleration_m_s2,
            } => ramp(start_m, velocity_m_s, acceleration_m_s2, t_s),
            Trajectory::Sine {
                centre_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                let omega = TAU * frequency_hz;
                sine_at(centre_m, amplitude_m, omega * t_s + phase_rad, omega, 0.0)
            }
            Trajectory::SineSpinUp {
                centre_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
                spin_up_s,
            } => {
                let (theta, rate, rate_dot) = spin_up_phase(TAU * frequency_hz, spin_up_s, t_s);
                sine_at(centre_m, amplitude_m, theta + phase_rad, rate, rate_dot)
            }
            Trajectory::PointToPoint {
                start_m,
                end_m,
                max_velocity_m_s,
                max_acceleration_m_s2,
                start_time_s,
            } => point_to_point(
                start_m,
                end_m,
                max_velocity_m_s,
                max_acceleration_m_s2,
                t_s - start_time_s,
            ),
            Trajectory::Table {
                ref times_s,
                ref positions_m,
                ref velocities_m_s,
                ref accelerations_m_s2,
            } => table::interpolate(
                times_s,
                positions_m,
                velocities_m_s,
                accelerations_m_s2,
                t_s,
            ),
        }
    }

    /// The time [s] after which the setpoint no longer changes, or `None` if it moves
    /// forever (ramps and sines). A hold (and a ramp or sine that does not move) gives
    /// `Some(0.0)`, a table its last sample time, a point-to-point move its end. Useful
    /// as a default run duration.
    pub fn end_time_s(&self) -> Option<Real> {
        match *self {
            Trajectory::Hold { .. } => Some(0.0),
            Trajectory::Ramp { velocity_m_s, .. } => (velocity_m_s == 0.0).then_some(0.0),
            Trajectory::Sine {
                amplitude_m,
                frequency_hz,
                ..
            }
            | Trajectory::SineSpinUp {
                amplitude_m,
                frequency_hz,
                ..
            } => (amplitude_m == 0.0 || frequency_hz == 0.0).then_some(0.0),
            Trajectory::PointToPoint {
                start_m,
                end_m,
                max_velocity_m_s,
                max_acceleration_m_s2,
                start_time_s,
            } => {
                let profile = Trapezoid::new(
                    (end_m - start_m).abs(),
                    max_velocity_m_s,
                    max_acceleration_m_s2,
                );
                Some(start_time_s + profile.duration_s())
            }
            Trajectory::Table { ref times_s, .. } => times_s.last().copied(),
        }
    }

    /// The times [s] in `[t0_s, t1_s]` at which the commanded velocity changes sign
    /// (direction changes), ascending.
    ///
    /// Sines: the zeros of the velocity, t = (π/2 + kπ − φ)/(2πf). Ramps, holds and
    /// point-to-point moves never reverse (starting from or stopping at rest is not a
    /// reversal). Tables: between consecutive samples whose velocities have opposite
    /// signs, the linearly interpolated zero crossing; across a run of samples with zero
    /// velocity between opposite signs (a dwell), the middle of the dwell.
    pub fn reversals(&self, t0_s: Real, t1_s: Real) -> Vec<Real> {
        let mut out = Vec::new();
        if t0_s.is_nan() || t1_s.is_nan() || t0_s > t1_s {
            return out;
        }
        match *self {
            Trajectory::Hold { .. } | Trajectory::Ramp { .. } | Trajectory::PointToPoint { .. } => {
            }
            Trajectory::Sine {
                amplitude_m,
                frequency_hz,
                phase_rad,
                ..
            } => {
                if amplitude_m != 0.0 && frequency_hz > 0.0 {
                    let omega = TAU * frequency_hz;
                    // Zeros of cos(ωt + φ): ωt + φ = π/2 + kπ.
                    // One below the first k, against rounding; filtered by t ≥ t0 below.
                    let mut k = ((omega * t0_s + phase_rad - FRAC_PI_2) / PI).ceil() - 1.0;
                    loop {
                        let t = (FRAC_PI_2 + k * PI - phase_rad) / omega;
                        if t > t1_s {
                            break;
                        }
                        if t >= t0_s {
                            out.push(t);
                        }
                        k += 1.0;
                    }
                }
            }
            Trajectory::SineSpinUp {
                amplitude_m,
                frequency_hz,
                phase_rad,
                spin_up_s,
                ..
            } => {
                if amplitude_m != 0.0 && frequency_hz > 0.0 {
                    let omega = TAU * frequency_hz;
                    // θ(t) ≥ 0 increases from 0 at t = 0; reversals where θ + φ = π/2 + kπ
                    // with θ > 0 (θ = 0 is the start from rest, not a reversal).
                    let k0 = ((phase_rad - FRAC_PI_2) / PI).floor() + 1.0;
                    let mut k = k0;
                    loop {
                        let theta = FRAC_PI_2 + k * PI - phase_rad;
                        k += 1.0;
                        if theta <= 0.0 {
                            continue;
                        }
                        let t = spin_up_time_at_phase(omega, spin_up_s, theta);
                        if t > t1_s {
                            break;
                        }
                        if t >= t0_s {
                            out.push(t);
                        }
                    }
                }
            }
            Trajectory::Table {
                ref times_s,
                ref velocities_m_s,
                ..
            } => {
                table::reversals(times_s, velocities_m_s, t0_s, t1_s, &mut out);
            }
        }
        out
    }

    /// A table trajectory from samples: `times_s` [s] strictly increasing, `positions_m`
    /// [m], and optionally the velocities [m/s] and accelerations [m/s²] at the samples.
    ///
    /// Missing derivatives come from finite differences at the samples: the derivative of
    /// the parabola through each sample and its two neighbours (second order on uneven
    /// spacing), the one-sided difference at the first and last sample; accelerations are
    /// the same operator applied to the velocities. A single sample has zero derivatives.
    ///
    /// Errors name the offending key and index (`t_s[3]`).
    pub fn from_samples(
        times_s: Vec<Real>,
        positions_m: Vec<Real>,
        velocities_m_s: Option<Vec<Real>>,
        accelerations_m_s2: Option<Vec<Real>>,
    ) -> Result<Trajectory, ParamError> {
        table::from_samples(times_s, positions_m, velocities_m_s, accelerations_m_s2)
    }

    /// A table trajectory from CSV text; `file_name` is used in error messages.
    ///
    /// The first line that is neither blank nor a `#` comment is the header, naming the
    /// columns in any order: `t_s` and `position_m` are required, `velocity_m_s` and
    /// `acceleration_m_s2` optional (missing ones come from finite differences, see
    /// [`Trajectory::from_samples`]); other columns are refused. Every later line that is
    /// not blank or a comment is one sample, times strictly increasing.
    ///
    /// Errors are [`Error::Input`] with `file:line: message` (lines from 1): a missing,
    /// duplicated or unknown column, a wrong number of fields, a malformed or non-finite
    /// number, time not increasing, no data rows.
    pub fn from_csv_str(text: &str, file_name: &str) -> Result<Trajectory, Error> {
        table::parse_csv(text, file_name)
    }

    /// A table trajectory from a CSV file (see [`Trajectory::from_csv_str`]).
    pub fn from_csv_file(path: impl AsRef<std::path::Path>) -> Result<Trajectory, Error> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text =
            resodrive_core::input::read_text_limited(path, resodrive_core::input::MAX_TABLE_BYTES)
                .map_err(|source| Error::Io {
                    path: name.clone(),
                    source,
                })?;
        Self::from_csv_str(&text, &name)
    }
}

impl Validate for Trajectory {
    /// Finite positions, velocities, phases and times; positive limits (+inf allowed where
    /// documented); frequencies and spin-up ≥ 0; table columns of equal length with times
    /// strictly increasing.
    fn validate(&self) -> Result<(), ParamError> {
        match *self {
            Trajectory::Hold { position_m } => ParamError::finite("position_m", position_m),
            Trajectory::Ramp {
                start_m,
                velocity_m_s,
                acceleration_m_s2,
            } => {
                ParamError::finite("start_m", start_m)?;
                ParamError::finite("velocity_m_s", velocity_m_s)?;
                positive_or_inf("acceleration_m_s2", acceleration_m_s2)
            }
            Trajectory::Sine {
                centre_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            }
            | Trajectory::SineSpinUp {
                centre_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
                ..
            } => {
                ParamError::finite("centre_m", centre_m)?;
                ParamError::finite("amplitude_m", amplitude_m)?;
                ParamError::non_negative("frequency_hz", frequency_hz)?;
                ParamError::finite("phase_rad", phase_rad)?;
                if let Trajectory::SineSpinUp { spin_up_s, .. } = *self {
                    ParamError::non_negative("spin_up_s", spin_up_s)?;
                }
                Ok(())
            }
            Trajectory::PointToPoint {
                start_m,
                end_m,
                max_velocity_m_s,
                max_acceleration_m_s2,
                start_time_s,
            } => {
                ParamError::finite("start_m", start_m)?;
                ParamError::finite("end_m", end_m)?;
                positive_or_inf("max_velocity_m_s", max_velocity_m_s)?;
                positive_or_inf("max_acceleration_m_s2", max_acceleration_m_s2)?;
                if max_velocity_m_s.is_infinite() && max_acceleration_m_s2.is_infinite() {
                    return Err(ParamError::new(
                        "max_velocity_m_s",
                        "the velocity and the acceleration limit cannot both be infinite",
                    ));
                }
                ParamError::finite("start_time_s", start_time_s)
            }
            Trajectory::Table {
                ref times_s,
                ref positions_m,
                ref velocities_m_s,
                ref accelerations_m_s2,
            } => table::check(times_s, positions_m, velocities_m_s, accelerations_m_s2),
        }
    }
}

/// `Ok` if `value` > 0 (finite or +inf).
fn positive_or_inf(key: &str, value: Real) -> Result<(), ParamError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("must be > 0 (+inf allowed), got {value}"),
        ))
    }
}

/// At rest at `position_m`.
#[inline]
fn rest(position_m: Real) -> Setpoint {
    Setpoint {
        position_m,
        velocity_m_s: 0.0,
        acceleration_m_s2: 0.0,
    }
}

/// The ramp of [`Trajectory::Ramp`] at time `t_s`.
#[inline]
fn ramp(start_m: Real, velocity_m_s: Real, acceleration_m_s2: Real, t_s: Real) -> Setpoint {
    if t_s <= 0.0 || velocity_m_s == 0.0 {
        return rest(start_m);
    }
    let accel = acceleration_m_s2.copysign(velocity_m_s);
    // Duration of the acceleration phase |v|/a (0 for an infinite limit).
    let t_accel_s = velocity_m_s / accel;
    if t_s < t_accel_s {
        Setpoint {
            position_m: start_m + 0.5 * accel * t_s * t_s,
            velocity_m_s: accel * t_s,
            acceleration_m_s2: accel,
        }
    } else {
        Setpoint {
            // x(t_a) = v t_a / 2, then v (t − t_a).
            position_m: start_m + velocity_m_s * (t_s - 0.5 * t_accel_s),
            velocity_m_s,
            acceleration_m_s2: 0.0,
        }
    }
}

/// x = c + A sin(phase) with phase rate `rate` [rad/s] and phase acceleration `rate_dot`
/// [rad/s²].
#[inline]
fn sine_at(centre_m: Real, amplitude_m: Real, phase: Real, rate: Real, rate_dot: Real) -> Setpoint {
    let (sin, cos) = phase.sin_cos();
    Setpoint {
        position_m: centre_m + amplitude_m * sin,
        velocity_m_s: amplitude_m * rate * cos,
        acceleration_m_s2: amplitude_m * (rate_dot * cos - rate * rate * sin),
    }
}

/// Phase θ [rad], its rate [rad/s] and its acceleration [rad/s²] of the spin-up of
/// [`Trajectory::SineSpinUp`].
#[inline]
fn spin_up_phase(omega: Real, spin_up_s: Real, t_s: Real) -> (Real, Real, Real) {
    if t_s <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if t_s < spin_up_s {
        let rate_dot = omega / spin_up_s;
        (0.5 * rate_dot * t_s * t_s, rate_dot * t_s, rate_dot)
    } else {
        (omega * (t_s - 0.5 * spin_up_s), omega, 0.0)
    }
}

/// The time at which the spin-up phase reaches `theta` > 0 [rad] (`omega` > 0).
fn spin_up_time_at_phase(omega: Real, spin_up_s: Real, theta: Real) -> Real {
    if theta < 0.5 * omega * spin_up_s {
        (2.0 * spin_up_s * theta / omega).sqrt()
    } else {
        theta / omega + 0.5 * spin_up_s
    }
}

/// A trapezoidal (or triangular) velocity profile over a distance ≥ 0, starting at τ = 0.
#[derive(Clone, Copy, Debug)]
struct Trapezoid {
    /// Distance [m] ≥ 0.
    distance_m: Real,
    /// Acceleration magnitude [m/s²] (may be +inf).
    accel_m_s2: Real,
    /// Peak velocity [m/s] reached (≤ the limit).
    peak_m_s: Real,
    /// Duration of the acceleration (and of the deceleration) phase [s].
    t_accel_s: Real,
    /// Duration of the constant-velocity phase [s].
    t_cruise_s: Real,
}

impl Trapezoid {
    fn new(distance_m: Real, max_velocity_m_s: Real, max_acceleration_m_s2: Real) -> Self {
        let (peak_m_s, t_accel_s, t_cruise_s) = if distance_m == 0.0 {
            (0.0, 0.0, 0.0)
        } else if max_velocity_m_s * max_velocity_m_s >= distance_m * max_acceleration_m_s2 {
            // Triangular: half the distance accelerating, d/2 = a t²/2.
            let t_accel_s = (distance_m / max_acceleration_m_s2).sqrt();
            ((distance_m * max_acceleration_m_s2).sqrt(), t_accel_s, 0.0)
        } else {
            // Trapezoidal: each ramp covers v²/(2a).
            let t_accel_s = max_velocity_m_s / max_acceleration_m_s2;
            let cruise_m = distance_m - max_velocity_m_s * t_accel_s;
            (max_velocity_m_s, t_accel_s, cruise_m / max_velocity_m_s)
        };
        Self {
            distance_m,
            accel_m_s2: max_acceleration_m_s2,
            peak_m_s,
            t_accel_s,
            t_cruise_s,
        }
    }

    fn duration_s(&self) -> Real {
        2.0 * self.t_accel_s + self.t_cruise_s
    }

    /// (distance travelled, speed, acceleration) at τ ∈ [0, duration].
    fn at(&self, tau_s: Real) -> (Real, Real, Real) {
        let t_decel_start_s = self.t_accel_s + self.t_cruise_s;
        if tau_s < self.t_accel_s {
            (
                0.5 * self.accel_m_s2 * tau_s * tau_s,
                self.accel_m_s2 * tau_s,
                self.accel_m_s2,
            )
        } else if tau_s < t_decel_start_s {
            let s = 0.5 * self.peak_m_s * self.t_accel_s + self.peak_m_s * (tau_s - self.t_accel_s);
            (s, self.peak_m_s, 0.0)
        } else {
            // Measured back from the end, so the move ends exactly at the distance.
            let remaining_s = self.duration_s() - tau_s;
            (
                self.distance_m - 0.5 * self.accel_m_s2 * remaining_s * remaining_s,
                self.accel_m_s2 * remaining_s,
                -self.accel_m_s2,
            )
        }
    }
}

/// The move of [`Trajectory::PointToPoint`] at `tau_s` after its start.
#[inline]
fn point_to_point(
    start_m: Real,
    end_m: Real,
    max_velocity_m_s: Real,
    max_acceleration_m_s2: Real,
    tau_s: Real,
) -> Setpoint {
    if tau_s <= 0.0 {
        return rest(start_m);
    }
    let profile = Trapezoid::new(
        (end_m - start_m).abs(),
        max_velocity_m_s,
        max_acceleration_m_s2,
    );
    if tau_s >= profile.duration_s() {
        return rest(end_m);
    }
    let direction = if end_m >= start_m { 1.0 } else { -1.0 };
    let (s, v, a) = profile.at(tau_s);
    Setpoint {
        position_m: start_m + direction * s,
        velocity_m_s: direction * v,
        acceleration_m_s2: direction * a,
    }
}

#[cfg(test)]
mod tests;
