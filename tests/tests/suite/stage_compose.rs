//! Stage composition by reference: `[[axis]] from = "FILE#PATH"` (and any plugin table the
//! same way) takes a table of another stage file, local keys overriding; errors inside a
//! referenced table name both files; cycles are refused with exit 2.

use crate::common;

use resodrive::sim::stage::{StageConfig, load_stage};
use std::path::{Path, PathBuf};

/// A scratch directory holding a copy of the single-axis preset as `single.toml`.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "resodrive-stage-compose-{}-{tag}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::copy(common::piline_stage(), dir.join("single.toml")).expect("copy preset");
    dir
}

/// The JSON form of a loaded stage (plugin tables with their `type`), for comparisons.
fn json(config: &StageConfig) -> serde_json::Value {
    serde_json::to_value(config).expect("stage serializes")
}

fn load(path: &Path) -> StageConfig {
    match load_stage(path, &[]) {
        Ok(s) => s.config,
        Err(e) => panic!("{e}"),
    }
}

/// Runs `resodrive check FILE`, asserting exit 2; the first line of standard error.
fn check_error(file: &Path) -> String {
    let out = common::check(file);
    let message = common::refused(&out, "");
    message.lines().next().unwrap_or_default().to_string()
}

#[test]
fn an_axis_by_reference_is_the_referenced_axis() {
    let dir = scratch("same");
    let file = dir.join("stage.toml");
    std::fs::write(
        &file,
        "name = \"by reference\"\n[[axis]]\nfrom = \"single.toml#x\"\n",
    )
    .expect("write");
    let composed = json(&load(&file));
    let single = json(&load(&dir.join("single.toml")));
    assert_eq!(composed["axis"], single["axis"]);
    // The top level is not taken along with an axis: `name` is this file's.
    assert_eq!(composed["name"], "by reference");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn local_keys_override_the_referenced_ones() {
    let dir = scratch("override");
    let file = dir.join("stage.toml");
    std::fs::write(
        &file,
        "name = \"overrides\"\n\
         [[axis]]\n\
         from = \"single.toml#x\"\n\
         carriage_mass_kg = 0.8\n\
         [axis.controller]\n\
         kd_s_per_m = 123.0\n\
         [axis.friction]\n\
         type = \"stribeck\"\n\
         mu_static = 0.3\n\
         mu_dynamic = 0.2\n\
         stribeck_velocity_m_s = 1.0e-3\n\
         [[axis]]\n\
         name = \"y\"\n\
         parent = \"x\"\n\
         direction = [0.0, 1.0, 0.0]\n\
         from = \"single.toml#x\"\n\
         [axis.motor]\n\
         from = \"single.toml#x.motor\"\n\
         preload_n = 12.0\n",
    )
    .expect("write");
    let composed = json(&load(&file));
    let single = json(&load(&dir.join("single.toml")));
    let (x, y, base) = (
        &composed["axis"][0],
        &composed["axis"][1],
        &single["axis"][0],
    );
    assert_eq!(x["carriage_mass_kg"], 0.8);
    // A key of a merged plugin table changes alone; its other keys stay the referenced ones.
    assert_eq!(x["controller"]["kd_s_per_m"], 123.0);
    assert_ne!(base["controller"]["kd_s_per_m"], 123.0);
    for key in ["kp_per_m", "ki_per_m_s", "speed_ref_m_s"] {
        assert_eq!(x["controller"][key], base["controller"][key], "{key}");
    }
    // Another plugin type replaces the table whole.
    assert_eq!(x["friction"]["type"], "stribeck");
    assert_eq!(x["friction"]["stribeck_velocity_m_s"], 1.0e-3);
    assert_eq!(x["motor"], base["motor"]);
    // A second axis from the same table, renamed, with a plugin table of its own by reference.
    assert_eq!(y["name"], "y");
    assert_eq!(y["parent"], "x");
    assert_eq!(y["motor"]["preload_n"], 12.0);
    assert_ne!(base["motor"]["preload_n"], 12.0);
    assert_eq!(
        y["motor"]["max_amplitude_n"],
        base["motor"]["max_amplitude_n"]
    );
    assert_eq!(y["controller"], base["controller"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_error_in_a_referenced_table_names_both_files() {
    let dir = scratch("error");
    let single = dir.join("single.toml");
    let text = std::fs::read_to_string(&single).expect("read");
    let mut found = false;
    let text: String = text
        .lines()
        .map(|l| {
            if !found && l.trim_start().starts_with("kd_s_per_m =") {
                found = true;
                "kd_s_per_m = \"1000\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(found);
    std::fs::write(&single, &text).expect("write");
    let line = text
        .lines()
        .position(|l| l.starts_with("kd_s_per_m = \"1000\""))
        .expect("mutated line")
        + 1;
    let file = dir.join("stage.toml");
    std::fs::write(
        &file,
        "name = \"broken reference\"\n[[axis]]\nname = \"x\"\nfrom = \"single.toml#x\"\n",
    )
    .expect("write");
    let message = check_error(&file);
    let expected = format!(
        "error: {}:{line}:14: axis[0].controller.kd_s_per_m: expected a number, found the \
         string \"1000\" (referenced from {}:4:1)",
        single.display(),
        file.display()
    );
    assert_eq!(message, expected);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn reference_cycles_are_refused() {
    let dir = scratch("cycle");
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    std::fs::write(
        &a,
        "name = \"a\"\n[[axis]]\nname = \"x\"\nfrom = \"b.toml#x\"\n",
    )
    .expect("a");
    std::fs::write(
        &b,
        "name = \"b\"\n[[axis]]\nname = \"x\"\nfrom = \"a.toml#x\"\n",
    )
    .expect("b");
    let message = check_error(&a);
    assert!(message.contains("reference cycle: "), "{message}");
    assert!(
        message.contains("a.toml#axis[0]") && message.contains("b.toml#axis[0]"),
        "{message}"
    );
    // A table referring to itself, and to a table below itself.
    std::fs::write(&a, "name = \"a\"\n[[axis]]\nname = \"x\"\nfrom = \"#x\"\n").expect("a");
    assert!(check_error(&a).contains("reference cycle: "));
    std::fs::write(
        &a,
        "name = \"a\"\n[[axis]]\nname = \"x\"\n[axis.motor]\nfrom = \"#x\"\n",
    )
    .expect("a");
    assert!(check_error(&a).contains("reference cycle: "));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_references_name_the_from_key() {
    let dir = scratch("bad");
    let file = dir.join("stage.toml");
    // Errors about the reference point at the `from` key; a value of the wrong type at
    // itself (column 8, after `from = `).
    for (from, fragment, column) in [
        ("\"single.toml#z\"", "no axis or table `z`", 1),
        ("\"missing.toml#x\"", "cannot read", 1),
        ("\"single.toml\"", "names no table", 1),
        ("3", "expected a string", 8),
    ] {
        std::fs::write(
            &file,
            format!("name = \"bad\"\n[[axis]]\nname = \"x\"\nfrom = {from}\n"),
        )
        .expect("write");
        let message = check_error(&file);
        let expected = format!("error: {}:4:{column}: axis[0].from: ", file.display());
        assert!(message.starts_with(&expected), "{from}: {message}");
        assert!(message.contains(fragment), "{from}: {message}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The stacked presets take the single-axis preset's motor, drive, friction, guide friction,
/// controller and encoder by reference: their axes run the same plugins.
#[test]
fn the_stacked_presets_share_the_single_axis_plugins() {
    let single = json(&load(&common::piline_stage()));
    let base = &single["axis"][0];
    for preset in ["u781-xy.toml", "xyz-stack.toml", "rotary-stage.toml"] {
        let stage = json(&load(&common::workspace_root().join("stages").join(preset)));
        let axes = stage["axis"].as_array().expect("axes");
        assert!(!axes.is_empty(), "{preset}");
        for axis in axes {
            for table in [
                "motor",
                "drive",
                "friction",
                "guide_friction",
                "controller",
                "encoder",
            ] {
                let mut own = axis[table].clone();
                let mut shared = base[table].clone();
                // The one key a preset changes on purpose (the file says why): the vertical
                // z of the XYZ stack lifts its load only with the per-pulse contact.
                if preset == "xyz-stack.toml" && axis["name"] == "z" && table == "motor" {
                    assert_eq!(own["normal_load"], "gated");
                    own["normal_load"] = serde_json::Value::Null;
                    shared["normal_load"] = serde_json::Value::Null;
                }
                assert_eq!(own, shared, "{preset} {} {table}", axis["name"]);
            }
        }
    }
}
