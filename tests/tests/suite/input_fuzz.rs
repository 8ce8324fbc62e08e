//! Mutated presets through the command line: whatever a user's editor leaves in a stage file,
//! `resodrive check` and a 10 ms `resodrive run` end with a message and a documented exit
//! status, never a panic (101), an abort (134) or a hang.
//!
//! Each case copies the presets into a fresh directory (a stage may name another by a relative
//! path), applies one mutation to one of them — a key deleted or doubled, a value replaced by
//! a wrong type, a negative, zero, NaN, ±inf, 1e308, a subnormal or a huge integer, the file
//! truncated at any byte, bytes (invalid UTF-8 among them) inserted, an unknown plugin type,
//! a cycle of parents — and asserts:
//! - `check` exits 0 or 2, `run` 0, 1 (a failed run) or 2, each within a time limit;
//! - every exit 2 names the mutant file with line:column, and, when the file is still valid
//!   TOML (the error is about a value, not the syntax), a key path;
//! - every exit-0 `run --json` has no `null` (a NaN or infinity serde could not write)
//!   beyond the figures that are `null` when absent.
use crate::common::{binary, workspace_root};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The presets mutated, in `stages/`.
const PRESETS: &[&str] = &[
    "piline-single-axis.toml",
    "u781-xy.toml",
    "xyz-stack.toml",
    "rotary-stage.toml",
    "inertia-linear.toml",
];

/// Replacement values: wrong types, out-of-range and non-finite numbers, unicode.
const VALUES: &[&str] = &[
    "\"1000\"",
    "-1.0",
    "0",
    "0.0",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "5e-324",
    "1e-310",
    "99999999999999999999",
    "4294967295",
    "18446744073709551615",
    "-9223372036854775808",
    "true",
    "[1.0, 2.0]",
    "{ q = 1.0 }",
    "\"ünïcødé ☃\"",
    "\"\"",
    "1e30",
    "1e12",
];

/// One edit of a stage file's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Remove the k-th `key = value` line (k modulo their number).
    DeleteKey(usize),
    /// Write the k-th key line twice.
    DuplicateKey(usize),
    /// Replace the value of the k-th key line with `VALUES[v]`.
    SetValue(usize, usize),
    /// Cut the file at byte b (modulo its length), perhaps inside a UTF-8 sequence.
    Truncate(usize),
    /// Insert raw bytes at byte b.
    InsertBytes(usize, Vec<u8>),
    /// Replace the k-th `type = "…"` with a plugin nobody registered.
    UnknownType(usize),
    /// Point the first axis' parent at the last axis (itself on a one-axis stage).
    ParentCycle,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let bytes = prop::collection::vec(
        prop_oneof![
            Just(0xffu8),
            Just(0xc3u8),
            Just(0x00u8),
            Just(b'"'),
            Just(b'['),
            Just(b'='),
            Just(b'\n'),
            any::<u8>(),
        ],
        1..6,
    );
    prop_oneof![
        2 => any::<usize>().prop_map(Mutation::DeleteKey),
        1 => any::<usize>().prop_map(Mutation::DuplicateKey),
        6 => (any::<usize>(), 0..VALUES.len()).prop_map(|(k, v)| Mutation::SetValue(k, v)),
        2 => any::<usize>().prop_map(Mutation::Truncate),
        1 => (any::<usize>(), bytes).prop_map(|(b, x)| Mutation::InsertBytes(b, x)),
        1 => any::<usize>().prop_map(Mutation::UnknownType),
        1 => Just(Mutation::ParentCycle),
    ]
}

/// Whether a line is `key = value` (not a comment, a table header or a continuation).
fn is_key_line(line: &str) -> bool {
    let t = line.trim_start();
    let Some(eq) = t.find('=') else {
        return false;
    };
    let key = t[..eq].trim();
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' || c == '"')
}

/// Applies `m` to `text` (bytes, since the result need not be UTF-8).
fn apply(text: &str, m: &Mutation) -> Vec<u8> {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let keys: Vec<usize> = (0..lines.len())
        .filter(|&i| is_key_line(lines[i]))
        .collect();
    let join = |lines: &[String]| lines.concat().into_bytes();
    let mut owned: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match m {
        Mutation::DeleteKey(k) => {
            owned.remove(keys[k % keys.len()]);
            join(&owned)
        }
        Mutation::DuplicateKey(k) => {
            let i = keys[k % keys.len()];
            owned.insert(i, owned[i].clone());
            join(&owned)
        }
        Mutation::SetValue(k, v) => {
            let i = keys[k % keys.len()];
            let line = &lines[i];
            let eq = line.find('=').expect("a key line has '='");
            // Keep a trailing comment (none of the presets' strings holds a '#').
            let rest = &line[eq + 1..];
            let comment = rest.find('#').map_or("\n", |c| &rest[c..]);
            owned[i] = format!("{}= {} {}", &line[..eq], VALUES[*v], comment.trim_start());
            if !owned[i].ends_with('\n') {
                owned[i].push('\n');
            }
            join(&owned)
        }
        Mutation::Truncate(b) => {
            let bytes = text.as_bytes();
            bytes[..b % bytes.len()].to_vec()
        }
        Mutation::InsertBytes(b, x) => {
            let mut bytes = text.as_bytes().to_vec();
            let at = b % bytes.len();
            bytes.splice(at..at, x.iter().copied());
            bytes
        }
        Mutation::UnknownType(k) => {
            let types: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].trim_start().starts_with("type ="))
                .collect();
            if let Some(&i) = types.get(k % types.len().max(1)) {
                owned[i] = "type = \"no_such_plugin\"\n".to_string();
            }
            join(&owned)
        }
        Mutation::ParentCycle => {
            let names: Vec<String> = lines
                .iter()
                .filter_map(|l| {
                    let t = l.trim_start();
                    t.strip_prefix("name = \"")
                        .and_then(|r| r.split('"').next())
                        .map(str::to_string)
                })
                .collect();
            if let (Some(last), Some(i)) = (
                names.last(),
                (0..lines.len()).find(|&i| lines[i].trim_start().starts_with("parent =")),
            ) {
                owned[i] = format!("parent = \"{last}\"\n");
            }
            join(&owned)
        }
    }
}

/// The outcome of one command: exit code (None: killed by a signal) and standard error.
struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs `resodrive ARGS` in `dir`, killing it after `limit`.
fn run_limited(dir: &Path, args: &[&str], limit: Duration) -> Outcome {
    let out_path = dir.join("stdout.txt");
    let err_path = dir.join("stderr.txt");
    let mut child = Command::new(binary())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("run resodrive");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for resodrive") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("resodrive {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    Outcome {
        code: status.code(),
        stdout: read(&out_path),
        stderr: read(&err_path),
    }
}

/// A directory holding a copy of every preset.
fn fresh_copy() -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "resodrive-fuzz-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).expect("fuzz dir");
    for name in PRESETS {
        std::fs::copy(workspace_root().join("stages").join(name), dir.join(name))
            .expect("copy preset");
    }
    dir
}

/// Whether standard error names `file` with a line and a column (`file:12:5`).
fn names_file_line_column(stderr: &str, file: &str) -> bool {
    stderr.match_indices(file).any(|(at, _)| {
        let rest = &stderr[at + file.len()..];
        let mut parts = rest.splitn(3, ':');
        parts.next() == Some("")
            && parts
                .next()
                .is_some_and(|l| !l.is_empty() && l.chars().all(|c| c.is_ascii_digit()))
            && parts.next().is_some_and(|r| {
                let col: String = r.chars().take_while(|c| c.is_ascii_digit()).collect();
                !col.is_empty()
            })
    })
}

/// Whether standard error carries a key path after a location: `F.toml:L:C: key.path…: …`,
/// where F is the mutant or, for an error inside a table taken by reference, the file the
/// table came from (the message then names the mutant after "referenced from").
fn names_key_path(stderr: &str, file: &str) -> bool {
    stderr.contains(file)
        && stderr.lines().any(|line| {
            let Some(at) = line.find(".toml:") else {
                return false;
            };
            // Skip `F.toml:L:C: ` to the key.
            let rest = &line[at + ".toml".len()..];
            let after: Vec<&str> = rest.splitn(4, ':').collect();
            after.len() == 4 && {
                let key = after[3].trim_start().split(':').next().unwrap_or("");
                !key.is_empty()
                    && !key.contains(' ')
                    && key
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_.[]-\"".contains(c))
            }
        })
}

/// Figures of `run --json` that are `null` by design when absent (no spectral peak, no
/// stick-slip).
const OPTIONAL: &[&str] = &["dominant_rad_s", "stick_slip_rad_s"];

/// The path of a `null` in a JSON value (what serde writes for NaN or ±inf), outside the
/// optional figures.
fn holds_null(v: &serde_json::Value) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(String::new()),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| holds_null(x).map(|p| format!("[{i}]{p}"))),
        serde_json::Value::Object(o) => o
            .iter()
            .filter(|(k, x)| !(x.is_null() && OPTIONAL.contains(&k.as_str())))
            .find_map(|(k, x)| holds_null(x).map(|p| format!(".{k}{p}"))),
        _ => None,
    }
}

/// Checks one mutant of `preset`; returns the two exit codes.
fn check_mutant(preset: &str, m: &Mutation) -> (Option<i32>, Option<i32>) {
    let dir = fresh_copy();
    let text = std::fs::read_to_string(dir.join(preset)).expect("read preset");
    let bytes = apply(&text, m);
    let file = format!("mutant-{preset}");
    std::fs::write(dir.join(&file), &bytes).expect("write mutant");
    let still_toml = std::str::from_utf8(&bytes)
        .ok()
        .is_some_and(|s| s.parse::<toml::Table>().is_ok());
    let limit = Duration::from_secs(60);
    let check = run_limited(&dir, &["check", &file], limit);
    let run = run_limited(
        &dir,
        &[
            "run",
            &file,
            "--duration-s",
            "0.01",
            "--settle-s",
            "0",
            "--json",
        ],
        limit,
    );
    for (what, out, allowed) in [
        ("check", &check, &[0, 2][..]),
        ("run", &run, &[0, 1, 2][..]),
    ] {
        assert!(
            out.code.is_some_and(|c| allowed.contains(&c)),
            "{what} of {preset} after {m:?} exited {:?}, allowed {allowed:?}:\n{}",
            out.code,
            out.stderr
        );
        if out.code == Some(2) {
            assert!(
                names_file_line_column(&out.stderr, &file),
                "{what} of {preset} after {m:?}: exit 2 without {file}:line:column:\n{}",
                out.stderr
            );
            if still_toml {
                assert!(
                    names_key_path(&out.stderr, &file),
                    "{what} of {preset} after {m:?}: exit 2 without a key path:\n{}",
                    out.stderr
                );
            }
        }
    }
    if run.code == Some(0) {
        let json: serde_json::Value = serde_json::from_str(&run.stdout)
            .unwrap_or_else(|e| panic!("run of {preset} after {m:?}: not JSON ({e})"));
        if let Some(path) = holds_null(&json) {
            panic!("run of {preset} after {m:?}: {path} is null (a non-finite result)");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    (check.code, run.code)
}

/// The mutations take every path: some cases are refused, some still run.
#[test]
fn mutations_reach_both_outcomes() {
    let text =
        std::fs::read_to_string(workspace_root().join("stages/piline-single-axis.toml")).unwrap();
    let refused = check_mutant("piline-single-axis.toml", &Mutation::ParentCycle);
    assert_eq!(refused.0, Some(2), "a parent cycle is refused by check");
    let kept = check_mutant(
        "piline-single-axis.toml",
        &Mutation::Truncate(text.len() - 1),
    );
    // Truncating at len − 1 drops only the final newline: still a valid stage.
    assert_eq!(kept, (Some(0), Some(0)));
}

macro_rules! fuzz_preset {
    ($name:ident, $preset:expr, $cases:expr) => {
        proptest! {
            #![proptest_config(ProptestConfig {
                cases: $cases,
                failure_persistence: None,
                ..ProptestConfig::default()
            })]
            #[test]
            fn $name(m in mutation()) {
                check_mutant($preset, &m);
            }
        }
    };
}

// 2 100 cases in all, most on the presets users start from.
fuzz_preset!(piline_single_axis, "piline-single-axis.toml", 700);
fuzz_preset!(u781_xy, "u781-xy.toml", 500);
fuzz_preset!(xyz_stack, "xyz-stack.toml", 300);
fuzz_preset!(rotary_stage, "rotary-stage.toml", 300);
fuzz_preset!(inertia_linear, "inertia-linear.toml", 300);
