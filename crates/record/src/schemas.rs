//! The JSON schemas (encoding `jsonschema`) of the MCAP channels.
//!
//! Every schema is an object with `properties` for each field, its type and its unit in the
//! `description`, and stays inside what Foxglove and Lichtblick read from a JSON schema: each
//! object (nested ones too) has `properties`, each `type` is one of `boolean`, `string`,
//! `number`, `integer`, `object` or `array` (no type lists, so a figure that can be missing
//! is left out of its message rather than written as `null`, and is not `required`).
//!
//! The servo and substep schemas end with the channels of the axis' motor
//! ([`resodrive_core::Signals`]), so each motor family's records name its own quantities.

use resodrive_core::Signals;

/// Schema name of `/resodrive/<axis>/servo`.
pub const SERVO_SCHEMA_NAME: &str = "resodrive.ServoFrame";
/// Schema name of `/resodrive/<axis>/substep`.
pub const SUBSTEP_SCHEMA_NAME: &str = "resodrive.SubstepFrame";
/// Schema name of `/resodrive/metrics`.
pub const METRICS_SCHEMA_NAME: &str = "resodrive.Metrics";
/// Schema name of `/tf`, exactly as Foxglove recognises it.
pub const FRAME_TRANSFORMS_SCHEMA_NAME: &str = "foxglove.FrameTransforms";

/// `/resodrive/<axis>/servo` up to its last fixed property: one message per servo cycle,
/// [`resodrive_core::AxisFrame`]; [`servo_schema`] adds the motor's channels.
const SERVO_HEAD: &str = r#"{
  "title": "resodrive.ServoFrame",
  "description": "One axis at the end of one servo cycle (SI units, named in each key)",
  "type": "object",
  "properties": {
    "t_s": {"type": "number", "description": "Simulated time at the end of the cycle [s]"},
    "cycle": {"type": "integer", "minimum": 0, "description": "Servo cycle index"},
    "command_m": {"type": "number", "description": "Commanded position [m]"},
    "command_velocity_m_s": {"type": "number", "description": "Commanded velocity [m/s]"},
    "position_m": {"type": "number", "description": "True position at the end of the cycle [m]"},
    "encoder_m": {"type": "number", "description": "Encoder reading at the start of the cycle [m]"},
    "error_m": {"type": "number", "description": "Following error, command minus encoder [m]"},
    "velocity_m_s": {"type": "number", "description": "True velocity at the end of the cycle [m/s]"},
    "command_um": {"type": "number", "description": "Commanded position [um] (command_m in plot-friendly units)"},
    "position_um": {"type": "number", "description": "True position at the end of the cycle [um]"},
    "encoder_um": {"type": "number", "description": "Encoder reading at the start of the cycle [um]"},
    "error_nm": {"type": "number", "description": "Following error, command minus encoder [nm]"},
    "velocity_mm_s": {"type": "number", "description": "True velocity at the end of the cycle [mm/s]"},
    "command_velocity_mm_s": {"type": "number", "description": "Commanded velocity [mm/s]"},
    "effort": {"type": "number", "description": "Controller effort held during the cycle, in [-1, 1]"},
    "tone_amplitudes_n": {"type": "array", "items": {"type": "number"}, "description": "Tip-force amplitude of each drive tone [N]"},
    "tone_frequencies_hz": {"type": "array", "items": {"type": "number"}, "description": "Frequency of each drive tone [Hz]"},
    "electrode": {"type": "integer", "enum": [-1, 1], "description": "Driven electrode: +1 A (pushes to +x), -1 B (pushes to -x)"},
    "normal_load_n": {"type": "number", "description": "Mean normal load at the motor contact over the cycle [N]"},
    "friction_n": {"type": "number", "description": "Mean tip friction force on the slider over the cycle [N]"},
    "guide_friction_n": {"type": "number", "description": "Mean guide friction force over the cycle [N]"}"#;

/// From the end of the fixed properties to the last fixed required key of the servo schema.
const SERVO_MIDDLE: &str = r#"
  },
  "required": ["t_s", "cycle", "command_m", "command_velocity_m_s", "position_m", "encoder_m",
    "error_m", "velocity_m_s", "command_um", "position_um", "encoder_um", "error_nm",
    "velocity_mm_s", "command_velocity_mm_s", "effort", "tone_amplitudes_n", "tone_frequencies_hz", "electrode",
    "normal_load_n", "friction_n", "guide_friction_n""#;

/// `/resodrive/<axis>/substep` up to its last fixed property: decimated substeps,
/// [`resodrive_core::SubstepFrame`]; [`substep_schema`] adds the motor's per-substep channels.
const SUBSTEP_HEAD: &str = r#"{
  "title": "resodrive.SubstepFrame",
  "description": "One axis at the end of one integration substep (SI units, named in each key)",
  "type": "object",
  "properties": {
    "t_s": {"type": "number", "description": "Simulated time at the end of the substep [s]"},
    "position_m": {"type": "number", "description": "Slider position [m]"},
    "velocity_m_s": {"type": "number", "description": "Slider velocity [m/s]"},
    "acceleration_m_s2": {"type": "number", "description": "Slider acceleration over the substep [m/s^2]"},
    "drive_force_n": {"type": "number", "description": "Tangential motor force on the slider [N]"},
    "normal_load_n": {"type": "number", "description": "Normal load at the contact [N]"},
    "friction_n": {"type": "number", "description": "Tip friction force [N]"},
    "guide_friction_n": {"type": "number", "description": "Guide friction force [N]"}"#;

/// From the end of the fixed properties to the last fixed required key of the substep schema.
const SUBSTEP_MIDDLE: &str = r#"
  },
  "required": ["t_s", "position_m", "velocity_m_s", "acceleration_m_s2", "drive_force_n",
    "normal_load_n", "friction_n", "guide_friction_n""#;

/// Column the `required` list wraps before (the fixed part's lines stay as written).
const REQUIRED_WIDTH: usize = 100;

/// The schema of `/resodrive/<axis>/servo` for an axis whose motor declares `signals`: the
/// fixed fields, then one number property per channel, described `<description> [<unit>]`
/// (the noise signal's followed by `(the noise signal)`), every channel required.
pub fn servo_schema(signals: &Signals) -> String {
    let channels = signals.channels.iter().enumerate().map(|(i, c)| {
        let noise = if signals.noise == Some(i) {
            " (the noise signal)"
        } else {
            ""
        };
        (c.name, format!("{} [{}]{noise}", c.description, c.unit))
    });
    with_channels(SERVO_HEAD, SERVO_MIDDLE, channels)
}

/// The schema of `/resodrive/<axis>/substep` for an axis whose motor declares `signals`: the
/// fixed fields, then the channels reported per substep, described by their
/// [`resodrive_core::Channel::substep`] text and unit.
pub fn substep_schema(signals: &Signals) -> String {
    let channels = signals.substep_channels().map(|(_, c)| {
        (
            c.name,
            format!("{} [{}]", c.substep.unwrap_or(c.description), c.unit),
        )
    });
    with_channels(SUBSTEP_HEAD, SUBSTEP_MIDDLE, channels)
}

/// `head`, a property line per `(name, description)`, `middle`, the names appended to the
/// `required` list (wrapped before [`REQUIRED_WIDTH`] columns), and the closing brackets.
fn with_channels(
    head: &str,
    middle: &str,
    channels: impl Iterator<Item = (&'static str, String)>,
) -> String {
    let channels: Vec<_> = channels.collect();
    let mut out = String::from(head);
    for (name, description) in &channels {
        out.push_str(&format!(
            ",\n    \"{name}\": {{\"type\": \"number\", \"description\": {}}}",
            serde_json::Value::from(description.as_str())
        ));
    }
    out.push_str(middle);
    let mut column = out.len() - out.rfind('\n').map_or(0, |i| i + 1);
    for (name, _) in &channels {
        // `, "name"` and the `,` or `]` after it.
        let width = name.len() + 5;
        if column + width > REQUIRED_WIDTH {
            out.push_str(&format!(",\n    \"{name}\""));
            column = 4 + name.len() + 2;
        } else {
            out.push_str(&format!(", \"{name}\""));
            column += width - 1;
        }
    }
    out.push_str("]\n}\n");
    out
}

/// Which document `/resodrive/metrics` carries, so that its schema names every field.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetricsKind {
    /// `resodrive run`'s summary (DESIGN.md's `run --json` without its wall-clock figures):
    /// stage, drive, duration, servo steps, interrupted, per-axis figures, the contour error.
    #[default]
    Run,
    /// `resodrive serve`'s closing figures: stage, command, servo steps, duration, seed.
    Serve,
}

/// The figures of one axis in a run's metrics: (key, JSON type, description, required).
const AXIS_METRICS: [(&str, &str, &str, bool); 7] = [
    (
        "max_abs_error_nm",
        "number",
        "Largest |command - encoder| after the settle time [nm]",
        true,
    ),
    (
        "rms_error_nm",
        "number",
        "RMS of command - encoder after the settle time [nm]",
        true,
    ),
    (
        "mean_velocity_mm_s",
        "number",
        "Mean velocity over the measured part (least-squares slope of position) [mm/s]",
        true,
    ),
    (
        "velocity_ripple",
        "number",
        "Std-dev of the 1 ms-smoothed velocity over its mean magnitude [1]",
        true,
    ),
    (
        "noise_level_db",
        "number",
        "A-weighted vibrator tip velocity level [dB re 1e-9 m/s]",
        true,
    ),
    (
        "dominant_rad_s",
        "number",
        "Dominant low-frequency peak of the noise signal [rad/s]; absent when there is none",
        false,
    ),
    (
        "stick_slip_rad_s",
        "number",
        "Stick-slip onset rate x 2 pi [rad/s]; absent without stick-slip",
        false,
    ),
];

/// The top-level figures of a run's metrics (besides `axes` and `contour_error_nm`).
const RUN_METRICS: [(&str, &str, &str, bool); 5] = [
    ("stage", "string", "Stage name", true),
    ("drive", "string", "Drive scheme of the first axis", true),
    ("duration_s", "number", "Simulated duration [s]", true),
    ("servo_steps", "integer", "Servo cycles simulated", true),
    (
        "interrupted",
        "boolean",
        "True when the run was stopped early by an interrupt",
        true,
    ),
];

/// The figures of `resodrive serve`'s metrics.
const SERVE_METRICS: [(&str, &str, &str, bool); 5] = [
    ("stage", "string", "Stage name", true),
    (
        "command",
        "string",
        "The resodrive command that wrote the file (serve)",
        true,
    ),
    (
        "servo_steps",
        "integer",
        "Servo cycles simulated while serving",
        true,
    ),
    ("duration_s", "number", "Simulated time served [s]", true),
    ("seed", "integer", "Seed of the run's random numbers", true),
];

/// An object schema of `fields` (key, type, description, required), plus `extra` properties
/// (key, schema, required) after them.
fn object_schema(
    title: Option<&str>,
    description: &str,
    fields: &[(&str, &str, &str, bool)],
    extra: Vec<(String, serde_json::Value, bool)>,
) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    let mut required = Vec::new();
    for &(key, kind, text, needed) in fields {
        properties.insert(
            key.to_owned(),
            serde_json::json!({"type": kind, "description": text}),
        );
        if needed {
            required.push(key.to_owned());
        }
    }
    for (key, schema, needed) in extra {
        if needed {
            required.push(key.clone());
        }
        properties.insert(key, schema);
    }
    let mut schema = serde_json::Map::new();
    if let Some(title) = title {
        schema.insert("title".into(), title.into());
    }
    schema.insert("description".into(), description.into());
    schema.insert("type".into(), "object".into());
    schema.insert("properties".into(), properties.into());
    schema.insert("required".into(), required.into());
    schema.into()
}

/// `/resodrive/metrics`: the schema of the run's metrics message (one message, at the end)
/// for a stage whose axes are named `axes`, in stage order.
pub fn metrics_schema(kind: MetricsKind, axes: &[&str]) -> String {
    let schema = match kind {
        MetricsKind::Run => {
            let per_axis = axes
                .iter()
                .map(|&axis| {
                    let figures = object_schema(
                        None,
                        &format!("Figures of axis {axis} after the settle time"),
                        &AXIS_METRICS,
                        Vec::new(),
                    );
                    (axis.to_owned(), figures, true)
                })
                .collect();
            let axes_schema = object_schema(None, "Per-axis figures by axis name", &[], per_axis);
            let contour = object_schema(
                None,
                "Contour error of an XY circle after the settle time; absent for other moves",
                &[
                    ("max", "number", "Largest contour error [nm]", true),
                    ("rms", "number", "RMS contour error [nm]", true),
                ],
                Vec::new(),
            );
            object_schema(
                Some(METRICS_SCHEMA_NAME),
                "Metrics of the run (run --json without its wall-clock figures), written once when the run ends",
                &RUN_METRICS,
                vec![
                    ("axes".to_owned(), axes_schema, true),
                    ("contour_error_nm".to_owned(), contour, false),
                ],
            )
        }
        MetricsKind::Serve => object_schema(
            Some(METRICS_SCHEMA_NAME),
            "Figures of a resodrive serve session, written once when the server stops",
            &SERVE_METRICS,
            Vec::new(),
        ),
    };
    serde_json::to_string_pretty(&schema).expect("a JSON value serialises")
}

/// `/tf`: Foxglove's `foxglove.FrameTransforms` (same structure, names and requirements as
/// the JSON schema the Foxglove SDK publishes for it).
pub const FRAME_TRANSFORMS_SCHEMA: &str = r#"{
  "title": "foxglove.FrameTransforms",
  "description": "An array of FrameTransform messages",
  "type": "object",
  "properties": {
    "transforms": {
      "type": "array",
      "description": "Array of transforms",
      "items": {
        "title": "foxglove.FrameTransform",
        "description": "A transform between two reference frames in 3D space",
        "type": "object",
        "properties": {
          "timestamp": {
            "title": "time",
            "type": "object",
            "description": "Timestamp of transform",
            "properties": {
              "sec": {"type": "integer", "minimum": 0},
              "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
            }
          },
          "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
          "child_frame_id": {"type": "string", "description": "Name of the child frame"},
          "translation": {
            "title": "foxglove.Vector3",
            "description": "Position of the child frame's origin in the parent frame",
            "type": "object",
            "properties": {
              "x": {"type": "number", "description": "x coordinate length"},
              "y": {"type": "number", "description": "y coordinate length"},
              "z": {"type": "number", "description": "z coordinate length"}
            },
            "required": ["x", "y", "z"]
          },
          "rotation": {
            "title": "foxglove.Quaternion",
            "description": "Orientation of the child frame in the parent frame",
            "type": "object",
            "properties": {
              "x": {"type": "number", "description": "x value"},
              "y": {"type": "number", "description": "y value"},
              "z": {"type": "number", "description": "z value"},
              "w": {"type": "number", "description": "w value"}
            },
            "required": ["x", "y", "z", "w"]
          }
        },
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]
      }
    }
  },
  "required": ["transforms"]
}
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use resodrive_core::Channel;

    /// Two channels, the second the noise signal and reported per cycle only.
    const TWO: Signals = Signals {
        channels: &[
            Channel {
                name: "element_position_m",
                unit: "m",
                description: "Element position at the end of the cycle",
                substep: Some("Element position"),
            },
            Channel {
                name: "a_rather_long_channel_name_velocity_m_s",
                unit: "m/s",
                description: "A velocity, mean over the cycle",
                substep: None,
            },
        ],
        noise: Some(1),
    };

    /// Each channel is a required number property with its unit in the description; only
    /// the per-substep ones are in the substep schema; the `required` list wraps.
    #[test]
    fn the_motor_channels_close_the_servo_and_substep_schemas() {
        let servo: serde_json::Value = serde_json::from_str(&servo_schema(&TWO)).expect("json");
        let substep: serde_json::Value = serde_json::from_str(&substep_schema(&TWO)).expect("json");
        let p = &servo["properties"];
        assert_eq!(p["element_position_m"]["type"], "number");
        assert_eq!(
            p["element_position_m"]["description"],
            "Element position at the end of the cycle [m]"
        );
        assert_eq!(
            p["a_rather_long_channel_name_velocity_m_s"]["description"],
            "A velocity, mean over the cycle [m/s] (the noise signal)"
        );
        assert_eq!(
            substep["properties"]["element_position_m"]["description"],
            "Element position [m]"
        );
        assert!(substep["properties"]["a_rather_long_channel_name_velocity_m_s"].is_null());
        let required = |v: &serde_json::Value| -> Vec<String> {
            v["required"]
                .as_array()
                .expect("array")
                .iter()
                .map(|k| k.as_str().expect("str").to_owned())
                .collect()
        };
        let servo_required = required(&servo);
        assert_eq!(
            servo_required[servo_required.len() - 2..],
            [
                "element_position_m",
                "a_rather_long_channel_name_velocity_m_s"
            ]
        );
        assert_eq!(
            required(&substep).last().map(String::as_str),
            Some("element_position_m")
        );
        let bare: serde_json::Value =
            serde_json::from_str(&servo_schema(&Signals::NONE)).expect("json");
        assert_eq!(
            required(&bare).last().map(String::as_str),
            Some("guide_friction_n")
        );
        // The lines the channel names were appended to stay within the wrap width.
        for text in [servo_schema(&TWO), substep_schema(&TWO)] {
            let required = &text[text.find("\"required\"").expect("required")..];
            let appended = required
                .lines()
                .filter(|l| l.contains("_m\"") || l.contains("_m_s\""));
            for line in appended {
                assert!(
                    line.len() <= REQUIRED_WIDTH,
                    "the required list wraps: {required}"
                );
            }
        }
    }

    #[test]
    fn schemas_are_json_with_their_names_as_title() {
        let run = metrics_schema(MetricsKind::Run, &["x", "y"]);
        let serve = metrics_schema(MetricsKind::Serve, &["x"]);
        let servo = servo_schema(&TWO);
        let substep = substep_schema(&TWO);
        let bare = servo_schema(&Signals::NONE);
        for (name, schema) in [
            (SERVO_SCHEMA_NAME, servo.as_str()),
            (SUBSTEP_SCHEMA_NAME, substep.as_str()),
            (SERVO_SCHEMA_NAME, bare.as_str()),
            (METRICS_SCHEMA_NAME, run.as_str()),
            (METRICS_SCHEMA_NAME, serve.as_str()),
            (FRAME_TRANSFORMS_SCHEMA_NAME, FRAME_TRANSFORMS_SCHEMA),
        ] {
            let v: serde_json::Value = serde_json::from_str(schema).expect("schema parses");
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
            assert!(v["properties"].is_object(), "{name} has properties");
        }
    }

    #[test]
    fn run_metrics_name_each_axis_and_require_the_figures_that_always_exist() {
        let v: serde_json::Value =
            serde_json::from_str(&metrics_schema(MetricsKind::Run, &["x", "y"])).expect("json");
        let axes = &v["properties"]["axes"];
        assert_eq!(axes["required"], serde_json::json!(["x", "y"]));
        let x = &axes["properties"]["x"];
        assert_eq!(x["properties"]["rms_error_nm"]["type"], "number");
        let required = x["required"].as_array().expect("required");
        assert!(required.contains(&"rms_error_nm".into()));
        assert!(!required.contains(&"stick_slip_rad_s".into()));
        let top = v["required"].as_array().expect("required");
        assert!(top.contains(&"axes".into()) && !top.contains(&"contour_error_nm".into()));
    }
}
