//! Subcommands, one module each.

pub mod bench;
pub mod check;
pub mod common;
pub mod friction;
pub mod inspect;
pub mod layout;
pub mod plugins;
pub mod records;
pub mod recover;
pub mod reproduce;
pub mod run;
pub mod schema;
pub mod serve;
pub mod sweep;

use clap::{Parser, Subcommand};
use resodrive::core::Error;

/// resodrive: simulate resonance-drive piezoelectric ultrasonic motors and stacked stages.
#[derive(Parser, Debug)]
#[command(name = "resodrive", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// One experiment: a stage along a trajectory; prints a summary.
    Run(run::Args),
    /// Derived quantities of a stage: ω_n, breakaway force, eq. 7 acceleration, masses.
    Inspect(inspect::Args),
    /// Validate a stage file only.
    Check(check::Args),
    /// The registered plugins (drive schemes, friction laws, controllers, motor models).
    Plugins(plugins::Args),
    /// The JSON Schema of stage files (for editors), or `--markdown` the key reference.
    Schema(schema::Args),
    /// Friction laboratory: one law under imposed velocity, force or a spring drag.
    Friction(friction::Args),
    /// The paper's experiments with both drives: report, figures, sound, results.json.
    Reproduce(reproduce::Args),
    /// Servo-step throughput per friction law, drive and stage; real-time factors.
    Bench(bench::Args),
    /// Rewrite a killed run's MCAP (`F.partial`) into a valid file of its complete chunks.
    Recover(recover::Args),
    /// Parameter sweeps: plan the cases, run a shard of them on every core, merge shards.
    Sweep(sweep::Args),
    /// A virtual PI C-867: GCS 2.0 over TCP for PIPython in front of the simulated stage.
    Serve(serve::Args),
    /// The Foxglove / Lichtblick layout for a stage's recordings (3-D view scaled to it).
    Layout(layout::Args),
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Check(args) => check::run(args),
        Command::Plugins(args) => plugins::run(args),
        Command::Schema(args) => schema::run(args),
        Command::Friction(args) => friction::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Recover(args) => recover::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Layout(args) => layout::run(args),
    }
}
