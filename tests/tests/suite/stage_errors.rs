//! Errors inside plugin tables, nested tables, JSON stage files, invalid UTF-8 and `--set`
//! name the key path and its line:column (or the `--set`), with the allowed values where
//! there is a list. Each case mutates one line of the single-axis preset, writes it to a
//! temporary file and runs `resodrive check` on it; the expected position is found in the
//! mutated text itself.

use crate::common;

use std::path::PathBuf;

/// A scratch directory for this test's files.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "resodrive-stage-errors-{}-{tag}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn preset() -> String {
    std::fs::read_to_string(common::piline_stage()).expect("preset")
}

/// The preset with the line holding `from` replaced by `to` (whole assignment: the line's
/// value and trailing comment go).
fn with_line(from: &str, to: &str) -> String {
    let text = preset();
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if !found && l.trim_start().starts_with(from) {
                found = true;
                to.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(found, "`{from}` not in the preset");
    out.join("\n") + "\n"
}

/// 1-based line and character column of the first occurrence of `needle` in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let offset = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Runs `resodrive check FILE [ARGS]`, asserting exit 2 and nothing on standard output;
/// returns the first line of standard error.
fn check_error(file: &std::path::Path, args: &[&str]) -> String {
    let mut all = vec![std::ffi::OsStr::new("check"), file.as_os_str()];
    all.extend(args.iter().map(std::ffi::OsStr::new));
    let out = common::resodrive(all);
    let message = common::refused(&out, "");
    assert!(common::stdout(&out).is_empty(), "{message}");
    message.lines().next().unwrap_or_default().to_string()
}

/// 1-based line and column of `at` inside the first occurrence of `needle` in `text`.
fn position_within(text: &str, needle: &str, at: &str) -> (usize, usize) {
    let (line, column) = position_of(text, needle);
    let inner = needle
        .find(at)
        .unwrap_or_else(|| panic!("`{at}` not in `{needle}`"));
    (line, column + needle[..inner].chars().count())
}

/// Writes `text` as `name` and asserts the error names `key` at the position of `at` inside
/// the first `needle` (a value of the wrong type is pointed at itself, other errors at the
/// key) and says `fragment`; returns the message.
fn assert_at(
    name: &str,
    text: &str,
    (needle, at): (&str, &str),
    key: &str,
    fragment: &str,
) -> String {
    let dir = scratch(name);
    let file = dir.join(name);
    std::fs::write(&file, text).expect("write");
    let (line, column) = position_within(text, needle, at);
    let message = check_error(&file, &[]);
    let expected = format!("error: {}:{line}:{column}: {key}: ", file.display());
    assert!(
        message.starts_with(&expected),
        "expected `{expected}…`, got: {message}"
    );
    assert!(
        message.contains(fragment),
        "`{fragment}` missing: {message}"
    );
    std::fs::remove_dir_all(&dir).ok();
    message
}

#[test]
fn a_string_for_a_number_in_a_plugin_table_names_the_key() {
    let text = with_line("kd_s_per_m =", "kd_s_per_m = \"1000\"");
    assert_at(
        "kd.toml",
        &text,
        ("kd_s_per_m = \"1000\"", "\"1000\""),
        "axis[0].controller.kd_s_per_m",
        "expected a number, found the string \"1000\"",
    );
}

#[test]
fn an_unknown_variant_names_the_key_and_lists_the_variants() {
    let text = with_line("normal_load =", "normal_load = \"bogus\"");
    let message = assert_at(
        "bogus.toml",
        &text,
        ("normal_load = \"bogus\"", "normal_load"),
        "axis[0].motor.normal_load",
        "unknown variant `bogus`",
    );
    for variant in ["averaged", "gated", "rectified"] {
        assert!(message.contains(&format!("`{variant}`")), "{message}");
    }
    assert!(message.contains("(allowed: "), "{message}");
}

#[test]
fn huge_integers_name_the_key() {
    // Beyond u32 (the type of `substeps`), within i64: the value is read, then refused.
    let text = with_line("substeps =", "substeps = 4294967296");
    assert_at(
        "u32.toml",
        &text,
        ("substeps = 4294967296", "4294967296"),
        "substeps",
        "expected a whole number from 0 to 4294967295, found the integer 4294967296",
    );
    // Beyond i64: the TOML parser refuses it; the key is still named, on its line.
    let text = with_line("substeps =", "substeps = 99999999999999999999");
    let dir = scratch("i64");
    let file = dir.join("i64.toml");
    std::fs::write(&file, &text).expect("write");
    let (line, _) = position_of(&text, "substeps = 99999999999999999999");
    let message = check_error(&file, &[]);
    let prefix = format!("error: {}:{line}:", file.display());
    assert!(message.starts_with(&prefix), "{message}");
    assert!(message.contains(": substeps: "), "{message}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_wrong_type_in_a_nested_table_names_the_full_path() {
    let text = with_line("oblique =", "oblique = { q = \"high\" }");
    assert_at(
        "nested.toml",
        &text,
        ("q = \"high\"", "\"high\""),
        "axis[0].motor.modes.oblique.q",
        "expected a number, found the string \"high\"",
    );
    let text = with_line("oblique =", "oblique = { q = true }");
    assert_at(
        "nested-bool.toml",
        &text,
        ("q = true", "true"),
        "axis[0].motor.modes.oblique.q",
        "found true",
    );
}

#[test]
fn a_table_for_a_number_names_the_key() {
    let text = with_line("mu_static = 0.3", "mu_static = { value = 0.3 }");
    assert_at(
        "table.toml",
        &text,
        ("mu_static = { value", "{"),
        "axis[0].friction.mu_static",
        "expected a number, found a table",
    );
}

/// The preset as pretty JSON, with `edit` applied to its parsed tree first.
fn preset_json(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let table: toml::Table = toml::from_str(&preset()).expect("preset parses");
    let mut json = serde_json::to_value(&table).expect("to JSON");
    edit(&mut json);
    serde_json::to_string_pretty(&json).expect("pretty")
}

#[test]
fn json_stage_files_locate_semantic_errors() {
    let text = preset_json(|j| {
        j["axis"][0]["controller"]["kd_s_per_m"] = serde_json::json!("1000");
    });
    assert_at(
        "kd.json",
        &text,
        ("\"kd_s_per_m\": \"1000\"", "\"1000\""),
        "axis[0].controller.kd_s_per_m",
        "expected a number, found the string \"1000\"",
    );
    let text = preset_json(|j| {
        j["axis"][0]["carriage_mass_kg"] = serde_json::json!(-0.3);
    });
    assert_at(
        "mass.json",
        &text,
        ("\"carriage_mass_kg\"", "\"carriage_mass_kg\""),
        "axis[0].carriage_mass_kg",
        "-0.3",
    );
    let text = preset_json(|j| {
        j["axis"][0]["motor"]["modes"]["oblique"]["q"] = serde_json::json!("high");
    });
    assert_at(
        "nested.json",
        &text,
        ("\"q\": \"high\"", "\"high\""),
        "axis[0].motor.modes.oblique.q",
        "expected a number",
    );
    // And the unmutated JSON form checks.
    let dir = scratch("json-ok");
    let file = dir.join("ok.json");
    std::fs::write(&file, preset_json(|_| {})).expect("write");
    let out = common::check(&file);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn invalid_utf8_gives_the_byte_offset() {
    let text = preset();
    let needle = "preload_n = 10.0";
    let at = text.find(needle).expect("preload line") + "preload_n = ".len();
    let mut bytes = text.as_bytes().to_vec();
    bytes.insert(at, 0xff);
    let dir = scratch("utf8");
    let file = dir.join("utf8.toml");
    std::fs::write(&file, &bytes).expect("write");
    let (line, column) = position_within(&text, needle, "10.0");
    let message = check_error(&file, &[]);
    let expected = format!(
        "error: {}:{line}:{column}: axis[0].motor.preload_n: invalid UTF-8 at byte {at}",
        file.display()
    );
    assert_eq!(message, expected);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_set_error_names_the_set_not_a_line_of_the_file() {
    let stage = common::piline_stage();
    for (set, key, fragment) in [
        (
            "x.controller.kd_s_per_m=\"1000\"",
            "axis[0].controller.kd_s_per_m",
            "expected a number, found the string \"1000\"",
        ),
        (
            "x.motor.normal_load=bogus",
            "axis[0].motor.normal_load",
            "unknown variant `bogus`",
        ),
        (
            "x.motor.modes.oblique.q=-5",
            "axis[0].motor.modes.oblique.q",
            "-5",
        ),
    ] {
        let message = check_error(&stage, &["--set", set]);
        assert!(
            message.starts_with(&format!("error: --set {set}: {key}: ")),
            "{set}: {message}"
        );
        assert!(message.contains(fragment), "{set}: {message}");
        assert!(
            !message.contains("piline-single-axis.toml:"),
            "{set}: names a line of the file: {message}"
        );
    }
}
