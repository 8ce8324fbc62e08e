//! `resodrive inspect STAGE [--json]`: derived quantities per axis.

use super::common::{load, print_json};
use resodrive::core::Error;
use serde_json::{Map, Value, json};

/// Arguments of `resodrive inspect`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stage file (TOML or JSON).
    pub stage: std::path::PathBuf,
    /// Override a stage key; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `resodrive inspect`.
pub fn run(args: Args) -> Result<(), Error> {
    let stage = load(&args.stage, &args.sets, None)?;
    let config = &stage.config;
    let mut axes = Map::new();
    let mut text = String::new();
    // The rigid stack at rest where every axis starts (position 0): its masses and loads.
    let rest = vec![resodrive::sim::stack::JointMotion::default(); config.axes.len()];
    let stack = resodrive::sim::stack::Stack::new(config, &rest);
    for (i, axis) in config.axes.iter().enumerate() {
        let carried = stack.carried_mass_kg(i);
        let load = stack.loads()[i];
        let moving = load.moving_mass_kg;
        let mut fields = Map::new();
        fields.insert("carried_mass_kg".into(), json!(carried));
        fields.insert("moving_mass_kg".into(), json!(moving));
        fields.insert(
            "guide_normal_load_n".into(),
            json!(load.guide_normal_load_n),
        );
        fields.insert("external_force_n".into(), json!(load.external_force_n));
        fields.insert("motor".into(), json!(axis.motor.typetag_name()));
        fields.insert("drive".into(), json!(axis.drive.typetag_name()));
        fields.insert("friction".into(), json!(axis.friction.typetag_name()));
        text.push_str(&format!("axis {} (parent {}):\n", axis.name, axis.parent));
        text.push_str(&format!(
            "  {:<34} {:>14.6}  {}\n",
            "carried_mass_kg", carried, "carriage and all it carries (rigid stack)"
        ));
        text.push_str(&format!(
            "  {:<34} {:>14.6}  {}\n",
            "moving_mass_kg", moving, "what the slider moves (rotary: I/r² at the ring)"
        ));
        text.push_str(&format!(
            "  {:<34} {:>14.6}  {}\n",
            "guide_normal_load_n",
            load.guide_normal_load_n,
            "at rest: weight across the travel + preload"
        ));
        text.push_str(&format!(
            "  {:<34} {:>14.6}  {}\n",
            "external_force_n", load.external_force_n, "at rest: gravity along the axis"
        ));
        for fig in axis.motor.figures(moving, axis.friction.as_ref()) {
            text.push_str(&format!(
                "  {:<34} {:>14.6}  {}\n",
                fig.key, fig.value, fig.doc
            ));
            fields.insert(fig.key.into(), json!(fig.value));
        }
        axes.insert(axis.name.clone(), Value::Object(fields));
    }
    if args.json {
        return print_json(&json!({
            "stage": config.name,
            "servo_rate_hz": config.servo_rate_hz,
            "substeps": config.substeps,
            "axes": axes,
        }));
    }
    crate::outln!(
        "{} ({}): servo {} Hz, {} substeps",
        config.name,
        stage.file,
        config.servo_rate_hz,
        config.substeps
    )?;
    super::common::write_stdout(&text)?;
    Ok(())
}
