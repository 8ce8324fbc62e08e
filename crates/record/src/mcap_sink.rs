//! The MCAP trace: what Foxglove and the `mcap` readers open.

use crate::chain::{ChainFrames, KinematicChain};
use crate::mcap_writer::{ChunkOptions, ChunkedWriter};
use crate::messages::{self, Stamp, time_ns};
use crate::schemas::{self, MetricsKind};
use crate::{RecordError, RecordResult};
use resodrive_core::{AxisFrame, Real, Signals, SubstepFrame, TraceSink};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;

/// Name of the metadata record that describes the run.
pub const METADATA_NAME: &str = "resodrive";
/// Topic of the `foxglove.FrameTransforms` messages.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the metrics message written by [`McapSink::finish`].
pub const METRICS_TOPIC: &str = "/resodrive/metrics";

/// Topic of axis `axis`'s servo messages: `/resodrive/<axis>/servo`.
pub fn servo_topic(axis: &str) -> String {
    format!("/resodrive/{axis}/servo")
}

/// Topic of axis `axis`'s substep messages: `/resodrive/<axis>/substep`.
pub fn substep_topic(axis: &str) -> String {
    format!("/resodrive/{axis}/substep")
}

/// What produced the run, stored in the metadata record [`METADATA_NAME`] under the keys
/// `stage`, `command_line`, `version` and `seed`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// The stage file, verbatim (TOML text).
    pub stage_toml: String,
    /// The command line that started the run (arguments joined by spaces).
    pub command_line: String,
    /// resodrive version (e.g. `"0.1.0"`); also names the writing library in the MCAP header.
    pub version: String,
    /// Seed of the run's random numbers (decimal in the metadata).
    pub seed: u64,
}

/// How the MCAP sink records.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct McapConfig {
    /// Write `/resodrive/<axis>/substep`, one message every this many substeps of each axis
    /// (the first one included); 0 (default) writes none and asks the engine for none.
    pub substep_every: u32,
    /// Publish `/tf` on the first servo cycle and every this many after (default 20: 1 kHz at
    /// a 20 kHz servo rate); 0 publishes none.
    pub tf_every: u32,
    /// zstd level of the chunks (default [`DEFAULT_ZSTD_LEVEL`]); negative levels are zstd's
    /// fast levels (`-1` to `-7` here: less CPU, larger files), up to 19. Measured on a
    /// one-axis trace (docs/performance.md, "Recording"): level 1 is the smallest file of
    /// levels −7 to 3 at ≈ 2.2 µs a servo cycle, −3 takes ≈ 20 % less CPU for a 50 % larger
    /// file, 3 and above cost more and are no smaller.
    pub zstd_level: i32,
    /// zstd worker threads (default 0: compress in the thread that writes, which for the CLI
    /// is already a writer thread beside the simulation, see [`crate::BackgroundSink`]). A
    /// worker does not overlap with the writer here: a 1 MiB chunk is smaller than zstd's
    /// multithreaded job, so the job only starts when the chunk is closed and the writer
    /// waits for it; measured on a one-axis trace, 1 worker cost 4.0 µs per cycle against 3.3
    /// for none. Fixed here, never from the CPU count, so the bytes do not depend on the
    /// machine.
    pub compression_threads: u32,
    /// Target uncompressed chunk size [bytes] (default 1 MiB).
    pub chunk_size_bytes: u64,
    /// Close the open chunk and flush the stream every this many servo cycles (default
    /// [`FLUSH_EVERY_CYCLES`]: 0.5 s at 20 kHz), so a killed run leaves every chunk but the
    /// last half second on disk for `resodrive recover`; 0 flushes only when a chunk fills.
    /// Counted in cycles, not wall time, so the bytes stay the same run to run.
    pub flush_every_cycles: u64,
    /// Which document [`McapSink::finish`] will write on `/resodrive/metrics` (default
    /// [`MetricsKind::Run`]), so that the channel's schema names its fields.
    pub metrics: MetricsKind,
}

/// Default of [`McapConfig::chunk_size_bytes`]: 1 MiB, the `mcap` crate's default.
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 1024 * 1024;

/// Default of [`McapConfig::zstd_level`].
pub const DEFAULT_ZSTD_LEVEL: i32 = 1;

/// The zstd levels [`McapConfig::zstd_level`] accepts: zstd's fast levels down to −7 (below,
/// the files grow and the time does not fall), its levels up to 19 (above, zstd's "ultra"
/// levels want a larger window than the readers allocate).
pub const ZSTD_LEVELS: std::ops::RangeInclusive<i32> = -7..=19;

/// Default of [`McapConfig::flush_every_cycles`]: 10 000 servo cycles (0.5 s at 20 kHz;
/// about 1.2 MB of messages per axis, near the 1 MiB chunk size, so chunks stay full).
pub const FLUSH_EVERY_CYCLES: u64 = 10_000;

impl Default for McapConfig {
    fn default() -> Self {
        Self {
            substep_every: 0,
            tf_every: 20,
            zstd_level: DEFAULT_ZSTD_LEVEL,
            compression_threads: 0,
            chunk_size_bytes: DEFAULT_CHUNK_SIZE_BYTES,
            flush_every_cycles: FLUSH_EVERY_CYCLES,
            metrics: MetricsKind::Run,
        }
    }
}

/// `value` with every `null` object member removed, at any depth (array items are kept).
fn without_nulls(value: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| (k.clone(), without_nulls(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.iter().map(without_nulls).collect()),
        other => other.clone(),
    }
}

/// One axis's channels and counters.
struct AxisChannels {
    /// The motor's channels, as the axis' schemas name them.
    signals: &'static Signals,
    servo: u16,
    servo_sequence: u32,
    substep: Option<u16>,
    substep_sequence: u32,
    substeps_seen: u64,
}

/// Writes a run as MCAP: JSON messages with `jsonschema` schemas, zstd chunks, summary and
/// indexes, log time = publish time = simulated time [ns].
///
/// Channels: `/resodrive/<axis>/servo` (every servo cycle), `/resodrive/<axis>/substep` (when
/// [`McapConfig::substep_every`] > 0), `/tf` (`foxglove.FrameTransforms`, every
/// [`McapConfig::tf_every`] cycles), `/resodrive/metrics` (once, from [`McapSink::finish`]);
/// the metadata record `resodrive` ([`RunInfo`]) comes first.
///
/// Same inputs give the same bytes: no clock is read, channels and schemas are added in a
/// fixed order, floats print shortest round-trip (zmij, as serde_json prints them), the zstd
/// thread count is fixed. The bytes are those the `mcap` crate's writer (0.26) writes for the
/// same records; the memory is not: the chunk indexes wait for the summary in a temporary
/// file, so what the sink holds does not grow with the length of the run.
/// A write error is kept and returned by [`McapSink::finish`] (see [`McapSink::error`]); later
/// frames are dropped. Dropping the sink without `finish` still closes the file validly
/// (summary and footer, no metrics), so an interrupted run leaves a readable file.
pub struct McapSink<W: Write> {
    writer: Option<ChunkedWriter<W>>,
    buf: Vec<u8>,
    axes: Vec<AxisChannels>,
    substep_every: u64,
    tf_channel: u16,
    tf_sequence: u32,
    tf_every: u64,
    frames: ChainFrames,
    metrics_channel: u16,
    cycles: u64,
    flush_every: u64,
    last_log_time_ns: u64,
    error: Option<RecordError>,
}

impl<W: Write> McapSink<W> {
    /// Starts the file on `writer` (wrap a `File` in a `BufWriter`): header, schemas,
    /// channels for every axis of `chain` (its axes in stage order, which is the order of
    /// the frames the engine hands to [`TraceSink::servo`]), and the metadata record `run`.
    pub fn new(
        writer: W,
        run: &RunInfo,
        chain: &KinematicChain,
        config: &McapConfig,
    ) -> RecordResult<Self> {
        let units = chain.validate()?;
        if chain.axes.is_empty() {
            return Err(RecordError::config("the kinematic chain has no axes"));
        }
        if !ZSTD_LEVELS.contains(&config.zstd_level) {
            return Err(RecordError::config(format!(
                "zstd level {}: allowed {} to {}",
                config.zstd_level,
                ZSTD_LEVELS.start(),
                ZSTD_LEVELS.end()
            )));
        }
        let options = ChunkOptions {
            zstd_level: config.zstd_level,
            zstd_threads: config.compression_threads,
            chunk_size_bytes: config.chunk_size_bytes.max(1),
        };
        // The library name keeps "mcap-rust": the files are byte for byte what that writer
        // wrote for the same run.
        let library = format!("resodrive {} (mcap-rust)", run.version);
        let mut w = ChunkedWriter::new(writer, "", &library, options)?;
        // Metadata first: outside any chunk, so schemas, channels and messages share chunks.
        let metadata = BTreeMap::from([
            ("stage".to_owned(), run.stage_toml.clone()),
            ("command_line".to_owned(), run.command_line.clone()),
            ("version".to_owned(), run.version.clone()),
            ("seed".to_owned(), run.seed.to_string()),
        ]);
        w.write_metadata(METADATA_NAME, &metadata)?;

        let no_metadata = BTreeMap::new();
        let json_schema = |w: &mut ChunkedWriter<W>, name: &str, text: &str| {
            w.add_schema(name, "jsonschema", text.as_bytes())
        };
        // One servo and one substep schema per axis, from its motor's channels (the writer
        // stores a schema once however many axes share it).
        let mut servo_schemas = Vec::with_capacity(chain.axes.len());
        for link in &chain.axes {
            let text = schemas::servo_schema(link.signals);
            servo_schemas.push(json_schema(&mut w, schemas::SERVO_SCHEMA_NAME, &text)?);
        }
        let mut substep_schemas = Vec::with_capacity(chain.axes.len());
        if config.substep_every > 0 {
            for link in &chain.axes {
                let text = schemas::substep_schema(link.signals);
                substep_schemas.push(json_schema(&mut w, schemas::SUBSTEP_SCHEMA_NAME, &text)?);
            }
        }
        let tf_schema = json_schema(
            &mut w,
            schemas::FRAME_TRANSFORMS_SCHEMA_NAME,
            schemas::FRAME_TRANSFORMS_SCHEMA,
        )?;
        let axis_names: Vec<&str> = chain.axes.iter().map(|a| a.name.as_str()).collect();
        let metrics_schema = json_schema(
            &mut w,
            schemas::METRICS_SCHEMA_NAME,
            &schemas::metrics_schema(config.metrics, &axis_names),
        )?;

        let mut axes = Vec::with_capacity(chain.axes.len());
        for (i, link) in chain.axes.iter().enumerate() {
            let servo = w.add_channel(
                servo_schemas[i],
                &servo_topic(&link.name),
                "json",
                &no_metadata,
            )?;
            let substep = match substep_schemas.get(i) {
                Some(&schema) => {
                    Some(w.add_channel(schema, &substep_topic(&link.name), "json", &no_metadata)?)
                }
                None => None,
            };
            axes.push(AxisChannels {
                signals: link.signals,
                servo,
                servo_sequence: 0,
                substep,
                substep_sequence: 0,
                substeps_seen: 0,
            });
        }
        let tf_channel = w.add_channel(tf_schema, TF_TOPIC, "json", &no_metadata)?;
        let metrics_channel = w.add_channel(metrics_schema, METRICS_TOPIC, "json", &no_metadata)?;

        Ok(Self {
            writer: Some(w),
            buf: Vec::with_capacity(1024),
            axes,
            substep_every: u64::from(config.substep_every),
            tf_channel,
            tf_sequence: 0,
            tf_every: u64::from(config.tf_every),
            frames: ChainFrames::new(chain, units),
            metrics_channel,
            cycles: 0,
            flush_every: config.flush_every_cycles,
            last_log_time_ns: 0,
            error: None,
        })
    }

    /// The first write error, if any (the sink has stopped writing since).
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// Servo cycles recorded so far.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Writes `metrics` (any JSON value, normally an object, of the document
    /// [`McapConfig::metrics`] names) on `/resodrive/metrics` at the last message time, closes
    /// the file (summary, indexes, footer), flushes and hands back the stream. Object members
    /// that are `null` (a figure that does not exist for the run) are left out: the viewers
    /// read no nullable types from a JSON schema. Returns the first error met during the run,
    /// if any, after closing.
    pub fn finish(mut self, metrics: &serde_json::Value) -> RecordResult<W> {
        let metrics = without_nulls(metrics);
        let Some(mut writer) = self.writer.take() else {
            return Err(RecordError::config("MCAP sink already closed"));
        };
        if self.error.is_none() {
            self.buf.clear();
            let written = serde_json::to_writer(&mut self.buf, &metrics)
                .map_err(RecordError::from)
                .and_then(|()| {
                    let t = self.last_log_time_ns;
                    Ok(writer.write_message(self.metrics_channel, 0, t, t, &self.buf)?)
                });
            if let Err(e) = written {
                self.error = Some(e);
            }
        }
        let closed = writer.finish();
        let mut inner = writer.into_inner();
        let flushed = inner.flush();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        closed?;
        flushed?;
        Ok(inner)
    }

    /// Writes a message on `channel` whose JSON `data` appends to the chunk, keeping the
    /// first error.
    #[inline]
    fn emit(
        writer: &mut Option<ChunkedWriter<W>>,
        error: &mut Option<RecordError>,
        channel: u16,
        sequence: &mut u32,
        log_time: u64,
        data: impl FnOnce(&mut Vec<u8>),
    ) {
        let Some(w) = writer else { return };
        let s = *sequence;
        *sequence = sequence.wrapping_add(1);
        if let Err(e) = w.write_message_with(channel, s, log_time, log_time, data) {
            *error = Some(e.into());
        }
    }
}

impl<W: Write> TraceSink for McapSink<W> {
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        debug_assert_eq!(
            axes.len(),
            self.axes.len(),
            "one frame per axis of the chain"
        );
        if self.error.is_some() {
            return;
        }
        let log_time = time_ns(t_s);
        self.last_log_time_ns = self.last_log_time_ns.max(log_time);
        for (channels, frame) in self.axes.iter_mut().zip(axes) {
            let signals = channels.signals;
            Self::emit(
                &mut self.writer,
                &mut self.error,
                channels.servo,
                &mut channels.servo_sequence,
                log_time,
                |buf| messages::write_servo(buf, signals, cycle, t_s, frame),
            );
        }
        if self.tf_every > 0 && self.cycles.is_multiple_of(self.tf_every) {
            self.frames.update(axes);
            let frames = &self.frames;
            Self::emit(
                &mut self.writer,
                &mut self.error,
                self.tf_channel,
                &mut self.tf_sequence,
                log_time,
                |buf| messages::write_frame_transforms(buf, Stamp::from_ns(log_time), frames),
            );
        }
        self.cycles += 1;
        if self.flush_every > 0
            && self.cycles.is_multiple_of(self.flush_every)
            && let Some(w) = &mut self.writer
            && let Err(e) = w.flush()
        {
            self.error = Some(e.into());
        }
    }

    fn wants_substeps(&self) -> bool {
        self.substep_every > 0
    }

    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        if self.error.is_some() {
            return;
        }
        let Some(channels) = self.axes.get_mut(axis) else {
            debug_assert!(
                false,
                "substep of axis {axis}, the chain has {}",
                self.axes.len()
            );
            return;
        };
        let Some(channel) = channels.substep else {
            return;
        };
        let due = channels
            .substeps_seen
            .is_multiple_of(self.substep_every.max(1));
        channels.substeps_seen += 1;
        if !due {
            return;
        }
        let log_time = time_ns(frame.t_s);
        self.last_log_time_ns = self.last_log_time_ns.max(log_time);
        let signals = channels.signals;
        Self::emit(
            &mut self.writer,
            &mut self.error,
            channel,
            &mut channels.substep_sequence,
            log_time,
            |buf| messages::write_substep(buf, signals, frame),
        );
    }
}

impl<W: Write> Drop for McapSink<W> {
    /// Closes the file validly (summary, footer; no metrics) if [`McapSink::finish`] was not
    /// called, e.g. on a panic or an early return.
    fn drop(&mut self) {
        if let Some(mut writer) = self.writer.take() {
            let _ = writer.finish();
            let _ = writer.into_inner().flush();
        }
    }
}
