//! Bad input at the command line (DESIGN.md "Bad input"): exit status 2 and a
//! message naming the file, the line:column of the offending key, the key path and, where
//! there is a list, the allowed values. The fixtures are `tests/data/bad/*.toml`; each
//! test finds the expected line:column in the fixture's own text.

use crate::common;

use std::collections::BTreeSet;
use std::path::PathBuf;

fn bad_file(name: &str) -> PathBuf {
    common::data_file(&format!("bad/{name}.toml"))
}

/// 1-based line and byte column of the `occurrence`-th (0-based) line holding `needle`,
/// pointing at the needle's start (the needle starts with the key).
fn position_of(text: &str, needle: &str, occurrence: usize) -> (usize, usize) {
    text.lines()
        .enumerate()
        .filter_map(|(i, line)| line.find(needle).map(|c| (i + 1, c + 1)))
        .nth(occurrence)
        .unwrap_or_else(|| panic!("`{needle}` (occurrence {occurrence}) not in the fixture"))
}

/// Runs `resodrive check` on the fixture and asserts exit status 2 and a first line
/// `error: <file>:<line>:<col>: <key path>: …` with the key at `needle`; returns the message.
fn check_fails_at(fixture: &str, needle: &str, occurrence: usize, key_path: &str) -> String {
    let path = bad_file(fixture);
    let text = std::fs::read_to_string(&path).expect("fixture");
    let (line, column) = position_of(&text, needle, occurrence);
    let out = common::check(&path);
    let message = common::refused(&out, fixture);
    let expected = format!("error: {}:{line}:{column}: {key_path}: ", path.display());
    assert!(
        message.starts_with(&expected),
        "{fixture}: expected `{expected}…`, got: {message}"
    );
    assert!(
        common::stdout(&out).is_empty(),
        "{fixture}: nothing on standard output"
    );
    message
}

/// The registered names of one `plugins --json` list.
fn registered(list: &str) -> BTreeSet<String> {
    let json = common::resodrive_json(["plugins", "--json"]);
    json[list]
        .as_array()
        .expect("a list")
        .iter()
        .map(|v| v.as_str().expect("a name").to_string())
        .collect()
}

fn assert_lists(message: &str, names: &BTreeSet<String>) {
    assert!(!names.is_empty());
    for name in names {
        assert!(
            message.contains(&format!("`{name}`")),
            "`{name}` not listed in: {message}"
        );
    }
}

#[test]
fn unknown_drive_type_lists_the_registered_schemes() {
    let message = check_fails_at(
        "unknown-drive-type",
        "type = \"dsfd\"",
        0,
        "axis[0].drive.type",
    );
    assert!(message.contains("`dsfd`"), "{message}");
    assert_lists(&message, &registered("drive_schemes"));
}

#[test]
fn unknown_friction_type_in_a_table_lists_the_registered_laws() {
    let message = check_fails_at(
        "unknown-guide-friction-type",
        "type = \"viscous\"",
        0,
        "axis[0].guide_friction.type",
    );
    assert_lists(&message, &registered("friction_laws"));
}

/// Fixtures located at their key whose message must also hold every listed piece:
/// (fixture, the line's key text, which occurrence of it, key path, pieces).
const LOCATED: &[(&str, &str, usize, &str, &[&str])] = &[
    (
        "misspelt-axis-key",
        "carriage_mass = 0.3",
        0,
        "axis[0].carriage_mass",
        &["unknown field `carriage_mass`", "`carriage_mass_kg`"],
    ),
    (
        "misspelt-plugin-key",
        "mu_statik = 0.3",
        0,
        "axis[0].friction.mu_statik",
        &["`mu_static`"],
    ),
    (
        "misspelt-inline-plugin-key",
        "kp = 1.0e6",
        0,
        "axis[0].controller.kp",
        &["`kp_per_m`"],
    ),
    (
        "negative-mass",
        "carriage_mass_kg = -0.3",
        0,
        "axis[0].carriage_mass_kg",
        &["-0.3"],
    ),
    (
        "negative-preload",
        "preload_n = -10.0",
        0,
        "axis[0].motor.preload_n",
        &["-10"],
    ),
    (
        "negative-guide-preload",
        "guide_preload_n = -5.0",
        0,
        "axis[0].guide_preload_n",
        &[],
    ),
    (
        "nan",
        "mu_dynamic = nan",
        0,
        "axis[0].friction.mu_dynamic",
        &["NaN"],
    ),
    (
        "infinity",
        "max_amplitude_n = inf",
        0,
        "axis[0].motor.max_amplitude_n",
        &["inf"],
    ),
    // f2 = f1 + f_servo = 156 kHz + 20 kHz (MODEL.md §5).
    (
        "unsynchronized-dsdf",
        "f2_hz = 177000.0",
        0,
        "axis[0].drive.f2_hz",
        &["176000", "allow_unsynchronized"],
    ),
    (
        "missing-parent",
        "parent = \"q\"",
        0,
        "axis[1].parent",
        &["`q`", "`base`", "`x`"],
    ),
    (
        "duplicate-axis-name",
        "name = \"x\"",
        1,
        "axis[1].name",
        &["axis[0]"],
    ),
    (
        "zero-direction",
        "direction = [0.0, 0.0, 0.0]",
        0,
        "axis[0].direction",
        &[],
    ),
];

/// Misspelt keys name the right one, bad values quote themselves, and the stage's own
/// constraints (dsdf's f2, parents, names, directions) say what is needed: each fixture of
/// [`LOCATED`].
#[test]
fn bad_keys_and_values_are_located_and_explained() {
    for &(fixture, needle, occurrence, key_path, pieces) in LOCATED {
        let message = check_fails_at(fixture, needle, occurrence, key_path);
        for piece in pieces {
            assert!(message.contains(piece), "{fixture}: `{piece}` in {message}");
        }
    }
}

#[test]
fn too_few_substeps_names_the_smallest_that_works() {
    let message = check_fails_at("too-few-substeps", "substeps = 8", 0, "substeps");
    // 16 substeps per period of the highest tone, DSDF's f2 = 176 kHz, at a 20 kHz servo
    // rate (MODEL.md §1): ceil(16 · 176e3 / 20e3) = ceil(140.8).
    let smallest = (16.0_f64 * 176e3 / 20e3).ceil() as u32;
    assert_eq!(smallest, 141);
    assert!(
        message.contains(&format!("substeps = {smallest}")),
        "{message}"
    );
    // And that number does work.
    let out = common::resodrive([
        std::ffi::OsStr::new("check"),
        bad_file("too-few-substeps").as_os_str(),
        "--set".as_ref(),
        format!("substeps={smallest}").as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let out = common::resodrive([
        std::ffi::OsStr::new("check"),
        bad_file("too-few-substeps").as_os_str(),
        "--set".as_ref(),
        format!("substeps={}", smallest - 1).as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
}

/// `--set` on an axis the stage does not have: exit 2, the override named, the axes listed;
/// `run` refuses it before simulating anything.
#[test]
fn set_on_an_unknown_axis_lists_the_axes() {
    let stage = common::piline_stage();
    for command in ["check", "inspect", "run"] {
        let out = common::resodrive_with_sets(command, &stage, &["y.drive.type=dsdf"]);
        let message = common::refused(&out, command);
        assert!(
            message.starts_with("error: --set y.drive.type=dsdf: "),
            "{command}: {message}"
        );
        assert!(
            message.contains("`y`") && message.contains("`x`"),
            "{command}: {message}"
        );
        assert!(
            common::stdout(&out).is_empty(),
            "{command}: nothing on standard output"
        );
    }
}

/// Bad values given by `--set` are refused like bad values in the file, naming the override.
#[test]
fn bad_values_from_set_name_the_override() {
    let stage = common::piline_stage();
    for (set, key, fragment) in [
        ("x.drive.type=nope", "axis[0].drive.type", "`single_source`"),
        (
            "x.friction.mu_dynamic=nan",
            "axis[0].friction.mu_dynamic",
            "NaN",
        ),
        ("x.carriage_mass_kg=-1", "axis[0].carriage_mass_kg", "-1"),
        ("x.drive.f2_hz=170000.0", "axis[0].drive.f2_hz", "176000"),
    ] {
        let out = common::resodrive_with_sets("check", &stage, &[set]);
        let message = common::refused(&out, set);
        assert!(
            message.starts_with(&format!("error: --set {set}: {key}: ")),
            "{set}: {message}"
        );
        assert!(
            message.contains(fragment),
            "{set}: `{fragment}` missing: {message}"
        );
    }
}

/// A file that does not exist, or is not TOML, is bad input too.
#[test]
fn unreadable_and_unparsable_files() {
    let missing = common::data_file("bad/no-such-stage.toml");
    let out = common::check(&missing);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(
        common::stderr(&out).contains("no-such-stage.toml"),
        "{}",
        common::stderr(&out)
    );
    let dir = std::env::temp_dir().join(format!("resodrive-cli-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "name = \"broken\"\n[[axis]\nname = \"x\"\n").expect("write");
    let out = common::check(&broken);
    let message = common::refused(&out, "");
    assert!(
        message.starts_with(&format!("error: {}:2:", broken.display())),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
