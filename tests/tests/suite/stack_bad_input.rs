//! Bad stacks are bad input: `resodrive check` exits 2 naming the file, the line and the
//! key of a parent that does not exist, a cycle of parents, two axes with one name, a zero
//! direction vector, a payload with negative mass.

use crate::stack_support;

use stack_support::{resodrive, workspace_root};

fn pilot_axis(name: &str, parent: &str, direction: &str) -> String {
    let text =
        std::fs::read_to_string(workspace_root().join("stages/piline-single-axis.toml")).unwrap();
    let body = &text[text.find("[[axis]]").unwrap()..];
    body.replacen("name = \"x\"", &format!("name = \"{name}\""), 1)
        .replacen("parent = \"base\"", &format!("parent = \"{parent}\""), 1)
        .replacen(
            "direction = [1.0, 0.0, 0.0]",
            &format!("direction = {direction}"),
            1,
        )
}

/// Writes a stage of `axes` (and `extra` top-level text), runs `check`, returns
/// (file, exit code, stderr).
fn check(tag: &str, extra: &str, axes: &[String]) -> (String, Option<i32>, String) {
    let dir = std::env::temp_dir().join(format!("resodrive-stack-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{tag}.toml"));
    let text = format!("name = \"bad\"\n{extra}\n{}", axes.join("\n"));
    std::fs::write(&file, text).unwrap();
    let path = file.display().to_string();
    let out = resodrive(&["check", &path]);
    let _ = std::fs::remove_file(&file);
    (
        path,
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_located(tag: &str, extra: &str, axes: &[String], key: &str, what: &str) {
    let (file, code, err) = check(tag, extra, axes);
    assert_eq!(code, Some(2), "{tag}: exit 2; stderr: {err}");
    let located = err
        .split(&format!("{file}:"))
        .nth(1)
        .and_then(|rest| rest.split(':').next())
        .is_some_and(|line| line.parse::<usize>().is_ok_and(|l| l > 0));
    assert!(located, "{tag}: names file and line: {err}");
    assert!(err.contains(key), "{tag}: names key {key}: {err}");
    assert!(err.contains(what), "{tag}: says `{what}`: {err}");
}

#[test]
fn a_missing_parent_is_named() {
    let axes = [
        pilot_axis("x", "base", "[1.0, 0.0, 0.0]"),
        pilot_axis("y", "w", "[0.0, 1.0, 0.0]"),
    ];
    assert_located(
        "missing",
        "",
        &axes,
        "axis[1].parent",
        "no axis is called `w`",
    );
}

/// A lone axis with a parent that does not exist: the allowed list is `base` alone, with no
/// dangling separator.
#[test]
fn a_lone_axis_missing_its_parent_is_offered_base() {
    let axes = [pilot_axis("x", "w", "[1.0, 0.0, 0.0]")];
    let (_, code, err) = check("lone", "", &axes);
    assert_eq!(code, Some(2), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("no axis is called `w`"))
        .unwrap_or_else(|| panic!("no parent message: {err}"));
    assert!(line.trim_end().ends_with("(allowed: `base`)"), "{line}");
}

#[test]
fn a_cycle_of_parents_is_named() {
    let axes = [
        pilot_axis("x", "y", "[1.0, 0.0, 0.0]"),
        pilot_axis("y", "x", "[0.0, 1.0, 0.0]"),
    ];
    assert_located("cycle", "", &axes, "axis[0].parent", "cycle");
    let own = [pilot_axis("x", "x", "[1.0, 0.0, 0.0]")];
    assert_located("own", "", &own, "axis[0].parent", "cycle");
}

#[test]
fn two_axes_with_one_name_are_named() {
    let axes = [
        pilot_axis("x", "base", "[1.0, 0.0, 0.0]"),
        pilot_axis("x", "base", "[0.0, 1.0, 0.0]"),
    ];
    assert_located("twice", "", &axes, "axis[", "already the name of axis[");
}

#[test]
fn a_zero_direction_is_named() {
    let axes = [pilot_axis("x", "base", "[0.0, 0.0, 0.0]")];
    assert_located("zero", "", &axes, "axis[0].direction", "non-zero");
}

#[test]
fn a_negative_payload_mass_is_named() {
    let axes = [pilot_axis("x", "base", "[1.0, 0.0, 0.0]")];
    let payload = "[payload]\nmass_kg = -0.1\n";
    assert_located("payload", payload, &axes, "payload.mass_kg", "");
}
