//! The vibrator noise signal as a WAV file: hear what the motor sings.

use crate::{RecordError, RecordResult};
use resodrive_core::{AxisFrame, Real, TraceSink};
use serde::{Deserialize, Serialize};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};

/// Sample rate of the WAV files [Hz].
pub const WAV_SAMPLE_RATE_HZ: u32 = 48_000;

/// Peak level of [`WavGain::Auto`]: −1 dBFS = 10^(−1/20) of full scale.
const AUTO_PEAK_FULL_SCALE: Real = 0.891_250_938_133_745_5;

/// How vibrator tip velocity [m/s] maps to the WAV's full scale (±1 = ±32767).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WavGain {
    /// Loudest sample at −1 dBFS; the gain used is reported by [`WavSink::finish`].
    #[default]
    Auto,
    /// A fixed gain [full scale per m/s] (e.g. 1e3: 1 mm/s is full scale); louder samples clip.
    Fixed {
        /// Full scale per m/s of tip velocity (> 0).
        full_scale_per_m_s: Real,
    },
}

/// How the WAV sink records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavConfig {
    /// Servo rate [Hz] (the rate frames arrive at, e.g. 20 000).
    pub servo_rate_hz: Real,
    /// Gain (default automatic, peak at −1 dBFS).
    #[serde(default)]
    pub gain: WavGain,
    /// Which axis to hear; `None` (default) mixes all axes (sum of their tip velocities).
    #[serde(default)]
    pub axis: Option<usize>,
    /// Servo cycles to reserve room for (avoids regrowing the buffer mid-run; 0 = none).
    #[serde(default)]
    pub expected_cycles: usize,
}

/// What [`WavSink::finish`] wrote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WavReport {
    /// Gain used [full scale per m/s] (also in the file's LIST/INFO ICMT comment).
    pub gain_full_scale_per_m_s: Real,
    /// Largest |tip velocity| recorded [m/s].
    pub peak_m_s: Real,
    /// Samples written (at [`WAV_SAMPLE_RATE_HZ`]).
    pub samples: u64,
    /// Samples clipped at full scale (0 with [`WavGain::Auto`]).
    pub clipped: u64,
    /// Duration of the sound [s].
    pub duration_s: Real,
}

/// Collects the motor's noise signal ([`AxisFrame::noise_m_s`], the vibrator tip velocity for
/// the resonant plate; once per servo cycle) and, at [`WavSink::finish`], writes it resampled to 48 kHz as mono 16-bit PCM.
/// The gain is known before the file is opened ([`WavSink::gain_full_scale_per_m_s`]), so the
/// caller can put it in the file name.
pub struct WavSink {
    config: WavConfig,
    samples: Vec<Real>,
    peak_m_s: Real,
}

impl WavSink {
    /// A collector for `config`.
    pub fn new(config: &WavConfig) -> RecordResult<Self> {
        if !(config.servo_rate_hz.is_finite() && config.servo_rate_hz > 0.0) {
            return Err(RecordError::config(format!(
                "WAV: servo_rate_hz must be positive, got {}",
                config.servo_rate_hz
            )));
        }
        if let WavGain::Fixed { full_scale_per_m_s } = config.gain
            && !(full_scale_per_m_s.is_finite() && full_scale_per_m_s > 0.0)
        {
            return Err(RecordError::config(format!(
                "WAV: gain must be positive, got {full_scale_per_m_s} full scale per m/s"
            )));
        }
        Ok(Self {
            config: config.clone(),
            samples: Vec::with_capacity(config.expected_cycles),
            peak_m_s: 0.0,
        })
    }

    /// The signal so far, one sample per servo cycle [m/s].
    pub fn samples(&self) -> &[Real] {
        &self.samples
    }

    /// The gain [full scale per m/s] the file would be written with now.
    pub fn gain_full_scale_per_m_s(&self) -> Real {
        match self.config.gain {
            WavGain::Auto => auto_gain(self.peak_m_s),
            WavGain::Fixed { full_scale_per_m_s } => full_scale_per_m_s,
        }
    }

    /// Resamples to 48 kHz, writes the WAV to `writer` and reports the gain used.
    pub fn finish<W: Write>(self, writer: W) -> RecordResult<WavReport> {
        let gain = self.gain_full_scale_per_m_s();
        let mut resampled = Vec::new();
        resample_linear(
            &self.samples,
            self.config.servo_rate_hz,
            Real::from(WAV_SAMPLE_RATE_HZ),
            &mut resampled,
        );
        let comment = wav_comment(&self.config, gain);
        let clipped = write_wav_mono_16(writer, &resampled, WAV_SAMPLE_RATE_HZ, gain, &comment)?;
        Ok(WavReport {
            gain_full_scale_per_m_s: gain,
            peak_m_s: self.peak_m_s,
            samples: resampled.len() as u64,
            clipped,
            duration_s: resampled.len() as Real / Real::from(WAV_SAMPLE_RATE_HZ),
        })
    }
}

impl TraceSink for WavSink {
    fn servo(&mut self, _cycle: u64, _t_s: Real, axes: &[AxisFrame]) {
        let v = mix(self.config.axis, axes);
        self.peak_m_s = self.peak_m_s.max(v.abs());
        self.samples.push(v);
    }
}

/// Gain [full scale per m/s] putting a peak of `peak_m_s` at −1 dBFS; 1 for a silent signal.
pub fn auto_gain(peak_m_s: Real) -> Real {
    if peak_m_s.is_finite() && peak_m_s > 0.0 {
        AUTO_PEAK_FULL_SCALE / peak_m_s
    } else {
        1.0
    }
}

/// Linear-interpolation resampler: `input` sampled at `input_rate_hz` (first sample at t = 0)
/// into `out` at `output_rate_hz`, covering the same span (`out` is cleared first). Fine for
/// upsampling (servo rate → 48 kHz); downsampling aliases (no low-pass filter).
pub fn resample_linear(
    input: &[Real],
    input_rate_hz: Real,
    output_rate_hz: Real,
    out: &mut Vec<Real>,
) {
    out.clear();
    let Some(&last) = input.last() else { return };
    if !(input_rate_hz > 0.0 && output_rate_hz > 0.0) {
        return;
    }
    let span = (input.len() - 1) as Real;
    // Output samples at k / f_out for k / f_out ≤ (n − 1) / f_in; the tiny slack keeps a sample
    // that falls exactly on the last input despite rounding.
    let n_out = (span * output_rate_hz / input_rate_hz + 1e-9).floor() as usize + 1;
    out.reserve(n_out);
    for k in 0..n_out {
        let position = (k as Real * input_rate_hz / output_rate_hz).min(span);
        let i = position.floor() as usize;
        let value = match input.get(i + 1) {
            Some(&next) => {
                let frac = position - i as Real;
                input[i] + frac * (next - input[i])
            }
            None => last,
        };
        out.push(value);
    }
}

/// Writes `samples` × `gain` (full scale = ±1, clipped beyond) as a mono 16-bit PCM WAV at
/// `sample_rate_hz`, with `comment` in a LIST/INFO ICMT chunk (RIFF: `fmt `, `LIST`, `data`).
/// Returns the number of clipped samples. Writes through its own buffer.
pub fn write_wav_mono_16<W: Write>(
    writer: W,
    samples: &[Real],
    sample_rate_hz: u32,
    gain: Real,
    comment: &str,
) -> RecordResult<u64> {
    let mut out = BufWriter::with_capacity(64 * 1024, writer);
    write_header_16(&mut out, samples.len(), sample_rate_hz, gain, comment)?;
    let mut clipped = 0u64;
    for &s in samples {
        clipped += u64::from(write_sample_16(&mut out, s, gain)?);
    }
    out.into_inner()
        .map_err(|e| RecordError::Io(e.into_error()))?
        .flush()?;
    Ok(clipped)
}

/// The RIFF header of [`write_wav_mono_16`] for `samples` samples (checks gain and rate).
fn write_header_16(
    out: &mut impl Write,
    samples: usize,
    sample_rate_hz: u32,
    gain: Real,
    comment: &str,
) -> RecordResult<()> {
    if !(gain.is_finite() && gain > 0.0) || sample_rate_hz == 0 {
        return Err(RecordError::config(format!(
            "WAV: gain {gain} and sample rate {sample_rate_hz} Hz must be positive"
        )));
    }
    // ICMT holds a NUL-terminated string, padded to an even length.
    let text: Vec<u8> = comment.bytes().filter(|&b| b != 0).chain([0]).collect();
    let icmt_len = text.len();
    let icmt_padded = icmt_len + icmt_len % 2;
    let list_len = 4 + 8 + icmt_padded;
    let data_len = samples.saturating_mul(2);
    let riff_len = (4 + (8 + 16) + (8 + list_len) + 8).saturating_add(data_len);
    let too_long = || RecordError::config("WAV: more than 4 GiB of samples");
    let riff_len = u32::try_from(riff_len).map_err(|_| too_long())?;
    let data_len = u32::try_from(data_len).map_err(|_| too_long())?;
    out.write_all(b"RIFF")?;
    out.write_all(&riff_len.to_le_bytes())?;
    out.write_all(b"WAVE")?;
    out.write_all(b"fmt ")?;
    out.write_all(&16u32.to_le_bytes())?;
    out.write_all(&1u16.to_le_bytes())?; // PCM
    out.write_all(&1u16.to_le_bytes())?; // mono
    out.write_all(&sample_rate_hz.to_le_bytes())?;
    out.write_all(&(sample_rate_hz * 2).to_le_bytes())?; // byte rate
    out.write_all(&2u16.to_le_bytes())?; // block align
    out.write_all(&16u16.to_le_bytes())?; // bits per sample
    out.write_all(b"LIST")?;
    out.write_all(&(list_len as u32).to_le_bytes())?;
    out.write_all(b"INFO")?;
    out.write_all(b"ICMT")?;
    out.write_all(&(icmt_len as u32).to_le_bytes())?;
    out.write_all(&text)?;
    if icmt_padded > icmt_len {
        out.write_all(&[0])?;
    }
    out.write_all(b"data")?;
    out.write_all(&data_len.to_le_bytes())?;
    Ok(())
}

/// One sample of [`write_wav_mono_16`]; true if it clipped.
#[inline]
fn write_sample_16(out: &mut impl Write, s: Real, gain: Real) -> std::io::Result<bool> {
    let scaled = if s.is_finite() { s * gain } else { 0.0 };
    let code = (scaled.clamp(-1.0, 1.0) * 32767.0).round() as i16;
    out.write_all(&code.to_le_bytes())?;
    Ok(scaled.abs() > 1.0)
}

/// Bytes of the spool's header ([`WavSpool`]): RIFF, a 16-byte `fmt ` and the `data` header.
const SPOOL_HEADER_BYTES: u64 = 44;

/// Spooled samples between two rewrites of the spool's header (2^16: 3.3 s at 20 kHz), so a
/// killed run leaves a WAV whose header covers all but the last few seconds.
const SPOOL_HEADER_EVERY: u64 = 1 << 16;

/// The streaming form of [`WavSink`]: each servo cycle's sample goes straight to disk, so
/// the memory does not grow with the run.
///
/// The spool is itself a WAV, mono 64-bit float at the servo rate (the raw tip velocity
/// [m/s]), its header rewritten every [`SPOOL_HEADER_EVERY`] samples and on
/// [`WavSpool::finish`]: a killed run leaves it readable (`scipy.io.wavfile`,
/// `soundfile`). [`write_wav_from_spool`] then writes the 48 kHz 16-bit file with the gain of
/// the whole signal, byte for byte what [`WavSink::finish`] writes for the same frames.
pub struct WavSpool<W: Write + Seek> {
    config: WavConfig,
    out: W,
    samples: u64,
    peak_m_s: Real,
    error: Option<RecordError>,
}

/// What a finished [`WavSpool`] holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpoolInfo {
    /// Samples spooled (one per servo cycle).
    pub samples: u64,
    /// Largest |tip velocity| [m/s].
    pub peak_m_s: Real,
}

impl<W: Write + Seek> WavSpool<W> {
    /// Starts the spool on `out` (a buffered file) for `config` (checked as [`WavSink::new`]).
    pub fn new(mut out: W, config: &WavConfig) -> RecordResult<Self> {
        WavSink::new(&WavConfig {
            expected_cycles: 0,
            ..config.clone()
        })?;
        write_spool_header(&mut out, config.servo_rate_hz, 0)?;
        Ok(Self {
            config: config.clone(),
            out,
            samples: 0,
            peak_m_s: 0.0,
            error: None,
        })
    }

    /// The first write error, if any (the spool has stopped writing since).
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// Rewrites the header for the samples so far and hands back the stream and what it
    /// holds, or the first error met.
    pub fn finish(mut self) -> RecordResult<(W, SpoolInfo)> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.patch_header()?;
        self.out.flush()?;
        Ok((
            self.out,
            SpoolInfo {
                samples: self.samples,
                peak_m_s: self.peak_m_s,
            },
        ))
    }

    fn patch_header(&mut self) -> std::io::Result<()> {
        let end = SPOOL_HEADER_BYTES + 8 * self.samples;
        self.out.seek(SeekFrom::Start(0))?;
        write_spool_header(&mut self.out, self.config.servo_rate_hz, self.samples)?;
        self.out.seek(SeekFrom::Start(end))?;
        Ok(())
    }
}

impl<W: Write + Seek> TraceSink for WavSpool<W> {
    fn servo(&mut self, _cycle: u64, _t_s: Real, axes: &[AxisFrame]) {
        if self.error.is_some() {
            return;
        }
        let v = mix(self.config.axis, axes);
        self.peak_m_s = self.peak_m_s.max(v.abs());
        let written = self.out.write_all(&v.to_le_bytes()).and_then(|()| {
            self.samples += 1;
            if self.samples.is_multiple_of(SPOOL_HEADER_EVERY) {
                self.patch_header()
            } else {
                Ok(())
            }
        });
        if let Err(e) = written {
            self.error = Some(e.into());
        }
    }
}

/// The spool's header: mono IEEE float 64-bit at the servo rate (rounded to whole Hz);
/// sizes saturate at 4 GiB (a spool beyond 3.1 h at 20 kHz is then read to its end).
fn write_spool_header(
    out: &mut impl Write,
    servo_rate_hz: Real,
    samples: u64,
) -> std::io::Result<()> {
    let rate = servo_rate_hz.round().clamp(1.0, Real::from(u32::MAX / 8)) as u32;
    let data_len = u32::try_from(samples.saturating_mul(8)).unwrap_or(u32::MAX);
    let riff_len = data_len.saturating_add(36);
    out.write_all(b"RIFF")?;
    out.write_all(&riff_len.to_le_bytes())?;
    out.write_all(b"WAVE")?;
    out.write_all(b"fmt ")?;
    out.write_all(&16u32.to_le_bytes())?;
    out.write_all(&3u16.to_le_bytes())?; // IEEE float
    out.write_all(&1u16.to_le_bytes())?; // mono
    out.write_all(&rate.to_le_bytes())?;
    out.write_all(&(rate * 8).to_le_bytes())?; // byte rate
    out.write_all(&8u16.to_le_bytes())?; // block align
    out.write_all(&64u16.to_le_bytes())?; // bits per sample
    out.write_all(b"data")?;
    out.write_all(&data_len.to_le_bytes())
}

/// The sample [`WavSink`] records for one servo cycle: the chosen axis' noise signal or the
/// sum over all axes [m/s] (an axis whose motor declares none adds 0), 0 when not finite.
#[inline]
fn mix(axis: Option<usize>, axes: &[AxisFrame]) -> Real {
    let v = match axis {
        Some(axis) => axes.get(axis).map_or(0.0, AxisFrame::noise_m_s),
        None => axes.iter().map(AxisFrame::noise_m_s).sum(),
    };
    if v.is_finite() { v } else { 0.0 }
}

/// Writes the 48 kHz 16-bit WAV of a finished spool (`spool` positioned anywhere; `info` from
/// [`WavSpool::finish`]) to `writer`, reading the spool once in blocks: the bytes of
/// [`WavSink::finish`] for the same frames and `config`.
pub fn write_wav_from_spool<R: Read + Seek, W: Write>(
    mut spool: R,
    info: &SpoolInfo,
    config: &WavConfig,
    writer: W,
) -> RecordResult<WavReport> {
    let gain = match config.gain {
        WavGain::Auto => auto_gain(info.peak_m_s),
        WavGain::Fixed { full_scale_per_m_s } => full_scale_per_m_s,
    };
    let (input_rate_hz, output_rate_hz) = (config.servo_rate_hz, Real::from(WAV_SAMPLE_RATE_HZ));
    // resample_linear's count: output samples at k / f_out up to the last input sample.
    let n_out = if info.samples == 0 || !(input_rate_hz > 0.0) {
        0
    } else {
        let span = (info.samples - 1) as Real;
        (span * output_rate_hz / input_rate_hz + 1e-9).floor() as u64 + 1
    };
    let n_out_usize = usize::try_from(n_out)
        .map_err(|_| RecordError::config("WAV: more than 4 GiB of samples"))?;
    let mut out = BufWriter::with_capacity(64 * 1024, writer);
    write_header_16(
        &mut out,
        n_out_usize,
        WAV_SAMPLE_RATE_HZ,
        gain,
        &wav_comment(config, gain),
    )?;
    spool.seek(SeekFrom::Start(SPOOL_HEADER_BYTES))?;
    let mut input = std::io::BufReader::with_capacity(64 * 1024, spool);
    let read_sample = |input: &mut std::io::BufReader<R>| -> RecordResult<Real> {
        let mut bytes = [0u8; 8];
        input.read_exact(&mut bytes)?;
        Ok(Real::from_le_bytes(bytes))
    };
    // The two input samples around the current output time, as resample_linear reads them.
    let (mut index, mut current, mut next) = (0u64, 0.0, None);
    if info.samples > 0 {
        current = read_sample(&mut input)?;
        if info.samples > 1 {
            next = Some(read_sample(&mut input)?);
        }
    }
    let span = info.samples.saturating_sub(1) as Real;
    let mut clipped = 0u64;
    for k in 0..n_out {
        let position = (k as Real * input_rate_hz / output_rate_hz).min(span);
        let i = position.floor() as u64;
        while index < i {
            index += 1;
            current = next.unwrap_or(current);
            next = if index + 1 < info.samples {
                Some(read_sample(&mut input)?)
            } else {
                None
            };
        }
        let value = match next {
            Some(next) => {
                let frac = position - i as Real;
                current + frac * (next - current)
            }
            None => current,
        };
        clipped += u64::from(write_sample_16(&mut out, value, gain)?);
    }
    out.into_inner()
        .map_err(|e| RecordError::Io(e.into_error()))?
        .flush()?;
    Ok(WavReport {
        gain_full_scale_per_m_s: gain,
        peak_m_s: info.peak_m_s,
        samples: n_out,
        clipped,
        duration_s: n_out as Real / output_rate_hz,
    })
}

/// The ICMT comment of the WAV files.
fn wav_comment(config: &WavConfig, gain: Real) -> String {
    let source = match config.axis {
        Some(axis) => format!("axis {axis}"),
        None => "sum of all axes".to_owned(),
    };
    format!(
        "resodrive vibrator tip velocity ({source}); gain {gain:e} full scale per m/s; \
         servo rate {} Hz, linearly resampled to {WAV_SAMPLE_RATE_HZ} Hz",
        config.servo_rate_hz
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_core::{Channel, Signals};
    use std::f64::consts::TAU;

    #[test]
    fn resampling_a_ramp_stays_on_the_ramp() {
        let input: Vec<Real> = (0..11).map(|i| i as Real).collect(); // 10 intervals at 20 kHz
        let mut out = Vec::new();
        resample_linear(&input, 20e3, 48e3, &mut out);
        assert_eq!(out.len(), 25); // 0.5 ms at 48 kHz: 24 intervals
        for (k, v) in out.iter().enumerate() {
            assert!(
                (v - k as Real * 20.0 / 48.0).abs() < 1e-12,
                "sample {k}: {v}"
            );
        }
        assert_eq!(out[24], 10.0);
    }

    #[test]
    fn auto_gain_puts_the_peak_at_minus_one_dbfs() {
        let g = auto_gain(2e-3);
        assert!((20.0 * (g * 2e-3).log10() + 1.0).abs() < 1e-12);
        assert_eq!(auto_gain(0.0), 1.0);
    }

    /// One channel, the noise signal.
    const NOISE: Signals = Signals {
        channels: &[Channel {
            name: "tip_velocity_m_s",
            unit: "m/s",
            description: "Tip velocity",
            substep: None,
        }],
        noise: Some(0),
    };

    /// A tip velocity with a tone, a step and a non-finite sample.
    fn frames(n: usize) -> Vec<[AxisFrame; 2]> {
        (0..n)
            .map(|k| {
                let t = k as Real / 20e3;
                let v = 1e-4 * (TAU * 440.0 * t).sin() + if k > n / 2 { 3e-5 } else { 0.0 };
                [
                    AxisFrame {
                        signals: &NOISE,
                        channels: [if k == 7 { Real::NAN } else { v }, 0.0, 0.0, 0.0],
                        ..Default::default()
                    },
                    AxisFrame {
                        signals: &NOISE,
                        channels: [0.5 * v, 0.0, 0.0, 0.0],
                        ..Default::default()
                    },
                ]
            })
            .collect()
    }

    #[test]
    fn the_spool_writes_the_bytes_of_the_in_memory_sink() {
        for (n, rate, gain, axis) in [
            (0, 20e3, WavGain::Auto, None),
            (1, 20e3, WavGain::Auto, None),
            (2, 20e3, WavGain::Auto, Some(1)),
            (5001, 20e3, WavGain::Auto, None),
            (70_001, 20e3, WavGain::Auto, Some(0)),
            (
                3333,
                7e3,
                WavGain::Fixed {
                    full_scale_per_m_s: 2e4,
                },
                None,
            ),
            (3333, 96e3, WavGain::Auto, None),
        ] {
            let config = WavConfig {
                servo_rate_hz: rate,
                gain,
                axis,
                expected_cycles: 0,
            };
            let mut sink = WavSink::new(&config).expect("sink");
            let mut spool =
                WavSpool::new(std::io::Cursor::new(Vec::new()), &config).expect("spool");
            for (k, f) in frames(n).iter().enumerate() {
                sink.servo(k as u64, 0.0, f);
                spool.servo(k as u64, 0.0, f);
            }
            let mut reference = Vec::new();
            let expected = sink.finish(&mut reference).expect("reference WAV");
            let (cursor, info) = spool.finish().expect("spool closes");
            assert_eq!(info.samples, n as u64);
            // The spool is a float WAV of all its samples.
            let bytes = cursor.get_ref();
            assert_eq!(bytes.len() as u64, SPOOL_HEADER_BYTES + 8 * n as u64);
            assert_eq!(&bytes[40..44], &(8 * n as u32).to_le_bytes());
            let mut written = Vec::new();
            let report =
                write_wav_from_spool(std::io::Cursor::new(bytes), &info, &config, &mut written)
                    .expect("WAV from the spool");
            assert_eq!(report, expected, "{n} samples at {rate} Hz");
            assert!(
                written == reference,
                "{n} samples at {rate} Hz: bytes differ"
            );
        }
    }

    #[test]
    fn fixed_gain_clips_and_counts() {
        let mut bytes = Vec::new();
        let clipped =
            write_wav_mono_16(&mut bytes, &[0.5, 2.0, -3.0], 48_000, 1.0, "odd").expect("writes");
        assert_eq!(clipped, 2);
        let data = &bytes[bytes.len() - 6..];
        assert_eq!(i16::from_le_bytes([data[0], data[1]]), 16384);
        assert_eq!(i16::from_le_bytes([data[2], data[3]]), 32767);
        assert_eq!(i16::from_le_bytes([data[4], data[5]]), -32767);
    }
}
