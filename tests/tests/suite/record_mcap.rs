//! Read-back of an MCAP trace with the `mcap` crate: channels, schemas, counts, contents,
//! metadata, summary and index; a dropped sink still leaves a valid file.

use crate::common;
use crate::record_support;

use record_support::*;
use resodrive::record::mcap::{self, MessageStream};
use resodrive::record::{METADATA_NAME, McapConfig, McapSink, ZSTD_LEVELS, time_ns};
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, SeekFrom, Write};

const CYCLES: u64 = 1000;

fn config() -> McapConfig {
    // Small chunks, so the file has several and the chunk index means something.
    McapConfig {
        substep_every: 5,
        tf_every: 20,
        chunk_size_bytes: 64 * 1024,
        ..McapConfig::default()
    }
}

/// The number after the first `"key":` following `anchor` in `json`, parsed exactly
/// (`str::parse` rounds correctly; serde_json's default float parser may be one ulp off).
fn number_after(json: &str, anchor: &str, key: &str) -> f64 {
    let start = json
        .find(anchor)
        .unwrap_or_else(|| panic!("{anchor} not in {json}"));
    let pattern = format!("\"{key}\":");
    let at = json[start..]
        .find(&pattern)
        .unwrap_or_else(|| panic!("{key} not after {anchor}"));
    let rest = &json[start + at + pattern.len()..];
    let end = rest.find([',', '}', ']']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("{key}: `{}`: {e}", &rest[..end]))
}

fn counts_by_topic(bytes: &[u8]) -> BTreeMap<String, u64> {
    let mut counts = BTreeMap::new();
    for message in MessageStream::new(bytes).expect("stream") {
        let message = message.expect("message");
        *counts.entry(message.channel.topic.clone()).or_insert(0) += 1;
    }
    counts
}

#[test]
fn every_channel_has_its_schema_and_message_count() {
    let bytes = mcap_bytes(CYCLES, &config(), 7);
    let summary = common::mcap_summary(&bytes);

    let mut schemas = BTreeMap::new();
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(channel.message_encoding, "json", "{}", channel.topic);
        assert_eq!(schema.encoding, "jsonschema", "{}", channel.topic);
        let parsed: serde_json::Value =
            serde_json::from_slice(&schema.data).expect("schema is JSON");
        assert_eq!(parsed["title"], schema.name.as_str());
        schemas.insert(channel.topic.clone(), schema.name.clone());
    }
    let expected_schemas = BTreeMap::from([
        (
            "/resodrive/x/servo".to_owned(),
            "resodrive.ServoFrame".to_owned(),
        ),
        (
            "/resodrive/y/servo".to_owned(),
            "resodrive.ServoFrame".to_owned(),
        ),
        (
            "/resodrive/x/substep".to_owned(),
            "resodrive.SubstepFrame".to_owned(),
        ),
        (
            "/resodrive/y/substep".to_owned(),
            "resodrive.SubstepFrame".to_owned(),
        ),
        ("/tf".to_owned(), "foxglove.FrameTransforms".to_owned()),
        (
            "/resodrive/metrics".to_owned(),
            "resodrive.Metrics".to_owned(),
        ),
    ]);
    assert_eq!(schemas, expected_schemas);

    let substeps = CYCLES * SUBSTEPS_PER_CYCLE as u64 / 5;
    let expected_counts = BTreeMap::from([
        ("/resodrive/x/servo".to_owned(), CYCLES),
        ("/resodrive/y/servo".to_owned(), CYCLES),
        ("/resodrive/x/substep".to_owned(), substeps),
        ("/resodrive/y/substep".to_owned(), substeps),
        ("/tf".to_owned(), CYCLES.div_ceil(20)),
        ("/resodrive/metrics".to_owned(), 1),
    ]);
    assert_eq!(counts_by_topic(&bytes), expected_counts);

    // The summary's statistics agree with what the data section holds.
    let stats = summary.stats.as_ref().expect("statistics record");
    let by_id: BTreeMap<String, u64> = stats
        .channel_message_counts
        .iter()
        .map(|(id, n)| (summary.channels[id].topic.clone(), *n))
        .collect();
    assert_eq!(by_id, expected_counts);
    assert_eq!(
        stats.message_start_time,
        time_ns(SERVO_PERIOD_S / SUBSTEPS_PER_CYCLE as f64)
    );
    assert_eq!(stats.message_end_time, time_ns(cycle_end_s(CYCLES - 1)));
}

#[test]
fn chunks_are_zstd_and_indexed() {
    let bytes = mcap_bytes(CYCLES, &config(), 7);
    let summary = common::mcap_summary(&bytes);
    assert!(
        summary.chunk_indexes.len() > 1,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    let servo_x = summary
        .channels
        .values()
        .find(|c| c.topic == "/resodrive/x/servo")
        .expect("x servo channel")
        .id;
    let mut indexed_servo_x = 0;
    for index in &summary.chunk_indexes {
        assert_eq!(index.compression, "zstd");
        assert!(
            index.compressed_size < index.uncompressed_size / 2,
            "{index:?}"
        );
        assert!(index.message_index_length > 0, "{index:?}");
        if index.message_index_offsets.contains_key(&servo_x) {
            let message_indexes = summary
                .read_message_indexes(&bytes, index)
                .expect("message index reads");
            let entries = message_indexes
                .iter()
                .find(|(c, _)| c.id == servo_x)
                .map(|(_, e)| e.len());
            indexed_servo_x += entries.unwrap_or(0);
        }
    }
    assert_eq!(
        indexed_servo_x as u64, CYCLES,
        "every x servo message is in a message index"
    );
    assert_eq!(summary.metadata_indexes.len(), 1);
    assert_eq!(summary.metadata_indexes[0].name, METADATA_NAME);
}

/// Every message of the file, in order: topic, sequence, log time, bytes.
fn all_messages(bytes: &[u8]) -> Vec<(String, u32, u64, Vec<u8>)> {
    MessageStream::new(bytes)
        .expect("stream")
        .map(|m| {
            let m = m.expect("message");
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.data.into_owned(),
            )
        })
        .collect()
}

#[test]
fn every_zstd_level_reads_back_the_same_messages() {
    let reference = mcap_bytes(CYCLES, &config(), 7);
    let messages = all_messages(&reference);
    assert!(messages.len() as u64 > CYCLES);
    let mut sizes = BTreeMap::new();
    for level in [*ZSTD_LEVELS.start(), -1, 3, *ZSTD_LEVELS.end()] {
        let bytes = mcap_bytes(
            CYCLES,
            &McapConfig {
                zstd_level: level,
                ..config()
            },
            7,
        );
        assert_eq!(all_messages(&bytes), messages, "zstd level {level}");
        sizes.insert(level, bytes.len());
    }
    // The fast levels really are zstd's negative levels (mcap passes the level through as
    // an i32): the fastest is the largest file.
    assert!(
        sizes[ZSTD_LEVELS.start()] > reference.len() && sizes[ZSTD_LEVELS.start()] > sizes[&-1],
        "{sizes:?} against {} at the default level",
        reference.len()
    );
    for level in [ZSTD_LEVELS.start() - 1, ZSTD_LEVELS.end() + 1] {
        let config = McapConfig {
            zstd_level: level,
            ..config()
        };
        let err = McapSink::new(Cursor::new(Vec::new()), &run_info(7), &xy_chain(), &config)
            .err()
            .expect("a level outside the range is refused");
        assert!(err.to_string().contains("-7 to 19"), "{err}");
    }
}

#[test]
fn metadata_holds_stage_command_line_version_and_seed() {
    let bytes = mcap_bytes(10, &McapConfig::default(), 4242);
    let summary = common::mcap_summary(&bytes);
    let metadata =
        mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).expect("metadata reads");
    let info = run_info(4242);
    assert_eq!(metadata.name, "resodrive");
    let expected = BTreeMap::from([
        ("stage".to_owned(), info.stage_toml),
        ("command_line".to_owned(), info.command_line),
        ("version".to_owned(), info.version),
        ("seed".to_owned(), "4242".to_owned()),
    ]);
    assert_eq!(metadata.metadata, expected);
}

#[test]
fn servo_messages_carry_the_frames_at_simulated_time() {
    let bytes = mcap_bytes(200, &config(), 7);
    let mut servo_x = 0u64;
    let mut tf = 0u64;
    for message in MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        let v: serde_json::Value = serde_json::from_slice(&message.data).expect("JSON message");
        let text = std::str::from_utf8(&message.data).expect("UTF-8 JSON");
        assert_eq!(message.publish_time, message.log_time);
        match message.channel.topic.as_str() {
            "/resodrive/x/servo" | "/resodrive/y/servo" => {
                let axis = usize::from(message.channel.topic.contains("/y/"));
                let cycle = v["cycle"].as_u64().expect("cycle");
                let f = frame(cycle, axis);
                assert_eq!(message.log_time, time_ns(cycle_end_s(cycle)));
                // Shortest round-trip floats: every value reads back bit for bit.
                assert_eq!(number_after(text, "{", "t_s"), cycle_end_s(cycle));
                assert_eq!(number_after(text, "{", "position_m"), f.position_m);
                assert_eq!(number_after(text, "{", "error_m"), f.error_m);
                assert_eq!(number_after(text, "{", "effort"), f.effort);
                assert_eq!(number_after(text, "{", "friction_n"), f.friction_n);
                assert_eq!(
                    number_after(text, "{", "vibrator_tip_velocity_m_s"),
                    f.channels[1]
                );
                let tones = v["tone_frequencies_hz"].as_array().expect("tone array");
                assert_eq!(tones.len(), f.waveform.tones().len());
                assert_eq!(
                    v["electrode"].as_i64(),
                    Some(f.waveform.electrode.sign() as i64)
                );
                if axis == 0 {
                    assert_eq!(
                        message.sequence as u64, cycle,
                        "sequence counts the channel's messages"
                    );
                    servo_x += 1;
                }
            }
            "/tf" => {
                let cycle = 20 * tf;
                let transforms = v["transforms"].as_array().expect("transforms");
                let children: Vec<&str> = transforms
                    .iter()
                    .filter_map(|t| t["child_frame_id"].as_str())
                    .collect();
                assert_eq!(children, ["base", "x_carriage", "y_carriage", "payload"]);
                assert_eq!(transforms[1]["parent_frame_id"], "base");
                assert_eq!(transforms[2]["parent_frame_id"], "x_carriage");
                assert_eq!(transforms[3]["parent_frame_id"], "y_carriage");
                // x carriage: offset (0, 0, 0.01) + (1, 0, 0) × position; y: (0, 0, 0.02) + (0, 1, 0) × position.
                let x_carriage = "\"child_frame_id\":\"x_carriage\"";
                let y_carriage = "\"child_frame_id\":\"y_carriage\"";
                assert_eq!(
                    number_after(text, x_carriage, "x"),
                    frame(cycle, 0).position_m
                );
                assert_eq!(number_after(text, x_carriage, "z"), 0.01);
                assert_eq!(number_after(text, y_carriage, "x"), 0.0);
                assert_eq!(
                    number_after(text, y_carriage, "y"),
                    frame(cycle, 1).position_m
                );
                assert_eq!(transforms[2]["rotation"]["w"].as_f64(), Some(1.0));
                let ns = time_ns(cycle_end_s(cycle));
                assert_eq!(message.log_time, ns);
                assert_eq!(
                    transforms[0]["timestamp"]["sec"].as_u64(),
                    Some(ns / 1_000_000_000)
                );
                assert_eq!(
                    transforms[0]["timestamp"]["nsec"].as_u64(),
                    Some(ns % 1_000_000_000)
                );
                tf += 1;
            }
            "/resodrive/metrics" => {
                assert_eq!(v, metrics());
                assert_eq!(message.log_time, time_ns(cycle_end_s(199)));
            }
            "/resodrive/x/substep" | "/resodrive/y/substep" => {
                let t = v["t_s"].as_f64().expect("t_s");
                assert_eq!(message.log_time, time_ns(t));
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!((servo_x, tf), (200, 10));
}

#[test]
fn no_substep_channel_unless_asked() {
    let bytes = mcap_bytes(50, &McapConfig::default(), 7);
    let counts = counts_by_topic(&bytes);
    assert!(
        !counts.keys().any(|t| t.ends_with("/substep")),
        "{counts:?}"
    );
    assert_eq!(counts["/resodrive/x/servo"], 50);
    let summary = common::mcap_summary(&bytes);
    assert!(
        !summary
            .channels
            .values()
            .any(|c| c.topic.ends_with("/substep"))
    );
}

#[test]
fn a_dropped_sink_still_leaves_a_valid_indexed_file() {
    let path = scratch_path("dropped.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&path).expect("create"));
        let mut sink =
            McapSink::new(file, &run_info(1), &xy_chain(), &config()).expect("sink opens");
        drive(&mut sink, 300, 2);
        // An interrupted run: the sink goes out of scope without `finish`.
    }
    let bytes = std::fs::read(&path).expect("read back");
    let summary = common::mcap_summary(&bytes);
    assert_eq!(summary.metadata_indexes.len(), 1);
    let counts = counts_by_topic(&bytes);
    assert_eq!(counts["/resodrive/x/servo"], 300);
    assert_eq!(counts["/resodrive/y/servo"], 300);
    assert!(
        !counts.contains_key("/resodrive/metrics"),
        "no metrics without finish"
    );
    std::fs::remove_file(&path).ok();
}

/// A stream that fails once more than `limit` bytes have been written.
struct FailingAfter {
    inner: Cursor<Vec<u8>>,
    limit: u64,
}

impl Write for FailingAfter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.position() + buf.len() as u64 > self.limit {
            return Err(std::io::Error::other("disk full"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for FailingAfter {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn a_write_error_stops_the_sink_and_comes_back_from_finish() {
    let out = FailingAfter {
        inner: Cursor::new(Vec::new()),
        limit: 20_000,
    };
    let config = McapConfig {
        chunk_size_bytes: 4096,
        ..McapConfig::default()
    };
    let mut sink = McapSink::new(out, &run_info(1), &xy_chain(), &config).expect("sink opens");
    drive(&mut sink, 2000, 2);
    assert!(
        sink.error().is_some(),
        "the sink noticed the failing stream"
    );
    let err = sink
        .finish(&metrics())
        .err()
        .expect("finish reports the error");
    assert!(
        err.to_string().contains("disk full") || err.to_string().contains("MCAP"),
        "{err}"
    );
}

#[test]
fn bad_chains_are_refused_before_anything_is_written() {
    let mut chain = xy_chain();
    chain.axes[1].name = "x".into();
    let err = McapSink::new(
        Cursor::new(Vec::new()),
        &run_info(1),
        &chain,
        &McapConfig::default(),
    )
    .err()
    .expect("duplicate axis refused");
    assert!(err.to_string().contains("appears twice"), "{err}");
}
