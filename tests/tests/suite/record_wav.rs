//! The WAV file parses back: RIFF header, 48 kHz mono 16-bit PCM, the gain in LIST/INFO ICMT,
//! the noise signal's frequency kept by resampling, automatic gain at −1 dBFS.

use crate::record_support;

use record_support::*;
use resodrive::record::{WAV_SAMPLE_RATE_HZ, WavConfig, WavGain, WavReport, WavSink};

/// A parsed WAV: format fields, INFO comment, samples.
struct Wav {
    format: u16,
    channels: u16,
    rate_hz: u32,
    byte_rate: u32,
    block_align: u16,
    bits: u16,
    comment: String,
    samples: Vec<i16>,
}

impl Wav {
    /// The largest sample magnitude (panics on a file without samples).
    fn peak(&self) -> u16 {
        self.samples
            .iter()
            .map(|s| s.unsigned_abs())
            .max()
            .expect("samples")
    }
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

/// Parses a RIFF/WAVE file chunk by chunk, checking every size adds up.
fn parse(bytes: &[u8]) -> Wav {
    assert_eq!(&bytes[0..4], b"RIFF");
    assert_eq!(u32_at(bytes, 4) as usize, bytes.len() - 8, "RIFF size");
    assert_eq!(&bytes[8..12], b"WAVE");
    let mut wav = Wav {
        format: 0,
        channels: 0,
        rate_hz: 0,
        byte_rate: 0,
        block_align: 0,
        bits: 0,
        comment: String::new(),
        samples: Vec::new(),
    };
    let mut at = 12;
    let mut seen = Vec::new();
    while at < bytes.len() {
        let id = &bytes[at..at + 4];
        let len = u32_at(bytes, at + 4) as usize;
        let body = &bytes[at + 8..at + 8 + len];
        match id {
            b"fmt " => {
                assert_eq!(len, 16);
                wav.format = u16_at(body, 0);
                wav.channels = u16_at(body, 2);
                wav.rate_hz = u32_at(body, 4);
                wav.byte_rate = u32_at(body, 8);
                wav.block_align = u16_at(body, 12);
                wav.bits = u16_at(body, 14);
            }
            b"LIST" => {
                assert_eq!(&body[0..4], b"INFO");
                assert_eq!(&body[4..8], b"ICMT");
                let text_len = u32_at(body, 8) as usize;
                let text = &body[12..12 + text_len];
                assert_eq!(text.last(), Some(&0), "ICMT is NUL-terminated");
                wav.comment = String::from_utf8(text[..text_len - 1].to_vec()).expect("ASCII");
                assert_eq!(
                    len,
                    4 + 8 + text_len + text_len % 2,
                    "LIST size with padding"
                );
            }
            b"data" => {
                wav.samples = body
                    .chunks_exact(2)
                    .map(|c| i16::from_le_bytes([c[0], c[1]]))
                    .collect();
            }
            other => panic!("unexpected chunk {other:?}"),
        }
        seen.push(id.to_vec());
        at += 8 + len + len % 2;
    }
    assert_eq!(at, bytes.len());
    assert_eq!(seen, [b"fmt ".to_vec(), b"LIST".to_vec(), b"data".to_vec()]);
    wav
}

fn record(cycles: u64, gain: WavGain, axis: Option<usize>) -> (Vec<u8>, WavReport, f64) {
    let config = WavConfig {
        servo_rate_hz: 1.0 / SERVO_PERIOD_S,
        gain,
        axis,
        expected_cycles: 0,
    };
    let mut sink = WavSink::new(&config).expect("wav sink");
    drive(&mut sink, cycles, 2);
    let announced = sink.gain_full_scale_per_m_s();
    let mut bytes = Vec::new();
    let report = sink.finish(&mut bytes).expect("wav written");
    (bytes, report, announced)
}

#[test]
fn header_is_48_khz_mono_16_bit_pcm_with_the_gain_in_the_comment() {
    let cycles = 2000; // 0.1 s at 20 kHz
    let (bytes, report, announced) = record(
        cycles,
        WavGain::Fixed {
            full_scale_per_m_s: 250.0,
        },
        Some(0),
    );
    let wav = parse(&bytes);
    assert_eq!((wav.format, wav.channels, wav.bits), (1, 1, 16));
    assert_eq!(wav.rate_hz, WAV_SAMPLE_RATE_HZ);
    assert_eq!(wav.byte_rate, 2 * WAV_SAMPLE_RATE_HZ);
    assert_eq!(wav.block_align, 2);
    // (cycles − 1) servo periods at 48 kHz, both ends included.
    let expected = ((cycles - 1) as f64 * SERVO_PERIOD_S * 48e3).floor() as usize + 1;
    assert_eq!(wav.samples.len(), expected);
    assert_eq!(report.samples as usize, expected);
    assert_eq!(report.gain_full_scale_per_m_s, 250.0);
    assert_eq!(announced, 250.0);
    assert!(
        wav.comment.contains("gain 2.5e2 full scale per m/s"),
        "{}",
        wav.comment
    );
    assert!(wav.comment.contains("axis 0"), "{}", wav.comment);
    // Each sample is the 1 kHz, 2 mm/s sine × 250 (0.5 of full scale) at its own time, to
    // within linear interpolation's error h²/8·max|f''| (h = servo period) and half an LSB.
    let t0 = cycle_end_s(0);
    let omega = std::f64::consts::TAU * NOISE_HZ;
    let bound = SERVO_PERIOD_S.powi(2) / 8.0 * omega.powi(2) * NOISE_M_S * 250.0 + 0.5 / 32767.0;
    for (k, &s) in wav.samples.iter().enumerate() {
        let t = t0 + k as f64 / 48e3;
        let truth = NOISE_M_S * 250.0 * (omega * t).sin();
        assert!(
            (f64::from(s) / 32767.0 - truth).abs() <= bound,
            "sample {k}: {s} vs {truth}"
        );
    }
    let peak = wav.peak();
    assert!(f64::from(peak) <= 0.5 * 32767.0 + 0.5, "peak {peak}");
    assert_eq!(report.clipped, 0);
}

#[test]
fn resampling_keeps_the_noise_frequency() {
    let (bytes, _, _) = record(4000, WavGain::Auto, Some(1)); // 0.2 s of a 1 kHz tone
    let wav = parse(&bytes);
    let crossings = wav
        .samples
        .windows(2)
        .filter(|w| (w[0] < 0) != (w[1] < 0))
        .count() as f64;
    let duration_s = wav.samples.len() as f64 / 48e3;
    let frequency_hz = crossings / (2.0 * duration_s);
    assert!((frequency_hz - NOISE_HZ).abs() < 10.0, "{frequency_hz} Hz");
}

#[test]
fn automatic_gain_peaks_at_minus_one_dbfs_and_is_reported() {
    let (bytes, report, announced) = record(2000, WavGain::Auto, None);
    let wav = parse(&bytes);
    assert_eq!(report.gain_full_scale_per_m_s, announced);
    assert_eq!(report.clipped, 0);
    let peak = wav.peak();
    let peak_dbfs = 20.0 * (f64::from(peak) / 32767.0).log10();
    // Resampling may fall between input samples: the peak is at most −1 dBFS, and close.
    assert!(
        peak_dbfs <= -1.0 + 1e-3 && peak_dbfs > -1.1,
        "{peak_dbfs} dBFS"
    );
    assert!(
        (report.peak_m_s * report.gain_full_scale_per_m_s - 10f64.powf(-1.0 / 20.0)).abs() < 1e-12
    );
    let gain_text = format!(
        "gain {:e} full scale per m/s",
        report.gain_full_scale_per_m_s
    );
    assert!(wav.comment.contains(&gain_text), "{}", wav.comment);
    assert!(wav.comment.contains("sum of all axes"), "{}", wav.comment);
}

#[test]
fn nonsense_configs_are_refused() {
    let bad_rate = WavConfig {
        servo_rate_hz: 0.0,
        gain: WavGain::Auto,
        axis: None,
        expected_cycles: 0,
    };
    assert!(WavSink::new(&bad_rate).is_err());
    let bad_gain = WavConfig {
        servo_rate_hz: 20e3,
        gain: WavGain::Fixed {
            full_scale_per_m_s: -1.0,
        },
        axis: None,
        expected_cycles: 0,
    };
    assert!(WavSink::new(&bad_gain).is_err());
}
