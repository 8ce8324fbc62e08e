//! `resodrive inspect STAGE [--json] [--push-figure FILE.svg]`: derived quantities per
//! axis, and what its drive does: the breakaway effort in each direction and the push
//! against effort ([`resodrive::sim::push`]: the motor alone, from rest, under the axis' load).

use super::common::{load, print_json};
use resodrive::core::Error;
use resodrive_plot::{Line, lines_svg};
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
    /// Also draw the push against effort of every axis into this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub push_figure: Option<std::path::PathBuf>,
}

/// Efforts of the push curve: −1 to 1 in steps of 0.05.
const CURVE_POINTS: usize = 41;

/// The push curve's efforts.
fn curve_efforts() -> Vec<f64> {
    (0..CURVE_POINTS)
        .map(|i| -1.0 + 2.0 * i as f64 / (CURVE_POINTS - 1) as f64)
        .collect()
}

/// Runs `resodrive inspect`.
pub fn run(args: Args) -> Result<(), Error> {
    let stage = load(&args.stage, &args.sets, None)?;
    let config = &stage.config;
    let mut axes = Map::new();
    let mut text = String::new();
    let mut lines = Vec::new();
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
        // The drive on this motor: breakaway from rest in each direction, push against effort.
        let probe = resodrive::sim::push::PushProbe::default();
        let breakaway = |direction: f64| {
            resodrive::sim::push::breakaway_effort(config, i, &load, direction, &probe)
        };
        let (forward, backward) = (breakaway(1.0), breakaway(-1.0));
        let curve = resodrive::sim::push::push_curve(config, i, &load, &curve_efforts(), &probe);
        for (key, value, doc) in [
            (
                "drive_breakaway_effort_forward",
                forward,
                "smallest effort that moves the slider forward from rest (this drive, measured)",
            ),
            (
                "drive_breakaway_effort_backward",
                backward,
                "smallest |effort| that moves it backward from rest (this drive, measured)",
            ),
        ] {
            let shown = value.map_or("none".to_string(), |v| format!("{v:.6}"));
            text.push_str(&format!("  {key:<34} {shown:>14}  {doc}\n"));
            fields.insert(key.into(), json!(value));
        }
        text.push_str(&format!(
            "  push against effort (mean motor force on the slider over {} cycles once settled):\n",
            probe.window_cycles
        ));
        for row in curve.chunks(7) {
            let cells: Vec<String> = row
                .iter()
                .map(|p| format!("{:+.2}: {:+8.4} N", p.effort, p.push_n))
                .collect();
            text.push_str(&format!("    {}\n", cells.join("  ")));
        }
        fields.insert("push_curve".into(), json!(curve));
        lines.push(Line {
            label: format!("{} ({})", axis.name, axis.drive.typetag_name()),
            points: curve.iter().map(|p| (p.effort, p.push_n)).collect(),
        });
        axes.insert(axis.name.clone(), Value::Object(fields));
    }
    if let Some(path) = &args.push_figure {
        lines_svg(
            path,
            &format!("{}: push against effort", config.name),
            "effort u",
            "mean motor force on the slider [N]",
            -1.0..1.0,
            &lines,
        )
        .map_err(|e| Error::Input(format!("--push-figure {}: {e}", path.display())))?;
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
