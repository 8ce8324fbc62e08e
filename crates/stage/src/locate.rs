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
    /// Every key path of the text (`axis[0].motor.modes.oblique.q`, array elements as
    /// `offset_m[2]`) with the byte offset of its key (of the element, in arrays).
    keys: Vec<(String, usize)>,
    /// The byte offset of the value of every key path whose value is a scalar or array.
    values: Vec<(String, usize)>,
    line_starts: Vec<usize>,
}

impl Locator {
    /// A locator over `source`, naming it `file` in messages.
    pub fn new(source: &str, file: &str, format: Format) -> Self {
        let mut index = Index::default();
        match format {
            Format::Json => json_keys(source.as_bytes(), &mut 0, "", &mut index),
            Format::Toml => {
                if let Ok(doc) = toml_edit::Document::parse(source.to_string()) {
                    toml_table_keys(doc.as_table(), "", &mut index);
                }
            }
        }
        let Index { keys, values } = index;
        let mut line_starts = vec![0];
        line_starts.extend(source.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            file: file.to_string(),
            source: source.to_string(),
            keys,
            values,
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

    /// A parse error of the TOML text, at its span, naming the key being read there.
    pub fn toml_error(&self, e: &toml::de::Error) -> InputError {
        let mut message = e.message().trim().replace('\n', " ");
        // toml reads integers beyond i64 as i128 and then refuses them.
        if let Some(number) = message
            .strip_prefix("invalid type: integer `")
            .and_then(|r| r.strip_suffix("as i128, expected any valid TOML value"))
        {
            message = format!(
                "the integer {} is out of range: TOML integers are 64-bit (at most {})",
                number.trim().trim_end_matches('`'),
                i64::MAX
            );
        }
        match e.span() {
            Some(span) => {
                let key = toml_key_at(&self.source, span.start);
                self.error_at(span.start, &key, &message)
            }
            None => InputError::new(&self.file, message).at(1, 1),
        }
    }

    /// Byte offset of the key at `path`, or of the deepest table on the way that exists
    /// (the table's header for a key it lacks); `None` if not even the first segment exists.
    pub fn offset_of(&self, path: &str) -> Option<usize> {
        let mut path = path;
        loop {
            if let Some((_, o)) = self.keys.iter().find(|(p, _)| p == path) {
                return Some(*o);
            }
            path = parent_path(path)?;
        }
    }

    /// An error about the value at key `path`: located at the key (or the nearest table that
    /// holds it), with an allowed list split off the message (`expected one of `a`, `b``).
    ///
    /// "unknown field `f`" at a table's path completes the path with `f`, found below it in
    /// the text; "missing field `f`" names `path.f` and points at the table.
    pub fn error(&self, path: &str, message: &str) -> InputError {
        let message = message.trim();
        let completed = self.completed_path(path, message);
        let path = completed.as_deref().unwrap_or(path);
        let (text, allowed) = split_allowed(message);
        let key = match missing_field(&text) {
            Some(field) if !path.ends_with(field) => join(path, field),
            _ => path.to_string(),
        };
        let e = InputError::new(&self.file, text).key(key).allowed(allowed);
        // A value of the wrong type is pointed at itself, everything else at its key.
        let value = e
            .message
            .starts_with("expected ")
            .then(|| self.values.iter().find(|(p, _)| p == path).map(|(_, o)| *o))
            .flatten();
        let offset = value.or_else(|| self.offset_of(path)).unwrap_or(0);
        let (line, column) = self.line_col(offset);
        e.at(line, column)
    }

    /// Whether the text writes the key (or array element) `path`.
    pub fn has_key(&self, path: &str) -> bool {
        self.keys.iter().any(|(p, _)| p == path)
    }

    /// 1-based line and column of the key `path`, if the text writes it.
    pub fn position_of(&self, path: &str) -> Option<(usize, usize)> {
        self.keys
            .iter()
            .find(|(p, _)| p == path)
            .map(|(_, o)| self.line_col(*o))
    }

    /// For "unknown field `f`" at a table's `path`: the full path of the key `f` in the
    /// text below `path` (`axis[0].motor.modes.oblique.f`), else `path.f`; `None` when the
    /// path already ends in `f` or the message is another one.
    pub fn completed_path(&self, path: &str, message: &str) -> Option<String> {
        let field = message.strip_prefix("unknown field `")?.split('`').next()?;
        if path == field || path.ends_with(&format!(".{field}")) {
            return None;
        }
        let below: Vec<&String> = self
            .keys
            .iter()
            .map(|(p, _)| p)
            .filter(|p| p.as_str() == field || p.ends_with(&format!(".{field}")))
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

/// `a.b[2]` → `a.b`, `a.b` → `a`, `a` → `None`.
fn parent_path(path: &str) -> Option<&str> {
    if path.is_empty() {
        return None;
    }
    let cut = path.rfind(['.', '[']).unwrap_or(0);
    Some(&path[..cut])
}

/// Key paths with the offsets of their keys and (scalars, arrays) of their values.
#[derive(Default)]
struct Index {
    keys: Vec<(String, usize)>,
    values: Vec<(String, usize)>,
}

impl Index {
    fn push(&mut self, path: &str, at: usize) {
        self.keys.push((path.to_string(), at));
    }
}

/// Collects every key path of a TOML table with the offset of its key.
fn toml_table_keys(table: &toml_edit::Table, path: &str, out: &mut Index) {
    for (key, item) in table.iter() {
        let here = join(path, key);
        let at = table
            .get_key_value(key)
            .and_then(|(k, _)| k.span())
            .map(|s| s.start)
            .or_else(|| match item {
                toml_edit::Item::Table(t) => t.span().map(|s| s.start),
                _ => None,
            });
        if let Some(at) = at {
            out.push(&here, at);
        }
        if let toml_edit::Item::Value(v) = item
            && let Some(s) = v.span()
        {
            out.values.push((here.clone(), s.start));
        }
        match item {
            toml_edit::Item::Table(t) => toml_table_keys(t, &here, out),
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let element = format!("{here}[{i}]");
                    if let Some(s) = t.span() {
                        out.push(&element, s.start);
                    }
                    toml_table_keys(t, &element, out);
                }
            }
            toml_edit::Item::Value(v) => toml_value_keys(v, &here, out),
            toml_edit::Item::None => {}
        }
    }
}

/// [`toml_table_keys`] for inline tables and arrays.
fn toml_value_keys(value: &toml_edit::Value, path: &str, out: &mut Index) {
    match value {
        toml_edit::Value::InlineTable(t) => {
            for (key, v) in t.iter() {
                let here = join(path, key);
                if let Some(s) = t.get_key_value(key).and_then(|(k, _)| k.span()) {
                    out.push(&here, s.start);
                }
                if let Some(s) = v.span() {
                    out.values.push((here.clone(), s.start));
                }
                toml_value_keys(v, &here, out);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let element = format!("{path}[{i}]");
                if let Some(s) = v.span() {
                    out.push(&element, s.start);
                    out.values.push((element.clone(), s.start));
                }
                toml_value_keys(v, &element, out);
            }
        }
        _ => {}
    }
}

/// Collects every key path of a JSON text with the offset of its key (of the element, in
/// arrays), reading from `*i`. Stops quietly at malformed text (the parser reports that).
fn json_keys(b: &[u8], i: &mut usize, path: &str, out: &mut Index) {
    fn ws(b: &[u8], i: &mut usize) {
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
    }
    /// After an element of an object or array: skips a `,` (true: another element
    /// follows) or the `close` bracket (false: done); anything else is malformed (false).
    fn next_element(b: &[u8], i: &mut usize, close: u8) -> bool {
        ws(b, i);
        match b.get(*i) {
            Some(b',') => {
                *i += 1;
                true
            }
            Some(&c) if c == close => {
                *i += 1;
                false
            }
            _ => false,
        }
    }
    /// Skips a string starting at `*i` (a `"`), returning its raw contents.
    fn string<'a>(b: &'a [u8], i: &mut usize) -> &'a [u8] {
        let start = *i + 1;
        *i += 1;
        while *i < b.len() && b[*i] != b'"' {
            *i += if b[*i] == b'\\' { 2 } else { 1 };
        }
        let end = (*i).min(b.len());
        *i += 1;
        &b[start.min(end)..end]
    }
    ws(b, i);
    match b.get(*i) {
        Some(b'{') => {
            *i += 1;
            loop {
                ws(b, i);
                match b.get(*i) {
                    Some(b'"') => {}
                    Some(b'}') => {
                        *i += 1;
                        return;
                    }
                    _ => return,
                }
                let at = *i;
                let key = String::from_utf8_lossy(string(b, i)).into_owned();
                let here = join(path, &key);
                out.push(&here, at);
                ws(b, i);
                if b.get(*i) != Some(&b':') {
                    return;
                }
                *i += 1;
                ws(b, i);
                out.values.push((here.clone(), *i));
                json_keys(b, i, &here, out);
                if !next_element(b, i, b'}') {
                    return;
                }
            }
        }
        Some(b'[') => {
            *i += 1;
            let mut index = 0;
            loop {
                ws(b, i);
                match b.get(*i) {
                    Some(b']') => {
                        *i += 1;
                        return;
                    }
                    None => return,
                    _ => {}
                }
                let element = format!("{path}[{index}]");
                out.push(&element, *i);
                out.values.push((element.clone(), *i));
                let before = *i;
                json_keys(b, i, &element, out);
                if *i == before {
                    return;
                }
                index += 1;
                if !next_element(b, i, b']') {
                    return;
                }
            }
        }
        Some(b'"') => {
            string(b, i);
        }
        Some(_) => {
            while *i < b.len()
                && !matches!(b[*i], b',' | b']' | b'}')
                && !b[*i].is_ascii_whitespace()
            {
                *i += 1;
            }
        }
        None => {}
    }
}

/// The key path being written at byte `offset` of a TOML text that failed to parse: the
/// last table header before it (`[[axis]]` counted, `axis[1]`), the key of its line and
/// the inline tables open at the offset (`axis[0].motor.preload_n`). Empty outside a key.
pub fn toml_key_at(source: &str, offset: usize) -> String {
    let offset = offset.min(source.len());
    let line_start = source[..offset].rfind('\n').map_or(0, |i| i + 1);
    let mut header = String::new();
    let mut arrays: Vec<(String, usize)> = Vec::new();
    for line in source[..line_start].lines() {
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let resolved = resolve_header(&name, &arrays);
            match arrays.iter_mut().find(|(n, _)| *n == name) {
                Some((_, count)) => *count += 1,
                None => arrays.push((name.clone(), 0)),
            }
            // Elements of nested arrays restart when their parent advances: good enough
            // for a message.
            let index = arrays
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(0, |(_, c)| *c);
            header = format!("{resolved}[{index}]");
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            header = resolve_header(name.trim(), &arrays);
        }
    }
    // Keys on the line up to the offset: `k = {` opens a table, `}` closes one.
    let text = &source[line_start..offset];
    let mut stack: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut word = String::new();
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        match c {
            '"' | '\'' => {
                for d in chars.by_ref() {
                    if d == c {
                        break;
                    }
                }
            }
            '=' => {
                current = word.trim().to_string();
                word.clear();
            }
            '{' => {
                stack.push(std::mem::take(&mut current));
                word.clear();
            }
            '}' => {
                stack.pop();
                current.clear();
                word.clear();
            }
            ',' => {
                current.clear();
                word.clear();
            }
            '#' => break,
            c => word.push(c),
        }
    }
    // A key being typed but not yet assigned (`mu = = 1`: the error is after the `=`).
    if current.is_empty() && !word.trim().is_empty() && stack.is_empty() {
        current = word.trim().to_string();
    }
    let mut path = header;
    for k in stack.iter().chain(std::iter::once(&current)) {
        let k = k.trim().trim_matches('"');
        if !k.is_empty() {
            path = join(&path, k);
        }
    }
    path
}

/// A header name (`axis.friction`) with the current element of every array of tables on
/// its way (`axis[1].friction`).
fn resolve_header(name: &str, arrays: &[(String, usize)]) -> String {
    let mut out = String::new();
    let mut prefix = String::new();
    for seg in name.split('.') {
        let seg = seg.trim().trim_matches('"');
        prefix = join(&prefix, seg);
        out = join(&out, seg);
        if let Some((_, i)) = arrays.iter().find(|(n, _)| *n == prefix) {
            out = format!("{out}[{i}]");
        }
    }
    out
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
