//! Loading a stage file: read, parse, override, deserialize, validate, each failure located.

use crate::compose::{Sources, resolve};
use crate::de::{ValueDe, plain_message};
use crate::error::InputError;
use crate::locate::{Format, Locator, Seg, split_path, toml_key_at};
use crate::overrides::{Override, apply_override};
use crate::schema::StageConfig;
use resodrive_core::ParamError;
use serde::Deserialize;
use std::path::Path;

/// A stage as loaded: the configuration and where it came from (for records and errors).
#[derive(Clone, Debug)]
pub struct LoadedStage {
    /// The validated configuration (overrides applied).
    pub config: StageConfig,
    /// The stage file's text as read.
    pub source: String,
    /// The file name used in messages.
    pub file: String,
    /// The overrides applied, as given (`x.friction.type=stribeck`).
    pub overrides: Vec<String>,
    /// The files tables were taken from by reference (`from = "FILE#PATH"`), as named in
    /// messages; empty for a self-contained file.
    pub referenced: Vec<String>,
    /// The stage with every reference resolved, as TOML (before the overrides): what a
    /// record needs to rebuild it without the referenced files. Equal in meaning to
    /// `source` when `referenced` is empty.
    pub composed: String,
}

impl LoadedStage {
    /// The text to record: the file as written when it is self-contained, else the
    /// composed stage with a comment naming the files it was built from.
    pub fn self_contained_source(&self) -> String {
        if self.referenced.is_empty() {
            self.source.clone()
        } else {
            format!(
                "# {} with its references resolved (from {})\n{}",
                self.file,
                self.referenced.join(", "),
                self.composed
            )
        }
    }
}

/// Reads, overrides, deserializes and validates a stage file.
pub fn load_stage(path: &Path, overrides: &[String]) -> Result<LoadedStage, InputError> {
    StageSource::read(path)?.load(overrides)
}

/// A stage file read and parsed once, its references resolved: each [`StageSource::load`]
/// applies its own overrides to a copy and deserializes and validates that, so overrides
/// that depend on the stage (one per axis name, a mass-dependent gain) need no second read.
pub struct StageSource {
    source: String,
    file: String,
    tree: toml::Table,
    sources: Sources,
    composed: String,
}

impl StageSource {
    /// Reads `path` and parses it ([`StageSource::parse`]).
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let file = path.display().to_string();
        let limit = resodrive_core::input::MAX_INPUT_BYTES;
        let bytes = resodrive_core::input::read_limited(path, limit)
            .map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
        Self::parse(&text_of(bytes, &file)?, &file)
    }

    /// Parses a stage from text and resolves its references; `file` names it in messages
    /// and is the path references (`from = "FILE#PATH"`) are resolved against. JSON if it
    /// starts with `{`.
    pub fn parse(source: &str, file: &str) -> Result<Self, InputError> {
        let format = Format::sniff(source);
        let locator = Locator::new(source, file, format);
        let mut tree: toml::Table = match format {
            Format::Json => serde_json::from_str(source).map_err(|e| {
                InputError::new(file, strip_position(&e.to_string())).at(e.line(), e.column())
            })?,
            Format::Toml => toml::from_str(source).map_err(|e| locator.toml_error(&e))?,
        };
        let sources = resolve(&mut tree, Path::new(file), locator)?;
        let composed = toml::to_string(&tree).unwrap_or_default();
        Ok(Self {
            source: source.to_string(),
            file: file.to_string(),
            tree,
            sources,
            composed,
        })
    }

    /// The stage with `overrides` applied (`--set` assignments, in order), deserialized and
    /// validated; an error names the file's line:column or the `--set` that caused it.
    pub fn load(&self, overrides: &[String]) -> Result<LoadedStage, InputError> {
        let mut tree = self.tree.clone();
        let mut set_keys = Vec::new();
        for o in overrides {
            set_keys.push(
                apply_override(&mut tree, o)
                    .map_err(|m| InputError::new(format!("--set {o}"), m))?,
            );
        }
        let config: StageConfig = deserialize_tracked(tree, &self.sources, &set_keys)?;
        config
            .validate()
            .map_err(|e| param_error(&self.sources, &e, &set_keys))?;
        Ok(LoadedStage {
            config,
            source: self.source.clone(),
            file: self.file.clone(),
            overrides: overrides.to_vec(),
            referenced: self.sources.referenced_files(),
            composed: self.composed.clone(),
        })
    }
}

/// The bytes of a file as text; invalid UTF-8 is refused at its byte offset (and the
/// line:column and key it falls in).
pub fn text_of(bytes: Vec<u8>, file: &str) -> Result<String, InputError> {
    String::from_utf8(bytes).map_err(|e| {
        let n = e.utf8_error().valid_up_to();
        let valid = std::str::from_utf8(&e.as_bytes()[..n]).unwrap_or_default();
        let (line, column) = Locator::new(valid, file, Format::Json).line_col(n);
        let key = match Format::sniff(valid) {
            Format::Toml => toml_key_at(valid, n),
            Format::Json => String::new(),
        };
        InputError::new(file, format!("invalid UTF-8 at byte {n}"))
            .at(line, column)
            .key(key)
    })
}

/// Parses a stage from text with `overrides` ([`StageSource::parse`], then
/// [`StageSource::load`]).
pub fn parse_stage(
    source: &str,
    file: &str,
    overrides: &[String],
) -> Result<LoadedStage, InputError> {
    StageSource::parse(source, file)?.load(overrides)
}

/// Reads a stage for `check`: the same as [`load_stage`].
pub fn check_stage(path: &Path) -> Result<StageConfig, InputError> {
    load_stage(path, &[]).map(|s| s.config)
}

/// The error about key `path`: located in the file, or naming the `--set` that put the value
/// there.
fn located(locator: &Sources, path: &str, message: &str, set_keys: &[Override]) -> InputError {
    let e = locator.error(path, message);
    // The override set this key, a table around it, or a key of this table.
    let covers = |outer: &str, inner: &str| {
        inner
            .strip_prefix(outer)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
    };
    match set_keys.iter().find(|o| {
        !path.is_empty()
            && (covers(&o.key, path)
                || o.key
                    .rsplit_once('.')
                    .is_some_and(|(table, _)| table == path))
    }) {
        Some(o) => InputError {
            file: format!("--set {}", o.given),
            line: None,
            column: None,
            ..e
        },
        None => e,
    }
}

fn param_error(locator: &Sources, e: &ParamError, set_keys: &[Override]) -> InputError {
    // The carrier check runs per axis (the carrier is the axis drive's), but `substeps`
    // is a stage-level key: point at it, and say which drive needs it.
    if let Some((axis, "substeps")) = e.key.split_once('.') {
        let message = format!("{} (the carrier of {axis}.drive)", e.message);
        return located(locator, "substeps", &message, set_keys);
    }
    located(locator, &e.key, &e.message, set_keys)
}

/// Deserializes the tree, tracking the key path of an error. A table whose `type` an
/// override changed sheds the keys its new type rejects (one at a time, each reported on
/// standard error), so `--set x.friction.type=coulomb` works on a LuGre table.
fn deserialize_tracked(
    mut tree: toml::Table,
    locator: &Sources,
    set_keys: &[Override],
) -> Result<StageConfig, InputError> {
    loop {
        let value = toml::Value::Table(tree.clone());
        let mut track = serde_path_to_error::Track::new();
        let de = serde_path_to_error::Deserializer::new(ValueDe(&value), &mut track);
        match StageConfig::deserialize(de) {
            Ok(c) => return Ok(c),
            Err(e) => {
                let path = track.path().to_string();
                let path = if path == "." { String::new() } else { path };
                let message = plain_message(&e.to_string());
                let unknown = message
                    .strip_prefix("unknown field `")
                    .and_then(|r| r.split('`').next());
                let shed = unknown.and_then(|field| {
                    set_keys
                        .iter()
                        .filter_map(|o| o.retyped_table.as_deref())
                        .find_map(|t| {
                            (path == t || path == format!("{t}.{field}"))
                                .then(|| (t.to_string(), field.to_string()))
                        })
                });
                match shed {
                    Some((table, field)) if remove_key(&mut tree, &table, &field) => {
                        eprintln!("note: dropped {table}.{field}: not a key of the new type");
                    }
                    _ => return Err(located(locator, &path, &message, set_keys)),
                }
            }
        }
    }
}

fn remove_key(tree: &mut toml::Table, table_path: &str, field: &str) -> bool {
    let mut value: &mut toml::Value = match split_path(table_path).first() {
        Some(Seg::Key(k)) => match tree.get_mut(*k) {
            Some(v) => v,
            None => return false,
        },
        _ => return false,
    };
    for seg in split_path(table_path).into_iter().skip(1) {
        let next = match (value, seg) {
            (toml::Value::Table(t), Seg::Key(k)) => t.get_mut(k),
            (toml::Value::Array(a), Seg::Index(i)) => a.get_mut(i),
            _ => None,
        };
        match next {
            Some(v) => value = v,
            None => return false,
        }
    }
    value
        .as_table_mut()
        .is_some_and(|t| t.remove(field).is_some())
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}
