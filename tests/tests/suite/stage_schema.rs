//! `resodrive schema`: a JSON Schema an editor can check stage files with. Every preset
//! (and the fixture naming every plugin) is valid against it, the files with a misspelt key
//! or an unknown plugin are not, and docs/stage-reference.md is what `schema --markdown`
//! prints.

use crate::common::{self, workspace_root};
use std::path::PathBuf;

/// Validation errors per file from `tests/python/validate_stage.py` (jsonschema, draft 07).
fn validate(files: &[PathBuf]) -> serde_json::Value {
    let out = common::resodrive(["schema"]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let dir = std::env::temp_dir().join(format!("resodrive-schema-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let schema = dir.join("stage.schema.json");
    std::fs::write(&schema, &out.stdout).unwrap();
    let script = workspace_root().join("tests/python/validate_stage.py");
    let output = common::python()
        .arg(&script)
        .arg(&schema)
        .args(files)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}): `tools/test` makes its venv"));
    assert!(
        output.status.success(),
        "validate_stage.py: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("validate_stage.py prints JSON")
}

fn presets() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(workspace_root().join("stages"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files.push(common::data_file("every-plugin.toml"));
    files
}

#[test]
fn every_preset_is_valid_against_the_schema() {
    let files = presets();
    assert!(files.len() >= 6, "{files:?}");
    let result = validate(&files);
    for f in &files {
        let errors = &result[f.to_str().unwrap()];
        assert_eq!(errors, &serde_json::json!([]), "{}", f.display());
    }
}

#[test]
fn a_misspelt_key_or_an_unknown_plugin_is_invalid_against_the_schema() {
    let bad = [
        "misspelt-axis-key.toml",
        "misspelt-plugin-key.toml",
        "misspelt-inline-plugin-key.toml",
        "unknown-drive-type.toml",
        "unknown-guide-friction-type.toml",
    ];
    let files: Vec<PathBuf> = bad
        .iter()
        .map(|b| common::data_file(&format!("bad/{b}")))
        .collect();
    let result = validate(&files);
    for f in &files {
        let errors = result[f.to_str().unwrap()].as_array().unwrap();
        assert!(!errors.is_empty(), "{} passes the schema", f.display());
    }
}

#[test]
fn the_stage_reference_is_what_schema_markdown_prints() {
    let out = common::resodrive(["schema", "--markdown"]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let generated = common::stdout(&out);
    let path = workspace_root().join("docs/stage-reference.md");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        generated == committed,
        "docs/stage-reference.md is out of date: \
         `cargo run --release -p resodrive -- schema --markdown > docs/stage-reference.md`"
    );
    for key in ["carriage_mass_kg", "sigma0_n_per_m", "f1_hz", "kp_per_m"] {
        assert!(generated.contains(&format!("`{key}`")), "{key}");
    }
}

#[test]
fn plugins_keys_lists_one_plugins_keys_and_refuses_an_unknown_name() {
    let keys = common::resodrive_json(["plugins", "--keys", "lugre", "--json"]);
    assert_eq!(keys["family"], "friction");
    let names: Vec<&str> = keys["keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["key"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"sigma0_n_per_m"), "{names:?}");
    let out = common::resodrive(["plugins", "--keys", "no_such_plugin"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("`lugre`"),
        "{}",
        common::stderr(&out)
    );
}
