//! The MCAP sink's memory does not grow with the length of the recording: its own test
//! binary, so the process's peak resident memory is this test's alone.
//!
//! Chunks of 1 byte make every servo message a chunk of its own, so 40 000 cycles close as
//! many chunks as a one-axis `run --mcap` of over half an hour (1 MiB chunks, 15 to 20 a
//! simulated second). The sink's peak memory after them
//! must be that after the first 4 000 chunks, within a small margin; the `mcap` crate's
//! writer, on the same messages, is measured too, to show the measure sees a per-chunk cost.

use resodrive_core::{AxisFrame, TraceSink};
use resodrive_record::mcap::records::MessageHeader;
use resodrive_record::mcap::{Compression, WriteOptions, Writer};
use resodrive_record::{KinematicChain, McapConfig, McapSink, RunInfo};
use std::collections::BTreeMap;

/// Chunks written before the first reading.
const WARM_UP_CHUNKS: u64 = 4_000;
/// Chunks written in all.
const CHUNKS: u64 = 40_000;
/// What the peak may grow by from the first reading to the last [kB]: allocator slack, far
/// below the ~10 MB that 36 000 kept chunk indexes take.
const MARGIN_KB: u64 = 512;

/// `field` of /proc/self/status [kB] (`VmHWM`: peak resident memory, `VmRSS`: resident now).
fn status_kb(field: &str) -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|line| line.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|rest| rest.trim().strip_suffix("kB")?.trim().parse().ok())
        .unwrap_or_else(|| panic!("{field} in /proc/self/status"))
}

fn frame(k: u64) -> AxisFrame {
    AxisFrame {
        position_m: k as f64 * 1.234_567e-9,
        velocity_m_s: (k as f64 * 0.01).sin() * 1e-3,
        ..Default::default()
    }
}

#[test]
#[cfg(target_os = "linux")]
fn peak_memory_does_not_grow_with_the_number_of_chunks() {
    let chain = KinematicChain::stacked(&[("x", [1.0, 0.0, 0.0], [0.0; 3])], [0.0; 3]);
    let config = McapConfig {
        chunk_size_bytes: 1,
        tf_every: 0,
        ..McapConfig::default()
    };
    let mut sink =
        McapSink::new(std::io::sink(), &RunInfo::default(), &chain, &config).expect("sink opens");
    let cycle = |sink: &mut McapSink<std::io::Sink>, k: u64| {
        sink.servo(k, k as f64 * 50e-6, &[frame(k)]);
    };
    for k in 0..WARM_UP_CHUNKS {
        cycle(&mut sink, k);
    }
    let peak_warm = status_kb("VmHWM");
    for k in WARM_UP_CHUNKS..CHUNKS {
        cycle(&mut sink, k);
    }
    let peak_end = status_kb("VmHWM");
    assert!(sink.error().is_none(), "{:?}", sink.error());
    sink.finish(&serde_json::json!({})).expect("closes");
    assert!(
        peak_end <= peak_warm + MARGIN_KB,
        "peak resident memory {peak_warm} kB after {WARM_UP_CHUNKS} chunks, {peak_end} kB after {CHUNKS}"
    );

    // Messages of the same size through the mcap crate's writer, which keeps every
    // chunk's index: the resident memory grows by what those take (about 300 bytes a chunk).
    let message = vec![b'7'; 400];
    let options = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(1));
    let mut writer = Writer::with_options(Discard::default(), options).expect("mcap writer");
    let schema = writer
        .add_schema("servo", "jsonschema", b"{}")
        .expect("schema");
    let channel = writer
        .add_channel(schema, "/x", "json", &BTreeMap::new())
        .expect("channel");
    let mut resident_warm = 0;
    for k in 0..CHUNKS {
        if k == WARM_UP_CHUNKS {
            resident_warm = status_kb("VmRSS");
        }
        let header = MessageHeader {
            channel_id: channel,
            sequence: k as u32,
            log_time: k,
            publish_time: k,
        };
        writer
            .write_to_known_channel(&header, &message)
            .expect("writes");
    }
    let resident_end = status_kb("VmRSS");
    writer.finish().expect("closes");
    assert!(
        resident_end > resident_warm + 4 * MARGIN_KB,
        "the mcap crate's writer grew {resident_warm} → {resident_end} kB: the measure must see it"
    );
}

/// A seekable stream that keeps nothing (the mcap crate's writer seeks back over each
/// chunk's header), so the file's bytes take no memory.
#[derive(Default)]
struct Discard {
    position: u64,
    len: u64,
}

impl std::io::Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.position += buf.len() as u64;
        self.len = self.len.max(self.position);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Discard {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.position = match pos {
            std::io::SeekFrom::Start(n) => n,
            std::io::SeekFrom::End(d) => self.len.saturating_add_signed(d),
            std::io::SeekFrom::Current(d) => self.position.saturating_add_signed(d),
        };
        Ok(self.position)
    }
}
