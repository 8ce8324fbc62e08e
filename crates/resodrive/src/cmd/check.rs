//! `resodrive check STAGE [--set K=V]...`: validate only.

use super::common::load;
use resodrive::core::Error;

/// Arguments of `resodrive check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stage file (TOML or JSON).
    pub stage: std::path::PathBuf,
    /// Override a stage key (`x.friction.type=stribeck`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Runs `resodrive check`.
pub fn run(args: Args) -> Result<(), Error> {
    let stage = load(&args.stage, &args.sets, None)?;
    crate::outln!(
        "{}: ok ({}, {} axes)",
        stage.file,
        stage.config.name,
        stage.config.axes.len()
    )?;
    Ok(())
}
