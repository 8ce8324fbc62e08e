//! Figures of merit of a run, as pure functions over series recorded once per servo cycle.
//!
//! Every function takes plain slices ([`Real`], SI units) sampled at the servo rate
//! (20 kHz by default, T = 50 µs), so the same code serves `run`, `reproduce` and the
//! tests. Conventions:
//!
//! - an *error* series is commanded minus measured position [m] (the sign does not matter
//!   for these statistics);
//! - `settle_samples` skips that many leading samples (the settle time times the servo
//!   rate) before anything is computed;
//! - empty or too-short inputs give documented neutral values (zero, the noise floor or
//!   `None`), never NaN; callers pass finite samples (the engine refuses a NaN state).
//!
//! | function | what |
//! |---|---|
//! | [`following_error`] | max and RMS following error after a settle time |
//! | [`reversal_error`] | the same within ± a window around each direction change (Figs. 24–27) |
//! | [`mean_velocity`] | least-squares slope of position against time |
//! | [`velocity_ripple`] | std-dev of the 1 ms-averaged velocity over its mean magnitude |
//! | [`a_weighted_velocity_level_db`] | A-weighted vibrator velocity level, dB re 1 nm/s (MODEL.md §3) |
//! | [`dominant_frequency_rad_s`] | strongest low-frequency spectral peak ω0 (eq. 15) |
//! | [`stick_slip_frequency_rad_s`] | rate of stick→slip onsets × 2π |
//! | [`contour_error`], [`circle_contour_error`] | XY path deviation |
//! | [`resample_linear`] | linear resampling (servo rate → 48 kHz WAV) |
//!
//! Runs that do not keep their series use the streaming forms (`Streaming*`, memory
//! bounded in the duration), each held to its slice function here by the tests.

use resodrive_core::Real;
use std::f64::consts::TAU;

mod spectrum;
mod streaming;

pub use spectrum::{
    AUDIBLE_BAND_HZ, NOISE_FLOOR_DB, VELOCITY_REFERENCE_M_S, a_weighted_velocity_level_db,
    a_weighting_db, dominant_frequency_rad_s, fft,
};
pub use streaming::{
    StreamingReversalError, StreamingRipple, StreamingSlope, StreamingSpectrum, StreamingStickSlip,
    WELCH_SEGMENT_SAMPLES,
};

/// The velocity averaging window of [`velocity_ripple`] [s]: 1 ms = 20 servo cycles at
/// 20 kHz, long against the servo period (so encoder steps and carrier-scale jitter are
/// averaged out), short against the paper's stick-slip periods (ω0 ≈ 150–350 rad/s, i.e.
/// 18–42 ms, Sec. II-D).
pub const VELOCITY_RIPPLE_WINDOW_S: Real = 1e-3;

/// A typical search band for [`dominant_frequency_rad_s`] [Hz]: 5–2000 Hz holds the
/// paper's ω0 ≈ 150 and 350 rad/s (24 and 56 Hz) and ω_n ≈ 413 rad/s (65.8 Hz, eq. 12)
/// with room on both sides.
pub const DOMINANT_BAND_HZ: (Real, Real) = (5.0, 2000.0);

/// Maximum and RMS of an error series [m].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    /// Largest |error| [m] (the paper's "max error": ≈ 20 nm to > 1 µm single-source,
    /// < 10 nm DSDF, MODEL.md §7).
    pub max_abs_m: Real,
    /// Root mean square of the error [m].
    pub rms_m: Real,
}

impl ErrorStats {
    /// The statistics of `errors_m` [m]; zero for an empty slice.
    pub fn of(errors_m: &[Real]) -> Self {
        let mut running = RunningErrorStats::default();
        errors_m.iter().for_each(|&e| running.push(e));
        running.stats()
    }

    /// [`ErrorStats::max_abs_m`] in nm, for people-facing output.
    pub fn max_abs_nm(&self) -> Real {
        self.max_abs_m * 1e9
    }

    /// [`ErrorStats::rms_m`] in nm, for people-facing output.
    pub fn rms_nm(&self) -> Real {
        self.rms_m * 1e9
    }
}

/// [`ErrorStats`] accumulated one sample at a time (no allocation), for runs that do not
/// keep the series: `push` once per servo cycle after the settle time, `stats` at the end.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunningErrorStats {
    max_abs_m: Real,
    sum_sq_m2: Real,
    samples: u64,
}

impl RunningErrorStats {
    /// Adds one error sample [m].
    #[inline]
    pub fn push(&mut self, error_m: Real) {
        debug_assert!(error_m.is_finite(), "non-finite error sample {error_m}");
        self.max_abs_m = self.max_abs_m.max(error_m.abs());
        self.sum_sq_m2 += error_m * error_m;
        self.samples += 1;
    }

    /// Number of samples pushed.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The statistics so far (zero before the first sample).
    pub fn stats(&self) -> ErrorStats {
        if self.samples == 0 {
            return ErrorStats::default();
        }
        ErrorStats {
            max_abs_m: self.max_abs_m,
            rms_m: (self.sum_sq_m2 / self.samples as Real).sqrt(),
        }
    }
}

/// Max |e| and RMS of the following error `errors_m` [m] after skipping the first
/// `settle_samples` samples (settle time × servo rate). Zero if nothing is left.
pub fn following_error(errors_m: &[Real], settle_samples: usize) -> ErrorStats {
    ErrorStats::of(errors_m.get(settle_samples..).unwrap_or(&[]))
}

/// The error statistics [m] over the samples within ±`window_s` [s] of any direction
/// change (the error "around each direction change" of the paper's sine runs,
/// Figs. 24–27).
///
/// `times_s` [s] and `errors_m` [m] are the recorded series (same length; the shorter
/// one decides); `reversal_times_s` [s] the direction changes, e.g. from
/// [`crate::trajectory::Trajectory::reversals`], in any order. A sample inside several
/// windows counts once. Zero if no sample is inside a window. A window of 5–20 ms
/// (100–400 servo cycles) covers the stick at a reversal at the paper's speeds.
pub fn reversal_error(
    times_s: &[Real],
    errors_m: &[Real],
    reversal_times_s: &[Real],
    window_s: Real,
) -> ErrorStats {
    let mut reversals = reversal_times_s.to_vec();
    reversals.sort_by(Real::total_cmp);
    let mut running = RunningErrorStats::default();
    for (&t, &e) in times_s.iter().zip(errors_m) {
        // Nearest reversals on either side of t.
        let next = reversals.partition_point(|&r| r < t);
        let near = |i: usize| reversals.get(i).is_some_and(|&r| (r - t).abs() <= window_s);
        if near(next) || (next > 0 && near(next - 1)) {
            running.push(e);
        }
    }
    running.stats()
}

/// Mean velocity [m/s] of `positions_m` [m] sampled every `sample_period_s` [s], after
/// `settle_samples` samples: the least-squares slope of position against time (less
/// sensitive to the end samples' noise and quantization than the end-to-end slope).
/// Zero with fewer than two samples.
pub fn mean_velocity(positions_m: &[Real], sample_period_s: Real, settle_samples: usize) -> Real {
    let x = positions_m.get(settle_samples..).unwrap_or(&[]);
    let n = x.len();
    if n < 2 || !is_positive(sample_period_s) {
        return 0.0;
    }
    let mean_index = 0.5 * (n - 1) as Real;
    let mean_x = x.iter().sum::<Real>() / n as Real;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &xi) in x.iter().enumerate() {
        let di = i as Real - mean_index;
        sxy += di * (xi - mean_x);
        sxx += di * di;
    }
    sxy / sxx / sample_period_s
}

/// Velocity ripple [1]: the standard deviation of the window-averaged velocity divided by
/// its mean magnitude, after `settle_samples` samples.
///
/// With n = round(`window_s` / `sample_period_s`) ≥ 1 samples per window, the averaged
/// velocity is v_k = (x_{k+n} − x_k)/(n T) for every k (overlapping windows; this is the
/// per-sample velocity through an n-sample moving average), and the ripple is
/// σ(v) / mean(|v|) with the population standard deviation. 0 for perfectly uniform
/// motion, ≈ 1 and more for stick-slip; 0 when there are fewer than two windows or the
/// axis does not move at all (mean |v| = 0).
///
/// Use [`VELOCITY_RIPPLE_WINDOW_S`] (1 ms) unless there is a reason not to. Measured on
/// encoder positions, quantization counts: at 1 nm resolution and 0.001 mm/s a 1 ms
/// window holds one count, so pass true positions to see the mechanics alone.
pub fn velocity_ripple(
    positions_m: &[Real],
    sample_period_s: Real,
    settle_samples: usize,
    window_s: Real,
) -> Real {
    let x = positions_m.get(settle_samples..).unwrap_or(&[]);
    if !is_positive(sample_period_s) || !window_s.is_finite() {
        return 0.0;
    }
    let n = ((window_s / sample_period_s).round() as usize).max(1);
    if x.len() < n + 2 {
        return 0.0;
    }
    let span_s = n as Real * sample_period_s;
    let velocities = || x.windows(n + 1).map(|w| (w[n] - w[0]) / span_s);
    let count = (x.len() - n) as Real;
    let mean = velocities().sum::<Real>() / count;
    let mean_abs = velocities().map(Real::abs).sum::<Real>() / count;
    if mean_abs == 0.0 {
        return 0.0;
    }
    let variance = velocities().map(|v| (v - mean) * (v - mean)).sum::<Real>() / count;
    variance.sqrt() / mean_abs
}

/// Stick-slip frequency [rad/s]: the rate of stick→slip onsets × 2π, or `None` when
/// there is no stick-slip.
///
/// A sample is *stuck* when |v| < `stick_threshold_m_s` [m/s]; an onset is a stuck
/// sample followed by a moving one. With onsets at times t_1 < … < t_n (sample index /
/// `sample_rate_hz`), ω = 2π (n − 1) / (t_n − t_1): the mean onset rate between the
/// first and the last onset, which does not depend on where the record starts or ends.
/// `None` with fewer than two onsets: never stuck, always stuck, or a single breakaway
/// from rest (starting a ramp is not stick-slip).
///
/// Pick a threshold well above the velocity noise and well below the commanded speed,
/// e.g. 10 % of it; a single threshold (no hysteresis) counts every crossing.
pub fn stick_slip_frequency_rad_s(
    velocities_m_s: &[Real],
    sample_rate_hz: Real,
    stick_threshold_m_s: Real,
) -> Option<Real> {
    if !is_positive(sample_rate_hz) {
        return None;
    }
    let stuck = |v: Real| v.abs() < stick_threshold_m_s;
    let mut onsets = velocities_m_s
        .windows(2)
        .enumerate()
        .filter(|(_, w)| stuck(w[0]) && !stuck(w[1]))
        .map(|(i, _)| i + 1);
    let first = onsets.next()?;
    let (count, last) = onsets.fold((1usize, first), |(count, _), i| (count + 1, i));
    if count < 2 {
        return None;
    }
    let span_s = (last - first) as Real / sample_rate_hz;
    Some(TAU * (count - 1) as Real / span_s)
}

/// Contour error [m] of an XY move: the component of the position error normal to the
/// commanded velocity, after `settle_samples` samples.
///
/// With error e = (e_x, e_y) [m] (command − actual) and commanded velocity
/// v = (v_x, v_y) [m/s] at each sample, the contour error is |e_x v_y − e_y v_x| / |v|:
/// the distance of the actual point from the commanded path's local tangent line. It is
/// exact for straight paths and first order in |e| on curves (a point lagging by an angle
/// α along a circle of radius r counts r(1 − cos α) ≈ rα²/2 although it is on the circle;
/// use [`circle_contour_error`] for circles). Where the command is at rest (v = 0) the
/// path is a point and the full |e| counts. The four slices have one entry per servo
/// cycle (the shortest decides).
pub fn contour_error(
    x_err_m: &[Real],
    y_err_m: &[Real],
    x_cmd_velocity_m_s: &[Real],
    y_cmd_velocity_m_s: &[Real],
    settle_samples: usize,
) -> ErrorStats {
    let mut running = RunningErrorStats::default();
    let samples = x_err_m
        .iter()
        .zip(y_err_m)
        .zip(x_cmd_velocity_m_s.iter().zip(y_cmd_velocity_m_s))
        .skip(settle_samples);
    for ((&ex, &ey), (&vx, &vy)) in samples {
        let speed = vx.hypot(vy);
        let normal = if speed > 0.0 {
            (ex * (vy / speed) - ey * (vx / speed)).abs()
        } else {
            ex.hypot(ey)
        };
        running.push(normal);
    }
    running.stats()
}

/// Contour error [m] of a circle: the distance of the actual point (x, y) [m] from the
/// circle of `radius_m` [m] about `centre_m` [m], | |p − c| − r |, after `settle_samples`
/// samples. Exact for any error size (unlike [`contour_error`]).
pub fn circle_contour_error(
    x_m: &[Real],
    y_m: &[Real],
    centre_m: [Real; 2],
    radius_m: Real,
    settle_samples: usize,
) -> ErrorStats {
    let mut running = RunningErrorStats::default();
    for (&x, &y) in x_m.iter().zip(y_m).skip(settle_samples) {
        running.push(((x - centre_m[0]).hypot(y - centre_m[1]) - radius_m).abs());
    }
    running.stats()
}

/// `signal` sampled at `from_hz` resampled to `to_hz` by linear interpolation between
/// neighbouring samples: output sample j is the signal at t = j / `to_hz`, for every t up
/// to the last input sample (floor((N − 1)·to/from) + 1 samples).
///
/// Meant for upsampling (the 20 kHz vibrator velocity to a 48 kHz WAV): there is no
/// anti-alias filter, so downsampling folds content above `to_hz`/2 back. Empty for an
/// empty signal or a rate that is not finite and > 0.
pub fn resample_linear(signal: &[Real], from_hz: Real, to_hz: Real) -> Vec<Real> {
    if signal.is_empty() || !is_positive(from_hz) || !is_positive(to_hz) {
        return Vec::new();
    }
    let last = signal.len() - 1;
    let step = from_hz / to_hz; // input samples per output sample
    // A hair of slack so that an exact ratio keeps the last input sample.
    let count = ((last as Real / step) * (1.0 + 1e-12)).floor() as usize + 1;
    (0..count)
        .map(|j| {
            let position = (j as Real * step).min(last as Real);
            let i = (position.floor() as usize).min(last);
            let frac = position - i as Real;
            match signal.get(i + 1) {
                Some(&next) if frac > 0.0 => signal[i] + frac * (next - signal[i]),
                _ => signal[i],
            }
        })
        .collect()
}

/// Finite and > 0.
fn is_positive(value: Real) -> bool {
    value.is_finite() && value > 0.0
}

#[cfg(test)]
mod tests;
