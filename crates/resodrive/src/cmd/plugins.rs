//! `resodrive plugins [--json]`: what the typetag registry holds.

use super::common::print_json;
use resodrive::core::Error;
use serde::Serialize;

/// Arguments of `resodrive plugins`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The registered plugins, by trait.
#[derive(Serialize, Debug)]
pub struct Registry {
    /// Drive schemes (`drive = { type = ... }`).
    pub drive_schemes: Vec<String>,
    /// Friction laws (`friction = { type = ... }`, `guide_friction`).
    pub friction_laws: Vec<String>,
    /// Controllers (`controller = { type = ... }`).
    pub controllers: Vec<String>,
    /// Motor models (`motor = { type = ... }`).
    pub motor_models: Vec<String>,
}

/// Reads the registry the stage loader uses: deserializing an unregistered `type` makes
/// typetag list every registered name.
pub fn registry() -> Registry {
    use resodrive::{
        control::Controller, drive::DriveScheme, friction::FrictionLaw, motor::MotorModel,
    };
    fn names<T: ?Sized>(probe: fn(&str) -> Result<Box<T>, toml::de::Error>) -> Vec<String> {
        match probe("type = \"\\u0000\"") {
            Ok(_) => Vec::new(),
            Err(e) => parse_expected(e.message()),
        }
    }
    Registry {
        drive_schemes: names::<dyn DriveScheme>(|s| toml::from_str(s)),
        friction_laws: names::<dyn FrictionLaw>(|s| toml::from_str(s)),
        controllers: names::<dyn Controller>(|s| toml::from_str(s)),
        motor_models: names::<dyn MotorModel>(|s| toml::from_str(s)),
    }
}

/// The names in serde's "unknown variant `x`, expected one of `a`, `b`" (or "expected `a`").
fn parse_expected(message: &str) -> Vec<String> {
    let Some(rest) = message.split_once("expected").map(|(_, r)| r) else {
        return Vec::new();
    };
    let mut names: Vec<String> = rest
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    names.sort();
    names
}

/// Runs `resodrive plugins`.
pub fn run(args: Args) -> Result<(), Error> {
    let reg = registry();
    if args.json {
        return print_json(&reg);
    }
    for (what, list) in [
        ("drive schemes", &reg.drive_schemes),
        ("friction laws", &reg.friction_laws),
        ("controllers", &reg.controllers),
        ("motor models", &reg.motor_models),
    ] {
        crate::outln!("{what:<14} {}", list.join(", "))?;
    }
    Ok(())
}
