//! `resodrive run … --mcap F --wav W`, read by the official Python `mcap` reader (PyPI
//! `mcap`, installed by `.ci/run`) and Python's `wave` module: one `/resodrive/x/servo`
//! message per servo step, the `foxglove.FrameTransforms` on `/tf`, the metadata record with
//! stage, command line, version and seed. Missing python3 or `mcap` fails, never skips.

use crate::common::{python_message_total, read_with_python};
use crate::records_cli_support;

use records_cli_support::*;
use resodrive::record::McapConfig;

const DURATION_S: f64 = 0.05;
const SEED: &str = "7";

#[test]
fn python_reader_finds_every_servo_step_the_transforms_and_the_metadata() {
    let dir = scratch_dir("python");
    let mcap = dir.join("run.mcap");
    let wav = dir.join("run.wav");
    let out = run_in(
        &dir,
        &[
            "--duration-s",
            &DURATION_S.to_string(),
            "--mcap",
            "run.mcap",
            "--wav",
            "run.wav",
            "--seed",
            SEED,
        ],
    );
    assert_success(&out, "run --mcap --wav");
    let cycles = cycles_for(DURATION_S);
    assert_eq!(cycles, 1000, "0.05 s at the stage's 20 kHz");

    let summary = read_with_python(&mcap, &wav);
    let topics = &summary["topics"];
    let servo = &topics["/resodrive/x/servo"];
    assert_eq!(
        servo["count"], cycles,
        "one servo message per step: {servo}"
    );
    assert_eq!(
        servo["time_matches"], cycles,
        "log time = simulated time t_s in ns: {servo}"
    );
    assert_eq!(servo["in_order"], true);
    let period_ns = (1e9 / servo_rate_hz()).round() as u64;
    assert_eq!(
        servo["min_log_time_ns"], period_ns,
        "first frame at the end of cycle 0"
    );
    assert_eq!(servo["max_log_time_ns"], cycles * period_ns);

    let tf_every = u64::from(McapConfig::default().tf_every);
    assert_eq!(
        topics["/tf"]["count"],
        cycles.div_ceil(tf_every),
        "{topics}"
    );
    assert_eq!(
        summary["schemas"]["/tf"]["name"],
        "foxglove.FrameTransforms"
    );
    assert_eq!(summary["schemas"]["/tf"]["encoding"], "jsonschema");
    assert_eq!(
        summary["tf_children"],
        serde_json::json!(["base", "x_carriage"]),
        "the one-axis stage has a base and one carriage, no payload"
    );
    for (topic, schema) in summary["schemas"].as_object().expect("schemas") {
        assert_eq!(schema["encoding"], "jsonschema", "{topic}");
        assert_eq!(schema["message_encoding"], "json", "{topic}");
    }

    assert_eq!(topics["/resodrive/metrics"]["count"], 1);
    let metrics = &summary["metrics"];
    assert_eq!(metrics["servo_steps"], cycles, "{metrics}");
    assert_eq!(metrics["interrupted"], false);
    assert!(
        metrics.get("wall_s").is_none(),
        "no wall-clock time in the file: {metrics}"
    );

    assert_eq!(
        summary["metadata_keys"],
        serde_json::json!({"resodrive": ["command_line", "seed", "stage", "version"]})
    );
    let metadata = &summary["metadata"]["resodrive"];
    assert_eq!(summary["seed"], SEED);
    assert_eq!(
        metadata["stage"].as_str(),
        Some(std::fs::read_to_string(stage()).expect("stage").as_str()),
        "the stage file verbatim"
    );
    let command_line = metadata["command_line"].as_str().expect("command line");
    for part in ["run", "--mcap run.mcap", "--seed 7", "--duration-s 0.05"] {
        assert!(command_line.contains(part), "{part} in {command_line}");
    }
    assert_eq!(metadata["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(summary["chunk_compression"], serde_json::json!(["zstd"]));
    let total = python_message_total(topics);
    assert_eq!(summary["message_count"], total, "summary statistics");

    let wav = &summary["wav"];
    assert_eq!(wav["channels"], 1);
    assert_eq!(wav["sample_width_bytes"], 2);
    assert_eq!(wav["rate_hz"], 48_000);
    let frames = wav["frames"].as_f64().expect("frames");
    assert!(
        (frames / 48_000.0 - DURATION_S).abs() < 2.0 / servo_rate_hz(),
        "{frames} frames for {DURATION_S} s"
    );
    std::fs::remove_dir_all(&dir).ok();
}
