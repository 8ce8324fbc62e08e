//! Reducing one run to what the experiments need: metrics, decimated series, spectra and
//! eq. 15.

use super::sinks::ReproSink;
use super::{ForcedAmplitude, Job, JobOutput, TRACE_POINTS, Trace, steady};
use resodrive_core::Real;
use resodrive_sim::experiment::{AxisSummary, RunOutcome, STICK_THRESHOLD_M_S};
use resodrive_sim::metrics;
use resodrive_sim::trajectory::Trajectory;
use serde::Serialize;
use std::f64::consts::TAU;

/// Reduces a finished run.
///
/// A ramp (constant velocity, noise) is measured from its own settle point
/// ([`steady::settle_index`]): every figure of merit in the summary is recomputed from
/// there. Other trajectories keep the job's settle time.
pub(super) fn reduce(job: &Job, axis: usize, outcome: &RunOutcome, sink: ReproSink) -> JobOutput {
    let s = &outcome.series[axis];
    let rate = outcome.servo_rate_hz;
    let fixed = ((job.settle_s * rate).round() as usize).min(s.error_m.len());
    let settle = match job.trajectory {
        Trajectory::Ramp { .. } => {
            steady::settle_index(&s.velocity_m_s, rate, job.settle_s, STICK_THRESHOLD_M_S)
        }
        _ => fixed,
    };
    let (startup, steady_state) = steady::split(
        &s.error_m,
        &s.velocity_m_s,
        &sink.friction_n,
        rate,
        settle,
        STICK_THRESHOLD_M_S,
    );
    let summary = summary_from(outcome, axis, settle);
    let distance_m = match (s.position_m.get(settle), s.position_m.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let times: Vec<Real> = (0..s.error_m.len()).map(|k| k as Real / rate).collect();
    let trace = Trace {
        t_s: bucket_starts(&times),
        command_m: bucket_starts(&s.command_m),
        position_m: bucket_starts(&s.position_m),
        error_min_m: decimate_min_max(&s.error_m, TRACE_POINTS).0,
        error_max_m: decimate_min_max(&s.error_m, TRACE_POINTS).1,
    };
    let end = outcome.simulated_s;
    let reversals = job.trajectory.reversals(
        job.settle_s + super::REVERSAL_WINDOW_S,
        end - super::REVERSAL_WINDOW_S,
    );
    let reversal = (!reversals.is_empty()).then(|| {
        (
            metrics::reversal_error(&times, &s.error_m, &reversals, super::REVERSAL_WINDOW_S),
            reversals.len(),
        )
    });
    let signal_m_s = if job.keep_signal {
        s.noise_m_s.get(settle..).unwrap_or(&[]).to_vec()
    } else {
        Vec::new()
    };
    let friction_variation_n = percentile_spread(sink.friction_n.get(settle..).unwrap_or(&[]));
    let rocking_amplitude_rad =
        0.5 * percentile_spread(sink.vibrator_angle_rad.get(settle..).unwrap_or(&[]));
    JobOutput {
        summary,
        servo_rate_hz: rate,
        simulated_s: outcome.simulated_s,
        interrupted: outcome.interrupted,
        wall_s: outcome.wall_s,
        distance_m,
        trace,
        reversal,
        signal_m_s,
        friction_variation_n,
        rocking_amplitude_rad,
        substeps: sink.substeps,
        startup,
        steady: steady_state,
    }
}

/// The run's summary figures after sample `settle` (as `AxisSummary` computes them after the
/// job's settle time).
fn summary_from(outcome: &RunOutcome, axis: usize, settle: usize) -> AxisSummary {
    let s = &outcome.series[axis];
    let rate = outcome.servo_rate_hz;
    let dt = 1.0 / rate;
    let settle = settle.min(s.error_m.len());
    let stats = metrics::following_error(&s.error_m, settle);
    let noise = &s.noise_m_s[settle.min(s.noise_m_s.len())..];
    AxisSummary {
        max_abs_error_nm: stats.max_abs_m * 1e9,
        rms_error_nm: stats.rms_m * 1e9,
        mean_velocity_mm_s: metrics::mean_velocity(&s.position_m, dt, settle) * 1e3,
        velocity_ripple: metrics::velocity_ripple(
            &s.position_m,
            dt,
            settle,
            metrics::VELOCITY_RIPPLE_WINDOW_S,
        ),
        noise_level_db: metrics::a_weighted_velocity_level_db(noise, rate),
        dominant_rad_s: metrics::dominant_frequency_rad_s(noise, rate, metrics::DOMINANT_BAND_HZ),
        stick_slip_rad_s: metrics::stick_slip_frequency_rad_s(
            s.velocity_m_s.get(settle..).unwrap_or(&[]),
            rate,
            STICK_THRESHOLD_M_S,
        ),
    }
}

/// The first sample of each of the ≤ [`TRACE_POINTS`] buckets of `x`.
fn bucket_starts(x: &[Real]) -> Vec<Real> {
    let n = x.len();
    let buckets = n.min(TRACE_POINTS);
    (0..buckets).map(|b| x[b * n / buckets]).collect()
}

/// Splits `x` into `buckets` (at most its length) contiguous buckets of near-equal size and
/// returns the smallest and the largest value of each: drawn as an envelope, it keeps every
/// peak of the series however long it is. Bucket `b` holds `x[b·n/B .. (b+1)·n/B]`.
pub fn decimate_min_max(x: &[Real], buckets: usize) -> (Vec<Real>, Vec<Real>) {
    let n = x.len();
    let buckets = n.min(buckets);
    let mut lo = Vec::with_capacity(buckets);
    let mut hi = Vec::with_capacity(buckets);
    for b in 0..buckets {
        let part = &x[b * n / buckets..(b + 1) * n / buckets];
        lo.push(part.iter().copied().fold(Real::INFINITY, Real::min));
        hi.push(part.iter().copied().fold(Real::NEG_INFINITY, Real::max));
    }
    (lo, hi)
}

/// P99 − P1 of `x` (0 for fewer than two samples): the spread of a series without its
/// rarest spikes (nearest-rank percentiles of the sorted samples).
pub(super) fn percentile_spread(x: &[Real]) -> Real {
    if x.len() < 2 {
        return 0.0;
    }
    let mut v: Vec<Real> = x.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return 0.0;
    }
    v.sort_by(Real::total_cmp);
    let at = |p: Real| v[((p * (v.len() - 1) as Real).round() as usize).min(v.len() - 1)];
    at(0.99) - at(0.01)
}

/// Eq. 15 with the run's numbers: |A| = F_a (d − w/2) / (k_θ |1 − (ω0/ω_n)²|).
pub(super) fn forced_amplitude(
    f_a_n: Real,
    lever_m: Real,
    k_theta: Real,
    omega_n: Real,
    omega0: Real,
    measured_rad: Real,
) -> ForcedAmplitude {
    let detuning = (1.0 - (omega0 / omega_n).powi(2)).abs();
    let predicted = if k_theta > 0.0 && detuning > 0.0 && omega_n > 0.0 {
        f_a_n * lever_m / (k_theta * detuning)
    } else {
        0.0
    };
    let predicted = if predicted.is_finite() {
        predicted
    } else {
        0.0
    };
    ForcedAmplitude {
        f_a_n,
        lever_m,
        k_theta_n_m_per_rad: k_theta,
        omega_n_rad_s: omega_n,
        omega0_rad_s: omega0,
        predicted_amplitude_rad: predicted,
        measured_amplitude_rad: measured_rad,
        measured_over_predicted: (predicted > 0.0).then(|| measured_rad / predicted),
    }
}

/// An amplitude spectrum for a figure, on log-spaced frequency buckets.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Spectrum {
    /// Bucket centre frequencies [Hz] (geometric), ascending.
    pub frequency_hz: Vec<Real>,
    /// Largest bin amplitude in the bucket [dB re 1 nm/s] (a sine of amplitude a m/s
    /// shows as 20 log10(a / 1e-9)).
    pub level_db: Vec<Real>,
}

/// Buckets of [`amplitude_spectrum_db`] (log-spaced from 5 Hz to Nyquist).
const SPECTRUM_BUCKETS: usize = 600;

/// Lowest level a bin is shown at [dB re 1 nm/s] (silence).
const SPECTRUM_FLOOR_DB: Real = -60.0;

/// The amplitude spectrum of a velocity signal [m/s] sampled at `sample_rate_hz`: mean
/// removed, Hann window, FFT zero-padded to a power of two, amplitude 2|X_k|/Σw (exact
/// for a sine on a bin), in dB re 1 nm/s, then the largest value in each of ≤ 600
/// log-spaced buckets between 5 Hz and fs/2. Empty for fewer than 16 samples.
pub fn amplitude_spectrum_db(signal: &[Real], sample_rate_hz: Real) -> Spectrum {
    let n = signal.len();
    if n < 16 || !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Spectrum::default();
    }
    let mean = signal.iter().sum::<Real>() / n as Real;
    let len = n.next_power_of_two();
    let mut re = vec![0.0; len];
    let mut im = vec![0.0; len];
    let mut window_sum = 0.0;
    for (i, (&x, slot)) in signal.iter().zip(re.iter_mut()).enumerate() {
        let w = 0.5 - 0.5 * (TAU * i as Real / (n - 1) as Real).cos();
        window_sum += w;
        *slot = (x - mean) * w;
    }
    metrics::fft(&mut re, &mut im);
    let bin_hz = sample_rate_hz / len as Real;
    let (low, high) = (5.0_f64.max(bin_hz), 0.5 * sample_rate_hz);
    let mut out = Spectrum::default();
    if high <= low {
        return out;
    }
    let ratio = (high / low).ln();
    let mut best = vec![Real::NEG_INFINITY; SPECTRUM_BUCKETS];
    for k in 1..=len / 2 {
        let f = k as Real * bin_hz;
        if f < low || f > high {
            continue;
        }
        let b = (((f / low).ln() / ratio) * SPECTRUM_BUCKETS as Real) as usize;
        let b = b.min(SPECTRUM_BUCKETS - 1);
        let amplitude = 2.0 * (re[k] * re[k] + im[k] * im[k]).sqrt() / window_sum;
        let db = 20.0 * (amplitude / metrics::VELOCITY_REFERENCE_M_S).log10();
        let db = if db.is_finite() {
            db.max(SPECTRUM_FLOOR_DB)
        } else {
            SPECTRUM_FLOOR_DB
        };
        best[b] = best[b].max(db);
    }
    for (b, &db) in best.iter().enumerate() {
        if db.is_finite() {
            out.frequency_hz
                .push(low * ((b as Real + 0.5) / SPECTRUM_BUCKETS as Real * ratio).exp());
            out.level_db.push(db);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_on_a_bin_shows_its_amplitude_at_its_frequency() {
        let fs = 20_000.0;
        let n = 20_000;
        // 1 µm/s at 100 Hz: 60 dB re 1 nm/s.
        let x: Vec<Real> = (0..n)
            .map(|i| 1e-6 * (TAU * 100.0 * i as Real / fs).sin())
            .collect();
        let s = amplitude_spectrum_db(&x, fs);
        let (k, peak) = s
            .level_db
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, v)| (k, *v))
            .expect("bins");
        assert!(
            (s.frequency_hz[k] / 100.0 - 1.0).abs() < 0.02,
            "{}",
            s.frequency_hz[k]
        );
        // Zero padding puts the tone between bins: within the Hann scalloping loss (1.4 dB).
        assert!(peak < 60.01 && peak > 58.5, "{peak}");
    }

    #[test]
    fn min_max_decimation_keeps_every_peak() {
        let mut x = vec![0.0; 10_001];
        x[1234] = 5.0;
        x[9999] = -3.0;
        let (lo, hi) = decimate_min_max(&x, 100);
        assert_eq!(lo.len(), 100);
        assert_eq!(hi.iter().copied().fold(Real::MIN, Real::max), 5.0);
        assert_eq!(lo.iter().copied().fold(Real::MAX, Real::min), -3.0);
    }

    #[test]
    fn eq15_grows_towards_resonance() {
        let a = forced_amplitude(1.0, 6.5e-3, 0.317, 413.0, 150.0, 0.0).predicted_amplitude_rad;
        let b = forced_amplitude(1.0, 6.5e-3, 0.317, 413.0, 350.0, 0.0).predicted_amplitude_rad;
        assert!((a - 6.5e-3 / (0.317 * (1.0 - (150.0f64 / 413.0).powi(2)))).abs() < 1e-15);
        assert!(b > 2.0 * a);
    }
}
