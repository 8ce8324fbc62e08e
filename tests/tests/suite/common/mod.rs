//! Shared helpers of the axis, CLI and plugin tests: paths of the workspace, the stage
//! files, and the `resodrive` binary (built on first use with the test's own profile).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::SystemTime;

/// Plugins that modules of this test binary register for their own use (`perf_dispatch`'s
/// `test_no_shortcut` law): in the binary's registry, not resodrive's.
pub const TEST_PLUGINS: &[&str] = &["test_no_shortcut"];

/// The per-axis columns of the servo-rate CSV record (the records' contract), each named once
/// per axis (`x.position_m` on a multi-axis stage).
pub const AXIS_CSV_COLUMNS: &[&str] = &[
    "command_m",
    "command_velocity_m_s",
    "position_m",
    "encoder_m",
    "error_m",
    "velocity_m_s",
    "effort",
    "tone0_amplitude_n",
    "tone0_frequency_hz",
    "electrode",
    "normal_load_n",
    "friction_n",
    "guide_friction_n",
    "vibrator_angle_rad",
    "vibrator_tip_velocity_m_s",
];

/// The numbers every axis of `run --json`'s `axes` reports.
pub const AXIS_SUMMARY_NUMBERS: &[&str] = &[
    "max_abs_error_nm",
    "rms_error_nm",
    "mean_velocity_mm_s",
    "velocity_ripple",
    "noise_level_db",
];

/// The workspace root (the parent of this crate's directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `stages/piline-single-axis.toml`: the one-axis PILine stage.
pub fn piline_stage() -> PathBuf {
    workspace_root().join("stages/piline-single-axis.toml")
}

/// A file in `tests/data/`.
pub fn data_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

/// The `resodrive` binary of this build's profile: `target/<profile>/resodrive`, found from
/// this test executable (`target/<profile>/deps/<test>-<hash>`).
///
/// `env!("CARGO_BIN_EXE_…")` only exists for binaries of the test's own package, and the
/// binary lives in the `resodrive` package. When it is missing or older than a source file
/// of the workspace (`crates/`, `plugins/`, the manifests, the lock file), the first call
/// runs `cargo build -p resodrive --profile <profile>` into the same target directory.
/// After `cargo test --workspace` the binary is fresh and nothing is built (building it
/// alone would resolve features for `resodrive` only and rebuild it needlessly).
pub fn binary() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("path of the test executable");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>/deps/<test>")
            .to_path_buf();
        let target_dir = profile_dir
            .parent()
            .expect("target/<profile>")
            .to_path_buf();
        let profile = match profile_dir.file_name().and_then(|n| n.to_str()) {
            Some("debug") => "dev".to_string(),
            Some(name) => name.to_string(),
            None => panic!("cannot tell the profile from {}", profile_dir.display()),
        };
        let bin = profile_dir.join(format!("resodrive{}", std::env::consts::EXE_SUFFIX));
        if modified(&bin).is_some_and(|built| built >= newest_source()) {
            return bin;
        }
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args([
                "build",
                "--quiet",
                "-p",
                "resodrive",
                "--profile",
                &profile,
                "--manifest-path",
            ])
            .arg(workspace_root().join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", &target_dir)
            .status()
            .expect("run cargo build -p resodrive");
        assert!(
            status.success(),
            "cargo build -p resodrive --profile {profile} failed"
        );
        assert!(bin.is_file(), "{} missing after the build", bin.display());
        bin
    })
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// The newest modification time of the files the binary is built from.
fn newest_source() -> SystemTime {
    fn walk(dir: &Path, newest: &mut SystemTime) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, newest);
            } else if let Some(t) = modified(&path) {
                *newest = (*newest).max(t);
            }
        }
    }
    let root = workspace_root();
    let mut newest = SystemTime::UNIX_EPOCH;
    for file in ["Cargo.toml", "Cargo.lock"] {
        if let Some(t) = modified(&root.join(file)) {
            newest = newest.max(t);
        }
    }
    for dir in ["crates", "plugins"] {
        walk(&root.join(dir), &mut newest);
    }
    newest
}

/// Runs `resodrive ARGS…` from the workspace root, standard input closed.
pub fn resodrive<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    run_in(&workspace_root(), args)
}

/// Runs `resodrive check STAGE` from the workspace root.
pub fn check(stage: &Path) -> Output {
    resodrive([std::ffi::OsStr::new("check"), stage.as_os_str()])
}

/// Runs `resodrive COMMAND STAGE --set S…` (one `--set` for each of `sets`) from the
/// workspace root.
pub fn resodrive_with_sets(command: &str, stage: &Path, sets: &[&str]) -> Output {
    let mut args: Vec<&std::ffi::OsStr> = vec![command.as_ref(), stage.as_os_str()];
    for set in sets {
        args.push("--set".as_ref());
        args.push(set.as_ref());
    }
    resodrive(args)
}

/// Runs `resodrive ARGS…` in `cwd`, standard input closed.
pub fn resodrive_in(cwd: &Path, args: &[&str]) -> Output {
    run_in(cwd, args)
}

fn run_in<I, S>(cwd: &Path, args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(binary())
        .args(args)
        .current_dir(cwd)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run resodrive")
}

/// Polls `done` every 5 ms until it holds while `child` runs; panics if `child` ends first
/// or `limit` passes, naming `what` was awaited.
pub fn poll_until(
    child: &mut std::process::Child,
    limit: std::time::Duration,
    what: &str,
    mut done: impl FnMut() -> bool,
) {
    let start = std::time::Instant::now();
    while !done() {
        if let Some(status) = child.try_wait().expect("try_wait") {
            panic!("resodrive ended ({status}) before {what}");
        }
        assert!(start.elapsed() < limit, "not {what} within {limit:?}");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// A fresh, empty scratch directory `<group>/<pid>-<name>` under Cargo's target tmp dir
/// (emptied if an earlier run of this process id left it).
pub fn scratch_dir(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(format!("{}-{name}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("clear scratch dir");
    }
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Standard output as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The standard error of a command that had to refuse its input (exit status 2); `what`
/// (the case) begins the failure message otherwise.
pub fn refused(out: &Output, what: impl std::fmt::Display) -> String {
    let stderr = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
    stderr
}

/// Runs `resodrive ARGS…`, asserts exit status 0 and parses standard output as JSON.
pub fn resodrive_json<I, S>(args: I) -> serde_json::Value
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = resodrive(args);
    assert!(
        out.status.success(),
        "resodrive failed ({:?}): {}",
        out.status.code(),
        stderr(&out)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", stdout(&out)))
}

/// The Python interpreter the tests run: `RESODRIVE_PYTHON` (set by `tools/test` to its venv,
/// which holds the pinned packages of `tools/requirements-test.txt`), else `python3`.
pub fn python() -> Command {
    Command::new(std::env::var_os("RESODRIVE_PYTHON").unwrap_or_else(|| "python3".into()))
}

/// `tests/python/read_mcap.py MCAP WAV`: the official Python `mcap` reader's and Python's
/// `wave` module's view of the two files, as JSON. Missing python3 or `mcap` (the script's
/// exit status 3) fails the test, never skips it.
pub fn read_with_python(mcap: &Path, wav: &Path) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/read_mcap.py");
    let output = match python().arg(&script).arg(mcap).arg(wav).output() {
        Ok(output) => output,
        Err(e) => panic!(
            "cannot run python3 ({e}): this test needs python3 with the `mcap` package \
             (`tools/test` installs it in a local venv)"
        ),
    };
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.code() != Some(3),
        "the Python `mcap` module is missing: run the tests with `tools/test`, which installs \
         it in a local venv. python said: {stderr}"
    );
    assert!(
        output.status.success(),
        "read_mcap.py failed ({}): {stderr}",
        output.status
    );
    serde_json::from_slice(&output.stdout).expect("read_mcap.py prints JSON")
}

/// The messages of all topics in [`read_with_python`]'s `topics` (each `{"count": n, …}`).
pub fn python_message_total(topics: &serde_json::Value) -> u64 {
    topics
        .as_object()
        .expect("topics")
        .values()
        .filter_map(|t| t["count"].as_u64())
        .sum()
}

/// The summary section of a closed MCAP file; panics if it does not parse or is missing.
pub fn mcap_summary(bytes: &[u8]) -> resodrive::record::mcap::Summary {
    resodrive::record::mcap::Summary::read(bytes)
        .expect("summary parses")
        .expect("a closed MCAP file has a summary")
}

/// The stage file `path` loaded with `overrides` (`--set` form), as JSON.
pub fn stage_json(path: &Path, overrides: &[String]) -> serde_json::Value {
    let loaded = resodrive::sim::stage::load_stage(path, overrides).expect("loads");
    serde_json::to_value(&loaded.config).expect("serializes")
}
