//! The TCP side: one listener, at most `max_clients` connections, one thread per client,
//! and the simulation loop on the calling thread.
//!
//! Client threads split the byte stream into commands and send each to the simulation
//! loop, which runs it at the next servo boundary and answers through the client's own
//! channel. The loop never waits on a client: a client that stops reading blocks only its
//! own thread, and is dropped when a write has not gone through within
//! [`WRITE_TIMEOUT`]. Lines are bounded ([`ServerOptions::max_line_bytes`]; a longer one
//! is discarded and sets error 1), reads go through a fixed buffer, and every client holds
//! at most one command in flight, so memory stays bounded whatever a client sends.
//! `ERR?` is answered by the client's thread from that connection's own error register.

use crate::device::{COMMAND_BYTES, Device, Input, Response};
use crate::gcs::GcsError;
use resodrive_core::TraceSink;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender};
use std::thread;
use std::time::{Duration, Instant};

/// How long a write to a client may block before the client is dropped.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// How often blocked threads look at the stop flag.
const POLL: Duration = Duration::from_millis(100);
/// Commands the simulation loop runs between two servo cycles at most (the rest wait for
/// the next boundary), so clients cannot hold the simulation still.
const COMMANDS_PER_CYCLE: usize = 16;

/// How the server listens and paces the simulation.
#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// Simulated seconds per wall-clock second (1: real time; 0: as fast as it can).
    pub speed: f64,
    /// Largest number of clients connected at once; more are refused with a message.
    pub max_clients: usize,
    /// Longest command line accepted [bytes] (GCS lines are short: 4096).
    pub max_line_bytes: usize,
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            speed: 1.0,
            max_clients: 4,
            max_line_bytes: 4096,
        }
    }
}

/// Why [`bind`] refused an address.
#[derive(Debug)]
pub enum BindError {
    /// A non-loopback address without the explicit permission.
    NotLoopback(SocketAddr),
    /// The socket could not be bound.
    Io(SocketAddr, io::Error),
}

impl std::fmt::Display for BindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BindError::NotLoopback(a) => write!(
                f,
                "--listen {a}: not a loopback address; anyone who reaches it can move the \
                 simulated stage: add --allow-remote to listen there anyway"
            ),
            BindError::Io(a, e) => write!(f, "--listen {a}: {e}"),
        }
    }
}

impl std::error::Error for BindError {}

/// Binds `addr`; a non-loopback address needs `allow_remote` (and then the caller should
/// warn).
pub fn bind(addr: SocketAddr, allow_remote: bool) -> Result<TcpListener, BindError> {
    if !addr.ip().is_loopback() && !allow_remote {
        return Err(BindError::NotLoopback(addr));
    }
    TcpListener::bind(addr).map_err(|e| BindError::Io(addr, e))
}

struct Request {
    input: Input,
    reply: SyncSender<Response>,
}

/// What a finished [`run`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Servo cycles simulated.
    pub cycles: u64,
    /// Simulated time [s].
    pub simulated_s: f64,
    /// Connections accepted.
    pub clients: u64,
    /// Connections refused (over `max_clients`).
    pub refused: u64,
}

/// Serves `device` on `listener` until `stop` is set: the simulation runs on this thread
/// (every servo cycle goes to `sink`), clients on their own threads. Returns when `stop`
/// is set, after every client thread has ended.
pub fn run<S: TraceSink + ?Sized>(
    device: &mut Device,
    listener: TcpListener,
    options: &ServerOptions,
    sink: &mut S,
    stop: &Arc<AtomicBool>,
) -> io::Result<RunStats> {
    listener.set_nonblocking(true)?;
    let (tx, rx) = mpsc::channel::<Request>();
    let counts = Arc::new((AtomicUsize::new(0), AtomicUsize::new(0)));
    let acceptor = {
        let stop = Arc::clone(stop);
        let options = options.clone();
        let counts = Arc::clone(&counts);
        thread::Builder::new()
            .name("gcs-accept".into())
            .spawn(move || accept_loop(listener, tx, &options, &stop, &counts))?
    };
    let cycles = simulate(device, &rx, options.speed, sink, stop);
    let active = acceptor.join().unwrap_or(0);
    debug_assert_eq!(active, 0);
    Ok(RunStats {
        cycles,
        simulated_s: device.engine().time_s(),
        clients: counts.0.load(Ordering::Relaxed) as u64,
        refused: counts.1.load(Ordering::Relaxed) as u64,
    })
}

fn simulate<S: TraceSink + ?Sized>(
    device: &mut Device,
    rx: &Receiver<Request>,
    speed: f64,
    sink: &mut S,
    stop: &AtomicBool,
) -> u64 {
    let dt = device.servo_period_s();
    let start = Instant::now();
    let first = device.engine().cycle();
    let answer = |device: &mut Device, req: Request| {
        let response = device.execute(&req.input);
        // A client that has gone away no longer needs its answer.
        let _ = req.reply.send(response);
    };
    while !stop.load(Ordering::Relaxed) {
        for _ in 0..COMMANDS_PER_CYCLE {
            match rx.try_recv() {
                Ok(req) => answer(device, req),
                Err(_) => break,
            }
        }
        let done = device.engine().cycle() - first;
        if speed > 0.0 {
            let due_s = (done + 1) as f64 * dt / speed;
            let now_s = start.elapsed().as_secs_f64();
            if now_s < due_s {
                let wait = Duration::from_secs_f64((due_s - now_s).min(0.02));
                match rx.recv_timeout(wait) {
                    Ok(req) => answer(device, req),
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => thread::sleep(wait),
                }
                continue;
            }
        }
        device.step(sink);
    }
    device.engine().cycle() - first
}

/// Counts one live client; uncounts it when the client's thread ends.
struct Live(Arc<AtomicUsize>);

impl Drop for Live {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

fn accept_loop(
    listener: TcpListener,
    tx: Sender<Request>,
    options: &ServerOptions,
    stop: &Arc<AtomicBool>,
    counts: &Arc<(AtomicUsize, AtomicUsize)>,
) -> usize {
    let live = Arc::new(AtomicUsize::new(0));
    let mut threads = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                threads.retain(|t: &thread::JoinHandle<()>| !t.is_finished());
                if live.load(Ordering::SeqCst) >= options.max_clients {
                    counts.1.fetch_add(1, Ordering::Relaxed);
                    refuse(stream, options.max_clients);
                    eprintln!(
                        "resodrive serve: refused {peer}: {} clients connected",
                        options.max_clients
                    );
                    continue;
                }
                live.fetch_add(1, Ordering::SeqCst);
                counts.0.fetch_add(1, Ordering::Relaxed);
                let guard = Live(Arc::clone(&live));
                let tx = tx.clone();
                let stop = Arc::clone(stop);
                let max_line = options.max_line_bytes;
                let spawned = thread::Builder::new()
                    .name(format!("gcs-{peer}"))
                    .spawn(move || {
                        let _guard = guard;
                        client(stream, &tx, &stop, max_line);
                    });
                match spawned {
                    Ok(t) => threads.push(t),
                    Err(e) => eprintln!("resodrive serve: no thread for {peer}: {e}"),
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                thread::sleep(Duration::from_millis(10))
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => {
                // Out of file descriptors and the like: keep serving the clients we have.
                eprintln!("resodrive serve: accept: {e}");
                thread::sleep(POLL);
            }
        }
    }
    drop(tx);
    for t in threads {
        let _ = t.join();
    }
    live.load(Ordering::SeqCst)
}

fn refuse(mut stream: TcpStream, max: usize) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
    let _ = stream.write_all(
        format!("resodrive serve: too many clients ({max} connected); try again later\n")
            .as_bytes(),
    );
    let _ = stream.shutdown(std::net::Shutdown::Both);
}

/// One client's connection: bytes in, commands to the simulation, answers out.
fn client(mut stream: TcpStream, tx: &Sender<Request>, stop: &AtomicBool, max_line: usize) {
    if stream.set_nonblocking(false).is_err()
        || stream.set_read_timeout(Some(POLL)).is_err()
        || stream.set_write_timeout(Some(WRITE_TIMEOUT)).is_err()
    {
        return;
    }
    let _ = stream.set_nodelay(true);
    let (reply_tx, reply_rx) = mpsc::sync_channel::<Response>(1);
    let mut session = Session {
        error: None,
        tx,
        reply_tx,
        reply_rx,
        stop,
    };
    let mut buf = [0u8; 4096];
    let mut line: Vec<u8> = Vec::with_capacity(256);
    let mut overflow = false;
    while !stop.load(Ordering::Relaxed) {
        let n = match stream.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                continue;
            }
            Err(_) => return,
        };
        for &byte in &buf[..n] {
            let out = if line.is_empty() && !overflow && COMMAND_BYTES.contains(&byte) {
                session.handle(Input::Byte(byte))
            } else if byte == b'\n' {
                let text = String::from_utf8_lossy(&line).into_owned();
                line.clear();
                if std::mem::take(&mut overflow) {
                    session.error = Some(GcsError::ParamSyntax);
                    text.split_ascii_whitespace()
                        .next()
                        .is_some_and(|w| w.ends_with('?'))
                        .then(|| b"\n".to_vec())
                } else {
                    session.handle(Input::Line(text))
                }
            } else {
                if byte != b'\r' {
                    if line.len() < max_line {
                        line.push(byte);
                    } else {
                        overflow = true;
                    }
                }
                None
            };
            match out {
                Some(bytes) => {
                    if stream.write_all(&bytes).is_err() {
                        return;
                    }
                }
                None if session.gone() => return,
                None => {}
            }
        }
    }
}

struct Session<'a> {
    error: Option<GcsError>,
    tx: &'a Sender<Request>,
    reply_tx: SyncSender<Response>,
    reply_rx: Receiver<Response>,
    stop: &'a AtomicBool,
}

impl Session<'_> {
    fn gone(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Runs one command; the bytes to send back, if any.
    fn handle(&mut self, input: Input) -> Option<Vec<u8>> {
        if let Input::Line(text) = &input {
            let mut words = text.split_ascii_whitespace();
            if words.next().is_some_and(|w| w.eq_ignore_ascii_case("ERR?")) {
                let code = self.error.take().map_or(0, GcsError::code);
                return Some(format!("{code}\n").into_bytes());
            }
        }
        let query = match &input {
            Input::Line(t) => t
                .split_ascii_whitespace()
                .next()
                .is_some_and(|w| w.ends_with('?')),
            Input::Byte(b) => *b != 0x18,
        };
        let request = Request {
            input,
            reply: self.reply_tx.clone(),
        };
        if self.tx.send(request).is_err() {
            return query.then(|| b"\n".to_vec());
        }
        loop {
            match self.reply_rx.recv_timeout(POLL) {
                Ok(response) => {
                    if let Some(e) = response.error {
                        self.error = Some(e);
                    }
                    return response.reply;
                }
                Err(RecvTimeoutError::Timeout) if !self.gone() => {}
                Err(_) => return query.then(|| b"\n".to_vec()),
            }
        }
    }
}
