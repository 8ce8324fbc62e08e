//! `resodrive serve STAGE [--listen ADDR] [--speed S] [--max-clients N] [--mcap F]
//! [--foxglove ADDR]`: a virtual PI C-867 speaking GCS 2.0 over TCP in front of the simulated
//! stage (`resodrive_serve`), optionally recorded and served live to Foxglove; runs until
//! SIGINT or SIGTERM.

use super::common::load;
use super::records::{Requests, Sinks, chain};
use resodrive::core::{Error, Real};
use resodrive::record::{LiveConfig, LiveSink, McapConfig, MetricsKind};
use resodrive_serve::{Device, DeviceSetup, DriveChoices, ServerOptions};
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Arguments of `resodrive serve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stage file (TOML or JSON).
    pub stage: PathBuf,
    /// Address to listen on; port 0 picks a free port (printed on start).
    #[arg(long, default_value = "127.0.0.1:50000")]
    pub listen: SocketAddr,
    /// Allow a non-loopback --listen address (anyone who reaches it can move the stage).
    #[arg(long)]
    pub allow_remote: bool,
    /// Simulated seconds per wall-clock second (1: real time; 0: as fast as possible).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub speed: Real,
    /// Clients connected at once; more are refused.
    #[arg(long, default_value_t = 4)]
    pub max_clients: usize,
    /// Record everything the server simulates as MCAP (closed on SIGINT/SIGTERM).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Serve the servo and /tf messages live over the Foxglove WebSocket protocol on this
    /// address (`ws://ADDR` in the Foxglove app or Lichtblick), decimated to about 100 a
    /// second per topic; port 0 picks a free port (printed on start).
    #[arg(long, value_name = "ADDR")]
    pub foxglove: Option<SocketAddr>,
    /// Overwrite an existing --mcap file.
    #[arg(long)]
    pub force: bool,
    /// Override a stage key (`x.friction.type=stribeck`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Seed of every seeded quantity (friction scatter, encoder noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Messages a second per live-view topic: enough for a plot to look continuous, few enough
/// for a browser to keep up with every axis at once.
const LIVE_RATE_HZ: Real = 100.0;

/// Runs `resodrive serve`.
pub fn run(args: Args) -> Result<(), Error> {
    if !(args.speed.is_finite() && args.speed >= 0.0) {
        return Err(Error::Input(format!(
            "--speed: must be a finite number ≥ 0, got {}",
            args.speed
        )));
    }
    if args.max_clients == 0 {
        return Err(Error::Input("--max-clients: must be ≥ 1, got 0".into()));
    }
    let stage = load(&args.stage, &args.sets, None)?;
    let drives = drive_choices(&args)?;
    // Signals first: a SIGINT while the files open must not kill the process.
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .map_err(|e| Error::Run(format!("cannot handle signal {signal}: {e}")))?;
    }
    let listener = resodrive_serve::bind(args.listen, args.allow_remote)
        .map_err(|e| Error::Input(e.to_string()))?;
    let local = listener
        .local_addr()
        .map_err(|e| Error::Run(format!("--listen {}: {e}", args.listen)))?;
    if !local.ip().is_loopback() {
        eprintln!(
            "warning: resodrive serve listens on {local}, not on loopback: anyone who reaches \
             it can move the simulated stage"
        );
    }
    if let Some(addr) = args.foxglove
        && !addr.ip().is_loopback()
        && !args.allow_remote
    {
        return Err(Error::Input(format!(
            "--foxglove {addr}: not a loopback address; anyone who reaches it sees the \
             simulated stage: add --allow-remote to serve there anyway"
        )));
    }
    let requests = Requests {
        mcap: args.mcap.as_deref(),
        csv: None,
        wav: None,
        substep_every: 0,
        tf_every: McapConfig::default().tf_every,
        zstd_level: McapConfig::default().zstd_level,
        force: args.force,
        metrics: MetricsKind::Serve,
    };
    let mut sinks = Sinks::open(&requests, &stage, args.seed)?;
    let mut device = Device::new(DeviceSetup {
        stage: stage.config.clone(),
        drives,
        seed: args.seed,
    });
    let axes: Vec<String> = stage
        .config
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| format!("{}={}", i + 1, a.name))
        .collect();
    let live = match args.foxglove {
        Some(addr) => {
            let config = LiveConfig::at_rate(stage.config.servo_rate_hz, LIVE_RATE_HZ);
            let sink = LiveSink::start(addr, &chain(&stage), &config)
                .map_err(|e| Error::Run(format!("--foxglove {addr}: {e}")))?;
            if !sink.local_addr().ip().is_loopback() {
                eprintln!(
                    "warning: the Foxglove live view listens on {}, not on loopback: anyone \
                     who reaches it sees the simulated stage",
                    sink.local_addr()
                );
            }
            Some(sink)
        }
        None => None,
    };
    println!("listening on {local}");
    if let Some(live) = &live {
        println!("foxglove live view on ws://{}", live.local_addr());
    }
    let _ = std::io::stdout().flush();
    eprintln!(
        "resodrive serve: {} ({}) as a virtual {}, axes {}, speed {}",
        stage.config.name,
        stage.file,
        resodrive_serve::device::MODEL,
        axes.join(" "),
        if args.speed == 0.0 {
            "as fast as possible".to_string()
        } else {
            format!("{}× real time", args.speed)
        }
    );
    let options = ServerOptions {
        speed: args.speed,
        max_clients: args.max_clients,
        ..ServerOptions::default()
    };
    let mut outputs = (&mut sinks, live);
    let stats = resodrive_serve::run(&mut device, listener, &options, &mut outputs, &stop)
        .map_err(|e| Error::Run(format!("serving on {local}: {e}")))?;
    if let Some(live) = outputs.1 {
        live.stop();
    }
    let metrics = serde_json::json!({
        "stage": stage.config.name,
        "command": "serve",
        "servo_steps": stats.cycles,
        "duration_s": stats.simulated_s,
        "seed": args.seed,
    });
    let files = sinks.close(&metrics)?;
    eprintln!(
        "resodrive serve: stopped after {:.6} s simulated ({} servo cycles, {} clients, {} refused){}",
        stats.simulated_s,
        stats.cycles,
        stats.clients,
        stats.refused,
        if files.is_empty() {
            String::new()
        } else {
            format!("; files closed: {}", files.join("; "))
        }
    );
    Ok(())
}

/// For every axis, the registered drive schemes it can run: the stage loaded once per
/// scheme with `<axis>.drive.type=<scheme>` on every axis (schemes whose table does not
/// fit this stage are left out). The stage's own scheme comes first.
fn drive_choices(args: &Args) -> Result<Vec<DriveChoices>, Error> {
    let own = load(&args.stage, &args.sets, None)?;
    let mut choices: Vec<DriveChoices> = own
        .config
        .axes
        .iter()
        .map(|a| vec![(a.drive.typetag_name().to_string(), a.drive.clone())])
        .collect();
    for name in super::plugins::registry().drive_schemes {
        let Ok(stage) = load(&args.stage, &args.sets, Some(&name)) else {
            continue;
        };
        for (axis, list) in stage.config.axes.iter().zip(&mut choices) {
            if !list.iter().any(|(n, _)| *n == name) {
                list.push((name.clone(), axis.drive.clone()));
            }
        }
    }
    Ok(choices)
}
