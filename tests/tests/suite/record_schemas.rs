//! Every JSON schema the MCAP writer registers, read back from files the CLI wrote
//! (`resodrive run` on the XY stage with substeps, `resodrive serve`): each is an object
//! schema with `properties` inside what Foxglove Studio's and Lichtblick's JSON-schema reader
//! accepts (every object, nested ones too, has `properties`; every `type` is one of its six
//! names; no type lists), each resodrive field says its unit; and every message's keys are
//! its schema's properties (a field added to a message without its schema entry fails here),
//! every required one present, each value of its declared type. And the layout the README
//! points at is what `resodrive layout` writes for the XY stage.

use crate::common;
use crate::records_cli_support::*;
use crate::serve_robustness::Server;
use resodrive::record::mcap::MessageStream;
use serde_json::Value;
use std::collections::BTreeMap;

/// The JSON types Foxglove Studio 1.48's `parseJsonSchema` reads for a property.
const VIEWER_TYPES: [&str; 6] = ["boolean", "string", "number", "integer", "object", "array"];

/// Checks `schema` (at `path`) the way the viewer reads it; `own` asks for a description
/// with a unit (`[…]`) on every number (resodrive's schemas; Foxglove's own ones have none).
fn check_viewer_schema(schema: &Value, path: &str, own: bool) {
    assert_eq!(schema["type"], "object", "{path}: an object schema");
    let properties = schema["properties"]
        .as_object()
        .unwrap_or_else(|| panic!("{path}: no properties (the viewer cannot read it)"));
    assert!(!properties.is_empty(), "{path}: empty properties");
    for key in schema["required"].as_array().into_iter().flatten() {
        let key = key.as_str().expect("required names are strings");
        assert!(
            properties.contains_key(key),
            "{path}: required {key} is no property"
        );
    }
    for (key, field) in properties {
        let at = format!("{path}.{key}");
        let kind = field["type"]
            .as_str()
            .unwrap_or_else(|| panic!("{at}: type {} is not one name", field["type"]));
        assert!(VIEWER_TYPES.contains(&kind), "{at}: type {kind}");
        if own {
            let text = field["description"].as_str().unwrap_or_default();
            assert!(!text.is_empty(), "{at}: no description");
            if kind == "number" {
                assert!(text.contains('['), "{at}: no unit in {text:?}");
            }
        }
        match kind {
            "object" => check_viewer_schema(field, &at, own),
            "array" => {
                let item = &field["items"];
                let item_kind = item["type"].as_str().unwrap_or_default();
                assert!(
                    VIEWER_TYPES[..5].contains(&item_kind),
                    "{at}: array of {}",
                    item["type"]
                );
                if item_kind == "object" {
                    check_viewer_schema(item, &at, own);
                }
            }
            _ => {}
        }
    }
}

/// Checks that `value` (at `path`) has exactly the keys `schema` allows: each one a
/// property, each required one there, each of its declared type.
fn check_message(value: &Value, schema: &Value, path: &str) {
    let object = value
        .as_object()
        .unwrap_or_else(|| panic!("{path}: {value} is not an object"));
    let properties = schema["properties"].as_object().expect("checked schema");
    for key in object.keys() {
        assert!(
            properties.contains_key(key),
            "{path}: message key {key} is not in the schema"
        );
    }
    for key in schema["required"].as_array().into_iter().flatten() {
        let key = key.as_str().expect("string");
        assert!(
            object.contains_key(key),
            "{path}: required {key} missing in {value}"
        );
    }
    for (key, field) in object {
        let at = format!("{path}.{key}");
        let declared = &properties[key];
        check_type(field, declared, &at);
    }
}

fn check_type(value: &Value, declared: &Value, at: &str) {
    match declared["type"].as_str().expect("checked schema") {
        "boolean" => assert!(value.is_boolean(), "{at}: {value} is no boolean"),
        "string" => assert!(value.is_string(), "{at}: {value} is no string"),
        "number" => assert!(value.is_number(), "{at}: {value} is no number"),
        "integer" => assert!(
            value.is_i64() || value.is_u64(),
            "{at}: {value} is no integer"
        ),
        "object" => check_message(value, declared, at),
        "array" => {
            let items = value
                .as_array()
                .unwrap_or_else(|| panic!("{at}: {value} is no array"));
            for (i, item) in items.iter().enumerate() {
                check_type(item, &declared["items"], &format!("{at}[{i}]"));
            }
        }
        other => panic!("{at}: type {other}"),
    }
}

/// Checks every schema of the MCAP `bytes` and every message against its schema; returns
/// the message count per schema name.
fn check_file(bytes: &[u8]) -> BTreeMap<String, u64> {
    let mut seen = BTreeMap::new();
    let mut parsed: BTreeMap<u16, Value> = BTreeMap::new();
    for m in MessageStream::new(bytes).expect("MCAP opens") {
        let m = m.expect("message reads");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema", "{}", m.channel.topic);
        assert_eq!(m.channel.message_encoding, "json");
        let parsed_schema = parsed.entry(schema.id).or_insert_with(|| {
            let v: Value = serde_json::from_slice(&schema.data).expect("schema is JSON");
            let own = schema.name.starts_with("resodrive.");
            check_viewer_schema(&v, &schema.name, own);
            assert_eq!(v["title"], schema.name.as_str());
            v
        });
        let message: Value = serde_json::from_slice(&m.data).expect("message is JSON");
        check_message(&message, parsed_schema, &m.channel.topic);
        *seen.entry(schema.name.clone()).or_insert(0) += 1;
    }
    seen
}

#[test]
fn a_run_file_has_viewer_readable_schemas_that_name_every_message_key() {
    let dir = scratch_dir("schemas-run");
    let stage = common::workspace_root().join("stages/u781-xy.toml");
    let out = resodrive_in(
        &dir,
        &[
            "run",
            stage.to_str().expect("UTF-8"),
            "--trajectory",
            "circle",
            "--duration-s",
            "0.05",
            "--substep-every",
            "50",
            "--mcap",
            "run.mcap",
        ],
    );
    assert_success(&out, "run --mcap");
    let bytes = std::fs::read(dir.join("run.mcap")).expect("the MCAP");
    let seen = check_file(&bytes);
    for name in [
        "resodrive.ServoFrame",
        "resodrive.SubstepFrame",
        "resodrive.Metrics",
        "foxglove.FrameTransforms",
    ] {
        assert!(seen.get(name).copied().unwrap_or(0) > 0, "{name}: {seen:?}");
    }
    // The metrics carry the contour error of the circle and both axes' figures.
    let metrics = messages(&bytes)
        .into_iter()
        .find(|m| m.topic == "/resodrive/metrics")
        .expect("metrics");
    let v: Value = serde_json::from_str(&metrics.text).expect("JSON");
    assert!(v["contour_error_nm"]["rms"].is_number(), "{v}");
    assert!(v["axes"]["y"]["rms_error_nm"].is_number(), "{v}");
    // The plot-unit fields are the SI ones scaled.
    let servo = messages(&bytes)
        .into_iter()
        .filter(|m| m.topic == "/resodrive/x/servo")
        .nth(100)
        .expect("servo message");
    let s: Value = serde_json::from_str(&servo.text).expect("JSON");
    let (m, nm) = (
        s["error_m"].as_f64().unwrap(),
        s["error_nm"].as_f64().unwrap(),
    );
    assert!(m != 0.0 && (nm - m * 1e9).abs() <= 1e-9 * nm.abs(), "{s}");
    let (m, um) = (
        s["position_m"].as_f64().unwrap(),
        s["position_um"].as_f64().unwrap(),
    );
    assert!(m != 0.0 && (um - m * 1e6).abs() <= 1e-9 * um.abs(), "{s}");
}

#[test]
fn a_serve_file_has_viewer_readable_schemas_that_name_every_message_key() {
    let dir = scratch_dir("schemas-serve");
    let mcap = dir.join("serve.mcap");
    let server = Server::start(&["--mcap", mcap.to_str().expect("UTF-8")]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let (code, err) = server.terminate();
    assert_eq!(code, Some(0), "{err}");
    let bytes = std::fs::read(&mcap).expect("the MCAP");
    let seen = check_file(&bytes);
    assert_eq!(seen.get("resodrive.Metrics"), Some(&1), "{seen:?}");
    assert!(seen.get("resodrive.ServoFrame").copied().unwrap_or(0) > 0);
}

#[test]
fn the_committed_layout_is_what_resodrive_layout_writes_for_the_xy_stage() {
    let root = common::workspace_root();
    let stage = root.join("stages/u781-xy.toml");
    let out = common::resodrive(["layout", stage.to_str().expect("UTF-8")]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let committed =
        std::fs::read_to_string(root.join("foxglove/resodrive-layout.json")).expect("layout");
    assert_eq!(
        common::stdout(&out),
        committed,
        "regenerate: resodrive layout stages/u781-xy.toml > foxglove/resodrive-layout.json"
    );
    // A one-axis stage gets one axis's plots; a close-up is scaled to its span.
    let single = root.join("stages/piline-single-axis.toml");
    let out = common::resodrive(["layout", single.to_str().unwrap(), "--span-mm", "0.01"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let layout: Value = serde_json::from_str(&common::stdout(&out)).expect("JSON");
    let ids: Vec<&String> = layout["configById"].as_object().unwrap().keys().collect();
    assert_eq!(
        ids,
        [
            "3D!resodrive",
            "Plot!x-effort",
            "Plot!x-error",
            "RawMessages!metrics"
        ]
    );
    let camera = &layout["configById"]["3D!resodrive"]["cameraState"];
    assert_eq!(camera["distance"], serde_json::json!(1.5e-5), "1.5 × 10 µm");
    let out = common::resodrive(["layout", single.to_str().unwrap(), "--span-mm", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(common::stderr(&out).contains("--span-mm"));
}
