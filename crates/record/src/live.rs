//! The live view: the MCAP's `/resodrive/<axis>/servo` and `/tf` messages, decimated, over
//! the Foxglove WebSocket protocol (the `foxglove` crate's server), for the Foxglove app or
//! Lichtblick to open as a live connection.

use crate::chain::{ChainFrames, KinematicChain};
use crate::mcap_sink::{TF_TOPIC, servo_topic};
use crate::messages::{self, Stamp, time_ns};
use crate::schemas;
use crate::{RecordError, RecordResult};
use foxglove::{
    Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use resodrive_core::{AxisFrame, Real, Signals, TraceSink};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How the live view decimates.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveConfig {
    /// Publish on the first servo cycle and every this many after (≥ 1; at a 20 kHz servo
    /// rate, 200 gives 100 messages a second per topic in simulated time).
    pub every_cycles: u64,
    /// Least wall-clock time between two publications [s] (0: no limit): a simulation that
    /// runs faster than real time still sends no more than a browser keeps up with.
    pub min_interval_s: Real,
    /// Messages queued per client before the oldest are dropped: a slow viewer loses
    /// messages, it never holds the simulation up.
    pub backlog: usize,
}

impl LiveConfig {
    /// About `rate_hz` messages a second per topic, in simulated time and (at twice that at
    /// most) in wall-clock time, for a stage servoed at `servo_rate_hz`.
    pub fn at_rate(servo_rate_hz: Real, rate_hz: Real) -> Self {
        let every = (servo_rate_hz / rate_hz).round();
        Self {
            every_cycles: if every >= 1.0 { every as u64 } else { 1 },
            min_interval_s: 0.5 / rate_hz,
            backlog: 1024,
        }
    }
}

/// A [`TraceSink`] that serves the run live over the Foxglove WebSocket protocol: one
/// `/resodrive/<axis>/servo` channel per axis and `/tf` (`foxglove.FrameTransforms`), the
/// same JSON and schemas as [`crate::McapSink`] writes, log time = simulated time [ns].
///
/// Messages are formatted only while a client subscribes. The server runs on the foxglove
/// crate's own threads; [`TraceSink::servo`] only queues, so a viewer that cannot keep up
/// loses messages and never slows the simulation. Dropping the sink stops the server.
pub struct LiveSink {
    server: Option<WebSocketServerHandle>,
    /// The channels' context: the server and the channels only hold weak references to it.
    _ctx: Arc<Context>,
    addr: SocketAddr,
    /// Per axis: its servo channel and the motor's channels its schema names.
    servo: Vec<(Arc<RawChannel>, &'static Signals)>,
    tf: Arc<RawChannel>,
    frames: ChainFrames,
    buf: Vec<u8>,
    every: u64,
    min_interval: Duration,
    cycles: u64,
    last: Option<Instant>,
    published: u64,
}

impl std::fmt::Debug for LiveSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveSink")
            .field("addr", &self.addr)
            .field("every", &self.every)
            .field("published", &self.published)
            .finish_non_exhaustive()
    }
}

fn foxglove_error(addr: SocketAddr) -> impl Fn(foxglove::FoxgloveError) -> RecordError {
    move |e| RecordError::Config(format!("Foxglove WebSocket server on {addr}: {e}"))
}

impl LiveSink {
    /// Starts the server on `addr` (port 0: a free port, see [`LiveSink::local_addr`]) with
    /// a channel per axis of `chain` (stage order) and `/tf`.
    pub fn start(
        addr: SocketAddr,
        chain: &KinematicChain,
        config: &LiveConfig,
    ) -> RecordResult<Self> {
        let units = chain.validate()?;
        if chain.axes.is_empty() {
            return Err(RecordError::config("the kinematic chain has no axes"));
        }
        if config.every_cycles == 0 || !(config.min_interval_s >= 0.0) {
            return Err(RecordError::config(format!(
                "live view: every_cycles must be ≥ 1 and min_interval_s ≥ 0, got {} and {}",
                config.every_cycles, config.min_interval_s
            )));
        }
        let err = foxglove_error(addr);
        // A context of its own: nothing else in the process logs to this server.
        let ctx = Context::new();
        let json = |name: &str, text: String| Schema::new(name, "jsonschema", text.into_bytes());
        let servo = chain
            .axes
            .iter()
            .map(|link| {
                let schema = schemas::servo_schema(link.signals);
                ctx.channel_builder(servo_topic(&link.name))
                    .message_encoding("json")
                    .schema(json(schemas::SERVO_SCHEMA_NAME, schema))
                    .build_raw()
                    .map(|channel| (channel, link.signals))
                    .map_err(&err)
            })
            .collect::<RecordResult<Vec<_>>>()?;
        let tf = ctx
            .channel_builder(TF_TOPIC)
            .message_encoding("json")
            .schema(json(
                schemas::FRAME_TRANSFORMS_SCHEMA_NAME,
                schemas::FRAME_TRANSFORMS_SCHEMA.to_owned(),
            ))
            .build_raw()
            .map_err(&err)?;
        let server = WebSocketServer::new()
            .name(format!("resodrive {}", env!("CARGO_PKG_VERSION")))
            .bind(addr.ip().to_string(), addr.port())
            .message_backlog_size(config.backlog.max(1))
            .context(&ctx)
            .start_blocking()
            .map_err(&err)?;
        let addr = SocketAddr::new(addr.ip(), server.port());
        Ok(Self {
            server: Some(server),
            _ctx: ctx,
            addr,
            servo,
            tf,
            frames: ChainFrames::new(chain, units),
            buf: Vec::with_capacity(1024),
            every: config.every_cycles,
            min_interval: Duration::from_secs_f64(config.min_interval_s),
            cycles: 0,
            last: None,
            published: 0,
        })
    }

    /// The address the server listens on (the chosen port if 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Servo cycles whose messages went out so far (to at least one subscriber).
    pub fn published(&self) -> u64 {
        self.published
    }

    /// Stops the server and waits for its tasks (clients are told it stopped).
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }

    fn log(channel: &RawChannel, buf: &[u8], log_time: u64) {
        channel.log_with_meta(
            buf,
            PartialMetadata {
                log_time: Some(log_time),
            },
        );
    }
}

impl TraceSink for LiveSink {
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        let due = self.cycles.is_multiple_of(self.every);
        self.cycles += 1;
        if !due {
            return;
        }
        let listened = self.tf.has_sinks() || self.servo.iter().any(|(c, _)| c.has_sinks());
        if !listened {
            return;
        }
        let now = Instant::now();
        if self.last.is_some_and(|last| now - last < self.min_interval) {
            return;
        }
        self.last = Some(now);
        let log_time = time_ns(t_s);
        for ((channel, signals), frame) in self.servo.iter().zip(axes) {
            if !channel.has_sinks() {
                continue;
            }
            self.buf.clear();
            messages::write_servo(&mut self.buf, signals, cycle, t_s, frame);
            Self::log(channel, &self.buf, log_time);
        }
        if self.tf.has_sinks() {
            self.frames.update(axes);
            self.buf.clear();
            messages::write_frame_transforms(&mut self.buf, Stamp::from_ns(log_time), &self.frames);
            Self::log(&self.tf, &self.buf, log_time);
        }
        self.published += 1;
    }
}

impl Drop for LiveSink {
    fn drop(&mut self) {
        self.shutdown();
    }
}
