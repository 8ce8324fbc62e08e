//! Stage composition by reference: any table of a stage file (an `[[axis]]`, a plugin table,
//! the payload) can say `from = "FILE#PATH"` and take the table at PATH of another stage file,
//! its own keys overriding.
//!
//! - FILE is relative to the including file's directory; an empty FILE is the including
//!   file itself (`from = "#x.controller"`).
//! - PATH is a key path as `--set` takes it: an axis by name (`x`) or index (`axis[1]`),
//!   then keys (`x.motor`, `x.motor.modes`); or a top-level table (`payload`); empty, the
//!   whole file.
//! - Local keys override the referenced ones key by key; a local sub-table merges into the
//!   referenced one unless it names another plugin `type` (then it replaces it whole).
//! - The referenced table's own references are followed; a cycle is refused.
//!
//! Errors about a key that came from another file are located in that file and say where it
//! was referenced from ([`Sources::error`]).

use crate::error::InputError;
use crate::load::text_of;
use crate::locate::{Format, Locator, Seg, join, split_path};
use crate::schema::quoted;
use std::path::{Path, PathBuf};

/// The key of a table that takes its keys from another table.
pub const FROM_KEY: &str = "from";

/// References are followed at most this deep (a chain longer than any sensible stage library;
/// cycles are caught before, this only bounds the recursion).
const MAX_DEPTH: usize = 32;

/// The locator of a composed stage: the including file's own, and one per referenced table.
pub struct Sources {
    local: Locator,
    refs: Vec<Reference>,
}

/// One table taken by reference.
struct Reference {
    /// Its path in the composed tree (`axis[1]`).
    prefix: String,
    /// Its path in the referenced file (`axis[0]`).
    remote_prefix: String,
    /// The referenced file's locator (with its own references).
    target: Sources,
    /// Where the `from` key is: `stages/u781-xy.toml:18:8`.
    via: String,
}

/// `inner` is `outer` or a key below it.
fn under(inner: &str, outer: &str) -> bool {
    outer.is_empty()
        || inner
            .strip_prefix(outer)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
}

impl Sources {
    /// A stage with no references (yet): only its own text.
    pub fn new(local: Locator) -> Self {
        Self {
            local,
            refs: Vec::new(),
        }
    }

    /// The including file's own locator.
    pub fn local(&self) -> &Locator {
        &self.local
    }

    /// The files references were taken from (display names, each once, in the order met).
    pub fn referenced_files(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.refs {
            for f in std::iter::once(r.target.local.file().to_string())
                .chain(r.target.referenced_files())
            {
                if !out.contains(&f) {
                    out.push(f);
                }
            }
        }
        out
    }

    /// The error about key `path` of the composed stage (see [`Locator::error`]): in this
    /// file if the key (or, for an unknown field, the field) is written here, else in the
    /// file its table was referenced from, with that reference named.
    pub fn error(&self, path: &str, message: &str) -> InputError {
        let target = self
            .local
            .completed_path(path, message)
            .unwrap_or_else(|| path.to_string());
        if self.local.has_key(&target) {
            return self.local.error(path, message);
        }
        let reference = self
            .refs
            .iter()
            .filter(|r| under(&target, &r.prefix) || under(path, &r.prefix))
            .max_by_key(|r| r.prefix.len());
        match reference {
            Some(r) => {
                let remote = format!("{}{}", r.remote_prefix, &path[r.prefix.len()..]);
                let mut e = r.target.error(&remote, message);
                if let Some(rest) = e.key.strip_prefix(&r.remote_prefix) {
                    e.key = format!("{}{rest}", r.prefix);
                }
                e.referenced_from.push(r.via.clone());
                e
            }
            None => self.local.error(path, message),
        }
    }
}

/// What a resolution needs to know about the file being read.
struct FileCtx<'a> {
    /// The file as found on disk (canonical), for cycles.
    canonical: PathBuf,
    /// The file's path as given, to resolve references relative to it.
    path: &'a Path,
    /// Its locator.
    locator: &'a Locator,
}

/// Replaces every table with a `from` key in `tree` (the parsed text of `path`, located by
/// `locator`) by the referenced table with its own keys laid over it; returns the composed
/// stage's locator.
pub fn resolve(
    tree: &mut toml::Table,
    path: &Path,
    locator: Locator,
) -> Result<Sources, InputError> {
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    let mut refs = Vec::new();
    {
        let ctx = FileCtx {
            canonical,
            path,
            locator: &locator,
        };
        resolve_table(tree, "", &ctx, &mut Vec::new(), &mut refs)?;
    }
    Ok(Sources {
        local: locator,
        refs,
    })
}

/// One step of a chain of references: a file and a table's path in it.
#[derive(Clone, PartialEq)]
struct Link {
    canonical: PathBuf,
    path: String,
    shown: String,
}

fn resolve_table(
    table: &mut toml::Table,
    path: &str,
    ctx: &FileCtx<'_>,
    chain: &mut Vec<Link>,
    refs: &mut Vec<Reference>,
) -> Result<(), InputError> {
    for (key, value) in table.iter_mut() {
        let here = join(path, key);
        match value {
            toml::Value::Table(t) => resolve_table(t, &here, ctx, chain, refs)?,
            toml::Value::Array(a) => {
                for (i, element) in a.iter_mut().enumerate() {
                    if let toml::Value::Table(t) = element {
                        resolve_table(t, &format!("{here}[{i}]"), ctx, chain, refs)?;
                    }
                }
            }
            _ => {}
        }
    }
    let Some(spec) = table.remove(FROM_KEY) else {
        return Ok(());
    };
    let from_key = join(path, FROM_KEY);
    let at_from = |message: String| ctx.locator.error(&from_key, &message);
    let spec = spec.as_str().ok_or_else(|| {
        at_from("expected a string `FILE#PATH` (e.g. \"piline-single-axis.toml#x\")".into())
    })?;
    let (file_part, fragment) = spec.split_once('#').ok_or_else(|| {
        at_from(format!(
            "`{spec}` names no table: write FILE#PATH (e.g. \"piline-single-axis.toml#x\")"
        ))
    })?;
    let target_path = if file_part.is_empty() {
        ctx.path.to_path_buf()
    } else {
        ctx.path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(file_part)
    };
    let shown_file = target_path.display().to_string();
    let bytes =
        resodrive_core::input::read_limited(&target_path, resodrive_core::input::MAX_INPUT_BYTES)
            .map_err(|e| at_from(format!("cannot read {shown_file}: {e}")))?;
    let canonical = target_path
        .canonicalize()
        .unwrap_or_else(|_| target_path.clone());
    let (line, column) = ctx.locator.position_of(&from_key).unwrap_or((1, 1));
    let via = format!("{}:{line}:{column}", ctx.locator.file());
    let with_via = |mut e: InputError| {
        e.referenced_from.push(via.clone());
        e
    };
    let text = text_of(bytes, &shown_file).map_err(with_via)?;
    let locator = Locator::new(&text, &shown_file, Format::sniff(&text));
    let target_tree: toml::Table = match Format::sniff(&text) {
        Format::Json => serde_json::from_str(&text).map_err(|e| {
            with_via(InputError::new(&shown_file, e.to_string()).at(e.line(), e.column()))
        })?,
        Format::Toml => toml::from_str(&text).map_err(|e| with_via(locator.toml_error(&e)))?,
    };
    let remote_prefix = fragment_path(&target_tree, fragment)
        .map_err(|(m, allowed)| at_from(format!("{m} in {shown_file}")).allowed(allowed))?;
    let mut referenced = table_at(&target_tree, &remote_prefix).ok_or_else(|| {
        at_from(format!(
            "{shown_file} has no table `{fragment}` (a reference cannot pass through \
             another referenced table: name that one's own file)"
        ))
    })?;
    let here = Link {
        canonical: ctx.canonical.clone(),
        path: path.to_string(),
        shown: format!("{}#{path}", ctx.locator.file()),
    };
    let there = Link {
        canonical: canonical.clone(),
        path: remote_prefix.clone(),
        shown: format!("{shown_file}#{remote_prefix}"),
    };
    // A table met again on the chain, or reached from below itself, is a cycle.
    let cycles = |l: &Link| {
        (l.canonical == there.canonical && (under(&l.path, &there.path)))
            || (l.canonical == here.canonical && l.path == here.path)
    };
    if chain.iter().any(cycles) || (here.canonical == there.canonical && under(path, &there.path)) {
        let mut shown: Vec<&str> = chain.iter().map(|l| l.shown.as_str()).collect();
        shown.push(&here.shown);
        shown.push(&there.shown);
        return Err(at_from(format!("reference cycle: {}", shown.join(" → "))));
    }
    if chain.len() >= MAX_DEPTH {
        return Err(at_from(format!(
            "references nested deeper than {MAX_DEPTH} tables"
        )));
    }
    chain.push(here);
    let mut sub_refs = Vec::new();
    {
        let sub = FileCtx {
            canonical,
            path: &target_path,
            locator: &locator,
        };
        resolve_table(&mut referenced, &remote_prefix, &sub, chain, &mut sub_refs)
            .map_err(with_via)?;
    }
    chain.pop();
    let local = std::mem::replace(table, referenced);
    overlay(table, local);
    refs.push(Reference {
        prefix: path.to_string(),
        remote_prefix,
        target: Sources {
            local: locator,
            refs: sub_refs,
        },
        via,
    });
    Ok(())
}

/// Lays `local`'s keys over `base`: a sub-table merges into the base's one of the same
/// plugin `type` (or with no `type`), anything else replaces.
fn overlay(base: &mut toml::Table, local: toml::Table) {
    for (key, value) in local {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(l))
                if l.get("type").is_none_or(|t| b.get("type") == Some(t)) =>
            {
                overlay(b, l);
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The canonical key path (`axis[0].motor`) of a reference's PATH (`x.motor`, `axis[0]`,
/// `payload`) in `tree`; else the message and the allowed first segments.
fn fragment_path(tree: &toml::Table, fragment: &str) -> Result<String, (String, Vec<String>)> {
    let axis_names = crate::overrides::axis_names(tree);
    if fragment.is_empty() {
        return Ok(String::new());
    }
    let (first, rest) = match fragment.split_once('.') {
        Some((f, r)) => (f, Some(r)),
        None => (fragment, None),
    };
    let head = if let Some(i) = axis_names.iter().position(|n| n == first) {
        format!("axis[{i}]")
    } else if first.starts_with("axis[") || tree.get(first).is_some_and(|v| v.is_table()) {
        first.to_string()
    } else {
        let tables = tree
            .iter()
            .filter(|(_, v)| v.is_table())
            .map(|(k, _)| k.clone());
        let allowed: Vec<String> = axis_names.iter().cloned().chain(tables).collect();
        return Err((
            format!(
                "no axis or table `{first}` (axes: {})",
                quoted(&axis_names.iter().map(String::as_str).collect::<Vec<_>>())
            ),
            allowed,
        ));
    };
    Ok(match rest {
        Some(r) => format!("{head}.{r}"),
        None => head,
    })
}

/// A copy of the table at `path` in `tree` (the whole tree for the empty path).
fn table_at(tree: &toml::Table, path: &str) -> Option<toml::Table> {
    if path.is_empty() {
        return Some(tree.clone());
    }
    let mut segments = split_path(path).into_iter();
    let mut value = match segments.next()? {
        Seg::Key(k) => tree.get(k)?,
        Seg::Index(_) => return None,
    };
    for seg in segments {
        value = match (value, seg) {
            (toml::Value::Table(t), Seg::Key(k)) => t.get(k)?,
            (toml::Value::Array(a), Seg::Index(i)) => a.get(i)?,
            _ => return None,
        };
    }
    value.as_table().cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).expect("toml")
    }

    #[test]
    fn local_keys_override_and_other_types_replace() {
        let mut base =
            table("a = 1\n[m]\ntype = \"p\"\nx = 1\ny = 2\n[f]\ntype = \"lugre\"\nsigma0 = 1\n");
        let local = table("a = 2\n[m]\ny = 3\n[f]\ntype = \"coulomb\"\nmu = 0.3\n");
        overlay(&mut base, local);
        assert_eq!(
            base,
            table("a = 2\n[m]\ntype = \"p\"\nx = 1\ny = 3\n[f]\ntype = \"coulomb\"\nmu = 0.3\n")
        );
    }

    #[test]
    fn fragments_name_axes_by_name_or_index() {
        let tree = table("[[axis]]\nname = \"x\"\n[[axis]]\nname = \"y\"\n[payload]\nm = 1\n");
        assert_eq!(fragment_path(&tree, "y").unwrap(), "axis[1]");
        assert_eq!(fragment_path(&tree, "x.motor").unwrap(), "axis[0].motor");
        assert_eq!(
            fragment_path(&tree, "axis[1].drive").unwrap(),
            "axis[1].drive"
        );
        assert_eq!(fragment_path(&tree, "payload").unwrap(), "payload");
        let (message, allowed) = fragment_path(&tree, "z").unwrap_err();
        assert!(message.contains("`z`"), "{message}");
        assert_eq!(allowed, ["x", "y", "payload"]);
    }
}
