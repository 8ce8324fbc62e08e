//! Command-line overrides: `--set KEY=VALUE` applied to the parsed tree of a stage file.

use crate::locate::join;
use crate::schema::quoted;

/// One applied `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The key path in `axis[i].…` form.
    pub key: String,
    /// The assignment as given.
    pub given: String,
    /// When the assignment changed a plugin's `type`: the path of that plugin's table.
    pub retyped_table: Option<String>,
}

/// Applies `KEY=VALUE` to the tree.
///
/// The first segment names an axis (`x.friction.type`), an axis by index (`axis[1].…`), or
/// a top-level key (`substeps`). VALUE is a TOML value (`0.3`, `true`, `"text"`,
/// `{ type = "coulomb", mu_static = 0.3 }`); anything that does not parse as one is a string.
/// Setting a plugin's `type` drops the keys the new type does not know.
pub fn apply_override(tree: &mut toml::Table, assignment: &str) -> Result<Override, String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let raw = raw.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut segments: Vec<&str> = key.split('.').collect();
    if segments.iter().any(|s| s.is_empty()) {
        return Err("empty key segment".into());
    }
    let axis_names = axis_names(tree);
    let first = segments.remove(0);
    let (mut table, mut path): (&mut toml::Table, String) = if let Some(i) =
        axis_names.iter().position(|n| n == first)
    {
        (axis_table(tree, i)?, format!("axis[{i}]"))
    } else if let Some(idx) = first
        .strip_prefix("axis[")
        .and_then(|r| r.strip_suffix(']'))
    {
        let i: usize = idx
            .parse()
            .map_err(|_| format!("`{first}`: bad axis index"))?;
        if i >= axis_names.len() {
            return Err(format!(
                "`{first}`: the stage has {} axes",
                axis_names.len()
            ));
        }
        (axis_table(tree, i)?, format!("axis[{i}]"))
    } else if segments.is_empty() || tree.contains_key(first) || TOP_LEVEL_KEYS.contains(&first) {
        segments.insert(0, first);
        (tree, String::new())
    } else {
        return Err(format!(
            "`{first}` is neither an axis ({}) nor a top-level key ({})",
            quoted(&axis_names.iter().map(String::as_str).collect::<Vec<_>>()),
            quoted(TOP_LEVEL_KEYS)
        ));
    };
    let last = segments.pop().ok_or("missing key after the axis name")?;
    for seg in segments {
        path = join(&path, seg);
        let entry = table
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{path}` is not a table"))?;
    }
    let retype = last == "type"
        && table
            .get("type")
            .is_some_and(|old| Some(old) != Some(&value));
    table.insert(last.to_string(), value);
    Ok(Override {
        key: join(&path, last),
        given: assignment.to_string(),
        retyped_table: retype.then_some(path),
    })
}

const TOP_LEVEL_KEYS: &[&str] = &[
    "name",
    "servo_rate_hz",
    "substeps",
    "gravity_m_s2",
    "payload",
    "mounting",
    "base_vibration",
];

fn axis_table(tree: &mut toml::Table, i: usize) -> Result<&mut toml::Table, String> {
    tree.get_mut("axis")
        .and_then(|a| a.as_array_mut())
        .and_then(|a| a.get_mut(i))
        .and_then(|t| t.as_table_mut())
        .ok_or_else(|| format!("axis[{i}] is not a table"))
}

/// The names of the stage tree's `[[axis]]` tables, in order (`""` where one has no name).
pub(crate) fn axis_names(tree: &toml::Table) -> Vec<String> {
    tree.get("axis")
        .and_then(|a| a.as_array())
        .map(|a| {
            a.iter()
                .map(|t| {
                    t.get("name")
                        .and_then(|n| n.as_str())
                        .unwrap_or("")
                        .to_string()
                })
                .collect()
        })
        .unwrap_or_default()
}
