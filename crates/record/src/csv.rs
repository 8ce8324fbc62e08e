//! CSV of the servo topic, for people who live in pandas.

use crate::{RecordError, RecordResult};
use resodrive_core::{AxisFrame, MAX_TONES, Real, Signals, TraceSink};
use serde::{Deserialize, Serialize};
use std::io::Write;

/// How the CSV sink records.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CsvConfig {
    /// One row on the first servo cycle and every this many after (default 1: every cycle).
    pub every: u32,
    /// Tone slots per axis, each a `tone<i>_amplitude_n` and a `tone<i>_frequency_hz` column
    /// (default [`MAX_TONES`], so no tone is ever dropped; 1 suits single-source, 2 DSDF).
    /// Slots without a tone in a cycle are left empty (NaN in pandas).
    pub tone_columns: usize,
}

impl Default for CsvConfig {
    fn default() -> Self {
        Self {
            every: 1,
            tone_columns: MAX_TONES,
        }
    }
}

/// Per-axis columns before and after the tone columns.
const HEAD_COLUMNS: [&str; 7] = [
    "command_m",
    "command_velocity_m_s",
    "position_m",
    "encoder_m",
    "error_m",
    "velocity_m_s",
    "effort",
];
const TAIL_COLUMNS: [&str; 4] = [
    "electrode",
    "normal_load_n",
    "friction_n",
    "guide_friction_n",
];

/// Writes the servo topic as CSV: a header with units in the names, then one row per
/// recorded servo cycle. Columns: `t_s`, then per axis `command_m`, `command_velocity_m_s`,
/// `position_m`, `encoder_m`, `error_m`, `velocity_m_s`, `effort`, `tone<i>_amplitude_n`,
/// `tone<i>_frequency_hz` (i < [`CsvConfig::tone_columns`]), `electrode` (+1 A / −1 B),
/// `normal_load_n`, `friction_n`, `guide_friction_n`, then the channels of the axis' motor
/// (`vibrator_angle_rad`, `vibrator_tip_velocity_m_s` for the resonant plate), prefixed
/// `<axis>.` when there is more than one axis (`x.position_m`). Floats print shortest round-trip, so the bytes are deterministic.
/// Buffered inside, and the buffer goes to `W` in whole rows only ([`CSV_FLUSH_BYTES`] at a
/// time; pass an unbuffered `File`), so a killed run leaves a file readable to its last full
/// row. A write error is kept, returned by [`CsvSink::finish`], and stops writing.
pub struct CsvSink<W: Write> {
    out: W,
    buf: Vec<u8>,
    /// Per axis, how many motor channels its columns end with.
    channels: Vec<usize>,
    every: u64,
    tone_columns: usize,
    cycles: u64,
    rows: u64,
    error: Option<RecordError>,
}

impl<W: Write> CsvSink<W> {
    /// Writes the header for the axes `axes` (stage order, as the engine's frames): each its
    /// name and the channels of its motor (`MotorModel::signals`).
    pub fn new<S: AsRef<str>>(
        writer: W,
        axes: &[(S, &'static Signals)],
        config: &CsvConfig,
    ) -> RecordResult<Self> {
        let axis_names: Vec<&str> = axes.iter().map(|(name, _)| name.as_ref()).collect();
        if axis_names.is_empty() {
            return Err(RecordError::config("CSV: no axes"));
        }
        if config.every == 0 {
            return Err(RecordError::config("CSV: `every` must be at least 1"));
        }
        for &name in &axis_names {
            if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
                return Err(RecordError::config(format!(
                    "CSV: axis name `{name}` cannot head a column"
                )));
            }
        }
        let mut out = Vec::with_capacity(CSV_FLUSH_BYTES + 4096);
        out.write_all(b"t_s")?;
        for (name, signals) in axes {
            let prefix = if axes.len() > 1 {
                format!("{}.", name.as_ref())
            } else {
                String::new()
            };
            for column in HEAD_COLUMNS {
                write!(out, ",{prefix}{column}")?;
            }
            for i in 0..config.tone_columns {
                write!(
                    out,
                    ",{prefix}tone{i}_amplitude_n,{prefix}tone{i}_frequency_hz"
                )?;
            }
            for column in TAIL_COLUMNS {
                write!(out, ",{prefix}{column}")?;
            }
            for channel in signals.channels {
                write!(out, ",{prefix}{}", channel.name)?;
            }
        }
        out.write_all(b"\n")?;
        Ok(Self {
            out: writer,
            buf: out,
            channels: axes.iter().map(|(_, s)| s.channels.len()).collect(),
            every: u64::from(config.every),
            tone_columns: config.tone_columns,
            cycles: 0,
            rows: 0,
            error: None,
        })
    }

    /// The first write error, if any (the sink has stopped writing since).
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// Data rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and hands back the stream, or the first error met.
    pub fn finish(mut self) -> RecordResult<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.write_all(&self.buf)?;
        self.out.flush()?;
        Ok(self.out)
    }

    fn write_row(&mut self, t_s: Real, axes: &[AxisFrame]) -> std::io::Result<()> {
        self.format_row(t_s, axes)?;
        if self.buf.len() >= CSV_FLUSH_BYTES {
            self.out.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    fn format_row(&mut self, t_s: Real, axes: &[AxisFrame]) -> std::io::Result<()> {
        let out = &mut self.buf;
        write_real(out, t_s)?;
        for (frame, &channels) in axes.iter().zip(&self.channels) {
            for value in [
                frame.command_m,
                frame.command_velocity_m_s,
                frame.position_m,
                frame.encoder_m,
                frame.error_m,
                frame.velocity_m_s,
                frame.effort,
            ] {
                out.write_all(b",")?;
                write_real(out, value)?;
            }
            let tones = frame.waveform.tones();
            for i in 0..self.tone_columns {
                match tones.get(i) {
                    Some(tone) => {
                        out.write_all(b",")?;
                        write_real(out, tone.amplitude_n)?;
                        out.write_all(b",")?;
                        write_real(out, tone.frequency_hz)?;
                    }
                    None => out.write_all(b",,")?,
                }
            }
            out.write_all(if frame.waveform.electrode.sign() > 0.0 {
                b",1"
            } else {
                b",-1"
            })?;
            let tail = [
                frame.normal_load_n,
                frame.friction_n,
                frame.guide_friction_n,
            ];
            for &value in tail.iter().chain(&frame.channels[..channels]) {
                out.write_all(b",")?;
                write_real(out, value)?;
            }
        }
        // A frame missing for an axis leaves its cells empty, so every row has every column.
        for &channels in self.channels.iter().skip(axes.len()) {
            let per_axis =
                HEAD_COLUMNS.len() + 2 * self.tone_columns + TAIL_COLUMNS.len() + channels;
            for _ in 0..per_axis {
                out.write_all(b",")?;
            }
        }
        out.write_all(b"\n")
    }
}

/// Bytes of whole rows [`CsvSink`] collects before writing them out (64 KiB: about 200
/// rows of one axis, 10 ms at 20 kHz).
pub const CSV_FLUSH_BYTES: usize = 64 * 1024;

/// Shortest round-trip decimal (the JSON formatter's: `2e-9`, `0.5`, `20.0`); an empty cell
/// for a non-finite value.
#[inline]
fn write_real(out: &mut impl Write, value: Real) -> std::io::Result<()> {
    if value.is_finite() {
        serde_json::to_writer(out, &value).map_err(std::io::Error::other)
    } else {
        Ok(())
    }
}

impl<W: Write> TraceSink for CsvSink<W> {
    fn servo(&mut self, _cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        debug_assert_eq!(
            axes.len(),
            self.channels.len(),
            "one frame per axis of the header"
        );
        let due = self.cycles.is_multiple_of(self.every);
        self.cycles += 1;
        if !due || self.error.is_some() {
            return;
        }
        match self.write_row(t_s, axes) {
            Ok(()) => self.rows += 1,
            Err(e) => self.error = Some(e.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_core::{Channel, ModeDirection, Tone, Waveform};

    /// One motor channel.
    const ONE: Signals = Signals {
        channels: &[Channel {
            name: "element_velocity_m_s",
            unit: "m/s",
            description: "Element velocity",
            substep: None,
        }],
        noise: Some(0),
    };

    #[test]
    fn one_axis_has_no_prefix_and_rows_match_the_header() {
        let mut sink = CsvSink::new(
            Vec::new(),
            &[("x", &ONE)],
            &CsvConfig {
                every: 2,
                tone_columns: 1,
            },
        )
        .expect("sink");
        let mut waveform = Waveform::silent();
        waveform.push(Tone {
            amplitude_n: 20.0,
            frequency_hz: 155e3,
            phase_rad: 0.0,
            mode: ModeDirection::OBLIQUE,
        });
        for cycle in 0..5u64 {
            let f = AxisFrame {
                position_m: cycle as Real * 1e-9,
                waveform,
                signals: &ONE,
                channels: [cycle as Real * 1e-3, 0.0, 0.0, 0.0],
                ..Default::default()
            };
            sink.servo(cycle, cycle as Real * 5e-5, &[f]);
        }
        assert_eq!(sink.rows(), 3);
        let text = String::from_utf8(sink.finish().expect("finish")).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("t_s,command_m,"), "{}", lines[0]);
        assert!(lines[0].contains(",tone0_amplitude_n,tone0_frequency_hz,electrode,"));
        let n = lines[0].split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == n));
        let row2: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(row2[0], "0.0001");
        assert_eq!(row2[3], "2e-9");
        assert_eq!(row2[8], "20.0");
        assert!(lines[0].ends_with(",guide_friction_n,element_velocity_m_s"));
        assert_eq!(row2.last(), Some(&"0.002"));
    }

    #[test]
    fn several_axes_are_prefixed() {
        let sink = CsvSink::new(
            Vec::new(),
            &[("x", &Signals::NONE), ("y", &ONE)],
            &CsvConfig::default(),
        )
        .expect("sink");
        let text = String::from_utf8(sink.finish().expect("finish")).expect("utf8");
        assert!(text.starts_with("t_s,x.command_m,"));
        assert!(text.contains(",y.position_m,"));
        assert!(text.contains(",x.tone3_frequency_hz,"));
        assert!(text.contains(",x.guide_friction_n,y.command_m,"));
        assert!(
            text.trim_end()
                .ends_with(",y.guide_friction_n,y.element_velocity_m_s")
        );
    }
}
