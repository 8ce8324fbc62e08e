//! The DSDF drive loaded from a stage snippet: the beat envelope of w_x peaks at the start of
//! every servo cycle over 1 s (20 000 cycles at 20 kHz), f2 − f1 equals the servo rate
//! exactly, an unsynchronized f2 is refused (and drifts when allowed), the modulation depth
//! fades to a single-source drive at high effort.

use resodrive::drive::{
    DriveScheme, Electrode, ModeDirection, ServoClock, Waveform, envelope_x_n, envelope_y_n,
    relative_phase_rad,
};
use resodrive::plugins::dsdf::Dsdf;
use resodrive::plugins::single_source::SingleSource;

const A_MAX_N: f64 = 20.0;

fn clock() -> ServoClock {
    ServoClock::new(20e3, 256)
}

fn load(toml_text: &str) -> Box<dyn DriveScheme> {
    resodrive::link_plugins();
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"))
}

fn amplitudes(w: &Waveform) -> (f64, f64) {
    let [t1, t2] = w.tones() else {
        panic!("DSDF emits two tones, got {:?}", w.tones())
    };
    (t1.amplitude_n, t2.amplitude_n)
}

#[test]
fn envelope_peaks_at_every_cycle_start_for_one_second() {
    let clock = clock();
    let mut drive = load("type = \"dsdf\"\nf1_hz = 156000.0\n");
    drive.validate(&clock).expect("synchronized by default");
    let period = clock.servo_period_s();
    let cycles = (1.0 / period).round() as u64; // 1 s
    assert_eq!(cycles, 20_000);
    let samples = 50;
    let mut worst_beat_phase: f64 = 0.0;
    let mut phases = None;
    for k in 0..cycles {
        // Low efforts (below the fade), varying from cycle to cycle.
        let effort = 0.05 + 0.4 * ((k % 11) as f64 / 11.0);
        let w = drive.waveform(effort, k, &clock, A_MAX_N);
        let (a1, a2) = amplitudes(&w);
        assert!(
            (a2 - a1).abs() <= 1e-12 * a1,
            "full depth at low effort: {a1} {a2}"
        );
        let [t1, t2] = w.tones() else { unreachable!() };
        // Tone phases refer to t = 0: the same in every cycle (phase continuity).
        let these = (t1.phase_rad, t2.phase_rad, t1.frequency_hz, t2.frequency_hz);
        assert_eq!(*phases.get_or_insert(these), these, "cycle {k}");

        let t_k = clock.cycle_start_s(k);
        let beat = relative_phase_rad(t1, t2, t_k);
        worst_beat_phase = worst_beat_phase.max(beat.abs());
        // f2 = fl(f1 + f_servo) and t_k = fl(k/f_servo) round; that moves the beat phase by
        // < 2π·(ulp(f2)·t + k·2⁻⁵³) ≈ 2e-10 rad within 1 s.
        assert!(beat.abs() < 1e-9, "cycle {k}: beat phase {beat} rad at t_k");
        let peak = envelope_x_n(&w, t_k);
        assert!(
            (peak - (a1 + a2)).abs() <= 1e-12 * (a1 + a2),
            "cycle {k}: envelope {peak} vs {}",
            a1 + a2
        );
        // ... and it is the maximum over the cycle, the minimum |a1 − a2| sits mid-cycle.
        for j in 1..samples {
            let t = t_k + period * j as f64 / samples as f64;
            assert!(
                envelope_x_n(&w, t) < peak,
                "cycle {k}: envelope at sample {j} not below the cycle-start peak"
            );
        }
        let middle = envelope_x_n(&w, t_k + period / 2.0);
        assert!(
            middle <= (a1 - a2).abs() + 1e-9 * a1,
            "cycle {k}: mid-cycle envelope {middle}"
        );
        // Only the oblique tone moves the tip normally: w_y has no beat.
        assert!((envelope_y_n(&w, t_k + period / 3.0) - a1).abs() <= 1e-12 * a1);
    }
    println!("worst beat phase at a cycle start over 1 s: {worst_beat_phase:e} rad");
}

#[test]
fn frequencies_are_exactly_synchronized() {
    let clock = clock();
    let d = Dsdf::new(155_321.125);
    assert_eq!(d.f2_hz(&clock), 155_321.125 + 20e3);
    let mut drive = load("type = \"dsdf\"\nf1_hz = 155321.125\nf2_hz = 175321.125\n");
    drive
        .validate(&clock)
        .expect("f2 = f1 + f_servo given explicitly");
    let w = drive.waveform(0.1, 0, &clock, A_MAX_N);
    let [t1, t2] = w.tones() else { panic!() };
    assert_eq!(t2.frequency_hz - t1.frequency_hz, clock.servo_rate_hz);
    assert_eq!(t1.mode, ModeDirection::OBLIQUE);
    assert_eq!(t2.mode, ModeDirection::TANGENTIAL);
    assert_eq!(drive.max_frequency_hz(&clock), 175_321.125);
    // At another servo rate the default f2 follows the clock.
    let clock_10k = ServoClock::new(10e3, 256);
    let w = load("type = \"dsdf\"\nf1_hz = 156000.0\n").waveform(0.1, 0, &clock_10k, A_MAX_N);
    assert_eq!(w.tones()[1].frequency_hz, 166e3);
}

#[test]
fn unsynchronized_second_frequency_is_refused_naming_the_required_value() {
    let clock = clock();
    let drive = load("type = \"dsdf\"\nf1_hz = 156000.0\nf2_hz = 176500.0\n");
    let err = drive
        .validate(&clock)
        .expect_err("f2 − f1 = 20.5 kHz ≠ 20 kHz");
    assert_eq!(err.key, "f2_hz");
    assert!(err.message.contains("176000 Hz"), "{}", err.message);
    assert!(
        err.message.contains("allow_unsynchronized"),
        "{}",
        err.message
    );
    // A mistuning of 1e-6 Hz is still a mistuning (relative 5e-11 of f_servo).
    let drive = load("type = \"dsdf\"\nf1_hz = 156000.0\nf2_hz = 176000.000001\n");
    assert_eq!(drive.validate(&clock).expect_err("mistuned").key, "f2_hz");
    // The same drive at a servo rate that matches is fine.
    let drive = load("type = \"dsdf\"\nf1_hz = 156000.0\nf2_hz = 176500.0\n");
    drive
        .validate(&ServoClock::new(20.5e3, 256))
        .expect("synchronized at 20.5 kHz");
}

#[test]
fn allowed_unsynchronized_drive_drifts() {
    // Allowed on request; the envelope peak then walks through the cycle at f2 − f1 − f_servo
    // (here 1 Hz: a quarter turn of beat phase after 0.25 s), which is why it is refused.
    let clock = clock();
    let mut drive =
        load("type = \"dsdf\"\nf1_hz = 156000.0\nf2_hz = 176001.0\nallow_unsynchronized = true\n");
    drive.validate(&clock).expect("allowed");
    let k = 5_000; // t = 0.25 s
    let w = drive.waveform(0.2, k, &clock, A_MAX_N);
    let [t1, t2] = w.tones() else { panic!() };
    let beat = relative_phase_rad(t1, t2, clock.cycle_start_s(k));
    assert!(
        (beat - std::f64::consts::FRAC_PI_2).abs() < 1e-6,
        "beat phase {beat}"
    );
    let (a1, a2) = amplitudes(&w);
    let at_start = envelope_x_n(&w, clock.cycle_start_s(k));
    assert!(
        at_start < 0.75 * (a1 + a2),
        "envelope {at_start} no longer peaks at t_k"
    );
}

#[test]
fn modulation_depth_fades_to_single_source() {
    let clock = clock();
    let mut drive = load(
        "type = \"dsdf\"\nf1_hz = 156000.0\nmodulation_depth = 0.8\n\
         depth_fade_start_effort = 0.3\ndepth_fade_end_effort = 0.6\n",
    );
    drive.validate(&clock).unwrap();
    let mut single = SingleSource::new(156e3);
    for (effort, depth) in [
        (0.1, 0.8),
        (-0.3, 0.8),
        (0.45, 0.4),
        (-0.55, 0.8 / 6.0),
        (0.6, 0.0),
        (-0.9, 0.0),
        (1.0, 0.0),
    ] {
        let w = drive.waveform(effort, 3, &clock, A_MAX_N);
        let (a1, a2) = amplitudes(&w);
        assert!(
            (a1 - f64::abs(effort) * A_MAX_N).abs() < 1e-12,
            "a1 at u = {effort}"
        );
        assert!(
            (a2 - depth * a1).abs() < 1e-12,
            "u = {effort}: a2/a1 = {} expected {depth}",
            a2 / a1
        );
        // Above the fade end the x force is the single-source one at every instant.
        if depth == 0.0 {
            let s = single.waveform(effort, 3, &clock, A_MAX_N);
            assert_eq!(s.electrode, w.electrode);
            for j in 0..64 {
                let t = clock.cycle_start_s(3) + j as f64 * 3.1e-7;
                let (wx, wy) = resodrive::drive::mode_forces_at(&w, t);
                let (sx, sy) = resodrive::drive::mode_forces_at(&s, t);
                assert!((wx - sx).abs() < 1e-12 && (wy - sy).abs() < 1e-12);
            }
        }
    }
    // Smoothstep: same ends, same midpoint, zero slope at the ends.
    let smooth = load(
        "type = \"dsdf\"\nf1_hz = 156000.0\ndepth_fade_start_effort = 0.3\n\
         depth_fade_end_effort = 0.6\ndepth_fade_shape = \"smoothstep\"\n",
    );
    let mut smooth = smooth;
    let ratio = |d: &mut Box<dyn DriveScheme>, u: f64| {
        let (a1, a2) = amplitudes(&d.waveform(u, 0, &clock, A_MAX_N));
        a2 / a1
    };
    assert!((ratio(&mut smooth, 0.45) - 0.5).abs() < 1e-12);
    assert!(1.0 - ratio(&mut smooth, 0.301) < 1e-4, "flat start");
    assert!(ratio(&mut smooth, 0.599) < 1e-4, "flat end");
}

#[test]
fn electrode_follows_the_sign_of_the_effort() {
    let clock = clock();
    let mut drive = load("type = \"dsdf\"\nf1_hz = 156000.0\n");
    assert_eq!(
        drive.waveform(0.0, 0, &clock, A_MAX_N).electrode,
        Electrode::Forward
    );
    assert_eq!(
        drive.waveform(0.2, 0, &clock, A_MAX_N).electrode,
        Electrode::Forward
    );
    assert_eq!(
        drive.waveform(-0.2, 0, &clock, A_MAX_N).electrode,
        Electrode::Reverse
    );
    let w = drive.waveform(f64::NAN, 0, &clock, A_MAX_N);
    assert_eq!(amplitudes(&w), (0.0, 0.0));
}

#[test]
fn bad_keys_are_refused() {
    let clock = clock();
    resodrive::link_plugins();
    let unknown =
        toml::from_str::<Box<dyn DriveScheme>>("type = \"dsdf\"\nf1_hz = 156000.0\nf3_hz = 1.0\n");
    let message = unknown.expect_err("unknown key").to_string();
    assert!(message.contains("f3_hz"), "{message}");
    for (text, key) in [
        ("f1_hz = -156000.0", "f1_hz"),
        (
            "f1_hz = 156000.0\nmodulation_depth = 1.5",
            "modulation_depth",
        ),
        (
            "f1_hz = 156000.0\ndepth_fade_start_effort = 0.7\ndepth_fade_end_effort = 0.6",
            "depth_fade_end_effort",
        ),
        (
            "f1_hz = 156000.0\nf2_hz = nan\nallow_unsynchronized = true",
            "f2_hz",
        ),
    ] {
        let drive = load(&format!("type = \"dsdf\"\n{text}\n"));
        assert_eq!(drive.validate(&clock).expect_err(text).key, key);
    }
}
