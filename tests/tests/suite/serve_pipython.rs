//! PI's own PIPython (PyPI `pipython`, installed by `tools/test`) drives `resodrive serve`
//! on the XY stage through its pure-Python socket gateway (tests/python/serve_pipython.py:
//! `*IDN?`, `pitools.startup` with FRF, MOV of two axes and `waitontarget`, error 7 beyond
//! travel, error 2 for an unknown command, the data recorder). Then the following error
//! PIPython's data recorder reads back from slow moves under each drive (switched by `SPA`)
//! is checked against what `resodrive run` says for the same velocity, acceleration and
//! measuring window. Missing PIPython fails the test, never skips it.

use crate::common::{binary, python, resodrive_json, workspace_root};

/// Velocity [mm/s] and distance [mm] of the slow moves: 0.01 mm/s, where `resodrive run`
/// shows the two drives apart on this stage, and 0.025 mm/s, the figure.
const MOVES: [(f64, f64); 2] = [(0.01, 0.003), (0.025, 0.008)];

#[test]
fn pipython_drives_the_virtual_c867_and_its_recorder_sees_what_run_sees() {
    let script = workspace_root().join("tests/python/serve_pipython.py");
    let stage = workspace_root().join("stages/u781-xy.toml");
    let moves: Vec<String> = MOVES.iter().map(|(v, d)| format!("{v}:{d}")).collect();
    let out = python()
        .arg(&script)
        .arg(binary())
        .arg(&stage)
        .args(&moves)
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run python3 ({e}): `tools/test` makes a venv with pipython")
        });
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        out.status.code(),
        Some(3),
        "PIPython is missing: run the tests with `tools/test`, which installs the pinned \
         pipython of tools/requirements-test.txt. python said: {stderr}"
    );
    assert!(out.status.success(), "serve_pipython.py failed: {stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value =
        serde_json::from_str(stdout.trim().lines().last().unwrap_or(""))
            .unwrap_or_else(|e| panic!("{e}: {stdout}"));
    assert_eq!(report["pipython"], "2.11.0.6", "{report}");
    let moves = report["moves"].as_array().expect("moves");
    assert_eq!(moves.len(), MOVES.len());
    for m in moves {
        let v = m["velocity_mm_s"].as_f64().unwrap();
        let accel = m["acceleration_mm_s2"].as_f64().unwrap();
        let end = m["cruise_end_s"].as_f64().unwrap();
        let start = m["cruise_start_s"].as_f64().unwrap();
        let mut recorded = Vec::new();
        let mut simulated = Vec::new();
        for drive in ["single_source", "dsdf"] {
            // `run` ramps from rest at the same acceleration and measures over the same
            // window: from 20 ms after the ramp to where the recorded move starts braking.
            let run = resodrive_json([
                "run",
                stage.to_str().unwrap(),
                "--velocity-mm-s",
                &v.to_string(),
                "--acceleration-mm-s2",
                &accel.to_string(),
                "--duration-s",
                &end.to_string(),
                "--settle-s",
                &start.to_string(),
                "--drive",
                drive,
                "--json",
            ]);
            let run_rms = run["axes"]["x"]["rms_error_nm"].as_f64().expect("rms");
            let rec_rms = m["drives"][drive]["rms_error_nm"]
                .as_f64()
                .expect("recorded rms");
            assert!(
                rec_rms <= 2.0 * run_rms + 0.3 && rec_rms >= 0.5 * run_rms - 0.3,
                "{drive} at {v} mm/s: recorded RMS following error {rec_rms:.3} nm, \
                 `resodrive run` {run_rms:.3} nm"
            );
            recorded.push(rec_rms);
            simulated.push(run_rms);
        }
        // Where `run` tells the drives apart (a factor ≥ 2), the recording does too.
        let run_ratio = simulated[1] / simulated[0];
        let rec_ratio = recorded[1] / recorded[0];
        if run_ratio >= 2.0 {
            assert!(
                rec_ratio >= 1.5,
                "{v} mm/s: dsdf/single_source {rec_ratio} recorded, {run_ratio} run"
            );
        } else if run_ratio <= 0.5 {
            assert!(
                rec_ratio <= 1.0 / 1.5,
                "{v} mm/s: dsdf/single_source {rec_ratio} recorded, {run_ratio} run"
            );
        }
        eprintln!(
            "{v} mm/s: recorded RMS following error single_source {:.3} nm, dsdf {:.3} nm; run {:.3} / {:.3} nm",
            recorded[0], recorded[1], simulated[0], simulated[1]
        );
    }
}
