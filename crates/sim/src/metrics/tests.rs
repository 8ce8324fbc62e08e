use super::spectrum::fft;
use super::*;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

const FS: Real = 20_000.0; // the servo rate [Hz]

fn sine(frequency_hz: Real, amplitude: Real, phase: Real, samples: usize) -> Vec<Real> {
    (0..samples)
        .map(|i| amplitude * (TAU * frequency_hz * i as Real / FS + phase).sin())
        .collect()
}

fn db_re_1nm_s(rms_m_s: Real) -> Real {
    20.0 * (rms_m_s / 1e-9).log10()
}

#[test]
fn following_error_skips_the_settle_time() {
    let errors = [10.0, -10.0, 1.0, -2.0, 2.0];
    let stats = following_error(&errors, 2);
    assert_eq!(stats.max_abs_m, 2.0);
    assert!((stats.rms_m - 3.0f64.sqrt()).abs() < 1e-15);
    assert_eq!(following_error(&errors, 0).max_abs_m, 10.0);
    assert_eq!(following_error(&errors, 5), ErrorStats::default());
    assert_eq!(following_error(&errors, 99), ErrorStats::default());
    let nm = ErrorStats {
        max_abs_m: 2e-9,
        rms_m: 1e-9,
    };
    assert!((nm.max_abs_nm() - 2.0).abs() < 1e-12 && (nm.rms_nm() - 1.0).abs() < 1e-12);
}

#[test]
fn reversal_error_looks_only_around_reversals() {
    // 1 s at 1 kHz; errors of 5 nm within 10 ms of the reversals at 0.25 and 0.75 s,
    // 1 nm elsewhere; one outlier of 100 nm far from both.
    let times: Vec<Real> = (0..1000).map(|i| i as Real * 1e-3).collect();
    let errors: Vec<Real> = times
        .iter()
        .map(|&t| {
            if (t - 0.25).abs() <= 0.0101 || (t - 0.75).abs() <= 0.0101 {
                5e-9
            } else if (t - 0.5).abs() < 1e-9 {
                100e-9
            } else {
                1e-9
            }
        })
        .collect();
    let around = reversal_error(&times, &errors, &[0.75, 0.25], 0.01);
    assert!((around.max_abs_m - 5e-9).abs() < 1e-21);
    assert!((around.rms_m - 5e-9).abs() < 1e-21);
    // A wider window takes in 1 nm samples too, and overlapping windows count once.
    // ±49.5 ms: 99 samples around each reversal, 21 of them at 5 nm.
    let wide = reversal_error(&times, &errors, &[0.25, 0.25, 0.75], 0.0495);
    let expected_rms = ((2.0 * 21.0 * 25.0 + 2.0 * 78.0 * 1.0) / 198.0f64).sqrt() * 1e-9;
    assert!(
        (wide.rms_m - expected_rms).abs() < 1e-3 * expected_rms,
        "{wide:?} vs {expected_rms}"
    );
    // A window around 0.5 s sees the outlier.
    assert!((reversal_error(&times, &errors, &[0.5], 0.001).max_abs_m - 100e-9).abs() < 1e-21);
    assert_eq!(
        reversal_error(&times, &errors, &[], 0.01),
        ErrorStats::default()
    );
}

#[test]
fn mean_velocity_is_the_least_squares_slope() {
    let v = 2.5e-5; // 0.025 mm/s
    let positions: Vec<Real> = (0..20_000)
        .map(|i| {
            let t = i as Real / FS;
            1e-3 + v * t + 3e-9 * (TAU * 37.0 * t).sin()
        })
        .collect();
    let measured = mean_velocity(&positions, 1.0 / FS, 2000);
    assert!((measured - v).abs() < 1e-3 * v, "{measured}");
    // Exact for a straight line, even after a transient.
    let mut line: Vec<Real> = (0..1000).map(|i| -4e-6 + 1e-6 * i as Real / FS).collect();
    line[0] = 1.0;
    assert!((mean_velocity(&line, 1.0 / FS, 1) - 1e-6).abs() < 1e-14);
    assert_eq!(mean_velocity(&line[..1], 1.0 / FS, 0), 0.0);
}

#[test]
fn velocity_ripple_counts_slow_variation_not_servo_scale_jitter() {
    // v(t) = v0 (1 + ε sin 2π·10 Hz t) plus a 5 kHz position jitter whose velocity
    // amplitude (2π·5 kHz·2 nm = 63 µm/s) dwarfs v0 = 10 µm/s.
    let (v0, eps, f_slow) = (1e-5, 0.2, 10.0);
    let positions: Vec<Real> = (0..40_000)
        .map(|i| {
            let t = i as Real / FS;
            v0 * t - v0 * eps / (TAU * f_slow) * (TAU * f_slow * t).cos()
                + 2e-9 * (TAU * 5000.0 * t).sin()
        })
        .collect();
    let ripple = velocity_ripple(&positions, 1.0 / FS, 0, VELOCITY_RIPPLE_WINDOW_S);
    // σ = ε v0 / √2 (the 1 ms average attenuates 10 Hz by sinc(0.01) ≈ 0.9998), mean |v| = v0.
    let expected = eps / 2.0f64.sqrt();
    assert!(
        (ripple - expected).abs() < 0.01 * expected,
        "ripple {ripple}, expected {expected}"
    );
    // Without the window the jitter dominates (σ ≈ 40 µm/s against mean |v| ≈ 36 µm/s).
    assert!(velocity_ripple(&positions, 1.0 / FS, 0, 0.0) > 5.0 * expected);
    // Uniform motion has no ripple; a stationary axis neither.
    let uniform: Vec<Real> = (0..4000).map(|i| 1e-3 + 1e-4 * i as Real / FS).collect();
    assert!(velocity_ripple(&uniform, 1.0 / FS, 0, VELOCITY_RIPPLE_WINDOW_S) < 1e-6);
    assert_eq!(velocity_ripple(&[3e-3; 100], 1.0 / FS, 0, 1e-3), 0.0);
    assert_eq!(velocity_ripple(&uniform[..20], 1.0 / FS, 0, 1e-3), 0.0);
}

#[test]
fn a_weighting_matches_the_iec_61672_table() {
    // IEC 61672-1 Table 3: nominal A-weightings [dB] (given to 0.1 dB) at the exact
    // base-ten frequencies 1000 · 10^(n/10) Hz (nominal 20, 31.5, 100, 250, 1k, 2k, 4k,
    // 10k, 16k).
    for (n, a) in [
        (-17, -50.5),
        (-15, -39.4),
        (-10, -19.1),
        (-6, -8.6),
        (0, 0.0),
        (3, 1.2),
        (6, 1.0),
        (10, -2.5),
        (12, -6.6),
    ] {
        let f = 1000.0 * 10f64.powf(n as Real / 10.0);
        let weighting = a_weighting_db(f);
        assert!(
            (weighting - a).abs() <= 0.05 + 1e-9,
            "A({f} Hz) = {weighting}, table {a}"
        );
    }
    assert_eq!(a_weighting_db(1000.0), 0.0);
}

#[test]
fn a_weighted_level_of_a_1_khz_sine_is_its_velocity_level() {
    let rms = 1e-6; // 1 µm/s → 60 dB re 1 nm/s
    for phase in [0.0, 0.7] {
        let signal = sine(1000.0, rms * 2.0f64.sqrt(), phase, 20_000);
        let level = a_weighted_velocity_level_db(&signal, FS);
        assert!((level - db_re_1nm_s(rms)).abs() < 0.2, "level {level} dB");
    }
    // Off-bin frequency and length, with a DC offset (not in the band).
    let signal: Vec<Real> = sine(1000.37, rms * 2.0f64.sqrt(), 0.1, 12_345)
        .into_iter()
        .map(|v| v + 1e-3)
        .collect();
    let level = a_weighted_velocity_level_db(&signal, FS);
    let expected = db_re_1nm_s(rms) + a_weighting_db(1000.37);
    assert!(
        (level - expected).abs() < 0.2,
        "level {level} dB, expected {expected}"
    );
}

#[test]
fn a_weighted_level_attenuates_100_hz_by_19_db() {
    let rms = 1e-6;
    let signal = sine(100.0, rms * 2.0f64.sqrt(), 0.3, 40_000);
    let level = a_weighted_velocity_level_db(&signal, FS);
    let attenuation = db_re_1nm_s(rms) - level;
    assert!(
        (attenuation - 19.1).abs() < 0.2,
        "attenuation {attenuation} dB"
    );
}

#[test]
fn a_weighted_level_adds_powers_and_ignores_out_of_band() {
    let rms = 1e-6;
    let amp = rms * 2.0f64.sqrt();
    let one = sine(1000.0, amp, 0.0, 20_000);
    let two = sine(2000.0, amp, 1.0, 20_000);
    let both: Vec<Real> = one.iter().zip(&two).map(|(a, b)| a + b).collect();
    let gain_2k = 10f64.powf(a_weighting_db(2000.0) / 20.0);
    let expected = 10.0 * ((rms * rms * (1.0 + gain_2k * gain_2k)) / 1e-18).log10();
    let level = a_weighted_velocity_level_db(&both, FS);
    assert!((level - expected).abs() < 0.2, "{level} vs {expected}");
    // A 5 Hz tone 100× larger is outside the band: far below its own level.
    let slow = sine(5.0, 100.0 * amp, 0.0, 20_000);
    assert!(a_weighted_velocity_level_db(&slow, FS) < db_re_1nm_s(100.0 * rms) - 60.0);
    // Above Nyquist of a slower recording nothing is lost that is not there: a 1 kHz tone
    // at 8 kHz sampling reads the same.
    let slow_rate: Vec<Real> = (0..8000)
        .map(|i| amp * (TAU * 1000.0 * i as Real / 8000.0 + 0.2).sin())
        .collect();
    let level = a_weighted_velocity_level_db(&slow_rate, 8000.0);
    assert!((level - db_re_1nm_s(rms)).abs() < 0.2, "{level}");
}

#[test]
fn silent_signals_give_the_floor_never_nan() {
    for signal in [vec![], vec![0.0], vec![0.0; 1000], vec![2.5e-3; 1000]] {
        let level = a_weighted_velocity_level_db(&signal, FS);
        assert_eq!(level, NOISE_FLOOR_DB, "{} samples", signal.len());
        assert_eq!(
            dominant_frequency_rad_s(&signal, FS, DOMINANT_BAND_HZ),
            None
        );
    }
    assert_eq!(
        a_weighted_velocity_level_db(&sine(1000.0, 1e-20, 0.0, 2000), FS),
        NOISE_FLOOR_DB
    );
    assert_eq!(
        a_weighted_velocity_level_db(&sine(1000.0, 1.0, 0.0, 2000), 0.0),
        NOISE_FLOOR_DB
    );
    assert_eq!(
        a_weighted_velocity_level_db(&sine(10.0, 1.0, 0.0, 2000), 30.0),
        NOISE_FLOOR_DB
    );
}

#[test]
fn dominant_frequency_of_a_60_hz_sine() {
    let signal = sine(60.0, 1e-6, 0.4, 20_000);
    let omega = dominant_frequency_rad_s(&signal, FS, DOMINANT_BAND_HZ).unwrap();
    let expected = TAU * 60.0;
    assert!(
        (omega - expected).abs() < 0.005 * expected,
        "{omega} vs {expected}"
    );
    // Off-bin (bins are 0.5 Hz here) with a stronger tone outside the band.
    let signal: Vec<Real> = sine(23.87, 1.0, 0.0, 20_000)
        .iter()
        .zip(sine(3000.0, 5.0, 0.0, 20_000))
        .map(|(a, b)| a + b + 7.0)
        .collect();
    let omega = dominant_frequency_rad_s(&signal, FS, DOMINANT_BAND_HZ).unwrap();
    let expected = TAU * 23.87;
    assert!(
        (omega - expected).abs() < 0.005 * expected,
        "{omega} vs {expected}"
    );
    // The 3 kHz tone is found when the band holds it.
    let omega = dominant_frequency_rad_s(&signal, FS, (2000.0, 5000.0)).unwrap();
    assert!((omega - TAU * 3000.0).abs() < 1e-3 * TAU * 3000.0);
    // An empty or inverted band finds nothing.
    assert_eq!(dominant_frequency_rad_s(&signal, FS, (100.0, 50.0)), None);
}

#[test]
fn fft_matches_a_direct_dft() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let n = 64;
    let x_re: Vec<Real> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let x_im: Vec<Real> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let (mut re, mut im) = (x_re.clone(), x_im.clone());
    fft(&mut re, &mut im);
    for k in 0..n {
        let (mut sr, mut si) = (0.0, 0.0);
        for j in 0..n {
            let (s, c) = (-TAU * (j * k) as Real / n as Real).sin_cos();
            sr += x_re[j] * c - x_im[j] * s;
            si += x_re[j] * s + x_im[j] * c;
        }
        assert!(
            (re[k] - sr).abs() < 1e-12 && (im[k] - si).abs() < 1e-12,
            "bin {k}"
        );
    }
}

/// A synthetic stick-slip velocity: stuck (v = 0) for 40 % of each period, then a
/// half-sine slip pulse of peak `peak_m_s`.
fn stick_slip(frequency_hz: Real, peak_m_s: Real, seconds: Real) -> Vec<Real> {
    (0..(seconds * FS) as usize)
        .map(|i| {
            let phase = (i as Real / FS * frequency_hz).fract();
            if phase < 0.4 {
                0.0
            } else {
                peak_m_s * (PI * (phase - 0.4) / 0.6).sin()
            }
        })
        .collect()
}

#[test]
fn stick_slip_frequency_of_a_synthetic_stick_slip() {
    let velocities = stick_slip(37.0, 1e-4, 1.0);
    let omega = stick_slip_frequency_rad_s(&velocities, FS, 1e-6).unwrap();
    let expected = TAU * 37.0;
    assert!(
        (omega - expected).abs() < 1e-3 * expected,
        "{omega} vs {expected}"
    );
    // Paper-like: ω0 = 150 rad/s.
    let velocities = stick_slip(150.0 / TAU, 2e-4, 2.0);
    let omega = stick_slip_frequency_rad_s(&velocities, FS, 1e-5).unwrap();
    assert!((omega - 150.0).abs() < 0.15, "{omega}");
}

#[test]
fn no_stick_slip_when_never_or_always_stuck() {
    // Steady sliding with a ripple that stays above the threshold.
    let sliding: Vec<Real> = sine(50.0, 2e-5, 0.0, 20_000)
        .iter()
        .map(|v| 1e-4 + v)
        .collect();
    assert_eq!(stick_slip_frequency_rad_s(&sliding, FS, 1e-5), None);
    assert_eq!(stick_slip_frequency_rad_s(&[0.0; 1000], FS, 1e-6), None);
    // A single breakaway from rest (the start of a ramp).
    let ramp: Vec<Real> = (0..1000)
        .map(|i| if i < 100 { 0.0 } else { 1e-4 })
        .collect();
    assert_eq!(stick_slip_frequency_rad_s(&ramp, FS, 1e-6), None);
    assert_eq!(stick_slip_frequency_rad_s(&[], FS, 1e-6), None);
}

#[test]
fn contour_error_of_circles() {
    let (r, f, c) = (5e-4, 0.5, [1e-3, 2e-3]);
    let [xt, yt] = crate::trajectory::circle(r, f, c);
    let samples = 40_000;
    let mut cmd = (vec![], vec![], vec![], vec![]);
    for i in 0..samples {
        let t = i as Real / FS;
        let (x, y) = (xt.setpoint(t), yt.setpoint(t));
        cmd.0.push(x.position_m);
        cmd.1.push(y.position_m);
        cmd.2.push(x.velocity_m_s);
        cmd.3.push(y.velocity_m_s);
    }
    // Ideal tracking.
    let zeros = vec![0.0; samples];
    assert_eq!(
        contour_error(&zeros, &zeros, &cmd.2, &cmd.3, 0),
        ErrorStats::default()
    );
    let ideal = circle_contour_error(&cmd.0, &cmd.1, c, r, 0);
    assert!(ideal.max_abs_m < 1e-18, "{ideal:?}");
    // Radially outwards by 7 nm: both measures give 7 nm.
    let offset = 7e-9;
    let (mut ax, mut ay, mut ex, mut ey) = (vec![], vec![], vec![], vec![]);
    for i in 0..samples {
        let (dx, dy) = (cmd.0[i] - c[0], cmd.1[i] - c[1]);
        let norm = dx.hypot(dy);
        let (x, y) = (cmd.0[i] + offset * dx / norm, cmd.1[i] + offset * dy / norm);
        ax.push(x);
        ay.push(y);
        ex.push(cmd.0[i] - x);
        ey.push(cmd.1[i] - y);
    }
    for stats in [
        circle_contour_error(&ax, &ay, c, r, 0),
        contour_error(&ex, &ey, &cmd.2, &cmd.3, 0),
    ] {
        assert!((stats.max_abs_m - offset).abs() < 1e-15, "{stats:?}");
        assert!((stats.rms_m - offset).abs() < 1e-15, "{stats:?}");
    }
    // Lagging along the circle by 1 ms: on the path, so the circle measure is ~0, while
    // the following error is 2πfr·1 ms = 1.57 µm.
    let lag_s = 1e-3;
    let lagging: (Vec<Real>, Vec<Real>) = (0..samples)
        .map(|i| {
            let t = i as Real / FS - lag_s;
            (xt.setpoint(t).position_m, yt.setpoint(t).position_m)
        })
        .unzip();
    assert!(circle_contour_error(&lagging.0, &lagging.1, c, r, 0).max_abs_m < 1e-15);
    let lag_x: Vec<Real> = cmd.0.iter().zip(&lagging.0).map(|(a, b)| a - b).collect();
    let lag_y: Vec<Real> = cmd.1.iter().zip(&lagging.1).map(|(a, b)| a - b).collect();
    let following = (lag_x[0]).hypot(lag_y[0]);
    assert!((following - TAU * f * r * lag_s).abs() < 1e-3 * following);
    // The tangent version is second order: r(1 − cos α) with α = 2πf·1 ms.
    let alpha = TAU * f * lag_s;
    let tangent = contour_error(&lag_x, &lag_y, &cmd.2, &cmd.3, 0);
    assert!((tangent.max_abs_m - r * (1.0 - alpha.cos())).abs() < 1e-3 * r * alpha * alpha);
}

#[test]
fn contour_error_of_a_straight_line_ignores_lag() {
    // Command along (3, 4)/5; the axis lags 1 µm along the line and sits 2 nm to its side.
    let (ux, uy) = (0.6, 0.8);
    let (lag, side) = (1e-6, 2e-9);
    let ex = vec![lag * ux - side * uy; 10];
    let ey = vec![lag * uy + side * ux; 10];
    let stats = contour_error(&ex, &ey, &[ux * 1e-4; 10], &[uy * 1e-4; 10], 3);
    assert!((stats.max_abs_m - side).abs() < 1e-20, "{stats:?}");
    // At rest, the whole error counts.
    let stats = contour_error(&ex, &ey, &[0.0; 10], &[0.0; 10], 0);
    assert!((stats.max_abs_m - lag.hypot(side)).abs() < 1e-20);
}

#[test]
fn resample_linear_upsamples_20_to_48_khz() {
    // A straight line is reproduced exactly.
    let line: Vec<Real> = (0..2001).map(|i| 3.0 * i as Real).collect();
    let out = resample_linear(&line, 20_000.0, 48_000.0);
    assert_eq!(out.len(), 4801); // 0.1 s and the endpoint
    for (j, &y) in out.iter().enumerate() {
        let t = j as Real / 48_000.0;
        assert!((y - 3.0 * 20_000.0 * t).abs() < 1e-9, "sample {j}");
    }
    // A 200 Hz sine survives to the interpolation error (ωT)²/8 ≈ 0.2 %.
    let signal = sine(200.0, 1.0, 0.0, 20_000);
    let out = resample_linear(&signal, FS, 48_000.0);
    let worst = out
        .iter()
        .enumerate()
        .map(|(j, y)| (y - (TAU * 200.0 * j as Real / 48_000.0).sin()).abs())
        .fold(0.0, Real::max);
    assert!(worst < 0.002, "{worst}");
    assert_eq!(resample_linear(&signal, FS, FS), signal);
    assert!(resample_linear(&signal, 0.0, FS).is_empty());
    assert!(resample_linear(&[], FS, 48_000.0).is_empty());
    assert_eq!(resample_linear(&[4.0], FS, 48_000.0), vec![4.0]);
}

/// A random walk with bursts of rest (so stick-slip onsets occur) and a 180 Hz tone.
fn random_motion(seed: u64, samples: usize) -> (Vec<Real>, Vec<Real>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut position = rng.random_range(-1e-3..1e-3);
    let mut positions = Vec::with_capacity(samples);
    let mut velocities = Vec::with_capacity(samples);
    for i in 0..samples {
        let moving = (i / 97) % 3 != 0;
        let v = if moving {
            1e-4 * (1.0 + 0.3 * (TAU * 180.0 * i as Real / FS).sin())
                + rng.random_range(-2e-5..2e-5)
        } else {
            0.0
        };
        position += v / FS;
        positions.push(position);
        velocities.push(v);
    }
    (positions, velocities)
}

fn relative(a: Real, b: Real) -> Real {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn streaming_metrics_match_their_slice_references() {
    for seed in 0..24u64 {
        let samples = [3, 25, 400, 5000, 20_000][seed as usize % 5] + seed as usize;
        let (positions, velocities) = random_motion(seed, samples);
        let errors: Vec<Real> = velocities.iter().map(|v| v * 1e-3 - 2e-8).collect();
        let settle = (seed as usize * 7) % (samples / 2 + 1);
        let period = 1.0 / FS;
        let tail = |x: &[Real]| x[settle..].to_vec();

        let mut error = RunningErrorStats::default();
        let mut slope = StreamingSlope::default();
        let mut ripple = StreamingRipple::new(period, VELOCITY_RIPPLE_WINDOW_S);
        let mut stick = StreamingStickSlip::new(1e-8);
        let mut noise = StreamingSpectrum::new(FS);
        for k in settle..samples {
            error.push(errors[k]);
            slope.push(positions[k]);
            ripple.push(positions[k]);
            stick.push(velocities[k]);
            noise.push(velocities[k]);
        }
        let what = format!("seed {seed}, {samples} samples, settle {settle}");
        // Bit-identical where the reference is a single pass in the same order.
        assert_eq!(error.stats(), following_error(&errors, settle), "{what}");
        assert_eq!(
            stick.frequency_rad_s(FS),
            stick_slip_frequency_rad_s(&tail(&velocities), FS, 1e-8),
            "{what}"
        );
        assert_eq!(
            noise.level_db(),
            a_weighted_velocity_level_db(&tail(&velocities), FS),
            "{what}"
        );
        assert_eq!(
            noise.dominant_rad_s(DOMINANT_BAND_HZ),
            dominant_frequency_rad_s(&tail(&velocities), FS, DOMINANT_BAND_HZ),
            "{what}"
        );
        // Welford's one-pass update against two passes: equal to rounding.
        let reference = mean_velocity(&positions, period, settle);
        assert!(
            relative(slope.slope(period), reference) < 1e-9,
            "{what}: {} vs {reference}",
            slope.slope(period)
        );
        let reference = velocity_ripple(&positions, period, settle, VELOCITY_RIPPLE_WINDOW_S);
        assert!(
            relative(ripple.ripple(), reference) < 1e-9,
            "{what}: {} vs {reference}",
            ripple.ripple()
        );
    }
}

#[test]
fn streaming_reversal_error_matches_its_reference() {
    for seed in 0..8u64 {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let times: Vec<Real> = (0..3000).map(|i| i as Real / 1000.0).collect();
        let errors: Vec<Real> = times
            .iter()
            .map(|_| rng.random_range(-1e-8..1e-8))
            .collect();
        let reversals: Vec<Real> = (0..5).map(|_| rng.random_range(-0.1..3.1)).collect();
        let window = rng.random_range(0.0..0.2);
        let mut streaming = StreamingReversalError::new(&reversals, window);
        for (&t, &e) in times.iter().zip(&errors) {
            streaming.push(t, e);
        }
        assert_eq!(
            streaming.stats(),
            reversal_error(&times, &errors, &reversals, window),
            "seed {seed}"
        );
    }
}

#[test]
fn welch_spectrum_of_a_long_signal_keeps_the_level_and_the_peak() {
    // 10 s of a 1 kHz tone of 1 µm/s RMS plus a weaker 60 Hz one and white noise: far more
    // than one segment, so the Welch average is used; the memory is one segment's.
    let samples = 200_000;
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let signal: Vec<Real> = (0..samples)
        .map(|i| {
            let t = i as Real / FS;
            1e-6 * 2f64.sqrt() * (TAU * 1000.0 * t).sin()
                + 3e-7 * (TAU * 60.0 * t).sin()
                + rng.random_range(-1e-8..1e-8)
        })
        .collect();
    let mut welch = StreamingSpectrum::new(FS);
    signal.iter().for_each(|&v| welch.push(v));
    let whole = a_weighted_velocity_level_db(&signal, FS);
    assert!(
        (welch.level_db() - whole).abs() < 0.05,
        "Welch {} dB, whole signal {whole} dB",
        welch.level_db()
    );
    assert!((welch.level_db() - db_re_1nm_s(1e-6)).abs() < 0.1);
    // The band 5–200 Hz holds only the 60 Hz tone; found within a tenth of a bin.
    let peak = welch.dominant_rad_s((5.0, 200.0)).expect("a peak") / TAU;
    assert!(
        (peak - 60.0).abs() < 0.1 * FS / (2 * WELCH_SEGMENT_SAMPLES) as Real,
        "{peak} Hz"
    );
    // A short segment shows the Welch path on a small signal too; silent stays at the floor.
    let mut short = StreamingSpectrum::with_segment(FS, 256);
    (0..10_000).for_each(|_| short.push(0.0));
    assert_eq!(short.level_db(), NOISE_FLOOR_DB);
    assert_eq!(short.dominant_rad_s(DOMINANT_BAND_HZ), None);
}
