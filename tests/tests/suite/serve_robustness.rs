//! `resodrive serve` against hostile and careless clients: binary junk, half lines, an
//! over-long line, malformed commands, a flood from a client that never reads, clients that
//! connect and leave at once, more clients than `--max-clients`. None of it crashes the
//! server or stalls the simulation; every malformed command leaves an error code (never a
//! hang); a second client is answered throughout; SIGTERM closes it cleanly with a valid
//! MCAP. A non-loopback `--listen` needs `--allow-remote`.

use crate::common;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `resodrive serve`, killed if the test panics.
pub(crate) struct Server {
    child: Child,
    /// The GCS port.
    pub(crate) addr: SocketAddr,
    /// `ws://…` of the live view, with `--foxglove`.
    pub(crate) live: Option<String>,
    /// Its stdout, kept open so that the server never writes to a closed pipe.
    _stdout: BufReader<std::process::ChildStdout>,
}

impl Server {
    /// `resodrive serve` on the XY stage at `--listen 127.0.0.1:0 --speed 0`, then `extra`.
    pub(crate) fn start(extra: &[&str]) -> Self {
        Self::start_at("127.0.0.1:0", "0", extra)
    }

    /// `resodrive serve` on the XY stage at `--listen listen --speed speed`, then `extra`;
    /// waits for the address lines it prints.
    pub(crate) fn start_at(listen: &str, speed: &str, extra: &[&str]) -> Self {
        let stage = common::workspace_root().join("stages/u781-xy.toml");
        let mut child = Command::new(common::binary())
            .arg("serve")
            .arg(&stage)
            .args(["--listen", listen, "--speed", speed])
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start resodrive serve");
        let mut stdout = BufReader::new(child.stdout.take().expect("stdout"));
        let mut line = String::new();
        stdout.read_line(&mut line).expect("first line");
        let addr = line
            .trim()
            .strip_prefix("listening on ")
            .and_then(|a| a.parse().ok())
            .unwrap_or_else(|| panic!("first line {line:?}"));
        let live = extra.contains(&"--foxglove").then(|| {
            let mut line = String::new();
            stdout.read_line(&mut line).expect("second line");
            line.trim()
                .strip_prefix("foxglove live view on ")
                .unwrap_or_else(|| panic!("second line {line:?}"))
                .to_string()
        });
        Self {
            child,
            addr,
            live,
            _stdout: stdout,
        }
    }

    pub(crate) fn connect(&self) -> Client {
        let stream = TcpStream::connect(self.addr).expect("connect");
        stream
            .set_read_timeout(Some(Duration::from_secs(20)))
            .expect("timeout");
        Client { stream }
    }

    /// SIGTERM (through the system's `kill`: the workspace forbids `unsafe`), then the exit
    /// status and stderr.
    pub(crate) fn terminate(self) -> (Option<i32>, String) {
        self.signal("TERM")
    }

    /// `kill -NAME`, then the exit status and stderr.
    pub(crate) fn signal(mut self, name: &str) -> (Option<i32>, String) {
        let status = Command::new("kill")
            .args([&format!("-{name}"), &self.child.id().to_string()])
            .status()
            .expect("kill -TERM");
        assert!(status.success());
        let start = Instant::now();
        let status = loop {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                break s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "still running after SIG{name}"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .expect("stderr")
            .read_to_string(&mut err)
            .expect("stderr");
        (status.code(), err)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub(crate) struct Client {
    stream: TcpStream,
}

impl Client {
    pub(crate) fn send(&mut self, bytes: &[u8]) {
        self.stream.write_all(bytes).expect("send");
    }

    /// One complete GCS answer: up to a `\n` not preceded by a space, or a single byte.
    pub(crate) fn answer(&mut self) -> String {
        let mut out = Vec::new();
        let mut byte = [0u8; 1];
        loop {
            match self.stream.read(&mut byte) {
                Ok(1) => out.push(byte[0]),
                Ok(_) => panic!(
                    "connection closed after {:?}",
                    String::from_utf8_lossy(&out)
                ),
                Err(e) => panic!("no answer ({e}) after {:?}", String::from_utf8_lossy(&out)),
            }
            let n = out.len();
            if out[n - 1] == b'\n' && (n == 1 || out[n - 2] != b' ') {
                break;
            }
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    pub(crate) fn query(&mut self, line: &str) -> String {
        self.send(format!("{line}\n").as_bytes());
        self.answer()
    }

    pub(crate) fn error(&mut self) -> i32 {
        self.query("ERR?").trim().parse().expect("ERR? is a number")
    }
}

#[test]
fn junk_floods_and_abrupt_clients_never_stop_the_server_answering() {
    let mcap = common::scratch_dir("serve", "robust").join("robust.mcap");
    let server = Server::start(&["--max-clients", "3", "--mcap", mcap.to_str().unwrap()]);

    // The second client, answered throughout. The data recorder counts servo cycles from
    // now on: DRL? growing shows the simulation runs.
    let mut good = server.connect();
    assert!(good.query("*IDN?").contains(", C-867.2U2, "));
    good.send(b"DRC 1 1 2\nRTR 1\nDRT 0 4 0\n");
    assert_eq!(good.error(), 0);
    let recorded = |c: &mut Client| -> u64 {
        let a = c.query("DRL? 1");
        a.trim()
            .strip_prefix("1=")
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("DRL? {a:?}"))
    };
    let before = recorded(&mut good);

    // Malformed commands: each an error code, every failed query answered at once.
    for (line, code) in [
        ("MOV 1", 1),
        ("MOV 1 abc", 1),
        ("MOV 9 1.0", 15),
        ("SVO 1 2", 17),
        ("MOV 1 0.5", 5), // servo off, unreferenced
        ("VEL 1 -1", 17),
        ("SPA? 1 0xFFFF", 54),
        ("SPA 1 0x70000001 warp_drive", 17),
        ("POS? 7", 15),
        ("FOO", 2),
        ("FOO?", 2),
        ("DRR? 1 9999 1", 17),
    ] {
        if line.split_whitespace().next().unwrap().ends_with('?') {
            assert_eq!(good.query(line), "\n", "{line}");
        } else {
            good.send(format!("{line}\n").as_bytes());
        }
        assert_eq!(good.error(), code, "{line}");
        assert_eq!(good.error(), 0, "{line}: read clears the error");
    }

    // At most --max-clients (3): good and two more; a fourth is refused politely.
    {
        let mut second = server.connect();
        let mut third = server.connect();
        assert!(second.query("CSV?").starts_with("2"));
        assert!(third.query("CSV?").starts_with("2"));
        let mut fourth = TcpStream::connect(server.addr).expect("connect");
        fourth
            .set_read_timeout(Some(Duration::from_secs(20)))
            .unwrap();
        let mut refusal = String::new();
        let _ = fourth.read_to_string(&mut refusal);
        assert!(refusal.contains("too many clients"), "refusal: {refusal:?}");
    }

    // Binary junk, a half line, an over-long line: the junk is an unknown command.
    let mut junk = server.connect();
    let bytes: Vec<u8> = (0..20_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .filter(|b| *b != b'\n')
        .collect();
    junk.send(&bytes);
    junk.send(b"\n");
    assert!(
        matches!(junk.error(), 1 | 2),
        "junk is a syntax or unknown-command error"
    );
    junk.send(&vec![b'A'; 200_000]);
    junk.send(b"?\n");
    assert_eq!(junk.error(), 1, "an over-long line is a syntax error");
    junk.send(b"POS? 1 2"); // half a line, then the client leaves
    drop(junk);

    // A flood from a client that never reads its answers, left connected.
    let mut flood = server.connect();
    flood
        .stream
        .set_write_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let chunk = b"POS?\n".repeat(10_000);
    for _ in 0..40 {
        if flood.stream.write_all(&chunk).is_err() {
            break; // the server stopped reading from it (or dropped it): both fine
        }
    }
    // Clients that connect and leave at once, some mid-command.
    for i in 0..30 {
        let mut c = TcpStream::connect(server.addr).expect("connect");
        if i % 2 == 0 {
            let _ = c.write_all(b"MOV 1 ");
        }
        let _ = c.shutdown(Shutdown::Both);
    }

    // The good client is still answered and the simulation has advanced meanwhile.
    assert!(good.query("*IDN?").contains("C-867"));
    let t0 = Instant::now();
    let after = loop {
        let n = recorded(&mut good);
        if n > before || t0.elapsed() > Duration::from_secs(20) {
            break n;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        after > before,
        "the simulation stalled: DRL? {before} then {after}"
    );
    assert_eq!(good.query("SAI?"), "1 \n2\n");

    drop(flood);
    // Their slots free again: a new client is served.
    let t0 = Instant::now();
    loop {
        let mut c = server.connect();
        c.stream
            .set_read_timeout(Some(Duration::from_secs(2)))
            .unwrap();
        let _ = c.stream.write_all(b"CSV?\n");
        let mut buf = [0u8; 64];
        match c.stream.read(&mut buf) {
            Ok(n) if buf[..n].starts_with(b"2.0\n") => break,
            _ => assert!(t0.elapsed() < Duration::from_secs(20), "slots never freed"),
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(good.query("POS? 1").starts_with("1="));
    drop(good);

    // SIGTERM: a clean stop, exit 0, the MCAP closed and readable.
    let (code, err) = server.terminate();
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("stopped after") && err.contains("robust.mcap"),
        "{err}"
    );
    let bytes = std::fs::read(&mcap).expect("the MCAP is in place");
    let summary = common::mcap_summary(&bytes);
    let count = summary.stats.as_ref().expect("statistics").message_count;
    assert!(
        count > 2 * after,
        "{count} messages for ≥ {after} servo cycles"
    );
}

#[test]
fn a_non_loopback_address_needs_allow_remote() {
    let stage = common::workspace_root().join("stages/u781-xy.toml");
    let out = common::resodrive(["serve", stage.to_str().unwrap(), "--listen", "0.0.0.0:0"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    let err = common::stderr(&out);
    assert!(
        err.contains("--allow-remote") && err.contains("0.0.0.0"),
        "{err}"
    );
    for bad in [["--speed", "-1"], ["--max-clients", "0"]] {
        let out = common::resodrive(["serve", stage.to_str().unwrap(), bad[0], bad[1]]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{bad:?}: {}",
            common::stderr(&out)
        );
        assert!(common::stderr(&out).contains(bad[0]), "{bad:?}");
    }
}

/// The simulated servo cycles `resodrive serve` reports on stderr when it stops.
pub(crate) fn cycles_reported(stderr: &str) -> u64 {
    stderr
        .split(" servo cycles")
        .next()
        .and_then(|head| head.rsplit('(').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no servo cycle count in {stderr}"))
}

#[test]
fn sigint_closes_cleanly_with_every_cycle_recorded_and_remote_listening_warns() {
    let mcap = common::scratch_dir("serve", "sigint").join("sigint.mcap");
    let server = Server::start_at(
        "0.0.0.0:0",
        "0",
        &["--allow-remote", "--mcap", mcap.to_str().unwrap()],
    );
    let mut client = server.connect();
    assert_eq!(client.query("CSV?"), "2.0\n");
    client.send(b"SVO 1 1\nRON 1 0\nMVR 1 0.01\n");
    assert_eq!(client.error(), 0);
    let (code, err) = server.signal("INT");
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: resodrive serve listens on 0.0.0.0:"),
        "{err}"
    );
    let cycles = cycles_reported(&err);
    assert!(cycles > 0, "{err}");
    let bytes = std::fs::read(&mcap).expect("the MCAP is in place");
    let summary = common::mcap_summary(&bytes);
    let counts = &summary
        .stats
        .as_ref()
        .expect("statistics")
        .channel_message_counts;
    let count = |topic: &str| {
        let (id, _) = summary
            .channels
            .iter()
            .find(|(_, c)| c.topic == topic)
            .unwrap_or_else(|| panic!("no channel {topic}"));
        counts.get(id).copied().unwrap_or(0)
    };
    // Every servo cycle the server simulated, on each axis, and the closing metrics.
    assert_eq!(count("/resodrive/x/servo"), cycles);
    assert_eq!(count("/resodrive/y/servo"), cycles);
    assert_eq!(count("/resodrive/metrics"), 1);
}
