//! A drive scheme and a motor that cannot work together are refused at load: a drive
//! declares the shape of its waveform (`DriveScheme::shape`), a motor says which shapes it
//! reads (`MotorModel::accepts`, given the drive's `WaveformTraits`), and stage validation refuses a pair that does not fit
//! with exit status 2, naming both plugins and the key path.
//!
//! By physics: the resonant plate's tones drive resonant modes whose response is the sine
//! at the tone's frequency, so it would ignore a sawtooth's shape (it used to, and ran with
//! the slider at rest): refused. The inertia stack follows its voltage whatever its shape
//! (`Waveform::mode_forces`): a sine is a voltage it reads, as symmetric a push forward as
//! back, so it moves the element but gives no stick-slip ratchet. Accepted.

use crate::common;
use crate::inertia_support::stage_open_loop;
use resodrive::core::{
    AxisState, Electrode, ModeDirection, Real, Tone, WaveShape, Waveform, WaveformTraits,
};
use resodrive::drive::DriveScheme;
use resodrive::motor::{Contacts, CycleInput, MotorModel, ResonantPlate, TravelLimits};
use resodrive::plugins::inertia_drive::Sawtooth;

/// The sawtooth table of `plugins/inertia-drive` (its keys), as a `--set` value.
const SAWTOOTH: &str = "x.drive={type=\"sawtooth\",frequency_hz=2000.0,rise_fraction=0.9,peak_voltage_v=100.0,rated_voltage_v=100.0}";

fn assert_refused(out: &std::process::Output, key_path: &str) -> String {
    let message = common::stderr(out);
    assert_eq!(out.status.code(), Some(2), "{message}");
    for name in ["`sawtooth`", "`resonant_plate`", key_path, "sine"] {
        assert!(message.contains(name), "`{name}` not in: {message}");
    }
    message
}

#[test]
fn sawtooth_drive_on_the_resonant_plate_is_refused() {
    let stage = common::piline_stage();
    for command in ["check", "run"] {
        let out = common::resodrive([command, stage.to_str().unwrap(), "--set", SAWTOOTH]);
        let message = assert_refused(&out, "axis[0].drive");
        assert!(message.contains("--set"), "names the override: {message}");
        assert!(
            common::stdout(&out).is_empty(),
            "{command}: nothing on standard output"
        );
    }
}

#[test]
fn sawtooth_drive_in_a_stage_file_is_refused_at_its_line() {
    let text = std::fs::read_to_string(common::piline_stage()).unwrap();
    let table = "[axis.drive]\ntype = \"dsdf\"\n";
    assert!(text.contains(table), "the preset's drive table");
    let text = text.replace(
        table,
        "[axis.drive]\ntype = \"sawtooth\"\nfrequency_hz = 2000.0\nrise_fraction = 0.9\n\
         peak_voltage_v = 100.0\nrated_voltage_v = 100.0\n#",
    );
    let dir = std::env::temp_dir().join(format!("resodrive-waveshape-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plate-sawtooth.toml");
    std::fs::write(&path, &text).unwrap();
    let out = common::resodrive(["check", path.to_str().unwrap()]);
    let message = assert_refused(&out, "axis[0].drive");
    let line = text
        .lines()
        .position(|l| l.starts_with("[axis.drive]"))
        .unwrap()
        + 1;
    assert!(
        message.starts_with(&format!("error: {}:{line}:", path.display())),
        "names the file and the drive table's line {line}: {message}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_plate_reads_sines_only_and_the_stack_every_shape() {
    resodrive::link_plugins();
    let plate = ResonantPlate::default();
    let saw = WaveShape::Sawtooth { rise_fraction: 0.9 };
    let one = |shape| WaveformTraits {
        shape,
        both_electrodes: false,
    };
    let both = |shape| WaveformTraits {
        shape,
        both_electrodes: true,
    };
    assert!(plate.accepts(&one(WaveShape::Sine)) && plate.accepts(&both(WaveShape::Sine)));
    assert!(!plate.accepts(&one(saw)));
    let stack = stage_open_loop(2000.0).motor;
    assert!(stack.accepts(&one(WaveShape::Sine)) && stack.accepts(&one(saw)));
    assert!(!stack.accepts(&both(WaveShape::Sine)));
    assert_eq!(Sawtooth::new(2000.0, 0.9).shape(), saw);
}

#[test]
fn a_sine_drive_on_the_inertia_stage_is_accepted() {
    let stage = common::workspace_root().join("stages/inertia-linear.toml");
    let out = common::resodrive([
        "check",
        stage.to_str().unwrap(),
        "--set",
        "x.drive={type=\"single_source\",f1_hz=2000.0}",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
}

/// Slider displacement and mean |element velocity| of the stage file's inertia axis driven
/// open loop for `cycles` servo cycles by one 2 kHz tone of full amplitude in `shape`.
fn drive_stack(shape: WaveShape, cycles: u64) -> (Real, Real) {
    let rig = stage_open_loop(2000.0);
    let mut motor = rig.motor.clone();
    motor.reset(0);
    let (mut friction, mut guide) = (rig.friction.clone(), rig.guide.clone());
    let mut w = Waveform::silent();
    w.electrode = Electrode::Forward;
    w.shape = shape;
    w.push(Tone {
        amplitude_n: motor.max_amplitude_n(),
        frequency_hz: 2000.0,
        phase_rad: 0.0,
        mode: ModeDirection::TANGENTIAL,
    });
    let mut state = AxisState::default();
    let mut element = 0.0;
    for k in 0..cycles {
        let out = motor.integrate_cycle(
            &CycleInput {
                clock: rig.clock,
                cycle: k,
                moving_mass_kg: rig.slider_mass_kg,
                external_force_n: 0.0,
                guide_normal_load_n: 0.0,
                travel: TravelLimits::UNLIMITED,
            },
            &w,
            &mut state,
            Contacts {
                drive: friction.as_mut(),
                guide: guide.as_mut(),
            },
            &mut (),
        );
        element += out.channels[0].abs();
    }
    (state.position_m, element / cycles as Real)
}

/// The stack reads a sine: its element moves as much as under the sawtooth, but a symmetric
/// push gives no ratchet, so over 20 periods the slider goes nowhere next to the
/// sawtooth's steps.
#[test]
fn the_inertia_stack_reads_a_sine_as_a_symmetric_push() {
    let cycles = 200; // 20 periods of 2 kHz at 20 kHz
    let (x_saw, e_saw) = drive_stack(WaveShape::Sawtooth { rise_fraction: 0.9 }, cycles);
    let (x_sine, e_sine) = drive_stack(WaveShape::Sine, cycles);
    assert!(x_saw > 1e-7, "the sawtooth steps: {x_saw:e} m");
    assert!(
        e_sine > 0.3 * e_saw,
        "the element follows the sine: {e_sine:e} against {e_saw:e} m/s"
    );
    assert!(
        x_sine.abs() < 0.05 * x_saw,
        "no ratchet under a sine: {x_sine:e} m against {x_saw:e} m"
    );
}
