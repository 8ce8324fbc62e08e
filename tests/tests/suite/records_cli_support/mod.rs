//! Helpers of the `records_cli_*` tests: scratch directories, the stage's servo rate, a
//! command runner with a working directory, an MCAP message reader and a RIFF/WAVE parser.
//! The binary itself comes from `common` (tests/tests/common/mod.rs).
#![allow(dead_code)]

use crate::common;
use resodrive::record::mcap::MessageStream;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The stage every CLI record test runs: `stages/piline-single-axis.toml`.
pub fn stage() -> PathBuf {
    common::piline_stage()
}

/// `servo_rate_hz` of [`stage`], read from the file (20 kHz today).
pub fn servo_rate_hz() -> f64 {
    let text = std::fs::read_to_string(stage()).expect("stage file reads");
    let value: toml::Value = toml::from_str(&text).expect("stage file is TOML");
    value["servo_rate_hz"]
        .as_float()
        .or_else(|| value["servo_rate_hz"].as_integer().map(|i| i as f64))
        .expect("servo_rate_hz in the stage file")
}

/// Servo cycles of a run of `duration_s`, as the CLI counts them.
pub fn cycles_for(duration_s: f64) -> u64 {
    (duration_s * servo_rate_hz()).round() as u64
}

pub use common::resodrive_in;

/// `resodrive run STAGE ARGS…` (the [`stage`]) in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    let stage = stage();
    let mut all = vec!["run", stage.to_str().expect("UTF-8 path")];
    all.extend_from_slice(args);
    resodrive_in(dir, &all)
}

/// A fresh, empty scratch directory for test `name` (under Cargo's target tmp dir).
pub fn scratch_dir(name: &str) -> PathBuf {
    common::scratch_dir("records_cli", name)
}

/// Panics with the command's output unless it exited 0.
pub fn assert_success(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: resodrive exited {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        common::stdout(out),
        common::stderr(out)
    );
}

/// One message of an MCAP file, owned.
pub struct Message {
    /// Channel topic.
    pub topic: String,
    /// Schema name of the channel.
    pub schema: String,
    /// Log time [ns].
    pub log_time: u64,
    /// Publish time [ns].
    pub publish_time: u64,
    /// The JSON payload as text.
    pub text: String,
}

/// Every message of the MCAP `bytes` in file order (chunks decompressed by the `mcap` crate).
pub fn messages(bytes: &[u8]) -> Vec<Message> {
    MessageStream::new(bytes)
        .expect("MCAP stream opens")
        .map(|m| {
            let m = m.expect("MCAP message reads");
            Message {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                log_time: m.log_time,
                publish_time: m.publish_time,
                text: String::from_utf8(m.data.to_vec()).expect("JSON messages are UTF-8"),
            }
        })
        .collect()
}

/// Message count per topic.
pub fn counts(messages: &[Message]) -> BTreeMap<String, u64> {
    let mut counts = BTreeMap::new();
    for m in messages {
        *counts.entry(m.topic.clone()).or_insert(0) += 1;
    }
    counts
}

/// The raw text of the JSON number after the first `"key":` in `json` (floats compared as
/// text are compared bit for bit: both writers print shortest round-trip).
pub fn raw_number<'a>(json: &'a str, key: &str) -> &'a str {
    let pattern = format!("\"{key}\":");
    let at = json
        .find(&pattern)
        .unwrap_or_else(|| panic!("{key} not in {json}"));
    let rest = &json[at + pattern.len()..];
    let end = rest.find([',', '}', ']']).unwrap_or(rest.len());
    &rest[..end]
}

/// A parsed mono/stereo PCM WAV: the `fmt ` fields and the 16-bit samples.
#[derive(Debug)]
pub struct Wav {
    /// 1 = PCM.
    pub format: u16,
    /// Channels.
    pub channels: u16,
    /// Sample rate [Hz].
    pub rate_hz: u32,
    /// Bytes per second.
    pub byte_rate: u32,
    /// Bytes per frame.
    pub block_align: u16,
    /// Bits per sample.
    pub bits: u16,
    /// The samples (16-bit only).
    pub samples: Vec<i16>,
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

/// Parses a RIFF/WAVE file chunk by chunk (any chunk order, odd sizes padded), checking that
/// the sizes add up to the file length and that `fmt ` and `data` are there.
pub fn parse_wav(bytes: &[u8]) -> Wav {
    assert!(bytes.len() >= 12, "WAV of {} bytes", bytes.len());
    assert_eq!(&bytes[0..4], b"RIFF", "RIFF magic");
    assert_eq!(u32_at(bytes, 4) as usize, bytes.len() - 8, "RIFF size");
    assert_eq!(&bytes[8..12], b"WAVE", "WAVE form");
    let mut fmt = None;
    let mut data = None;
    let mut at = 12;
    while at < bytes.len() {
        assert!(at + 8 <= bytes.len(), "chunk header past the end at {at}");
        let id = [bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]];
        let len = u32_at(bytes, at + 4) as usize;
        let body = bytes
            .get(at + 8..at + 8 + len)
            .unwrap_or_else(|| panic!("chunk {:?} runs past the end", id));
        match &id {
            b"fmt " => fmt = Some(body),
            b"data" => data = Some(body),
            _ => {}
        }
        at += 8 + len + len % 2;
    }
    assert_eq!(at, bytes.len(), "chunks fill the file exactly");
    let fmt = fmt.expect("a `fmt ` chunk");
    assert!(fmt.len() >= 16, "fmt chunk of {} bytes", fmt.len());
    let data = data.expect("a `data` chunk");
    let bits = u16_at(fmt, 14);
    assert_eq!(bits, 16, "16-bit samples");
    assert_eq!(data.len() % 2, 0, "whole 16-bit samples");
    Wav {
        format: u16_at(fmt, 0),
        channels: u16_at(fmt, 2),
        rate_hz: u32_at(fmt, 4),
        byte_rate: u32_at(fmt, 8),
        block_align: u16_at(fmt, 12),
        bits,
        samples: data
            .chunks_exact(2)
            .map(|c| i16::from_le_bytes([c[0], c[1]]))
            .collect(),
    }
}

/// `resodrive run STAGE ARGS…` (the [`stage`]) in `dir`, its output piped.
pub fn spawn_run(dir: &Path, args: &[&str]) -> Child {
    Command::new(common::binary())
        .arg("run")
        .arg(stage())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start resodrive")
}

/// All the child's standard error (read to its end).
pub fn read_stderr(child: &mut Child) -> String {
    let mut text = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut text)
        .expect("read stderr");
    text
}

/// The temporaries `<name>.XXXXXX.partial` of output `name` in `dir`, sorted.
pub fn partials(dir: &Path, name: &str) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read scratch dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&format!("{name}.")) && n.ends_with(".partial"))
        })
        .collect();
    found.sort();
    found
}

/// The number that follows `label` in an interrupted run's message
/// ("interrupted at t = 1.234500 s (servo cycle 24690 of 1200000); …"), up to the next space.
pub fn number_after<T: std::str::FromStr>(stderr: &str, label: &str) -> Option<T> {
    stderr
        .split(label)
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
}

/// Sends `signal` (`TERM`, `HUP`, `KILL`, `INT`) with the system's `kill` (the workspace
/// forbids `unsafe`, so no `libc::kill`).
pub fn send(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(status.success(), "kill -{signal} {} failed", child.id());
}

/// Waits up to `limit` for the child; kills it and panics after that.
pub fn wait_for(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            return status;
        }
        if start.elapsed() > limit {
            child.kill().ok();
            child.wait().ok();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
