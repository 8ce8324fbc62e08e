//! Trace sinks of resodrive: what a run leaves behind.
//!
//! - [`McapSink`]: MCAP for Foxglove and the `mcap` readers (JSON + `jsonschema`, zstd
//!   chunks, summary and index, `/tf` as `foxglove.FrameTransforms`).
//! - [`CsvSink`]: the servo topic's fields, one row per servo cycle, for pandas.
//! - [`WavSink`]: the vibrator noise signal as a 48 kHz 16-bit WAV ([`WavSpool`] and
//!   [`write_wav_from_spool`]: the same bytes, streamed through a file).
//! - [`recover_mcap`]: a valid MCAP of every complete chunk of a killed run's file.
//! - [`foxglove_layout`]: the Foxglove / Lichtblick layout of a stage's recordings.
//! - [`LiveSink`]: the MCAP's servo and `/tf` messages, decimated, served live over the
//!   Foxglove WebSocket protocol.
//!
//! All implement [`resodrive_core::TraceSink`]. Combine them with the tuple and `Option`
//! impls of `TraceSink` (in `resodrive-core`): `(Option<McapSink<_>>, Option<CsvSink<_>>,
//! Option<WavSink>)` is one sink, without boxing. Same inputs give byte-identical files.
//! [`BackgroundSink`] moves any of them (or such a tuple) to a writer thread, so formatting,
//! compression and I/O stay off the simulation thread.
#![warn(missing_docs)]

mod background;
mod chain;
mod csv;
mod error;
mod layout;
mod live;
mod mcap_sink;
mod mcap_writer;
mod messages;
mod recover;
pub mod schemas;
mod wav;

pub use background::{BackgroundSink, DEFAULT_BATCH_CYCLES};
pub use chain::{AxisLink, FixedLink, JointKind, KinematicChain};
pub use csv::{CSV_FLUSH_BYTES, CsvConfig, CsvSink};
pub use error::{RecordError, RecordResult};
pub use layout::{LayoutView, foxglove_layout};
pub use live::{LiveConfig, LiveSink};
pub use mcap_sink::{
    DEFAULT_CHUNK_SIZE_BYTES, DEFAULT_ZSTD_LEVEL, FLUSH_EVERY_CYCLES, METADATA_NAME, METRICS_TOPIC,
    McapConfig, McapSink, RunInfo, TF_TOPIC, ZSTD_LEVELS, servo_topic, substep_topic,
};
pub use messages::time_ns;
pub use recover::{RecoverReport, recover_mcap};
pub use schemas::MetricsKind;
pub use wav::{
    SpoolInfo, WAV_SAMPLE_RATE_HZ, WavConfig, WavGain, WavReport, WavSink, WavSpool, auto_gain,
    resample_linear, write_wav_from_spool, write_wav_mono_16,
};

/// The `mcap` crate this one writes with (0.26), for readers and tests.
pub use mcap;
