//! Noise figures in the frequency domain (MODEL.md §3): the A-weighted velocity level and
//! the dominant low-frequency peak, on a Hann-windowed radix-2 FFT.

use resodrive_core::Real;
use std::f64::consts::TAU;

/// Reference velocity of velocity levels [m/s]: 1 nm/s (ISO 1683).
pub const VELOCITY_REFERENCE_M_S: Real = 1e-9;

/// What [`a_weighted_velocity_level_db`] returns for a silent signal [dB re 1 nm/s]
/// (−100 dB is 1e-14 m/s RMS, far below anything the simulator produces).
pub const NOISE_FLOOR_DB: Real = -100.0;

/// The audible band [Hz] (MODEL.md §3), limited above by the Nyquist frequency.
pub const AUDIBLE_BAND_HZ: (Real, Real) = (20.0, 20_000.0);

/// The IEC 61672-1 A-weighting [dB] at `frequency_hz` [Hz]: 0 dB at 1 kHz, −19.1 dB at
/// 100 Hz, −39.4 dB at 31.5 Hz, +1.0 dB at 4 kHz, −2.5 dB at 10 kHz. −inf at 0 Hz.
pub fn a_weighting_db(frequency_hz: Real) -> Real {
    20.0 * (a_weighting_gain(frequency_hz)).log10()
}

/// The A-weighting as an amplitude gain [1] (1 at 1 kHz).
fn a_weighting_gain(frequency_hz: Real) -> Real {
    a_weighting_response(frequency_hz) / a_weighting_response(1000.0)
}

/// R_A(f) of IEC 61672-1 (before the +2.0 dB normalization, done here by dividing by
/// R_A(1 kHz) so that 1 kHz is exactly 0 dB).
fn a_weighting_response(frequency_hz: Real) -> Real {
    // Pole frequencies of IEC 61672-1:2013, eq. (E.6)–(E.7) [Hz].
    const F1: Real = 20.598_997;
    const F2: Real = 107.652_65;
    const F3: Real = 737.862_23;
    const F4: Real = 12_194.217;
    let f2 = frequency_hz * frequency_hz;
    F4 * F4 * f2 * f2 / ((f2 + F1 * F1) * ((f2 + F2 * F2) * (f2 + F3 * F3)).sqrt() * (f2 + F4 * F4))
}

/// A-weighted velocity level [dB re 1 nm/s] of a velocity signal [m/s] sampled at
/// `sample_rate_hz` [Hz] (the vibrator tip velocity θ̇·l/2 at the servo rate, MODEL.md
/// §3), over the audible band 20 Hz – min(20 kHz, fs/2).
///
/// Computed in the frequency domain: remove the mean; Hann window; FFT (zero-padded to a
/// power of two M); mean square v²_A = Σ_k c_k A(f_k)² |X_k|² / (M Σ w_n²) over the bins
/// f_k = k fs / M inside the band, with c_k = 2 for the one-sided spectrum (1 at Nyquist)
/// and A the IEC 61672 weighting ([`a_weighting_db`]). The window normalization makes this
/// Parseval's RMS of the windowed signal, exact for a stationary signal. The level is
/// 10 log10(v²_A / v_ref²), v_ref = 1 nm/s; a sine of RMS v at 1 kHz gives
/// 20 log10(v / 1 nm/s).
///
/// Sampling caveat: content at or above fs/2 is not in the samples (it aliases). At the
/// 20 kHz servo rate, DSDF's servo-rate excitation, sampled at the same phase every
/// cycle, lands at DC and is removed with the mean. To count it, pass a signal sampled
/// faster (e.g. substep samples averaged down to 80 kHz; the band still ends at 20 kHz).
/// The FFT holds the whole signal: decimate multi-MHz substep records first.
///
/// Returns [`NOISE_FLOOR_DB`] (never NaN or −inf) for a silent signal, fewer than two
/// samples, a band that is empty at this sample rate (fs ≤ 40 Hz) or a level below the
/// floor.
pub fn a_weighted_velocity_level_db(signal_m_s: &[Real], sample_rate_hz: Real) -> Real {
    let Some(spectrum) = Spectrum::of(signal_m_s, sample_rate_hz, 1) else {
        return NOISE_FLOOR_DB;
    };
    level_db(a_weighted_mean_square(&spectrum, sample_rate_hz))
}

/// The A-weighted mean square [m²/s²] of the audible band of `spectrum` (the sum of
/// [`a_weighted_velocity_level_db`]).
pub(super) fn a_weighted_mean_square(spectrum: &Spectrum, sample_rate_hz: Real) -> Real {
    let high_hz = AUDIBLE_BAND_HZ.1.min(0.5 * sample_rate_hz);
    spectrum
        .bins_in(AUDIBLE_BAND_HZ.0, high_hz)
        .map(|k| {
            let gain = a_weighting_gain(spectrum.frequency_hz(k));
            spectrum.one_sided_power(k) * gain * gain
        })
        .sum::<Real>()
        / spectrum.power_normalization
}

/// The level [dB re 1 nm/s] of a mean square velocity [m²/s²], never below [`NOISE_FLOOR_DB`].
pub(super) fn level_db(mean_square: Real) -> Real {
    let level = 10.0 * (mean_square / (VELOCITY_REFERENCE_M_S * VELOCITY_REFERENCE_M_S)).log10();
    if level.is_finite() && level > NOISE_FLOOR_DB {
        level
    } else {
        NOISE_FLOOR_DB
    }
}

/// The strongest spectral peak of `signal` (any unit) sampled at `sample_rate_hz` [Hz]
/// within `band_hz` = (low, high) [Hz], as an angular frequency [rad/s]; `None` if the
/// signal is silent (constant) or has no peak in the band.
///
/// The mean is removed, the signal Hann-windowed and zero-padded to a power of two at
/// least twice its length; the peak is the largest local maximum of the power spectrum
/// among the bins inside the band, refined by fitting a parabola to the log power of the
/// peak bin and its two neighbours (error well under a tenth of a bin, fs/N, for a pure
/// tone). The band is cut at the Nyquist frequency. Use [`super::DOMINANT_BAND_HZ`]
/// (5–2000 Hz) for the paper's ω0 (eq. 15).
pub fn dominant_frequency_rad_s(
    signal: &[Real],
    sample_rate_hz: Real,
    band_hz: (Real, Real),
) -> Option<Real> {
    let spectrum = Spectrum::of(signal, sample_rate_hz, 2)?;
    spectral_peak_rad_s(&spectrum.power, spectrum.bin_hz, band_hz)
}

/// The peak of [`dominant_frequency_rad_s`] in a one-sided power spectrum `power` (bins
/// 0 ..= M/2, `bin_hz` [Hz] apart; any positive scale, e.g. a sum of periodograms).
pub(super) fn spectral_peak_rad_s(
    power: &[Real],
    bin_hz: Real,
    band_hz: (Real, Real),
) -> Option<Real> {
    let half = power.len().checked_sub(1)?;
    let (peak, peak_power) = bins_in(half, bin_hz, band_hz.0, band_hz.1)
        .filter(|&k| k > 0 && k < half)
        .map(|k| (k, power[k]))
        .filter(|&(k, p)| p > 0.0 && p >= power[k - 1] && p >= power[k + 1])
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    // Parabola through the log power of the three bins around the peak.
    let log = |p: Real| p.max(peak_power * 1e-300).ln();
    let (before, centre, after) = (log(power[peak - 1]), log(peak_power), log(power[peak + 1]));
    let curvature = before - 2.0 * centre + after;
    let offset = if curvature < 0.0 {
        (0.5 * (before - after) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Some(TAU * (peak as Real + offset) * bin_hz)
}

/// The one-sided power spectrum of a demeaned, Hann-windowed signal.
pub(super) struct Spectrum {
    /// |X_k|² for k = 0 ..= M/2.
    pub(super) power: Vec<Real>,
    /// Bin spacing fs / M [Hz].
    pub(super) bin_hz: Real,
    /// M Σ w_n²: divides a sum of one-sided powers into a mean square.
    power_normalization: Real,
}

impl Spectrum {
    /// `None` for fewer than two samples, a bad rate or a silent (constant) signal. The
    /// FFT length is the power of two ≥ `pad_factor` × the signal length.
    pub(super) fn of(signal: &[Real], sample_rate_hz: Real, pad_factor: usize) -> Option<Spectrum> {
        let n = signal.len();
        if n < 2 || !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return None;
        }
        let mean = signal.iter().sum::<Real>() / n as Real;
        let largest = signal.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
        let energy: Real = signal.iter().map(|x| (x - mean) * (x - mean)).sum();
        let rms = (energy / n as Real).sqrt();
        // Constant to rounding (a demeaned constant leaves ~1e-16 of it).
        if rms.is_nan() || rms <= 1e-12 * largest {
            return None;
        }
        let len = (n * pad_factor).next_power_of_two();
        let mut re = vec![0.0; len];
        let mut im = vec![0.0; len];
        let mut window_sq_sum = 0.0;
        let denom = (n - 1) as Real;
        for (i, (&x, slot)) in signal.iter().zip(re.iter_mut()).enumerate() {
            let w = 0.5 - 0.5 * (TAU * i as Real / denom).cos();
            window_sq_sum += w * w;
            *slot = (x - mean) * w;
        }
        fft(&mut re, &mut im);
        let power = re[..=len / 2]
            .iter()
            .zip(&im[..=len / 2])
            .map(|(r, i)| r * r + i * i)
            .collect();
        Some(Spectrum {
            power,
            bin_hz: sample_rate_hz / len as Real,
            power_normalization: len as Real * window_sq_sum,
        })
    }

    fn fft_len(&self) -> usize {
        2 * (self.power.len() - 1)
    }

    fn frequency_hz(&self, k: usize) -> Real {
        k as Real * self.bin_hz
    }

    /// Bins with frequency in [low, high] (within 0 ..= M/2).
    fn bins_in(&self, low_hz: Real, high_hz: Real) -> std::ops::Range<usize> {
        bins_in(self.power.len() - 1, self.bin_hz, low_hz, high_hz)
    }

    /// |X_k|² counted for both the positive and negative frequency (once at 0 and M/2).
    fn one_sided_power(&self, k: usize) -> Real {
        if k == 0 || k == self.fft_len() / 2 {
            self.power[k]
        } else {
            2.0 * self.power[k]
        }
    }
}

/// Bins with frequency in [low, high] among 0 ..= `half`, `bin_hz` [Hz] apart.
fn bins_in(half: usize, bin_hz: Real, low_hz: Real, high_hz: Real) -> std::ops::Range<usize> {
    let first = (low_hz / bin_hz).ceil().max(0.0);
    let last = (high_hz / bin_hz).floor().min(half as Real);
    // Also empty for NaN bounds (the comparison is false).
    if first <= last {
        first as usize..last as usize + 1
    } else {
        0..0
    }
}

/// In-place iterative radix-2 FFT, X_k = Σ x_n e^{−2πikn/N}, of the complex signal
/// `re + i·im` (any unit; the transform is in the same unit); N, the length of both slices,
/// must be a power of two. The one FFT of the workspace (the metrics and the reproduction's
/// figure spectra).
pub fn fft(re: &mut [Real], im: &mut [Real]) {
    let n = re.len();
    assert!(
        n.is_power_of_two() && im.len() == n,
        "fft needs two slices of one power-of-two length"
    );
    // Bit-reversal permutation.
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    // Twiddles e^{−2πik/N} computed directly (no recurrence error), shared by all stages.
    let twiddles: Vec<(Real, Real)> = (0..n / 2)
        .map(|k| {
            let (sin, cos) = (-TAU * k as Real / n as Real).sin_cos();
            (cos, sin)
        })
        .collect();
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        let half = len / 2;
        for start in (0..n).step_by(len) {
            for k in 0..half {
                let (wr, wi) = twiddles[k * stride];
                let (a, b) = (start + k, start + k + half);
                let tr = re[b] * wr - im[b] * wi;
                let ti = re[b] * wi + im[b] * wr;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}
