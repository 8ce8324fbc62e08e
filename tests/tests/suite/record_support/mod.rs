//! A synthetic two-axis run for the record tests: deterministic frames, no simulator.
#![allow(dead_code)]

use resodrive::core::{
    AxisFrame, Electrode, ModeDirection, Real, Signals, SubstepFrame, Tone, TraceSink, Waveform,
};
use resodrive::motor::ResonantPlate;
use resodrive::record::{KinematicChain, McapConfig, McapSink, RunInfo};
use std::f64::consts::TAU;
use std::io::Cursor;

/// Servo period of the synthetic run [s] (20 kHz).
pub const SERVO_PERIOD_S: Real = 50e-6;
/// Substeps per servo cycle and axis in the synthetic run.
pub const SUBSTEPS_PER_CYCLE: usize = 10;
/// Frequency of the synthetic vibrator noise [Hz].
pub const NOISE_HZ: Real = 1000.0;
/// Amplitude of the synthetic vibrator noise [m/s].
pub const NOISE_M_S: Real = 2e-3;

/// The motor channels of both synthetic axes: the resonant plate's.
pub const SIGNALS: &Signals = ResonantPlate::SIGNALS;

/// The axes' names and motor channels, for the CSV sink.
pub const XY_AXES: [(&str, &Signals); 2] = [("x", SIGNALS), ("y", SIGNALS)];

/// The XY stack: x on the base, y on the x carriage 20 mm up, payload 5 mm above y, both
/// axes with the resonant plate's channels.
pub fn xy_chain() -> KinematicChain {
    let mut chain = KinematicChain::stacked(
        &[
            ("x", [1.0, 0.0, 0.0], [0.0, 0.0, 0.01]),
            ("y", [0.0, 1.0, 0.0], [0.0, 0.0, 0.02]),
        ],
        [0.0, 0.0, 0.005],
    );
    for axis in &mut chain.axes {
        axis.signals = SIGNALS;
    }
    chain
}

/// The run description stored in the metadata record.
pub fn run_info(seed: u64) -> RunInfo {
    RunInfo {
        stage_toml: "[stage]\nname = \"synthetic xy\"\n".into(),
        command_line: "resodrive run stages/xy.toml --mcap out.mcap".into(),
        version: "0.1.0".into(),
        seed,
    }
}

/// Absolute time at the end of servo cycle `cycle` [s].
pub fn cycle_end_s(cycle: u64) -> Real {
    (cycle + 1) as Real * SERVO_PERIOD_S
}

/// What axis `axis` did in cycle `cycle`: smooth made-up signals, one or two tones.
pub fn frame(cycle: u64, axis: usize) -> AxisFrame {
    let t = cycle_end_s(cycle);
    let phase = axis as Real;
    let command_m = 1e-3 * (TAU * 5.0 * t + phase).sin();
    let encoder_m = command_m - 2e-8 * (TAU * 40.0 * t).cos();
    let effort = (0.8 * (TAU * 7.0 * t + phase).sin()).clamp(-1.0, 1.0);
    let mut waveform = Waveform::silent();
    waveform.push(Tone {
        amplitude_n: 20.0 * effort.abs(),
        frequency_hz: 155e3,
        phase_rad: 0.0,
        mode: ModeDirection::OBLIQUE,
    });
    if axis == 1 {
        waveform.push(Tone {
            amplitude_n: 5.0,
            frequency_hz: 310e3 + cycle as Real,
            phase_rad: 0.0,
            mode: ModeDirection::TANGENTIAL,
        });
    }
    waveform.electrode = if effort >= 0.0 {
        Electrode::Forward
    } else {
        Electrode::Reverse
    };
    AxisFrame {
        command_m,
        command_velocity_m_s: 1e-3 * TAU * 5.0 * (TAU * 5.0 * t + phase).cos(),
        position_m: encoder_m + 1e-9,
        encoder_m,
        error_m: command_m - encoder_m,
        velocity_m_s: 3e-2 * (TAU * 5.0 * t).cos(),
        effort,
        waveform,
        normal_load_n: 30.0 + 0.1 * effort,
        friction_n: 3.0 * effort,
        guide_friction_n: -0.05 * effort.signum(),
        signals: SIGNALS,
        // The rocking angle and the tip velocity (the noise signal).
        channels: [
            1e-6 * (TAU * 900.0 * t).sin(),
            NOISE_M_S * (TAU * NOISE_HZ * t + phase).sin(),
            0.0,
            0.0,
        ],
    }
}

/// Substep `j` of cycle `cycle` of axis `axis`.
pub fn substep(cycle: u64, axis: usize, j: usize) -> SubstepFrame {
    let t = cycle as Real * SERVO_PERIOD_S
        + (j + 1) as Real * SERVO_PERIOD_S / SUBSTEPS_PER_CYCLE as Real;
    SubstepFrame {
        t_s: t,
        position_m: 1e-3 * (TAU * 5.0 * t + axis as Real).sin(),
        velocity_m_s: 1e-2,
        acceleration_m_s2: -0.5,
        drive_force_n: 2.0 * (TAU * 155e3 * t).sin(),
        normal_load_n: 30.0,
        friction_n: 1.5,
        guide_friction_n: 0.01,
        channels: [1e-6, 0.0, 0.0, 0.0],
    }
}

/// Drives `sink` like the engine would: substeps (if wanted) then the servo call, per cycle.
pub fn drive<S: TraceSink>(sink: &mut S, cycles: u64, axes: usize) {
    let mut frames = vec![AxisFrame::default(); axes];
    for cycle in 0..cycles {
        if sink.wants_substeps() {
            for (axis, _) in frames.iter().enumerate() {
                for j in 0..SUBSTEPS_PER_CYCLE {
                    sink.substep(axis, &substep(cycle, axis, j));
                }
            }
        }
        for (axis, f) in frames.iter_mut().enumerate() {
            *f = frame(cycle, axis);
        }
        sink.servo(cycle, cycle_end_s(cycle), &frames);
    }
}

/// The metrics the synthetic run ends with.
pub fn metrics() -> serde_json::Value {
    serde_json::json!({"rms_error_m": 1.5e-8, "settled": true, "axes": ["x", "y"]})
}

/// A whole synthetic XY run as MCAP bytes.
pub fn mcap_bytes(cycles: u64, config: &McapConfig, seed: u64) -> Vec<u8> {
    let mut sink = McapSink::new(
        Cursor::new(Vec::new()),
        &run_info(seed),
        &xy_chain(),
        config,
    )
    .expect("sink opens");
    drive(&mut sink, cycles, 2);
    sink.finish(&metrics()).expect("sink closes").into_inner()
}

/// A file path under Cargo's per-target scratch directory, unique per test.
pub fn scratch_path(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("record");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(format!("{}-{name}", std::process::id()))
}
