//! The single-source drive loaded from a stage snippet: electrode by the sign of the effort,
//! one oblique tone at f1 with amplitude |u|·a_max, phase from t = 0.

use resodrive::drive::{
    DriveScheme, Electrode, ModeDirection, ServoClock, envelope_x_n, mode_forces_at,
};

fn load(toml_text: &str) -> Box<dyn DriveScheme> {
    resodrive::link_plugins();
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"))
}

#[test]
fn electrode_sign_and_amplitude() {
    let clock = ServoClock::new(20e3, 256);
    let mut drive = load("type = \"single_source\"\nf1_hz = 158000.0\n");
    drive.validate(&clock).unwrap();
    assert_eq!(drive.max_frequency_hz(&clock), 158e3);
    let a_max = 25.0;
    for i in -20..=20 {
        let effort = i as f64 / 20.0;
        let w = drive.waveform(effort, (i + 120) as u64, &clock, a_max);
        let expected = if effort >= 0.0 {
            Electrode::Forward
        } else {
            Electrode::Reverse
        };
        assert_eq!(w.electrode, expected, "u = {effort}");
        let [tone] = w.tones() else {
            panic!("one tone expected")
        };
        assert_eq!(tone.mode, ModeDirection::OBLIQUE);
        assert_eq!(tone.frequency_hz, 158e3);
        assert!(
            (tone.amplitude_n - effort.abs() * a_max).abs() < 1e-12,
            "u = {effort}"
        );
        // Oblique: the same force along x and y; no beat, the envelope is a1 all cycle long.
        let t = clock.cycle_start_s((i + 120) as u64) + 1.3e-5;
        let (wx, wy) = mode_forces_at(&w, t);
        assert_eq!(wx, wy);
        assert!((envelope_x_n(&w, t) - tone.amplitude_n).abs() < 1e-12);
    }
    // Outside [−1, 1] the effort is clamped, NaN gives no drive.
    let w = drive.waveform(-3.0, 0, &clock, a_max);
    assert_eq!(
        (w.electrode, w.tones()[0].amplitude_n),
        (Electrode::Reverse, a_max)
    );
    assert_eq!(
        drive.waveform(f64::NAN, 0, &clock, a_max).tones()[0].amplitude_n,
        0.0
    );
}

#[test]
fn phase_is_relative_to_absolute_time() {
    let clock = ServoClock::new(20e3, 256);
    let mut drive = load("type = \"single_source\"\nf1_hz = 160000.0\nphase_rad = 0.5\n");
    let w = drive.waveform(0.5, 77, &clock, 10.0);
    // 160 kHz is 8 carrier periods per servo cycle: at every t_k the phase is φ again.
    let (wx, _) = mode_forces_at(&w, clock.cycle_start_s(77));
    assert!((wx - 5.0 * 0.5f64.sin()).abs() < 1e-9, "{wx}");
}

#[test]
fn bad_keys_are_refused() {
    let clock = ServoClock::new(20e3, 256);
    resodrive::link_plugins();
    let err = toml::from_str::<Box<dyn DriveScheme>>(
        "type = \"single_source\"\nf1_hz = 1.0\nf2_hz = 2.0\n",
    )
    .expect_err("unknown key");
    assert!(err.to_string().contains("f2_hz"), "{err}");
    let drive = load("type = \"single_source\"\nf1_hz = 0.0\n");
    assert_eq!(drive.validate(&clock).expect_err("f1 = 0").key, "f1_hz");
}
