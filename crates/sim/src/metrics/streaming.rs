//! The figures of merit in streaming form: one sample at a time, memory bounded whatever the
//! run's length, for runs that do not keep their series (`resodrive run`, any duration).
//!
//! Each accumulator has the slice function of [`super`] as its plain reference and is held
//! to it by the tests (`metrics/tests.rs`):
//!
//! | accumulator | reference | agreement |
//! |---|---|---|
//! | [`super::RunningErrorStats`] | [`super::following_error`] | bit-identical |
//! | [`StreamingSlope`] | [`super::mean_velocity`] | ≤ 1e-9 relative (Welford's update against two passes) |
//! | [`StreamingRipple`] | [`super::velocity_ripple`] | ≤ 1e-9 relative; needs the last window only |
//! | [`StreamingStickSlip`] | [`super::stick_slip_frequency_rad_s`] | bit-identical |
//! | [`StreamingReversalError`] | [`super::reversal_error`] | bit-identical |
//! | [`StreamingSpectrum`] | [`super::a_weighted_velocity_level_db`], [`super::dominant_frequency_rad_s`] | bit-identical up to [`WELCH_SEGMENT_SAMPLES`] samples, Welch's average of segments beyond |

use super::spectrum::{Spectrum, a_weighted_mean_square, level_db, spectral_peak_rad_s};
use super::{ErrorStats, RunningErrorStats, is_positive};
use resodrive_core::Real;
use std::f64::consts::TAU;

/// Segment length of the Welch spectrum [samples]: 2^16 = 3.28 s at 20 kHz. A signal of at
/// most this many samples is analysed whole, exactly as the slice functions do (every run of
/// `reproduce` is shorter); a longer one as the mean of the periodograms of segments of this
/// length overlapping by half (Welch), each demeaned and Hann-windowed, so the memory is
/// that of one segment (≈ 5 MB with the FFT scratch) for any duration. The frequency
/// resolution stays 0.3 Hz (level) and 0.15 Hz (dominant peak, zero-padded twice) at 20 kHz.
pub const WELCH_SEGMENT_SAMPLES: usize = 1 << 16;

/// Least-squares slope of samples against time, one sample at a time (Welford's
/// co-moment update): the streaming form of [`super::mean_velocity`].
#[derive(Clone, Copy, Debug, Default)]
pub struct StreamingSlope {
    samples: u64,
    mean_index: Real,
    mean_value: Real,
    co_moment: Real,
    index_moment: Real,
}

impl StreamingSlope {
    /// Adds the next sample (index = number of samples so far).
    #[inline]
    pub fn push(&mut self, value: Real) {
        let index = self.samples as Real;
        self.samples += 1;
        let n = self.samples as Real;
        let d_index = index - self.mean_index;
        self.mean_index += d_index / n;
        self.mean_value += (value - self.mean_value) / n;
        self.co_moment += d_index * (value - self.mean_value);
        self.index_moment += d_index * (index - self.mean_index);
    }

    /// The slope [unit per s] for samples `sample_period_s` [s] apart; 0 with fewer than two
    /// samples (as [`super::mean_velocity`]).
    pub fn slope(&self, sample_period_s: Real) -> Real {
        if self.samples < 2 || !is_positive(sample_period_s) {
            return 0.0;
        }
        self.co_moment / self.index_moment / sample_period_s
    }
}

/// Velocity ripple over a moving window, one position at a time: the streaming form of
/// [`super::velocity_ripple`]; holds the last window of positions (20 samples at 20 kHz and
/// 1 ms) and Welford's running mean and variance of the window velocities.
#[derive(Clone, Debug)]
pub struct StreamingRipple {
    window: usize,
    span_s: Real,
    ring: Vec<Real>,
    seen: usize,
    count: u64,
    sum: Real,
    sum_abs: Real,
    mean: Real,
    m2: Real,
}

impl StreamingRipple {
    /// A ripple over windows of `window_s` [s] of samples `sample_period_s` [s] apart
    /// ([`super::VELOCITY_RIPPLE_WINDOW_S`] is 1 ms). Invalid periods or windows give 0 at
    /// the end, as the reference does.
    pub fn new(sample_period_s: Real, window_s: Real) -> Self {
        let valid = is_positive(sample_period_s) && window_s.is_finite();
        let window = if valid {
            ((window_s / sample_period_s).round() as usize).max(1)
        } else {
            0
        };
        Self {
            window,
            span_s: window as Real * sample_period_s,
            // A window is at most a few hundred samples for any sensible rate; a larger one
            // grows the ring as samples come, never from the request alone.
            ring: Vec::with_capacity((window + 1).min(4096)),
            seen: 0,
            count: 0,
            sum: 0.0,
            sum_abs: 0.0,
            mean: 0.0,
            m2: 0.0,
        }
    }

    /// Adds the next position [m].
    #[inline]
    pub fn push(&mut self, position_m: Real) {
        if self.window == 0 {
            return;
        }
        let slots = self.window + 1;
        let slot = self.seen % slots;
        if self.ring.len() < slots {
            self.ring.push(position_m);
        } else {
            self.ring[slot] = position_m;
        }
        self.seen += 1;
        if self.seen <= self.window {
            return;
        }
        // The oldest position still held is the one `window` samples back.
        let oldest = self.ring[self.seen % slots];
        let v = (position_m - oldest) / self.span_s;
        self.count += 1;
        self.sum += v;
        self.sum_abs += v.abs();
        let delta = v - self.mean;
        self.mean += delta / self.count as Real;
        self.m2 += delta * (v - self.mean);
    }

    /// σ(v) / mean |v| [1]; 0 with fewer than two windows or an axis at rest.
    pub fn ripple(&self) -> Real {
        if self.window == 0 || self.seen < self.window + 2 {
            return 0.0;
        }
        let count = self.count as Real;
        let mean_abs = self.sum_abs / count;
        if mean_abs == 0.0 {
            return 0.0;
        }
        (self.m2 / count).sqrt() / mean_abs
    }
}

/// Stick→slip onsets counted one velocity at a time: the streaming form of
/// [`super::stick_slip_frequency_rad_s`] (first and last onset and their count).
#[derive(Clone, Copy, Debug)]
pub struct StreamingStickSlip {
    threshold_m_s: Real,
    index: usize,
    previous_stuck: Option<bool>,
    onsets: usize,
    first: usize,
    last: usize,
}

impl StreamingStickSlip {
    /// Stuck means |v| < `stick_threshold_m_s` [m/s].
    pub fn new(stick_threshold_m_s: Real) -> Self {
        Self {
            threshold_m_s: stick_threshold_m_s,
            index: 0,
            previous_stuck: None,
            onsets: 0,
            first: 0,
            last: 0,
        }
    }

    /// Adds the next velocity [m/s].
    #[inline]
    pub fn push(&mut self, velocity_m_s: Real) {
        let stuck = velocity_m_s.abs() < self.threshold_m_s;
        if self.previous_stuck == Some(true) && !stuck {
            if self.onsets == 0 {
                self.first = self.index;
            }
            self.last = self.index;
            self.onsets += 1;
        }
        self.previous_stuck = Some(stuck);
        self.index += 1;
    }

    /// 2π × onset rate [rad/s] at `sample_rate_hz` [Hz]; `None` with fewer than two onsets.
    pub fn frequency_rad_s(&self, sample_rate_hz: Real) -> Option<Real> {
        if !is_positive(sample_rate_hz) || self.onsets < 2 {
            return None;
        }
        let span_s = (self.last - self.first) as Real / sample_rate_hz;
        Some(TAU * (self.onsets - 1) as Real / span_s)
    }
}

/// Error statistics within ± a window of the direction changes, one sample at a time in
/// time order: the streaming form of [`super::reversal_error`].
#[derive(Clone, Debug)]
pub struct StreamingReversalError {
    reversals_s: Vec<Real>,
    window_s: Real,
    next: usize,
    stats: RunningErrorStats,
}

impl StreamingReversalError {
    /// Reversal times [s] in any order; a window of `window_s` [s] on either side.
    pub fn new(reversal_times_s: &[Real], window_s: Real) -> Self {
        let mut reversals_s = reversal_times_s.to_vec();
        reversals_s.sort_by(Real::total_cmp);
        Self {
            reversals_s,
            window_s,
            next: 0,
            stats: RunningErrorStats::default(),
        }
    }

    /// Adds the error `error_m` [m] at time `t_s` [s] (times must not decrease).
    #[inline]
    pub fn push(&mut self, t_s: Real, error_m: Real) {
        let r = &self.reversals_s;
        while self.next < r.len() && r[self.next] < t_s {
            self.next += 1;
        }
        let near = |i: usize| r.get(i).is_some_and(|&x| (x - t_s).abs() <= self.window_s);
        if near(self.next) || (self.next > 0 && near(self.next - 1)) {
            self.stats.push(error_m);
        }
    }

    /// The statistics so far.
    pub fn stats(&self) -> ErrorStats {
        self.stats.stats()
    }
}

/// The noise signal's A-weighted level and dominant peak from a bounded buffer: whole up to
/// [`WELCH_SEGMENT_SAMPLES`] samples, Welch's average of half-overlapping segments beyond
/// (the samples after the last complete segment, under half a segment, are left out).
#[derive(Clone, Debug)]
pub struct StreamingSpectrum {
    sample_rate_hz: Real,
    segment: usize,
    buffer: Vec<Real>,
    segments: u64,
    mean_square_sum: Real,
    power_sum: Vec<Real>,
    bin_hz: Real,
}

impl StreamingSpectrum {
    /// A spectrum of a signal sampled at `sample_rate_hz` [Hz] with the default segment.
    pub fn new(sample_rate_hz: Real) -> Self {
        Self::with_segment(sample_rate_hz, WELCH_SEGMENT_SAMPLES)
    }

    /// The same with segments of `segment` samples (a power of two ≥ 4; tests use short ones).
    pub fn with_segment(sample_rate_hz: Real, segment: usize) -> Self {
        assert!(
            segment.is_power_of_two() && segment >= 4,
            "a Welch segment is a power of two ≥ 4, got {segment}"
        );
        Self {
            sample_rate_hz,
            segment,
            buffer: Vec::new(),
            segments: 0,
            mean_square_sum: 0.0,
            power_sum: Vec::new(),
            bin_hz: 0.0,
        }
    }

    /// Adds the next sample.
    #[inline]
    pub fn push(&mut self, value: Real) {
        if self.buffer.len() == self.segment {
            self.take_segment();
            self.buffer.drain(..self.segment / 2);
        }
        self.buffer.push(value);
    }

    /// Adds the full buffer as one Welch segment.
    fn take_segment(&mut self) {
        self.segments += 1;
        if let Some(s) = Spectrum::of(&self.buffer, self.sample_rate_hz, 1) {
            self.mean_square_sum += a_weighted_mean_square(&s, self.sample_rate_hz);
        }
        if let Some(s) = Spectrum::of(&self.buffer, self.sample_rate_hz, 2) {
            if self.power_sum.is_empty() {
                self.power_sum = vec![0.0; s.power.len()];
            }
            self.bin_hz = s.bin_hz;
            for (sum, p) in self.power_sum.iter_mut().zip(&s.power) {
                *sum += p;
            }
        }
    }

    /// Whether the samples so far fit one segment (the exact, whole-signal analysis).
    fn whole(&self) -> bool {
        self.segments == 0
    }

    /// A-weighted level [dB re 1 nm/s] ([`super::a_weighted_velocity_level_db`]).
    pub fn level_db(&self) -> Real {
        if self.whole() {
            return super::a_weighted_velocity_level_db(&self.buffer, self.sample_rate_hz);
        }
        let (sum, count) = self.with_last_segment(|s| {
            Spectrum::of(&s.buffer, s.sample_rate_hz, 1)
                .map_or(0.0, |sp| a_weighted_mean_square(&sp, s.sample_rate_hz))
        });
        level_db(sum / count)
    }

    /// Dominant peak [rad/s] in `band_hz` ([`super::dominant_frequency_rad_s`]).
    pub fn dominant_rad_s(&self, band_hz: (Real, Real)) -> Option<Real> {
        if self.whole() {
            return super::dominant_frequency_rad_s(&self.buffer, self.sample_rate_hz, band_hz);
        }
        let mut power = self.power_sum.clone();
        let mut bin_hz = self.bin_hz;
        if self.buffer.len() == self.segment
            && let Some(s) = Spectrum::of(&self.buffer, self.sample_rate_hz, 2)
        {
            if power.is_empty() {
                power = vec![0.0; s.power.len()];
            }
            bin_hz = s.bin_hz;
            for (sum, p) in power.iter_mut().zip(&s.power) {
                *sum += p;
            }
        }
        if power.is_empty() {
            return None;
        }
        spectral_peak_rad_s(&power, bin_hz, band_hz)
    }

    /// The mean-square sum and segment count including a complete last segment still in the
    /// buffer (`per_segment` gives its mean square).
    fn with_last_segment(&self, per_segment: impl Fn(&Self) -> Real) -> (Real, Real) {
        if self.buffer.len() == self.segment {
            (
                self.mean_square_sum + per_segment(self),
                (self.segments + 1) as Real,
            )
        } else {
            (self.mean_square_sum, self.segments as Real)
        }
    }
}
