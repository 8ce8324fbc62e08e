//! The sweep file: schema, parsing, and errors that name the file, line:column and key.
//!
//! ```toml
//! name = "tiny"                                   # default: the file name without .toml
//! description = "what the sweep is for"           # optional, copied into summary.md
//! stage = "../stages/piline-single-axis.toml"     # the base stage, relative to this file
//!
//! [experiment]                 # one experiment, as `resodrive run` flags
//! trajectory = "ramp"          # ramp (default) | sine | hold
//! velocity_mm_s = 0.1          # ramp velocity [mm/s] (default 0.1)
//! acceleration_mm_s2 = 100.0   # ramp acceleration limit [mm/s²] (default 100)
//! amplitude_mm = 0.1           # sine amplitude [mm] (default 0.1)
//! frequency_hz = 1.0           # sine frequency [Hz] (default 1)
//! axis = "x"                   # the axis that moves and is measured (default: the first)
//! duration_s = 0.2             # simulated duration [s] (required)
//! settle_s = 0.05              # excluded from the statistics (default: 20 ms after the ramp)
//! drive = "dsdf"               # drive of every axis (default: the stage's)
//! seed = 0                     # seed (default 0)
//! metrics = ["max_abs_error_nm", "rms_error_nm"]   # default: all of plan::METRICS
//! records = ["csv"]            # per-case records: csv, mcap (default: none)
//!
//! [grid]                       # full factorial; the LAST key varies fastest
//! drive = ["single_source", "dsdf"]
//! "x.friction.mu_static" = { from = 0.25, to = 0.35, steps = 3 }     # also log = true
//! "x.friction.type" = ["coulomb", { value = "stribeck", with = { stribeck_velocity_m_s = 1e-3 } }]
//! seed = { count = 2 }         # seeds experiment.seed, +1, …
//!
//! [zip]                        # varied together: every list the same length
//! velocity_mm_s = [0.025, 0.1]
//! duration_s = [0.4, 0.2]
//!
//! [[case]]                     # named cases: each a set of fixed values
//! name = "light"
//! "x.carriage_mass_kg" = 0.15
//! ```
//!
//! A key is an experiment key ([`VARIABLE_EXPERIMENT_KEYS`]) or a stage key as `--set`
//! takes it (`x.friction.mu_static`, `substeps`, `x.friction` for a whole table). A value
//! `{ value = V, with = { k = v, … } }` also sets the keys `k` beside the varied one (in the
//! same table: the keys a new friction `type` needs). The cases are the product named cases
//! × zip × grid ([`crate::plan`] gives the order).

use crate::fnv1a64;
use resodrive_core::{Error, Real};
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// Keys of `[experiment]`.
pub const EXPERIMENT_KEYS: &[&str] = &[
    "trajectory",
    "velocity_mm_s",
    "acceleration_mm_s2",
    "amplitude_mm",
    "frequency_hz",
    "axis",
    "duration_s",
    "settle_s",
    "drive",
    "seed",
    "metrics",
    "records",
];

/// Experiment keys a sweep may vary (every other key it varies is a stage key).
pub const VARIABLE_EXPERIMENT_KEYS: &[&str] = &[
    "trajectory",
    "velocity_mm_s",
    "acceleration_mm_s2",
    "amplitude_mm",
    "frequency_hz",
    "duration_s",
    "settle_s",
    "drive",
    "seed",
];

const TOP_LEVEL_KEYS: &[&str] = &[
    "name",
    "description",
    "stage",
    "experiment",
    "grid",
    "zip",
    "case",
];

/// One step of a key path in the sweep file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    /// A key of a table.
    Key(String),
    /// An element of an array (or of an array of tables).
    Index(usize),
}

/// `a.b` as a path.
pub fn at(keys: &[&str]) -> Vec<Seg> {
    keys.iter().map(|k| Seg::Key(k.to_string())).collect()
}

/// The key path as TOML writes it: `grid."x.friction.mu_static"[2]`.
pub fn path_string(path: &[Seg]) -> String {
    let mut out = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                if !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                {
                    out.push_str(k);
                } else {
                    out.push_str(&format!("{k:?}"));
                }
            }
            Seg::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

fn with(path: &[Seg], seg: Seg) -> Vec<Seg> {
    let mut p = path.to_vec();
    p.push(seg);
    p
}

/// One value a varied key takes.
#[derive(Clone, Debug)]
pub struct Level {
    /// The value (a number, string, boolean, array or table).
    pub value: toml::Value,
    /// Keys set beside it, in the varied key's table (`{ value = V, with = { … } }`).
    pub with: Vec<(String, toml::Value)>,
    /// Where it is written.
    pub at: Vec<Seg>,
}

impl Level {
    /// The value as a case parameter.
    pub fn param(&self) -> serde_json::Value {
        serde_json::to_value(&self.value).unwrap_or(serde_json::Value::Null)
    }

    /// What the case id hashes for this level: the value, or `{value, with}` when it sets
    /// other keys too (so two levels that differ only in `with` are two cases).
    pub fn identity(&self) -> serde_json::Value {
        if self.with.is_empty() {
            return self.param();
        }
        let with: serde_json::Map<String, serde_json::Value> = self
            .with
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
            .collect();
        serde_json::json!({ "value": self.param(), "with": with })
    }
}

/// A varied key and its values.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The key (`x.friction.mu_static`, `drive`, `seed`).
    pub key: String,
    /// Its values in file order.
    pub levels: Vec<Level>,
    /// Where the key is written.
    pub at: Vec<Seg>,
}

/// A `[[case]]`: a name and fixed values.
#[derive(Clone, Debug)]
pub struct NamedCase {
    /// The case's `name` (unique).
    pub name: String,
    /// Its keys and values, in file order.
    pub settings: Vec<(String, Level)>,
    /// Where the table is written.
    pub at: Vec<Seg>,
}

/// A parsed, structurally checked sweep file. Cases are built and checked against the
/// stage by [`crate::plan::Plan::new`].
#[derive(Debug)]
pub struct SweepFile {
    /// The file name used in messages.
    pub file: String,
    /// The sweep file's text.
    pub source: String,
    /// The sweep's name.
    pub name: String,
    /// Its description, if any.
    pub description: Option<String>,
    /// The base stage file (resolved against the sweep file's directory).
    pub stage_path: PathBuf,
    /// The base stage's text.
    pub stage_source: String,
    /// `[experiment]` as written (checked per case, with the case's values applied).
    pub experiment: toml::Table,
    /// `[grid]` keys in file order.
    pub grid: Vec<Axis>,
    /// `[zip]` keys in file order.
    pub zip: Vec<Axis>,
    /// `[[case]]` tables in file order.
    pub cases: Vec<NamedCase>,
    locator: Locator,
}

impl SweepFile {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let file = path.display().to_string();
        let source =
            resodrive_core::input::read_text_limited(path, resodrive_core::input::MAX_INPUT_BYTES)
                .map_err(|e| Error::Input(format!("{file}: cannot read: {e}")))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::parse(&source, &file, dir)
    }

    /// Checks a sweep file's text; `file` names it in messages, `dir` is where `stage` is
    /// resolved from.
    pub fn parse(source: &str, file: &str, dir: &Path) -> Result<Self, Error> {
        let locator = Locator::new(source, file);
        let table: toml::Table = toml::from_str(source).map_err(|e| {
            let msg = e.message().trim().to_string();
            match e.span().map(|s| locator.line_col(s.start)) {
                Some((l, c)) => Error::Input(format!("{file}:{l}:{c}: {msg}")),
                None => Error::Input(format!("{file}: {msg}")),
            }
        })?;
        let mut sweep = SweepFile {
            file: file.to_string(),
            source: source.to_string(),
            name: String::new(),
            description: None,
            stage_path: PathBuf::new(),
            stage_source: String::new(),
            experiment: toml::Table::new(),
            grid: Vec::new(),
            zip: Vec::new(),
            cases: Vec::new(),
            locator,
        };
        for key in table.keys() {
            if !TOP_LEVEL_KEYS.contains(&key.as_str()) {
                return Err(sweep.error(
                    &at(&[key]),
                    format!("unknown key; allowed: {}", quoted(TOP_LEVEL_KEYS)),
                ));
            }
        }
        sweep.name = match table.get("name") {
            Some(toml::Value::String(s)) if !s.trim().is_empty() => s.clone(),
            Some(_) => return Err(sweep.error(&at(&["name"]), "must be a non-empty string")),
            None => Path::new(file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into()),
        };
        sweep.description = match table.get("description") {
            Some(toml::Value::String(s)) => Some(s.clone()),
            Some(_) => return Err(sweep.error(&at(&["description"]), "must be a string")),
            None => None,
        };
        let stage = match table.get("stage") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => {
                return Err(sweep.error(&at(&["stage"]), "must be the path of a stage file"));
            }
            None => {
                return Err(sweep.error(
                    &[],
                    "missing key `stage` (the base stage file, relative to the sweep file)",
                ));
            }
        };
        sweep.stage_path = dir.join(&stage);
        sweep.stage_source = resodrive_core::input::read_text_limited(
            &sweep.stage_path,
            resodrive_core::input::MAX_INPUT_BYTES,
        )
        .map_err(|e| {
            sweep.error(
                &at(&["stage"]),
                format!("cannot read {}: {e}", sweep.stage_path.display()),
            )
        })?;
        sweep.experiment = match table.get("experiment") {
            Some(toml::Value::Table(t)) => t.clone(),
            Some(_) => return Err(sweep.error(&at(&["experiment"]), "must be a table")),
            None => {
                return Err(sweep.error(&[], "missing table [experiment] (at least `duration_s`)"));
            }
        };
        for key in sweep.experiment.keys() {
            if !EXPERIMENT_KEYS.contains(&key.as_str()) {
                return Err(sweep.error(
                    &at(&["experiment", key]),
                    format!("unknown key; allowed: {}", quoted(EXPERIMENT_KEYS)),
                ));
            }
        }
        let base_seed = match sweep.experiment.get("seed") {
            Some(toml::Value::Integer(i)) if *i >= 0 => *i,
            Some(_) => {
                return Err(sweep.error(&at(&["experiment", "seed"]), "must be an integer ≥ 0"));
            }
            None => 0,
        };
        for section in ["grid", "zip"] {
            let Some(value) = table.get(section) else {
                continue;
            };
            let toml::Value::Table(t) = value else {
                return Err(sweep.error(&at(&[section]), "must be a table of key = values"));
            };
            let mut axes = Vec::new();
            for key in sweep.locator.keys_in_order(section, t) {
                let path = at(&[section, &key]);
                sweep.check_variable(&key, &path)?;
                let levels = sweep.levels(&key, &t[&key], &path, base_seed)?;
                axes.push(Axis {
                    key,
                    levels,
                    at: path,
                });
            }
            if section == "grid" {
                sweep.grid = axes;
            } else {
                if let Some(first) = axes.first() {
                    let n = first.levels.len();
                    if let Some(other) = axes.iter().find(|a| a.levels.len() != n) {
                        return Err(sweep.error(
                            &other.at,
                            format!(
                                "zipped keys need as many values each: `{}` has {n}, this one {}",
                                first.key,
                                other.levels.len()
                            ),
                        ));
                    }
                }
                sweep.zip = axes;
            }
        }
        if let Some(value) = table.get("case") {
            let toml::Value::Array(items) = value else {
                return Err(sweep.error(&at(&["case"]), "must be [[case]] tables"));
            };
            for (i, item) in items.iter().enumerate() {
                let path = with(&at(&["case"]), Seg::Index(i));
                let toml::Value::Table(t) = item else {
                    return Err(sweep.error(&path, "must be a table"));
                };
                let name = match t.get("name") {
                    Some(toml::Value::String(s)) if !s.trim().is_empty() => s.clone(),
                    _ => {
                        return Err(sweep.error(
                            &with(&path, Seg::Key("name".into())),
                            "every [[case]] needs a non-empty string `name`",
                        ));
                    }
                };
                if sweep.cases.iter().any(|c| c.name == name) {
                    return Err(sweep.error(
                        &with(&path, Seg::Key("name".into())),
                        format!("`{name}` names an earlier case too; names must be unique"),
                    ));
                }
                let mut settings = Vec::new();
                for key in sweep.locator.keys_in_order_at(&path, t) {
                    if key == "name" {
                        continue;
                    }
                    let kpath = with(&path, Seg::Key(key.clone()));
                    sweep.check_variable(&key, &kpath)?;
                    let level = sweep.item_level(&t[&key], &kpath)?;
                    settings.push((key, level));
                }
                sweep.cases.push(NamedCase {
                    name,
                    settings,
                    at: path,
                });
            }
        }
        let mut seen: Vec<(&str, &[Seg])> = Vec::new();
        for axis in sweep.grid.iter().chain(&sweep.zip) {
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == axis.key) {
                return Err(sweep.error(
                    &axis.at,
                    format!(
                        "`{}` is varied twice (also at {})",
                        axis.key,
                        path_string(first)
                    ),
                ));
            }
            seen.push((&axis.key, &axis.at));
        }
        for case in &sweep.cases {
            for (key, level) in &case.settings {
                if let Some((_, first)) = seen.iter().find(|(k, _)| k == key) {
                    return Err(sweep.error(
                        &level.at,
                        format!("`{key}` is varied at {} already", path_string(first)),
                    ));
                }
            }
        }
        Ok(sweep)
    }

    /// An input error located at `path` in the sweep file: `file:line:column: key: message`.
    pub fn error(&self, path: &[Seg], message: impl Display) -> Error {
        let key = if path.is_empty() {
            String::new()
        } else {
            format!(" {}:", path_string(path))
        };
        match self.locator.offset(path).map(|o| self.locator.line_col(o)) {
            Some((l, c)) => Error::Input(format!("{}:{l}:{c}:{key} {message}", self.file)),
            None => Error::Input(format!("{}:{key} {message}", self.file)),
        }
    }

    /// Fingerprint of the sweep file's text (`fnv1a64:` and 16 hex digits).
    pub fn sweep_hash(&self) -> String {
        format!("fnv1a64:{:016x}", fnv1a64(self.source.as_bytes()))
    }

    /// Fingerprint of the base stage's text.
    pub fn stage_hash(&self) -> String {
        format!("fnv1a64:{:016x}", fnv1a64(self.stage_source.as_bytes()))
    }

    /// The stage file's name as messages give it.
    pub fn stage_file(&self) -> String {
        self.stage_path.display().to_string()
    }

    fn check_variable(&self, key: &str, path: &[Seg]) -> Result<(), Error> {
        if EXPERIMENT_KEYS.contains(&key) && !VARIABLE_EXPERIMENT_KEYS.contains(&key) {
            return Err(self.error(
                path,
                format!(
                    "`{key}` is fixed for the whole sweep (set it in [experiment]); the experiment keys that vary: {}",
                    quoted(VARIABLE_EXPERIMENT_KEYS)
                ),
            ));
        }
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(self.error(path, "not a key path (`x.friction.mu_static`)"));
        }
        Ok(())
    }

    /// The values of a `[grid]` or `[zip]` key.
    fn levels(
        &self,
        key: &str,
        value: &toml::Value,
        path: &[Seg],
        base_seed: i64,
    ) -> Result<Vec<Level>, Error> {
        let levels = match value {
            toml::Value::Array(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| self.item_level(v, &with(path, Seg::Index(i))))
                .collect::<Result<Vec<_>, _>>()?,
            toml::Value::Table(t)
                if t.contains_key("from") || t.contains_key("to") || t.contains_key("steps") =>
            {
                self.range(t, path)?
            }
            toml::Value::Table(t) if t.contains_key("count") => {
                if key != "seed" {
                    return Err(self.error(path, "`{ count = N }` is for `seed` only"));
                }
                self.seeds(t, path, base_seed)?
            }
            toml::Value::Table(t) if t.contains_key("value") => vec![self.item_level(value, path)?],
            toml::Value::Table(_) => {
                return Err(self.error(
                    path,
                    "a table here is a range `{ from, to, steps [, log] }`, `{ count = N }` (seed) or \
                     `{ value = V, with = { … } }`; to vary whole tables, give a list of them",
                ));
            }
            other => vec![self.item_level(other, path)?],
        };
        if levels.is_empty() {
            return Err(self.error(path, "needs at least one value"));
        }
        Ok(levels)
    }

    fn item_level(&self, value: &toml::Value, path: &[Seg]) -> Result<Level, Error> {
        match value {
            toml::Value::Datetime(_) => Err(self.error(path, "a date is not a parameter value")),
            toml::Value::Table(t) if t.contains_key("value") => {
                for k in t.keys() {
                    if k != "value" && k != "with" {
                        return Err(self.error(
                            &with(path, Seg::Key(k.clone())),
                            "unknown key; allowed: `value`, `with`",
                        ));
                    }
                }
                let with_keys = match t.get("with") {
                    None => Vec::new(),
                    Some(toml::Value::Table(w)) => {
                        w.iter().map(|(k, v)| (k.clone(), v.clone())).collect()
                    }
                    Some(_) => {
                        return Err(self.error(
                            &with(path, Seg::Key("with".into())),
                            "must be a table of the keys to set beside the value",
                        ));
                    }
                };
                Ok(Level {
                    value: t["value"].clone(),
                    with: with_keys,
                    at: path.to_vec(),
                })
            }
            other => Ok(Level {
                value: other.clone(),
                with: Vec::new(),
                at: path.to_vec(),
            }),
        }
    }

    fn range(&self, t: &toml::Table, path: &[Seg]) -> Result<Vec<Level>, Error> {
        for k in t.keys() {
            if !["from", "to", "steps", "log"].contains(&k.as_str()) {
                return Err(self.error(
                    &with(path, Seg::Key(k.clone())),
                    "unknown key of a range; allowed: `from`, `to`, `steps`, `log`",
                ));
            }
        }
        let number = |k: &str| -> Result<Real, Error> {
            let p = with(path, Seg::Key(k.into()));
            match t.get(k) {
                Some(toml::Value::Float(f)) if f.is_finite() => Ok(*f),
                Some(toml::Value::Integer(i)) => Ok(*i as Real),
                Some(_) => Err(self.error(&p, "must be a finite number")),
                None => Err(self.error(path, format!("a range needs `{k}`"))),
            }
        };
        let from = number("from")?;
        let to = number("to")?;
        let steps = match t.get("steps") {
            Some(toml::Value::Integer(n)) if *n >= 1 && *n <= 100_000 => *n as usize,
            Some(_) => {
                return Err(self.error(
                    &with(path, Seg::Key("steps".into())),
                    "must be an integer in [1, 100000]",
                ));
            }
            None => return Err(self.error(path, "a range needs `steps`")),
        };
        let log = match t.get("log") {
            None => false,
            Some(toml::Value::Boolean(b)) => *b,
            Some(_) => {
                return Err(
                    self.error(&with(path, Seg::Key("log".into())), "must be true or false")
                );
            }
        };
        if log && !(from > 0.0 && to > 0.0) {
            return Err(self.error(
                path,
                "a range with `log = true` needs `from` > 0 and `to` > 0",
            ));
        }
        Ok(range_values(from, to, steps, log)
            .into_iter()
            .map(|v| Level {
                value: toml::Value::Float(v),
                with: Vec::new(),
                at: path.to_vec(),
            })
            .collect())
    }

    fn seeds(&self, t: &toml::Table, path: &[Seg], base_seed: i64) -> Result<Vec<Level>, Error> {
        for k in t.keys() {
            if k != "count" && k != "first" {
                return Err(self.error(
                    &with(path, Seg::Key(k.clone())),
                    "unknown key; allowed: `count`, `first`",
                ));
            }
        }
        let count = match t.get("count") {
            Some(toml::Value::Integer(n)) if *n >= 1 && *n <= 100_000 => *n,
            _ => {
                return Err(self.error(
                    &with(path, Seg::Key("count".into())),
                    "must be an integer in [1, 100000]",
                ));
            }
        };
        let first = match t.get("first") {
            None => base_seed,
            Some(toml::Value::Integer(n)) if *n >= 0 => *n,
            Some(_) => {
                return Err(self.error(
                    &with(path, Seg::Key("first".into())),
                    "must be an integer ≥ 0",
                ));
            }
        };
        Ok((0..count)
            .map(|i| Level {
                value: toml::Value::Integer(first + i),
                with: Vec::new(),
                at: path.to_vec(),
            })
            .collect())
    }
}

/// `steps` values from `from` to `to` inclusive, evenly spaced (geometrically with `log`);
/// the end points are exactly `from` and `to`.
pub fn range_values(from: Real, to: Real, steps: usize, log: bool) -> Vec<Real> {
    if steps == 1 {
        return vec![from];
    }
    (0..steps)
        .map(|i| {
            if i == 0 {
                return from;
            }
            if i == steps - 1 {
                return to;
            }
            let t = i as Real / (steps - 1) as Real;
            if log {
                (from.ln() + (to.ln() - from.ln()) * t).exp()
            } else {
                from + (to - from) * t
            }
        })
        .collect()
}

/// `` `a`, `b` `` for messages.
pub fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Finds key paths in the text for line:column. Written for this file's paths, whose keys
/// contain dots (`grid."x.friction.mu_static"`), which the stage loader's dotted-path
/// locator cannot address.
#[derive(Debug)]
struct Locator {
    doc: Option<toml_edit::Document<String>>,
    line_starts: Vec<usize>,
}

impl Locator {
    fn new(source: &str, _file: &str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(source.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            doc: toml_edit::Document::parse(source.to_string()).ok(),
            line_starts,
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset);
        (line, offset - self.line_starts[line - 1] + 1)
    }

    /// Byte offset of the deepest part of `path` that exists in the text.
    fn offset(&self, path: &[Seg]) -> Option<usize> {
        enum Node<'a> {
            Item(&'a toml_edit::Item),
            Value(&'a toml_edit::Value),
            Table(&'a toml_edit::Table),
        }
        let doc = self.doc.as_ref()?;
        let mut node = Node::Table(doc.as_table());
        let mut best = None;
        for seg in path {
            node = match (node, seg) {
                (Node::Item(toml_edit::Item::Table(t)) | Node::Table(t), Seg::Key(k)) => {
                    match t.get_key_value(k) {
                        Some((key, it)) => {
                            best = key.span().map(|s| s.start).or(best);
                            Node::Item(it)
                        }
                        None => return best,
                    }
                }
                (
                    Node::Item(toml_edit::Item::Value(toml_edit::Value::InlineTable(t)))
                    | Node::Value(toml_edit::Value::InlineTable(t)),
                    Seg::Key(k),
                ) => match t.get_key_value(k) {
                    Some((key, v)) => {
                        best = key.span().map(|s| s.start).or(best);
                        Node::Item(v)
                    }
                    None => return best,
                },
                (Node::Item(toml_edit::Item::ArrayOfTables(a)), Seg::Index(i)) => match a.get(*i) {
                    Some(t) => {
                        best = t.span().map(|s| s.start).or(best);
                        Node::Table(t)
                    }
                    None => return best,
                },
                (
                    Node::Item(toml_edit::Item::Value(toml_edit::Value::Array(a)))
                    | Node::Value(toml_edit::Value::Array(a)),
                    Seg::Index(i),
                ) => match a.get(*i) {
                    Some(v) => {
                        best = v.span().map(|s| s.start).or(best);
                        Node::Value(v)
                    }
                    None => return best,
                },
                _ => return best,
            };
        }
        best
    }

    /// The keys of the top-level table `section` in file order (those of `table` that the
    /// text does not show, last, sorted).
    fn keys_in_order(&self, section: &str, table: &toml::Table) -> Vec<String> {
        self.keys_in_order_at(&at(&[section]), table)
    }

    fn keys_in_order_at(&self, path: &[Seg], table: &toml::Table) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        if let Some(doc) = &self.doc {
            let mut item: Option<&toml_edit::Item> = None;
            let mut table_node: Option<&toml_edit::Table> = Some(doc.as_table());
            for seg in path {
                let next = match (seg, item, table_node) {
                    (Seg::Key(k), _, Some(t)) => t.get(k),
                    (Seg::Index(i), Some(toml_edit::Item::ArrayOfTables(a)), _) => {
                        table_node = a.get(*i);
                        item = None;
                        continue;
                    }
                    (Seg::Key(k), Some(toml_edit::Item::Table(t)), None) => t.get(k),
                    _ => None,
                };
                item = next;
                table_node = match next {
                    Some(toml_edit::Item::Table(t)) => Some(t),
                    _ => None,
                };
            }
            match (table_node, item) {
                (Some(t), _) => keys.extend(t.iter().map(|(k, _)| k.to_string())),
                (None, Some(toml_edit::Item::Value(toml_edit::Value::InlineTable(t)))) => {
                    keys.extend(t.iter().map(|(k, _)| k.to_string()))
                }
                _ => {}
            }
        }
        keys.retain(|k| table.contains_key(k));
        let mut rest: Vec<String> = table
            .keys()
            .filter(|k| !keys.contains(k))
            .cloned()
            .collect();
        rest.sort();
        keys.extend(rest);
        keys
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_end_exactly_on_their_bounds() {
        assert_eq!(range_values(0.25, 0.35, 1, false), vec![0.25]);
        let v = range_values(0.25, 0.35, 5, false);
        assert_eq!(v.len(), 5);
        assert_eq!((v[0], v[4]), (0.25, 0.35));
        assert!((v[2] - 0.3).abs() < 1e-15);
        let l = range_values(1e-3, 1.0, 4, true);
        assert_eq!((l[0], l[3]), (1e-3, 1.0));
        assert!((l[1] - 1e-2).abs() < 1e-15 && (l[2] - 1e-1).abs() < 1e-14);
    }

    #[test]
    fn paths_quote_dotted_keys() {
        let p = vec![
            Seg::Key("grid".into()),
            Seg::Key("x.friction.type".into()),
            Seg::Index(2),
        ];
        assert_eq!(path_string(&p), "grid.\"x.friction.type\"[2]");
    }
}
