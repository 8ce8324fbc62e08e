//! `resodrive recover F.partial`: a valid MCAP from a killed run's temporary.

use super::records::Staged;
use crate::outln;
use resodrive::core::Error;
use resodrive::record::recover_mcap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Arguments of `resodrive recover`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The MCAP a killed run left (`run.mcap.Xy12Ab.partial`), or any truncated MCAP.
    pub partial: PathBuf,
    /// Where to write the recovered file; default: the name without `.partial` and the
    /// temporary's random part (`run.mcap`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output file (a regular file only).
    #[arg(long)]
    pub force: bool,
}

/// `run.mcap.Xy12Ab.partial` → `run.mcap`; `x.partial` → `x`; anything else → `<name>.recovered.mcap`.
pub fn default_output(partial: &Path) -> PathBuf {
    let name = partial
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = match name.strip_suffix(".partial") {
        Some(stem) => match stem.rsplit_once('.') {
            // The six random characters of a temporary made by `run`.
            Some((base, token))
                if !base.is_empty()
                    && token.len() == 6
                    && token.chars().all(|c| c.is_ascii_alphanumeric()) =>
            {
                base.to_string()
            }
            _ => stem.to_string(),
        },
        None => format!("{name}.recovered.mcap"),
    };
    partial.with_file_name(stem)
}

/// Runs `resodrive recover`.
pub fn run(args: Args) -> Result<(), Error> {
    let input = std::fs::File::open(&args.partial)
        .map_err(|e| Error::Input(format!("{}: {e}", args.partial.display())))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_output(&args.partial));
    let mut staged = Staged::check(&out, "--out", args.force)?;
    let file = BufWriter::with_capacity(1 << 20, staged.create()?);
    let library = format!(
        "resodrive {} recover (mcap-rust)",
        env!("CARGO_PKG_VERSION")
    );
    let reader = std::io::BufReader::with_capacity(1 << 20, input);
    let (file, report) = recover_mcap(reader, file, &library).map_err(|e| match e {
        resodrive::record::RecordError::Config(message) => {
            Error::Input(format!("{}: {message}", args.partial.display()))
        }
        other => staged.io_error(other),
    })?;
    let file = file.into_inner().map_err(|e| staged.io_error(e.error()))?;
    file.sync_data().map_err(|e| staged.io_error(e))?;
    let path = staged.commit()?;
    outln!(
        "{}: {} complete chunks, {} messages, {} metadata records; {}",
        path.display(),
        report.chunks,
        report.messages,
        report.metadata,
        match (&report.stopped_because, report.complete) {
            (_, true) => "the input was complete".to_string(),
            (Some(why), false) => format!("dropped {} bytes ({why})", report.dropped_bytes),
            (None, false) => format!(
                "dropped {} bytes (no data end: the file was cut between records)",
                report.dropped_bytes
            ),
        }
    )?;
    Ok(())
}
