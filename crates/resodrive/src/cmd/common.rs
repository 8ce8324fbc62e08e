//! Pieces several subcommands share: loading a stage with overrides, progress bars, JSON.

use resodrive::core::Error;
use resodrive::sim::stage::{LoadedStage, load_stage};
use std::io::IsTerminal;
use std::path::Path;

/// Loads `path` with `--set` overrides; `--drive T` is `--set <axis>.drive.type=T` on every axis.
pub fn load(path: &Path, sets: &[String], drive: Option<&str>) -> Result<LoadedStage, Error> {
    let mut overrides = sets.to_vec();
    if let Some(drive) = drive {
        // Read the axis names first (without overrides) to expand `--drive`.
        let plain = load_stage(path, &[])?;
        for axis in &plain.config.axes {
            overrides.push(format!("{}.drive.type={drive}", axis.name));
        }
    }
    Ok(load_stage(path, &overrides)?)
}

/// Prints `value` as pretty JSON on standard output.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Run(e.to_string()))?;
    println!("{text}");
    Ok(())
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
