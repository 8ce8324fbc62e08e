//! Pieces several subcommands share: loading a stage with overrides, progress bars, JSON.

use resodrive::core::Error;
use resodrive::sim::stage::{LoadedStage, StageSource};
use std::io::IsTerminal;
use std::path::Path;

/// Loads `path` with `--set` overrides; `--drive T` is `--set <axis>.drive.type=T` on every axis.
pub fn load(path: &Path, sets: &[String], drive: Option<&str>) -> Result<LoadedStage, Error> {
    let source = StageSource::read(path)?;
    let mut overrides = sets.to_vec();
    if let Some(drive) = drive {
        // The axis names of the stage as written (without overrides) expand `--drive`.
        for axis in &source.load(&[])?.config.axes {
            overrides.push(format!("{}.drive.type={drive}", axis.name));
        }
    }
    Ok(source.load(&overrides)?)
}

/// The name standard output goes by in errors ([`write_stdout`]).
pub const STDOUT: &str = "standard output";

/// Writes `text` to standard output: the one way every command prints. A write error is
/// `Error::Io` on [`STDOUT`]: a closed pipe (`| head`, `| grep -q`) is told apart by
/// [`is_broken_pipe`] and ends the process quietly; any other (`> /dev/full`) exits 1.
pub fn write_stdout(text: &str) -> Result<(), Error> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|source| Error::Io {
            path: STDOUT.into(),
            source,
        })
}

/// Whether `e` is a write to a closed pipe on standard output.
pub fn is_broken_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { path, source }
        if path == STDOUT && source.kind() == std::io::ErrorKind::BrokenPipe)
}

/// `println!` through [`write_stdout`]: `outln!("{x}")?`.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cmd::common::write_stdout(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// Prints `value` as pretty JSON on standard output.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Run(e.to_string()))?;
    write_stdout(&format!("{text}\n"))
}

/// The process's peak resident memory [MB of 2^20 bytes], from the kernel's high-water mark
/// (`VmHWM` in `/proc/self/status`); `None` where there is no procfs.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib / 1024.0)
}

/// A progress bar on a terminal (standard error), nothing when piped.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    /// A bar over `total` units labelled `what`, shown only if standard error is a terminal.
    pub fn new(total: u64, what: &str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
                    .expect("static template")
                    .progress_chars("=> "),
            );
            bar.set_message(what.to_string());
            bar
        });
        Self { bar }
    }

    /// Sets the position.
    pub fn set(&self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
