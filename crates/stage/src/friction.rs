//! Friction-law files and input traces of the friction laboratory, loaded with the same
//! locator as stage files.
//!
//! No file I/O here: the caller reads the file and passes its text and its name, which the
//! errors quote (`law.toml:3:18: mu_static: ...`, `trace.csv:7:3: v_m_s: ...`).

use crate::de::{ValueDe, plain_message};
use crate::error::InputError;
use crate::locate::{Format, Locator};
use resodrive_core::Real;
use resodrive_friction::FrictionLaw;
use resodrive_friction::lab::TracePoint;

/// Parses one friction law table (`type = "lugre"`, ...) from TOML `text` and validates it.
///
/// Errors name `file`, the line:column and the key: an unknown `type` lists the registered
/// laws; a missing, misspelt or unknown key names itself; a bad value (negative, NaN,
/// μs < μd, ...) names its key.
pub fn law_from_toml(text: &str, file: &str) -> Result<Box<dyn FrictionLaw>, InputError> {
    let locator = Locator::new(text, file, Format::Toml);
    let table: toml::Table = toml::from_str(text).map_err(|e| locator.toml_error(&e))?;
    let value = toml::Value::Table(table);
    let law: Box<dyn FrictionLaw> =
        serde_path_to_error::deserialize(ValueDe(&value)).map_err(|e| {
            let path = e.path().to_string();
            let path = if path == "." { String::new() } else { path };
            let e = locator.error(&path, &plain_message(&e.into_inner().to_string()));
            if e.key == "type" && e.allowed.is_empty() {
                e.allowed(resodrive_friction::LAW_NAMES.iter().copied())
            } else {
                e
            }
        })?;
    law.validate()
        .map_err(|e| locator.error(&e.key, &e.message))?;
    Ok(law)
}

/// Parses a CSV trace with a header line naming its columns, taking `t_s` and
/// `value_column` (e.g. `v_m_s` or `force_n`), in any order, other columns ignored.
///
/// Blank lines and lines starting with `#` are skipped. Times must not run backwards
/// (equal times are allowed: a step in the value). Errors name `file`, the line and column
/// and the column's name: a missing column, a malformed or non-finite number, a short row,
/// time running backwards, no data rows.
pub fn trace_from_csv(
    text: &str,
    file: &str,
    value_column: &str,
) -> Result<Vec<TracePoint>, InputError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });
    let Some((header_index, header)) = lines.next() else {
        return Err(InputError::new(
            file,
            format!("empty trace: expected a header line `t_s,{value_column}`"),
        )
        .at(1, 1));
    };
    let names: Vec<&str> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"'))
        .collect();
    let column = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            InputError::new(
                file,
                format!(
                    "missing column `{name}` (the header has: {}; expected t_s,{value_column})",
                    names.join(", ")
                ),
            )
            .at(header_index + 1, 1)
            .key(name)
        })
    };
    let time_index = column("t_s")?;
    let value_index = column(value_column)?;
    let mut points = Vec::new();
    let mut last_time = Real::NEG_INFINITY;
    for (index, line) in lines {
        let line_no = index + 1;
        let raw_fields: Vec<&str> = line.split(',').collect();
        // 1-based character column where field `i` starts.
        let start = |i: usize| -> usize {
            raw_fields[..i.min(raw_fields.len())]
                .iter()
                .map(|f| f.chars().count() + 1)
                .sum::<usize>()
                + 1
        };
        let field = |i: usize, name: &str| -> Result<Real, InputError> {
            let at = |message: String| {
                InputError::new(file, message)
                    .at(line_no, start(i))
                    .key(name)
            };
            let raw = raw_fields
                .get(i)
                .map(|s| s.trim().trim_matches('"'))
                .ok_or_else(|| {
                    at(format!(
                        "missing field ({} fields, header has {})",
                        raw_fields.len(),
                        names.len()
                    ))
                })?;
            let value: Real = raw
                .parse()
                .map_err(|_| at(format!("malformed number `{raw}`")))?;
            if !value.is_finite() {
                return Err(at(format!("must be finite, got `{raw}`")));
            }
            Ok(value)
        };
        let t_s = field(time_index, "t_s")?;
        let value = field(value_index, value_column)?;
        if t_s < last_time {
            return Err(InputError::new(
                file,
                format!("time runs backwards: t_s = {t_s} after {last_time}"),
            )
            .at(line_no, start(time_index))
            .key("t_s"));
        }
        last_time = t_s;
        points.push(TracePoint { t_s, value });
    }
    if points.is_empty() {
        return Err(InputError::new(file, "no data rows after the header").at(header_index + 1, 1));
    }
    Ok(points)
}
