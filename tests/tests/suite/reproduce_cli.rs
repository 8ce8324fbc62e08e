//! `resodrive reproduce` on the command line: the files it writes (report, figures, WAVs,
//! results.json) and its handling of the output directory. Shortened runs
//! (`--duration-scale`); nothing here asserts which drive wins.

use crate::common;

use serde_json::Value;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("resodrive-reproduce-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A parsed 16-bit mono PCM WAV: sample rate, samples, ICMT comment.
fn read_wav(path: &Path) -> (u32, Vec<i16>, String) {
    let bytes = std::fs::read(path).expect("read wav");
    assert_eq!(&bytes[0..4], b"RIFF", "{}", path.display());
    assert_eq!(
        u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize,
        bytes.len() - 8,
        "RIFF length"
    );
    assert_eq!(&bytes[8..12], b"WAVE");
    let (mut rate, mut samples, mut comment) = (0, Vec::new(), String::new());
    let mut at = 12;
    while at + 8 <= bytes.len() {
        let id = &bytes[at..at + 4];
        let len = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().unwrap()) as usize;
        let body = &bytes[at + 8..at + 8 + len];
        match id {
            b"fmt " => {
                assert_eq!(u16::from_le_bytes([body[0], body[1]]), 1, "PCM");
                assert_eq!(u16::from_le_bytes([body[2], body[3]]), 1, "mono");
                rate = u32::from_le_bytes(body[4..8].try_into().unwrap());
                assert_eq!(u16::from_le_bytes([body[14], body[15]]), 16, "16 bit");
            }
            b"LIST" => {
                comment = String::from_utf8_lossy(&body[12..])
                    .trim_end_matches('\0')
                    .to_string()
            }
            b"data" => {
                samples = body
                    .chunks_exact(2)
                    .map(|c| i16::from_le_bytes([c[0], c[1]]))
                    .collect()
            }
            _ => {}
        }
        at += 8 + len + len % 2;
    }
    (rate, samples, comment)
}

#[test]
fn writes_the_report_figures_sounds_and_json_it_prints() {
    let out = scratch("files");
    let run = common::resodrive([
        "reproduce",
        "--quick",
        "--json",
        "--duration-scale",
        "0.3",
        "--only",
        "constant_velocity,sine,noise,force_waveforms,sensitivity",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(
        run.status.success(),
        "reproduce failed: {}",
        common::stderr(&run)
    );
    let printed: Value = serde_json::from_str(&common::stdout(&run)).expect("stdout is the JSON");
    let file: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("results.json parses");
    assert_eq!(printed, file, "--json prints what results.json holds");

    // Every figure and file the report links to exists and is not empty; PNGs are PNGs.
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let links: Vec<&str> = report
        .split("](")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .collect();
    assert!(
        links.iter().filter(|l| l.ends_with(".png")).count() >= 10,
        "{links:?}"
    );
    for link in &links {
        let bytes = std::fs::read(out.join(link)).unwrap_or_else(|e| panic!("{link}: {e}"));
        assert!(bytes.len() > 1000, "{link}: {} bytes", bytes.len());
        if link.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{link}");
        }
    }
    for row in file["constant_velocity"].as_array().expect("rows") {
        assert!(
            links.contains(&row["figure"].as_str().expect("figure")),
            "the report embeds {}",
            row["figure"]
        );
    }

    // The two WAVs: 48 kHz, same length, one gain recorded in each and in the JSON.
    let rows: Vec<&Value> = file["noise"]
        .as_array()
        .expect("rows")
        .iter()
        .filter(|r| r["velocity_mm_s"] == 0.2)
        .collect();
    assert_eq!(rows.len(), 2);
    let gain = rows[0]["wav_gain_full_scale_per_m_s"]
        .as_f64()
        .expect("gain");
    assert_eq!(
        rows[1]["wav_gain_full_scale_per_m_s"].as_f64(),
        Some(gain),
        "the same gain for both drives"
    );
    let mut lengths = Vec::new();
    let mut peaks = Vec::new();
    for row in rows {
        let name = row["wav_file"].as_str().expect("wav_file");
        assert!(links.contains(&name), "the report links {name}");
        let (rate, samples, comment) = read_wav(&out.join(name));
        assert_eq!(rate, 48_000);
        assert!(comment.contains(&format!("gain {gain:e}")), "{comment}");
        assert!(
            comment.contains(row["drive"].as_str().expect("drive")),
            "{comment}"
        );
        lengths.push(samples.len());
        peaks.push(samples.iter().map(|s| s.unsigned_abs()).max().unwrap_or(0));
    }
    assert_eq!(lengths[0], lengths[1]);
    // One gain for both, set by the louder signal's peak at −1 dBFS (29205 of 32767); linear
    // resampling to 48 kHz can only lower a peak, so no sample goes beyond it, and the louder
    // file stays within 6 dB of it.
    let loudest = *peaks.iter().max().expect("two");
    assert!((29_205 / 2..=29_206).contains(&loudest), "{peaks:?}");
}

#[test]
fn output_directory_rules() {
    let stage = common::piline_stage();
    let stage = stage.to_str().expect("utf-8");
    let base = [
        "reproduce",
        "--quick",
        "--only",
        "force",
        "--duration-scale",
        "0.05",
        "--stage",
        stage,
    ];
    let with_out = |out: &Path, extra: &[&str]| {
        let mut args: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        args.extend(["--out".to_string(), out.display().to_string()]);
        args.extend(extra.iter().map(|s| s.to_string()));
        common::resodrive(args)
    };
    let root = scratch("dirs");
    std::fs::create_dir_all(&root).expect("scratch dir");

    // Parent missing: bad input, nothing created.
    let deep = root.join("missing/parent/out");
    let r = with_out(&deep, &[]);
    assert_eq!(r.status.code(), Some(2), "{}", common::stderr(&r));
    assert!(!deep.exists());

    // A file: refused.
    let file = root.join("a-file");
    std::fs::write(&file, "x").expect("write");
    assert_eq!(with_out(&file, &[]).status.code(), Some(2));

    // A new directory under an existing parent: created and filled; a second run overwrites.
    let fresh = root.join("fresh");
    let r = with_out(&fresh, &[]);
    assert!(r.status.success(), "{}", common::stderr(&r));
    assert!(fresh.join("report.md").is_file() && fresh.join("results.json").is_file());
    assert!(
        with_out(&fresh, &[]).status.success(),
        "an earlier reproduction is overwritten"
    );

    // A non-empty directory that is not a reproduction: refused without --force.
    let foreign = root.join("foreign");
    std::fs::create_dir_all(&foreign).expect("dir");
    std::fs::write(foreign.join("notes.txt"), "mine").expect("write");
    let r = with_out(&foreign, &[]);
    assert_eq!(r.status.code(), Some(2), "{}", common::stderr(&r));
    assert!(!foreign.join("report.md").exists());
    assert!(with_out(&foreign, &["--force"]).status.success());
    assert!(foreign.join("report.md").is_file() && foreign.join("notes.txt").is_file());

    // An unknown experiment is bad input.
    let r = with_out(&root.join("x"), &["--only", "nonsense"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        common::stderr(&r).contains("constant_velocity"),
        "lists the allowed names"
    );
    let _ = std::fs::remove_dir_all(&root);
}
