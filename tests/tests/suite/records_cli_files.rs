//! What `resodrive run … --mcap F --csv C --wav W` leaves behind, read back in Rust: the MCAP
//! with the `mcap` crate (counts, log time = simulated time in ns, `/tf` following the
//! carriage, metadata, the metrics message last), the CSV (units in the header, one row per
//! servo cycle, the same numbers as the MCAP), the WAV (48 kHz 16-bit mono, the CSV's tip
//! velocity resampled); and determinism: same inputs and seed, same bytes; another seed with
//! encoder noise on, other bytes.

use crate::common;
use crate::records_cli_support;

use records_cli_support::*;
use resodrive::record::mcap;
use resodrive::record::{McapConfig, time_ns};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const DURATION_S: f64 = 0.05;

/// The three files of one run.
struct Run {
    mcap: Vec<u8>,
    csv: String,
    wav: Vec<u8>,
}

/// Runs the stage for [`DURATION_S`] in `dir` (relative output names, so two runs in two
/// directories have the same command line) and reads the three files.
fn run_in(dir: &Path, seed: &str, extra: &[&str]) -> Run {
    let stage = stage();
    let duration = DURATION_S.to_string();
    let mut args = vec![
        "run",
        stage.to_str().expect("UTF-8 path"),
        "--duration-s",
        &duration,
        "--mcap",
        "run.mcap",
        "--csv",
        "run.csv",
        "--wav",
        "run.wav",
        "--seed",
        seed,
    ];
    args.extend_from_slice(extra);
    let out = resodrive_in(dir, &args);
    assert_success(&out, &format!("run {args:?}"));
    let stdout = common::stdout(&out);
    let cycles = cycles_for(DURATION_S);
    assert!(
        stdout.contains(&format!("({cycles} servo cycles)")),
        "{stdout}"
    );
    assert!(stdout.contains(&format!("({cycles} rows)")), "{stdout}");
    let left: Vec<_> = std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "temporaries left behind: {left:?}");
    Run {
        mcap: std::fs::read(dir.join("run.mcap")).expect("MCAP written"),
        csv: std::fs::read_to_string(dir.join("run.csv")).expect("CSV written"),
        wav: std::fs::read(dir.join("run.wav")).expect("WAV written"),
    }
}

/// The seed-7 run every read-back test looks at (run once per test binary).
fn reference() -> &'static (PathBuf, Run) {
    static RUN: OnceLock<(PathBuf, Run)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch_dir("reference");
        let run = run_in(&dir, "7", &[]);
        (dir, run)
    })
}

fn period_ns() -> u64 {
    let ns = 1e9 / servo_rate_hz();
    assert_eq!(ns.fract(), 0.0, "a servo period of whole nanoseconds");
    ns as u64
}

#[test]
fn mcap_reads_back_with_the_rust_reader() {
    let (_, run) = reference();
    let cycles = cycles_for(DURATION_S);
    let messages = messages(&run.mcap);
    let counts = counts(&messages);
    let tf_every = u64::from(McapConfig::default().tf_every);
    let expected = BTreeMap::from([
        ("/resodrive/metrics".to_owned(), 1),
        ("/resodrive/x/servo".to_owned(), cycles),
        ("/tf".to_owned(), cycles.div_ceil(tf_every)),
    ]);
    assert_eq!(counts, expected);

    let period = period_ns();
    let mut next_cycle = 0u64;
    let mut position_at: BTreeMap<u64, String> = BTreeMap::new();
    let mut tf_seen = 0u64;
    for m in &messages {
        assert_eq!(m.publish_time, m.log_time, "{}", m.topic);
        let v: serde_json::Value = serde_json::from_str(&m.text).expect("JSON message");
        match m.topic.as_str() {
            "/resodrive/x/servo" => {
                assert_eq!(m.schema, "resodrive.ServoFrame");
                let cycle = v["cycle"].as_u64().expect("cycle");
                assert_eq!(cycle, next_cycle, "servo messages in cycle order");
                next_cycle += 1;
                // Frames are stamped at the end of their cycle: t = (k + 1) / f_servo.
                assert_eq!(m.log_time, (cycle + 1) * period, "cycle {cycle}");
                let t_s: f64 = raw_number(&m.text, "t_s").parse().expect("t_s");
                assert_eq!(m.log_time, time_ns(t_s), "log time = t_s in ns");
                position_at.insert(m.log_time, raw_number(&m.text, "position_m").to_owned());
            }
            "/tf" => {
                assert_eq!(m.schema, "foxglove.FrameTransforms");
                let transforms = v["transforms"].as_array().expect("transforms");
                let children: Vec<&str> = transforms
                    .iter()
                    .map(|t| t["child_frame_id"].as_str().expect("child"))
                    .collect();
                assert_eq!(children, ["base", "x_carriage"]);
                assert_eq!(transforms[1]["parent_frame_id"], "base");
                for t in transforms {
                    let stamp = &t["timestamp"];
                    let ns = stamp["sec"].as_u64().expect("sec") * 1_000_000_000
                        + stamp["nsec"].as_u64().expect("nsec");
                    assert_eq!(ns, m.log_time, "transform stamped at the log time");
                }
                // The carriage moves along +x by the axis position of the same cycle (compared
                // as text: serde_json's float parser may be an ulp off; both print shortest).
                let position = position_at
                    .get(&m.log_time)
                    .expect("the servo message of this cycle came first");
                let carriage = m
                    .text
                    .split("\"child_frame_id\":\"x_carriage\"")
                    .nth(1)
                    .expect("x_carriage transform");
                assert_eq!(raw_number(carriage, "x"), position.as_str());
                let translation = &transforms[1]["translation"];
                assert_eq!(translation["y"].as_f64(), Some(0.0));
                assert_eq!(translation["z"].as_f64(), Some(0.0));
                assert_eq!(m.log_time, (tf_seen * tf_every + 1) * period);
                tf_seen += 1;
            }
            "/resodrive/metrics" => assert_eq!(m.schema, "resodrive.Metrics"),
            other => panic!("unexpected topic {other}"),
        }
    }

    // The metrics come last, at the last servo time, and describe this run.
    let last = messages.last().expect("messages");
    assert_eq!(last.topic, "/resodrive/metrics");
    assert_eq!(last.log_time, cycles * period);
    let metrics: serde_json::Value = serde_json::from_str(&last.text).expect("metrics JSON");
    assert_eq!(metrics["servo_steps"], cycles);
    assert_eq!(metrics["interrupted"], false);
    assert_eq!(metrics["duration_s"].as_f64(), Some(DURATION_S));
    assert!(
        metrics["axes"]["x"]["rms_error_nm"].is_number(),
        "{metrics}"
    );
    for key in ["wall_s", "servo_steps_per_s", "realtime_factor"] {
        assert!(metrics.get(key).is_none(), "wall-clock {key} in {metrics}");
    }

    // Summary section: statistics, zstd chunk index, the metadata record.
    let summary = common::mcap_summary(&run.mcap);
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, messages.len() as u64);
    assert_eq!(stats.message_start_time, period);
    assert_eq!(stats.message_end_time, cycles * period);
    assert!(!summary.chunk_indexes.is_empty());
    for index in &summary.chunk_indexes {
        assert_eq!(index.compression, "zstd");
    }
    assert_eq!(summary.metadata_indexes.len(), 1);
    let metadata =
        mcap::read::metadata(&run.mcap, &summary.metadata_indexes[0]).expect("metadata reads");
    assert_eq!(metadata.name, "resodrive");
    let m = &metadata.metadata;
    assert_eq!(
        m.keys().map(String::as_str).collect::<Vec<_>>(),
        ["command_line", "seed", "stage", "version"]
    );
    assert_eq!(m["seed"], "7");
    assert_eq!(m["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        m["stage"],
        std::fs::read_to_string(stage()).expect("stage file"),
        "the stage file verbatim"
    );
    assert!(
        m["command_line"].contains("run ") && m["command_line"].contains("--mcap run.mcap"),
        "{}",
        m["command_line"]
    );
}

/// The CSV header and rows, split.
fn csv_table(text: &str) -> (Vec<&str>, Vec<Vec<&str>>) {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows = lines.map(|l| l.split(',').collect()).collect();
    (header, rows)
}

fn column(header: &[&str], name: &str) -> usize {
    header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn csv_has_units_in_the_header_and_one_row_per_servo_cycle() {
    let (_, run) = reference();
    let cycles = cycles_for(DURATION_S);
    assert!(run.csv.ends_with('\n'), "the last row is complete");
    let (header, rows) = csv_table(&run.csv);
    assert_eq!(header[0], "t_s");
    // Every column names its unit, except the dimensionless effort and electrode sign.
    const UNITS: [&str; 5] = ["_s", "_m", "_n", "_hz", "_rad"];
    for name in &header {
        assert!(
            matches!(*name, "effort" | "electrode") || UNITS.iter().any(|u| name.ends_with(u)),
            "column `{name}` names no unit"
        );
    }
    let mut unique = header.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), header.len(), "column names are unique");
    for required in common::AXIS_CSV_COLUMNS {
        column(&header, required);
    }

    assert_eq!(rows.len() as u64, cycles, "one row per servo cycle");
    let rate = servo_rate_hz();
    let electrode = column(&header, "electrode");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "row {k}");
        let t: f64 = row[0].parse().expect("t_s");
        assert!(
            (t - (k + 1) as f64 / rate).abs() < 1e-12,
            "row {k}: t = {t}"
        );
        for (cell, name) in row.iter().zip(&header) {
            if !cell.is_empty() {
                let v: f64 = cell
                    .parse()
                    .unwrap_or_else(|e| panic!("row {k} {name} `{cell}`: {e}"));
                assert!(v.is_finite(), "row {k} {name}");
            }
        }
        assert!(matches!(row[electrode], "1" | "-1"), "row {k}");
    }
    // The DSDF drive (the stage's) plays two tones every cycle: both slots filled.
    let tone1 = column(&header, "tone1_frequency_hz");
    assert!(rows.iter().all(|r| !r[tone1].is_empty()));

    // The same numbers as the MCAP's servo messages, digit for digit.
    let servo: Vec<Message> = messages(&run.mcap)
        .into_iter()
        .filter(|m| m.topic == "/resodrive/x/servo")
        .collect();
    assert_eq!(servo.len(), rows.len());
    for name in [
        "t_s",
        "command_m",
        "position_m",
        "encoder_m",
        "error_m",
        "velocity_m_s",
        "effort",
        "normal_load_n",
        "friction_n",
        "vibrator_angle_rad",
        "vibrator_tip_velocity_m_s",
    ] {
        let c = column(&header, name);
        for (k, (row, m)) in rows.iter().zip(&servo).enumerate() {
            assert_eq!(row[c], raw_number(&m.text, name), "row {k} {name}");
        }
    }
    // The error really is command − encoder (the servo's view), not a constant column.
    let (cmd, enc, err) = (
        column(&header, "command_m"),
        column(&header, "encoder_m"),
        column(&header, "error_m"),
    );
    let mut moving = 0;
    for row in &rows {
        let [c, e, r]: [f64; 3] = [cmd, enc, err].map(|i| row[i].parse().expect("number"));
        assert!(
            (c - e - r).abs() <= 1e-15 + 1e-12 * c.abs(),
            "{c} − {e} ≠ {r}"
        );
        moving += usize::from(c != 0.0);
    }
    assert!(moving > rows.len() / 2, "the ramp moves the command");
}

#[test]
fn wav_is_48_khz_16_bit_mono_and_holds_the_tip_velocity() {
    let (_, run) = reference();
    let wav = parse_wav(&run.wav);
    assert_eq!(wav.format, 1, "PCM");
    assert_eq!(wav.channels, 1, "mono");
    assert_eq!(wav.rate_hz, 48_000);
    assert_eq!(wav.bits, 16);
    assert_eq!(wav.block_align, 2);
    assert_eq!(wav.byte_rate, 96_000);

    // The CSV's vibrator tip velocity, one sample per servo cycle from t = 0, resampled
    // linearly to 48 kHz over the same span, peak at −1 dBFS.
    let (header, rows) = csv_table(&run.csv);
    let c = column(&header, "vibrator_tip_velocity_m_s");
    let v: Vec<f64> = rows.iter().map(|r| r[c].parse().expect("v")).collect();
    let rate = servo_rate_hz();
    let span_s = (v.len() - 1) as f64 / rate;
    let n = (span_s * 48_000.0 + 1e-9).floor() as usize + 1;
    assert_eq!(wav.samples.len(), n, "samples over {span_s} s");
    let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 0.0, "the vibrator makes a sound");
    let minus_1_dbfs = 10f64.powf(-1.0 / 20.0);
    let gain = minus_1_dbfs / peak;
    let mut loudest = 0i16;
    for (k, &s) in wav.samples.iter().enumerate() {
        let x = (k as f64 * rate / 48_000.0).min((v.len() - 1) as f64);
        let i = x.floor() as usize;
        let next = v.get(i + 1).copied().unwrap_or(v[i]);
        let expected = (v[i] + (x - i as f64) * (next - v[i])) * gain * 32767.0;
        assert!(
            (f64::from(s) - expected).abs() <= 1.0,
            "sample {k}: {s}, expected {expected:.2}"
        );
        loudest = loudest.max(s.saturating_abs());
    }
    assert!(
        f64::from(loudest) <= minus_1_dbfs * 32767.0 + 0.5,
        "peak {loudest} above −1 dBFS"
    );
}

#[test]
fn same_inputs_and_seed_give_the_same_bytes_another_seed_other_bytes() {
    let (_, reference) = reference();
    let again = run_in(&scratch_dir("again"), "7", &[]);
    assert!(
        again.mcap == reference.mcap,
        "MCAP bytes differ between two runs"
    );
    assert!(
        again.csv == reference.csv,
        "CSV bytes differ between two runs"
    );
    assert!(
        again.wav == reference.wav,
        "WAV bytes differ between two runs"
    );

    // With encoder noise on, the seed matters: the same seed still repeats itself…
    let noise = ["--set", "x.encoder.noise_m=1e-9"];
    let a = run_in(&scratch_dir("noise-a"), "7", &noise);
    let b = run_in(&scratch_dir("noise-b"), "7", &noise);
    assert!(a.mcap == b.mcap, "MCAP bytes differ with noise, same seed");
    assert!(a.csv == b.csv, "CSV bytes differ with noise, same seed");
    assert!(a.wav == b.wav, "WAV bytes differ with noise, same seed");
    assert!(
        a.csv != reference.csv,
        "1 nm of encoder noise changed nothing"
    );

    // …and another seed gives another run: other samples, not just another metadata record.
    let c = run_in(&scratch_dir("noise-c"), "8", &noise);
    assert!(c.csv != a.csv, "seeds 7 and 8 gave the same CSV");
    assert!(c.wav != a.wav, "seeds 7 and 8 gave the same WAV");
    assert!(c.mcap != a.mcap, "seeds 7 and 8 gave the same MCAP");
    let servo = |bytes: &[u8]| -> Vec<String> {
        messages(bytes)
            .into_iter()
            .filter(|m| m.topic == "/resodrive/x/servo")
            .map(|m| m.text)
            .collect()
    };
    let (servo_a, servo_c) = (servo(&a.mcap), servo(&c.mcap));
    assert_eq!(servo_a.len(), servo_c.len());
    assert!(
        servo_a != servo_c,
        "seeds 7 and 8 gave the same servo messages"
    );
    // The encoder noise is what differs: some encoder readings differ.
    let differing = servo_a
        .iter()
        .zip(&servo_c)
        .filter(|(a, c)| raw_number(a, "encoder_m") != raw_number(c, "encoder_m"))
        .count();
    assert!(differing > 0, "no encoder reading differs");
}

/// Panel ids of a Foxglove layout tree (`"Type!id"` leaves, `{first, second, …}` splits).
fn panel_ids(node: &serde_json::Value, out: &mut Vec<String>) {
    match node {
        serde_json::Value::String(id) => out.push(id.clone()),
        serde_json::Value::Object(split) => {
            assert!(
                split.contains_key("direction"),
                "split without direction: {node}"
            );
            panel_ids(&split["first"], out);
            panel_ids(&split["second"], out);
        }
        other => panic!("not a layout node: {other}"),
    }
}

#[test]
fn foxglove_layout_plots_fields_the_recorder_writes() {
    let path = common::workspace_root().join("foxglove/resodrive-layout.json");
    let text = std::fs::read_to_string(&path).expect("foxglove/resodrive-layout.json");
    let layout: serde_json::Value = serde_json::from_str(&text).expect("layout is JSON");
    for key in [
        "configById",
        "globalVariables",
        "userNodes",
        "playbackConfig",
        "layout",
    ] {
        assert!(layout.get(key).is_some(), "layout lacks {key}");
    }
    let config = layout["configById"].as_object().expect("configById");
    let mut ids = Vec::new();
    panel_ids(&layout["layout"], &mut ids);
    let mut placed = ids.clone();
    placed.sort();
    let configured: Vec<String> = config.keys().cloned().collect();
    assert_eq!(placed, configured, "every configured panel is placed, once");

    let schema: serde_json::Value = serde_json::from_str(
        &resodrive::record::schemas::servo_schema(resodrive::motor::ResonantPlate::SIGNALS),
    )
    .expect("servo schema");
    let fields = schema["properties"].as_object().expect("schema properties");
    let mut plotted = Vec::new();
    for (id, panel) in config {
        let (kind, _) = id.split_once('!').expect("panel id `Type!id`");
        match kind {
            "Plot" => {
                for p in panel["paths"].as_array().expect("plot paths") {
                    let value = p["value"].as_str().expect("path value");
                    let (topic, field) = value.split_once('.').expect("topic.field");
                    let axis = topic
                        .strip_prefix("/resodrive/")
                        .and_then(|t| t.strip_suffix("/servo"))
                        .unwrap_or_else(|| panic!("{value}: not a servo topic"));
                    assert!(fields.contains_key(field), "{value}: no field {field}");
                    assert_eq!(p["timestampMethod"], "receiveTime", "log time axis");
                    plotted.push(format!("{axis}.{field}"));
                }
            }
            "3D" => {
                let base = resodrive::record::KinematicChain::default()
                    .base
                    .expect("default base frame");
                assert_eq!(
                    panel["followTf"],
                    base.frame_id.as_str(),
                    "follows the base"
                );
                assert_eq!(panel["topics"]["/tf"]["visible"], true);
            }
            "RawMessages" => assert_eq!(panel["topicPath"], "/resodrive/metrics"),
            other => panic!("unexpected panel type {other}"),
        }
    }
    plotted.sort();
    assert_eq!(
        plotted,
        ["x.effort", "x.error_nm", "y.effort", "y.error_nm"]
    );
}
