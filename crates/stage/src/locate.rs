//! The one error locator of every loader: finds a key path (`axis[0].motor.modes.oblique.q`)
//! in the source text and builds the [`InputError`] that names file, line:column, key and the
//! allowed values.

use crate::error::InputError;

/// The syntax of a source text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// TOML (stage files, friction-law files).
    Toml,
    /// JSON (stage files whose first non-blank character is `{`).
    Json,
}

impl Format {
    /// JSON if the text's first non-blank character is `{`, else TOML.
    pub fn sniff(source: &str) -> Self {
        if source.trim_start().starts_with('{') {
            Format::Json
        } else {
            Format::Toml
        }
    }
}

/// Finds key paths in one source text, for messages with line:column.
pub struct Locator {
    file: String,
    source: String,
    doc: Option<toml_edit::Document<String>>,
    line_starts: Vec<usize>,
}

impl Locator {
    /// A locator over `source`, naming it `file` in messages.
    pub fn new(source: &str, file: &str, format: Format) -> Self {
        let doc = match format {
            Format::Json => None,
            Format::Toml => toml_edit::Document::parse(source.to_string()).ok(),
        };
        let mut line_starts = vec![0];
        line_starts.extend(source.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            file: file.to_string(),
            source: source.to_string(),
            doc,
            line_starts,
        }
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.source.len());
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line - 1];
        let column = self
            .source
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line, column + 1)
    }

    /// An error at byte `offset` of the text, naming `key`.
    pub fn error_at(&self, offset: usize, key: &str, message: &str) -> InputError {
        let (line, column) = self.line_col(offset);
        let (message, allowed) = split_allowed(message);
        InputError::new(&self.file, message)
            .at(line, column)
            .key(key)
            .allowed(allowed)
    }

    /// A parse error of the TOML text, at its span; `key` when the caller knows it.
    pub fn toml_error(&self, e: &toml::de::Error) -> InputError {
        let message = e.message().trim().replace('\n', " ");
        match e.span() {
            Some(span) => self.error_at(span.start, "", &message),
            None => InputError::new(&self.file, message),
        }
    }

    /// Byte offset of the key at `path`, or of the deepest table on the way that exists
    /// (the table's header for a key it lacks); `None` if not even the first segment exists.
    pub fn offset_of(&self, path: &str) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        span_in_values(doc.as_item(), path)
    }

    /// An error about the value at key `path`: located at the key (or the nearest table that
    /// holds it), with an allowed list split off the message (`expected one of `a`, `b``).
    ///
    /// "unknown field `f`" at a table's path completes the path with `f`, found below it in
    /// the text.
    pub fn error(&self, path: &str, message: &str) -> InputError {
        let message = message.trim();
        let completed = self.complete_unknown_field(path, message);
        let path = completed.as_deref().unwrap_or(path);
        let (text, allowed) = split_allowed(message);
        // A missing key is named by its full path, and located at the table that lacks it.
        let key = match missing_field(&text) {
            Some(field) if !path.ends_with(field) => join(path, field),
            _ => path.to_string(),
        };
        let e = InputError::new(&self.file, text).key(key).allowed(allowed);
        let offset = self.offset_of(path).unwrap_or(0);
        let (line, column) = self.line_col(offset);
        e.at(line, column)
    }

    /// For "unknown field `f`" at a table's `path`: the full path of the key `f` in the
    /// text below `path` (`axis[0].motor.modes.oblique.f`), else `path.f`; `None` when the
    /// path already ends in `f` or the message is another one.
    fn complete_unknown_field(&self, path: &str, message: &str) -> Option<String> {
        let field = message.strip_prefix("unknown field `")?.split('`').next()?;
        if path == field || path.ends_with(&format!(".{field}")) {
            return None;
        }
        let mut found = Vec::new();
        if let Some(doc) = &self.doc {
            walk_table(doc.as_table(), "", field, &mut found);
        }
        let below: Vec<&String> = found
            .iter()
            .filter(|p| {
                path.is_empty()
                    || p.strip_prefix(path)
                        .is_some_and(|rest| rest.starts_with(['.', '[']))
            })
            .collect();
        Some(match below.as_slice() {
            [only] => (*only).clone(),
            _ => join(path, field),
        })
    }
}

/// The field of serde's "missing field `f`".
fn missing_field(message: &str) -> Option<&str> {
    message.strip_prefix("missing field `")?.split('`').next()
}

/// Splits serde's and the validators' lists off a message: "unknown variant `x`, expected
/// one of `a`, `b`" → ("unknown variant `x`", [a, b]); "…; allowed: `a`, `b`" likewise.
pub fn split_allowed(message: &str) -> (String, Vec<String>) {
    for marker in [", expected one of ", ", expected ", "; allowed: "] {
        if let Some(i) = message.find(marker) {
            let list = &message[i + marker.len()..];
            if !list.starts_with('`') {
                continue;
            }
            let names: Vec<String> = list
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect();
            // Only a list of quoted names ("`a`, `b` or `c`") counts; anything after it
            // stays in the message.
            let rest_ok = list
                .split('`')
                .step_by(2)
                .skip(1)
                .all(|sep| matches!(sep.trim(), "" | "," | "or"));
            if !names.is_empty() && rest_ok {
                return (message[..i].to_string(), names);
            }
        }
    }
    (message.to_string(), Vec::new())
}

/// Full walk that also descends into inline tables and arrays of tables.
fn span_in_values(root: &toml_edit::Item, path: &str) -> Option<usize> {
    enum Node<'a> {
        Item(&'a toml_edit::Item),
        Value(&'a toml_edit::Value),
        Table(&'a toml_edit::Table),
    }
    let mut node = Node::Item(root);
    let mut best = None;
    for seg in split_path(path) {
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
            (Node::Item(toml_edit::Item::Value(toml_edit::Value::InlineTable(t))), Seg::Key(k))
            | (Node::Value(toml_edit::Value::InlineTable(t)), Seg::Key(k)) => {
                match t.get_key_value(k) {
                    Some((key, v)) => {
                        best = key.span().map(|s| s.start).or(best);
                        Node::Item(v)
                    }
                    None => return best,
                }
            }
            (Node::Item(toml_edit::Item::ArrayOfTables(a)), Seg::Index(i)) => match a.get(i) {
                Some(t) => {
                    best = t.span().map(|s| s.start).or(best);
                    Node::Table(t)
                }
                None => return best,
            },
            (Node::Item(toml_edit::Item::Value(toml_edit::Value::Array(a))), Seg::Index(i))
            | (Node::Value(toml_edit::Value::Array(a)), Seg::Index(i)) => match a.get(i) {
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

/// Collects the full path of every key called `name` in `table` (at `path`).
fn walk_table(table: &toml_edit::Table, path: &str, name: &str, out: &mut Vec<String>) {
    for (key, item) in table.iter() {
        let here = join(path, key);
        if key == name {
            out.push(here.clone());
        }
        match item {
            toml_edit::Item::Table(t) => walk_table(t, &here, name, out),
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    walk_table(t, &format!("{here}[{i}]"), name, out);
                }
            }
            toml_edit::Item::Value(v) => walk_value(v, &here, name, out),
            toml_edit::Item::None => {}
        }
    }
}

/// [`walk_table`] for inline tables and arrays.
fn walk_value(value: &toml_edit::Value, path: &str, name: &str, out: &mut Vec<String>) {
    match value {
        toml_edit::Value::InlineTable(t) => {
            for (key, v) in t.iter() {
                let here = join(path, key);
                if key == name {
                    out.push(here.clone());
                }
                walk_value(v, &here, name, out);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                walk_value(v, &format!("{path}[{i}]"), name, out);
            }
        }
        _ => {}
    }
}

/// `path.seg`, or `seg` at the root.
pub(crate) fn join(path: &str, seg: &str) -> String {
    if path.is_empty() {
        seg.to_string()
    } else {
        format!("{path}.{seg}")
    }
}

/// One segment of a key path.
pub(crate) enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// `axis[0].modes.oblique.q` → [axis, 0, modes, oblique, q].
pub(crate) fn split_path(path: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Seg::Key(name));
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                out.push(Seg::Index(i));
            }
        }
    }
    out
}
