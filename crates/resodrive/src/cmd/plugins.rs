//! `resodrive plugins [--json] [--keys NAME]`: what the plugin registry holds, and one
//! plugin's keys.

use super::common::print_json;
use resodrive::core::Error;
use serde::Serialize;

/// Arguments of `resodrive plugins`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Print the keys of one plugin (`lugre`, `dsdf`): type, default, units.
    #[arg(long, value_name = "NAME")]
    pub keys: Option<String>,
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

/// Reads the plugin registry: every plugin registers its schema beside its typetag name
/// (`register_plugin_schema!`), and a test holds the two registries equal.
pub fn registry() -> Registry {
    use resodrive::core::schema::plugins_of;
    let names = |family: &str| -> Vec<String> {
        plugins_of(family)
            .iter()
            .map(|p| p.type_name.to_string())
            .collect()
    };
    Registry {
        drive_schemes: names("drive"),
        friction_laws: names("friction"),
        controllers: names("controller"),
        motor_models: names("motor"),
    }
}

/// One plugin's keys (`--keys NAME`).
#[derive(Serialize, Debug)]
struct PluginKeys {
    /// The plugin's `type`.
    name: String,
    /// Its family: `motor`, `drive`, `friction` or `controller`.
    family: String,
    /// Its keys.
    keys: Vec<resodrive::stage::json_schema::KeyDoc>,
}

fn print_keys(name: &str, json: bool) -> Result<(), Error> {
    let Some((family, keys)) = resodrive::stage::json_schema::plugin_keys(name) else {
        let reg = registry();
        let mut all: Vec<String> = [
            reg.drive_schemes,
            reg.friction_laws,
            reg.controllers,
            reg.motor_models,
        ]
        .concat();
        all.sort();
        return Err(Error::Located(Box::new(
            resodrive::stage::InputError::new("--keys", format!("no plugin is named `{name}`"))
                .allowed(all),
        )));
    };
    if json {
        return print_json(&PluginKeys {
            name: name.to_string(),
            family: family.to_string(),
            keys,
        });
    }
    crate::outln!("{family} plugin `{name}`: `type = \"{name}\"` and")?;
    for k in keys {
        let default = if k.required {
            "required".to_string()
        } else if k.default.is_empty() {
            "optional".to_string()
        } else {
            format!("default {}", k.default)
        };
        crate::outln!(
            "  {:<28} {:<18} {:<20} {}",
            k.key,
            k.kind,
            default,
            k.description
        )?;
    }
    Ok(())
}

/// Runs `resodrive plugins`.
pub fn run(args: Args) -> Result<(), Error> {
    if let Some(name) = &args.keys {
        return print_keys(name, args.json);
    }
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
