//! The official Python `mcap` reader (PyPI `mcap`, installed by `.ci/run`) reads a trace: as
//! many `/servo` messages per axis as servo cycles, the FrameTransforms, the metadata. Python's
//! `wave` module reads the WAV. Missing python3 or `mcap` is a failure, never a skip.

use crate::common::{python_message_total, read_with_python};
use crate::record_support;

use record_support::*;
use resodrive::record::{McapConfig, McapSink, WavConfig, WavSink};

const CYCLES: u64 = 1200;

#[test]
fn python_mcap_reader_finds_every_servo_message_the_transforms_and_the_metadata() {
    let mcap_path = scratch_path("python.mcap");
    let wav_path = scratch_path("python.wav");
    let config = McapConfig {
        substep_every: 4,
        tf_every: 20,
        chunk_size_bytes: 64 * 1024,
        ..McapConfig::default()
    };
    let file = std::io::BufWriter::new(std::fs::File::create(&mcap_path).expect("create mcap"));
    let mut mcap = McapSink::new(file, &run_info(99), &xy_chain(), &config).expect("mcap sink");
    let mut wav = WavSink::new(&WavConfig {
        servo_rate_hz: 1.0 / SERVO_PERIOD_S,
        gain: Default::default(),
        axis: None,
        expected_cycles: 0,
    })
    .expect("wav sink");
    let mut both = (&mut mcap, &mut wav);
    drive(&mut both, CYCLES, 2);
    mcap.finish(&metrics()).expect("mcap closes");
    let report = wav
        .finish(std::fs::File::create(&wav_path).expect("create wav"))
        .expect("wav");

    let summary = read_with_python(&mcap_path, &wav_path);
    let topics = &summary["topics"];
    for axis in ["x", "y"] {
        let servo = &topics[format!("/resodrive/{axis}/servo")];
        assert_eq!(servo["count"], CYCLES, "{axis}: {servo}");
        assert_eq!(
            servo["time_matches"], CYCLES,
            "log time = simulated time: {servo}"
        );
        assert_eq!(servo["in_order"], true);
        assert_eq!(
            servo["max_log_time_ns"],
            resodrive::record::time_ns(cycle_end_s(CYCLES - 1))
        );
        let substep = &topics[format!("/resodrive/{axis}/substep")];
        assert_eq!(
            substep["count"],
            CYCLES * SUBSTEPS_PER_CYCLE as u64 / 4,
            "{substep}"
        );
        assert_eq!(substep["time_matches"], substep["count"]);
    }
    assert_eq!(topics["/tf"]["count"], CYCLES.div_ceil(20));
    assert_eq!(topics["/resodrive/metrics"]["count"], 1);
    assert_eq!(summary["metrics"], metrics());
    assert_eq!(
        summary["tf_children"],
        serde_json::json!(["base", "x_carriage", "y_carriage", "payload"])
    );

    let schemas = &summary["schemas"];
    assert_eq!(schemas["/tf"]["name"], "foxglove.FrameTransforms");
    assert_eq!(
        schemas["/resodrive/x/servo"]["name"],
        "resodrive.ServoFrame"
    );
    for (topic, schema) in schemas.as_object().expect("schemas") {
        assert_eq!(schema["encoding"], "jsonschema", "{topic}");
        assert_eq!(schema["message_encoding"], "json", "{topic}");
    }
    assert_eq!(
        summary["metadata_keys"],
        serde_json::json!({"resodrive": ["command_line", "seed", "stage", "version"]})
    );
    assert_eq!(summary["seed"], "99");
    assert_eq!(summary["chunk_compression"], serde_json::json!(["zstd"]));
    assert!(
        summary["chunk_count"].as_u64().is_some_and(|n| n > 1),
        "{}",
        summary["chunk_count"]
    );
    let total = python_message_total(topics);
    assert_eq!(
        summary["message_count"], total,
        "summary statistics agree with the data"
    );

    let wav = &summary["wav"];
    assert_eq!(wav["channels"], 1);
    assert_eq!(wav["sample_width_bytes"], 2);
    assert_eq!(wav["rate_hz"], 48_000);
    assert_eq!(wav["frames"], report.samples);

    std::fs::remove_file(&mcap_path).ok();
    std::fs::remove_file(&wav_path).ok();
}
