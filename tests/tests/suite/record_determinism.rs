//! Same inputs, same bytes: MCAP, CSV and WAV written twice are identical, and a changed
//! input changes them (so the comparison can fail).

use crate::record_support;

use record_support::*;
use resodrive::core::TraceSink;
use resodrive::record::{CsvConfig, CsvSink, McapConfig, WavConfig, WavGain, WavSink};

fn csv_bytes(cycles: u64, position_shift_m: f64) -> Vec<u8> {
    let mut sink = CsvSink::new(Vec::new(), &XY_AXES, &CsvConfig::default()).expect("csv");
    for cycle in 0..cycles {
        let mut frames = [frame(cycle, 0), frame(cycle, 1)];
        frames[0].position_m += position_shift_m;
        sink.servo(cycle, cycle_end_s(cycle), &frames);
    }
    sink.finish().expect("csv closes")
}

fn wav_bytes(cycles: u64, gain: WavGain) -> Vec<u8> {
    let config = WavConfig {
        servo_rate_hz: 1.0 / SERVO_PERIOD_S,
        gain,
        axis: None,
        expected_cycles: 0,
    };
    let mut sink = WavSink::new(&config).expect("wav");
    drive(&mut sink, cycles, 2);
    let mut out = Vec::new();
    sink.finish(&mut out).expect("wav closes");
    out
}

#[test]
fn mcap_is_byte_identical_across_runs() {
    for config in [
        McapConfig::default(),
        McapConfig {
            substep_every: 3,
            tf_every: 7,
            chunk_size_bytes: 32 * 1024,
            ..McapConfig::default()
        },
        McapConfig {
            compression_threads: 0,
            ..McapConfig::default()
        },
    ] {
        let a = mcap_bytes(3000, &config, 11);
        let b = mcap_bytes(3000, &config, 11);
        assert_eq!(a.len(), b.len(), "{config:?}");
        assert!(a == b, "two writes differ with {config:?}");
        // The seed lands in the metadata: a different seed, different bytes.
        assert!(
            a != mcap_bytes(3000, &config, 12),
            "the seed is not recorded"
        );
    }
}

#[test]
fn mcap_bytes_do_not_depend_on_the_zstd_thread_count_beyond_the_setting() {
    // Worker threads compress beside the caller: whatever the scheduling, same bytes.
    let config = McapConfig {
        compression_threads: 2,
        chunk_size_bytes: 16 * 1024,
        ..McapConfig::default()
    };
    let first = mcap_bytes(4000, &config, 5);
    for _ in 0..3 {
        assert!(first == mcap_bytes(4000, &config, 5));
    }
}

#[test]
fn csv_is_byte_identical_across_runs() {
    let a = csv_bytes(2000, 0.0);
    assert!(a == csv_bytes(2000, 0.0));
    assert!(a != csv_bytes(2000, 1e-12), "a 1 pm change must show");
}

#[test]
fn wav_is_byte_identical_across_runs() {
    for gain in [
        WavGain::Auto,
        WavGain::Fixed {
            full_scale_per_m_s: 100.0,
        },
    ] {
        let a = wav_bytes(2000, gain);
        assert!(a == wav_bytes(2000, gain), "{gain:?}");
    }
    assert!(wav_bytes(2000, WavGain::Auto) != wav_bytes(2001, WavGain::Auto));
}
