//! The `resonant_plate` table: typetag deserialization, defaults (Table I), validation that
//! names the key, and the figures `inspect` prints.

use resodrive::core::{Real, ServoClock};
use resodrive::friction::Coulomb;
use resodrive::motor::{ContactKind, MotorModel, NormalLoad, ResonantPlate};

fn load(toml_text: &str) -> Result<Box<dyn MotorModel>, String> {
    resodrive::link_plugins();
    toml::from_str::<Box<dyn MotorModel>>(toml_text).map_err(|e| e.to_string())
}

fn clock() -> ServoClock {
    ServoClock::new(20_000.0, 256)
}

fn figure(motor: &dyn MotorModel, key: &str) -> Real {
    let law = Coulomb::new(0.3, 0.2, 0.0);
    motor
        .figures(0.3, &law)
        .into_iter()
        .find(|f| f.key == key)
        .map(|f| f.value)
        .unwrap_or(Real::NAN)
}

#[test]
fn every_key_loads_and_round_trips() {
    let text = r#"
        type = "resonant_plate"
        preload_n = 10.0
        max_amplitude_n = 20.0
        normal_load = "signed"
        contact = "tip"
        vibrator_length_m = 0.025
        vibrator_width_m = 0.011
        cog_distance_m = 0.012
        vibrator_mass_kg = 0.009
        side_spring_force_n = 30.0
        side_spring_lever_m = 0.00396
        preload_lever_m = 0.00396
        rocking_damping_ratio = 0.02
        texture_amplitude = 0.05
        texture_wavelength_m = 50e-6
        scatter = 0.02
        scatter_length_m = 100e-6
        direction_asymmetry = 0.1
        tip_compliance_m_per_n = 3e-8
        ellipse_phase_rad = -0.3
        contact_stiffness_n_per_m = 2e7
        contact_damping_n_s_per_m = 1.0
        body_damping_ratio = 0.1
        [modes.oblique]
        resonance_hz = 155000.0
        q = 50.0
        [modes.tangential]
        q = 30.0
    "#;
    let motor = load(text).expect("loads");
    motor.validate(&clock()).expect("valid");
    let json = serde_json::to_string(&motor).expect("serializes");
    let back: Box<dyn MotorModel> = serde_json::from_str(&json).expect("reloads");
    assert_eq!(serde_json::to_string(&back).expect("serializes"), json);
    assert!(
        json.contains(r#""type":"resonant_plate""#) && json.contains(r#""contact":"tip""#),
        "{json}"
    );
}

#[test]
fn defaults_are_table_one() {
    let motor = load(r#"type = "resonant_plate""#).expect("loads");
    motor.validate(&clock()).expect("valid");
    let plate = ResonantPlate::default();
    assert_eq!(plate.preload_n, 10.0);
    assert_eq!(plate.normal_load, NormalLoad::Rectified);
    assert_eq!(plate.contact, ContactKind::Lumped);
    assert!((figure(motor.as_ref(), "omega_n_rad_s") / 413.0 - 1.0).abs() < 0.01);
    assert!((figure(motor.as_ref(), "moment_of_inertia_kg_m2") / 1.86e-6 - 1.0).abs() < 0.01);
    assert_eq!(figure(motor.as_ref(), "preload_n"), 10.0);
    assert_eq!(
        figure(motor.as_ref(), "max_amplitude_n"),
        motor.max_amplitude_n()
    );
}

#[test]
fn figures_follow_eqs_2_4_and_7() {
    let motor = load(r#"type = "resonant_plate""#).expect("loads");
    let (mu_s, mu_d, f_p, m) = (0.3, 0.2, 10.0, 0.3);
    assert_eq!(figure(motor.as_ref(), "mu_static"), mu_s);
    assert_eq!(figure(motor.as_ref(), "mu_dynamic"), mu_d);
    assert!(
        (figure(motor.as_ref(), "breakaway_force_n") - 2.0 * f_p * mu_s / (1.0 + mu_s)).abs()
            < 1e-12
    );
    let eq7 = 2.0 * f_p * (mu_s - mu_d) / ((1.0 + mu_s) * m);
    assert!((figure(motor.as_ref(), "breakaway_acceleration_m_s2") - eq7).abs() < 1e-12);
    assert!(
        (figure(motor.as_ref(), "rocking_stiffness_n_m_per_rad") - 2.0 * (30.0 + 10.0) * 3.96e-3)
            .abs()
            < 1e-12
    );
}

#[test]
fn unknown_keys_and_values_are_refused() {
    let err = load("type = \"resonant_plate\"\npreload = 10.0").expect_err("unknown key");
    assert!(err.contains("preload"), "{err}");
    let err = load("type = \"resonant_plate\"\n[modes.oblique]\nQ = 3.0").expect_err("unknown key");
    assert!(err.contains('Q'), "{err}");
    let err = load("type = \"resonant_plate\"\nnormal_load = \"half\"").expect_err("bad variant");
    assert!(err.contains("rectified") && err.contains("signed"), "{err}");
}

#[test]
fn validation_names_the_key() {
    let cases = [
        ("preload_n = -10.0", "preload_n"),
        ("vibrator_mass_kg = nan", "vibrator_mass_kg"),
        ("max_amplitude_n = inf", "max_amplitude_n"),
        ("rocking_damping_ratio = -0.1", "rocking_damping_ratio"),
        (
            "side_spring_lever_m = 0.0\npreload_lever_m = 0.0",
            "side_spring_lever_m",
        ),
        ("texture_wavelength_m = 0.0", "texture_wavelength_m"),
        ("direction_asymmetry = 1.5", "direction_asymmetry"),
        ("scatter = -0.1", "scatter"),
        ("[modes.oblique]\nq = -1.0", "modes.oblique.q"),
        (
            "[modes.tangential]\nresonance_hz = -5.0",
            "modes.tangential.resonance_hz",
        ),
        (
            "[modes.oblique]\nresonance_hz = 1e6\nq = 10.0",
            "modes.oblique.resonance_hz",
        ),
        (
            "contact = \"tip\"\ncontact_stiffness_n_per_m = 1e12",
            "contact_stiffness_n_per_m",
        ),
        (
            "contact = \"tip\"\ncontact_stiffness_n_per_m = -1.0",
            "contact_stiffness_n_per_m",
        ),
    ];
    for (body, key) in cases {
        let motor = load(&format!("type = \"resonant_plate\"\n{body}")).expect("parses");
        let err = motor.validate(&clock()).expect_err(body);
        assert_eq!(err.key, key, "{body}: {err}");
    }
    // Q = 0 is allowed (ideal).
    let motor = load("type = \"resonant_plate\"\n[modes.oblique]\nq = 0.0").expect("parses");
    motor.validate(&clock()).expect("Q = 0 is the ideal mode");
}
