//! The `sawtooth` drive scheme: shape, inversion for negative effort, once-per-period latch.

use resodrive::core::{Electrode, ServoClock, WaveShape};
use resodrive::drive::DriveScheme;
use resodrive::plugins::inertia_drive::Sawtooth;

#[test]
fn negative_effort_inverts_the_wave() {
    let clock = ServoClock::new(20e3, 256);
    let mut fwd = Sawtooth::new(2000.0, 0.9);
    let mut back = fwd.clone();
    let w_f = fwd.waveform(0.4, 0, &clock, 37.5);
    let w_b = back.waveform(-0.4, 0, &clock, 37.5);
    assert_eq!(w_f.electrode, Electrode::Forward);
    assert_eq!(w_b.electrode, Electrode::Reverse);
    assert_eq!(w_f.shape, WaveShape::Sawtooth { rise_fraction: 0.9 });
    assert_eq!(w_f.tones()[0].amplitude_n, 0.4 * 37.5);
    for i in 0..1000 {
        let t = i as f64 * 1.37e-6;
        let (a, _) = w_f.mode_forces(t);
        let (b, _) = w_b.mode_forces(t);
        assert!((a + b).abs() < 1e-9, "t = {t}: {a} vs {b}");
    }
}

#[test]
fn effort_is_latched_once_per_period_mid_fall() {
    // 2 kHz at a 20 kHz servo: ten cycles per period; the fall's zero crossing is at
    // p = 1/2, i.e. t = 250 µs + n·500 µs, the start of cycles 5, 15, 25, ...
    let clock = ServoClock::new(20e3, 256);
    let mut drive = Sawtooth::new(2000.0, 0.9);
    let mut taken = Vec::new();
    let mut last = f64::NAN;
    for k in 0..40u64 {
        let effort = 0.01 * (k + 1) as f64;
        let w = drive.waveform(effort, k, &clock, 1.0);
        let a = w.tones()[0].amplitude_n;
        if a != last {
            taken.push(k);
            last = a;
        }
    }
    assert_eq!(taken, vec![0, 5, 15, 25, 35]);
    // Without the latch every cycle takes its effort.
    let mut every = Sawtooth::new(2000.0, 0.9);
    every.hold_per_period = false;
    let a: Vec<f64> = (0..3u64)
        .map(|k| every.waveform(0.1 * (k + 1) as f64, k, &clock, 1.0).tones()[0].amplitude_n)
        .collect();
    let expected: Vec<f64> = (0..3u64).map(|k| 0.1 * (k + 1) as f64).collect();
    assert_eq!(a, expected);
}

#[test]
fn substep_resolution_follows_the_fall() {
    let clock = ServoClock::new(20e3, 256);
    let drive = Sawtooth::new(5000.0, 0.9);
    // The fall lasts (1 − r)/f = 20 µs: a tone of 50 kHz for the 16-substeps rule.
    assert!((drive.max_frequency_hz(&clock) - 50_000.0).abs() < 1e-6);
    assert!(drive.validate(&clock).is_ok());
}
