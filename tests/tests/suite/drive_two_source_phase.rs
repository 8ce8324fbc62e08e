//! The `two_source_phase` drive (both electrodes at f1, effort → phase difference and
//! magnitude balance): it loads from a stage file and through `--set`; it reverses without
//! an electrode switch (the same electrode and tone layout for every effort); its push,
//! measured as `resodrive inspect` measures it (`resodrive::sim::push`), is continuous and
//! monotonic in effort over [−1, 1] on the PILine preset and reverses with the effort; runs
//! are deterministic; bad keys exit 2 naming them.

use crate::common;
use resodrive::drive::{DriveScheme, Electrode, ModeDirection, ServoClock};
use resodrive::sim::push::{PushProbe, push_at, push_curve};
use resodrive::sim::stack::static_load;
use resodrive::sim::stage::load_stage;
use serde_json::Value;
use std::f64::consts::PI;

const A_MAX_N: f64 = 20.0;

fn two_source_stage() -> std::path::PathBuf {
    common::workspace_root().join("stages/piline-two-source.toml")
}

/// A fresh scratch directory for this process and `tag`.
fn scratch(tag: &str) -> std::path::PathBuf {
    let dir =
        std::env::temp_dir().join(format!("resodrive-two-source-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

fn drive(toml_text: &str) -> Box<dyn DriveScheme> {
    resodrive::link_plugins();
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("{toml_text}: {e}"))
}

/// `resodrive inspect STAGE --json --set SETS… EXTRA…` (the drive's name and figures per axis).
fn inspect(stage: &std::path::Path, sets: &[&str], extra: &[&str]) -> Value {
    let stage = stage.display().to_string();
    let mut args = vec!["inspect", stage.as_str(), "--json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend_from_slice(extra);
    common::resodrive_json(args)
}

#[test]
fn loads_from_a_stage_file_and_through_set() {
    let dir = scratch("figure");
    let svg = dir.join("push.svg");
    let svg_arg = format!("--push-figure={}", svg.display());
    let from_file = inspect(&two_source_stage(), &[], &[svg_arg.as_str()]);
    assert_eq!(from_file["axes"]["x"]["drive"], "two_source_phase");
    let figure = std::fs::read_to_string(&svg).expect("the push figure");
    assert!(
        figure.starts_with("<svg") && figure.contains("two_source_phase"),
        "an SVG naming the drive"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let from_set = inspect(
        &common::piline_stage(),
        &[
            "x.drive.type=two_source_phase",
            "x.drive.amplitude_balance=0.5",
        ],
        &[],
    );
    assert_eq!(from_set["axes"]["x"]["drive"], "two_source_phase");
    // The key set through --set reached the drive: a smaller balance gives less push at
    // full effort ((a_A − a_B)/π = 2β/(1 + β)·a_max/π: 2/3 of the β = 1 push).
    let push_at_full = |v: &Value| {
        let curve = v["axes"]["x"]["push_curve"]
            .as_array()
            .expect("a push curve");
        let last = curve.last().expect("points");
        assert_eq!(last["effort"], 1.0);
        last["push_n"].as_f64().expect("a number")
    };
    let (full, half) = (push_at_full(&from_file), push_at_full(&from_set));
    assert!(
        (half / full - 2.0 / 3.0).abs() < 1e-3,
        "β = 0.5 against β = 1 at u = 1: {half} N against {full} N"
    );
}

#[test]
fn reverses_without_an_electrode_switch() {
    let clock = ServoClock::new(20e3, 256);
    let mut d = drive("type = \"two_source_phase\"\nf1_hz = 156000.0\n");
    d.validate(&clock).expect("valid");
    assert!(d.drives_both_electrodes());
    let layout = |u: f64, d: &mut Box<dyn DriveScheme>| {
        let w = d.waveform(u, 17, &clock, A_MAX_N);
        let tones: Vec<_> = w
            .tones()
            .iter()
            .enumerate()
            .map(|(i, t)| (w.tone_electrode(i), t.frequency_hz, t.mode))
            .collect();
        (w.electrode, tones)
    };
    let reference = layout(0.5, &mut d);
    assert_eq!(
        reference,
        (
            Electrode::Forward,
            vec![
                (Electrode::Forward, 156e3, ModeDirection::OBLIQUE),
                (Electrode::Reverse, 156e3, ModeDirection::OBLIQUE),
            ]
        )
    );
    for i in 0..=400 {
        let u = -1.0 + i as f64 / 200.0;
        assert_eq!(layout(u, &mut d), reference, "u = {u}");
    }
    // And the slider does reverse: on the preset's motor the push from rest has the
    // effort's sign, with the same layout on both sides.
    let stage = load_stage(&two_source_stage(), &[]).expect("stage").config;
    let load = static_load(&stage, 0);
    let probe = PushProbe::default();
    let forward = push_at(&stage, 0, &load, 0.9, &probe);
    let backward = push_at(&stage, 0, &load, -0.9, &probe);
    assert!(
        forward.push_n > 0.0 && forward.displacement_m > 0.0,
        "{forward:?}"
    );
    assert!(
        backward.push_n < 0.0 && backward.displacement_m < 0.0,
        "{backward:?}"
    );
}

/// Push on a fine effort grid (Δu = 0.005) on the preset's motor: strictly increasing, odd,
/// and no step larger than the mapping's steepest slope allows. In the preset's contact
/// (`averaged`, `summed`, modes tuned to f1) the push is `(a_A − a_B)/π` with
/// `a_A − a_B = 2β a_max L(u) u/(1 + β)`, `L(u) = L0 + (1 − L0)|u|`, whose slope in u is at
/// most `2β a_max (2 − L0)/((1 + β)π)` (at |u| = 1): a step between neighbours is at most
/// that times Δu. 1 % on top for the settling residue of the measurement (≤ 1e-7·a_max per
/// cycle at the start of the window, ~1e-5 N against steps of ~1e-2 N).
#[test]
fn push_is_continuous_and_monotonic_in_effort() {
    for (beta, level) in [(1.0, 1.0), (0.5, 0.4)] {
        let sets = [
            "x.drive.type=two_source_phase".to_string(),
            format!("x.drive.amplitude_balance={beta}"),
            format!("x.drive.level_at_zero_effort={level}"),
        ];
        let stage = load_stage(&common::piline_stage(), &sets)
            .expect("stage")
            .config;
        let a_max = stage.axes[0].motor.max_amplitude_n();
        let load = static_load(&stage, 0);
        let n = 401;
        let du = 2.0 / (n - 1) as f64;
        let efforts: Vec<f64> = (0..n).map(|i| -1.0 + i as f64 * du).collect();
        let curve = push_curve(&stage, 0, &load, &efforts, &PushProbe::default());
        let slope = 2.0 * beta * a_max * (2.0 - level) / ((1.0 + beta) * PI);
        let bound = 1.01 * slope * du;
        for pair in curve.windows(2) {
            let step = pair[1].push_n - pair[0].push_n;
            assert!(
                step > 0.0,
                "β {beta}: push falls from u = {} to {}: {} → {} N",
                pair[0].effort,
                pair[1].effort,
                pair[0].push_n,
                pair[1].push_n
            );
            assert!(
                step <= bound,
                "β {beta}: jump of {step} N from u = {} (bound {bound} N)",
                pair[0].effort
            );
        }
        for (p, q) in curve.iter().zip(curve.iter().rev()) {
            assert!(
                (p.push_n + q.push_n).abs() <= 1e-9 * a_max,
                "β {beta}: not odd at u = {}: {} and {}",
                p.effort,
                p.push_n,
                q.push_n
            );
        }
        // It reaches the full single-electrode push at u = ±1 when β = 1.
        if beta == 1.0 {
            let full = curve.last().expect("points").push_n;
            assert!((full - a_max / PI).abs() < 1e-4 * a_max, "{full}");
        }
    }
}

#[test]
fn runs_are_deterministic() {
    let stage = two_source_stage().display().to_string();
    let dir = scratch("determinism");
    let csv = |name: &str| dir.join(name).display().to_string();
    let (first, second) = (csv("a.csv"), csv("b.csv"));
    for out in [&first, &second] {
        let o = common::resodrive([
            "run",
            stage.as_str(),
            "--velocity-mm-s",
            "0.025",
            "--duration-s",
            "0.05",
            "--settle-s",
            "0.02",
            "--csv",
            out.as_str(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    }
    let (a, b) = (
        std::fs::read(&first).expect("csv"),
        std::fs::read(&second).expect("csv"),
    );
    assert!(a.len() > 1000, "a trace was written");
    assert!(a == b, "two runs of the same stage and seed differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_keys_exit_2_naming_the_key() {
    let dir = scratch("bad-keys");
    let text = std::fs::read_to_string(two_source_stage()).expect("stage");
    let preset = common::piline_stage();
    std::fs::copy(&preset, dir.join("piline-single-axis.toml")).expect("copy preset");
    for (from, to, key, fragment) in [
        (
            "amplitude_balance = 1.0",
            "amplitude_balnce = 1.0",
            "axis[0].drive.amplitude_balnce",
            "`amplitude_balance`",
        ),
        (
            "phase_span_rad = 1.5707963267948966",
            "phase_span_rad = 2.0",
            "axis[0].drive.phase_span_rad",
            "[0, 1.5707963267948966]",
        ),
        (
            "level_at_zero_effort = 1.0",
            "level_at_zero_effort = -0.5",
            "axis[0].drive.level_at_zero_effort",
            "[0, 1]",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).expect("write");
        let o = common::check(&bad);
        let message = common::refused(&o, to);
        let line = text
            .lines()
            .position(|l| l.starts_with(from))
            .expect("the line")
            + 1;
        assert!(
            message.starts_with(&format!("error: {}:{line}:1: {key}: ", bad.display())),
            "{to}: {message}"
        );
        assert!(message.contains(fragment), "{to}: {message}");
    }
    // `check` of a stage with `--set`s, which must refuse it: its message.
    let refused_with = |stage: &std::path::Path, sets: &[&str]| {
        common::refused(&common::resodrive_with_sets("check", stage, sets), "")
    };
    // Through --set, on the preset retyped to this drive.
    let message = refused_with(
        &preset,
        &["x.drive.type=two_source_phase", "x.drive.phase_span_rad=-1"],
    );
    assert!(
        message.contains("--set x.drive.phase_span_rad=-1: axis[0].drive.phase_span_rad: "),
        "{message}"
    );
    // A motor that reads one electrode only refuses the drive, naming the drive table.
    let inertia = common::workspace_root().join("stages/inertia-linear.toml");
    let message = refused_with(
        &inertia,
        &["x.drive.type=two_source_phase", "x.drive.f1_hz=156000.0"],
    );
    assert!(
        message.contains("axis[0].drive: drive `two_source_phase` excites both electrodes"),
        "{message}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
