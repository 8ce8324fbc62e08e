//! Output files of a run (`--mcap`, `--csv`, `--wav`) and of other commands: checked before
//! anything runs, written to a temporary of a unique name beside the target
//! (`run.mcap.Xy12Ab.partial`) and published when closed without replacing a file that
//! appeared meanwhile, so nothing existing is overwritten silently, two runs on one path do
//! not share a temporary, and nothing is left half-written under its name.

use resodrive::core::{AxisFrame, Error, Real, SubstepFrame, TraceSink};
use resodrive::record::{
    AxisLink, BackgroundSink, CsvConfig, CsvSink, FixedLink, JointKind, KinematicChain, McapConfig,
    McapSink, MetricsKind, RunInfo, WavConfig, WavSpool, write_wav_from_spool,
};
use resodrive::sim::stage::{AxisKind, LoadedStage};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::TempPath;

/// An output file: its final path, checked, and the temporary it is written to.
#[derive(Debug)]
pub struct Staged {
    /// Where the file ends up.
    pub path: PathBuf,
    parent: PathBuf,
    /// `path` with its directory canonicalized: two outputs with equal `resolved` are one file.
    resolved: PathBuf,
    flag: &'static str,
    force: bool,
    temp: Option<TempPath>,
}

/// Whether what is at an output path may be replaced: nothing, or (with `force`) a regular
/// file. A directory, a symlink (whatever it names: replacing `/dev/stdout`'s link would
/// break the system) and a device, FIFO or socket are refused even with `force`.
fn refuse_unless_replaceable(path: &Path, flag: &str, force: bool) -> Result<(), Error> {
    let Ok(link) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    // What a symlink names (nothing when dangling).
    let target = std::fs::metadata(path).ok();
    let refuse = |what: String| {
        Err(Error::Input(format!(
            "{flag} {}: is {what}; --force replaces only regular files",
            path.display()
        )))
    };
    if target.as_ref().is_some_and(|m| m.is_dir()) {
        return refuse("a directory".into());
    }
    if link.file_type().is_symlink() {
        return refuse(match &target {
            Some(m) => format!("a symlink to a {}", kind_of(&m.file_type())),
            None => "a dangling symlink".into(),
        });
    }
    if !link.is_file() {
        return refuse(format!("a {}", kind_of(&link.file_type())));
    }
    if !force {
        return Err(Error::Input(format!(
            "{flag} {}: file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

/// "FIFO", "character device", ... for a message.
fn kind_of(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_fifo() {
        "FIFO"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else if t.is_socket() {
        "socket"
    } else if t.is_dir() {
        "directory"
    } else if t.is_file() {
        "regular file"
    } else {
        "special file"
    }
}

impl Staged {
    /// Checks `path`: its directory exists; an existing file only with `force`, and then
    /// only a regular one (never a directory, symlink, device, FIFO or socket).
    /// Bad paths are bad input (exit 2).
    pub fn check(path: &Path, flag: &'static str, force: bool) -> Result<Self, Error> {
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(Error::Input(format!(
                "{flag} {}: directory {} does not exist",
                path.display(),
                parent.display()
            )));
        }
        if path.file_name().is_none() {
            return Err(Error::Input(format!(
                "{flag} {}: names a directory, not a file",
                path.display()
            )));
        }
        refuse_unless_replaceable(path, flag, force)?;
        let file_name = path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        let resolved = parent
            .canonicalize()
            .unwrap_or_else(|_| parent.clone())
            .join(&file_name);
        Ok(Self {
            path: path.to_path_buf(),
            parent,
            resolved,
            flag,
            force,
            temp: None,
        })
    }

    /// Bad input if two outputs name the same file.
    pub fn distinct(outputs: &[Option<&Self>]) -> Result<(), Error> {
        let outputs: Vec<&Self> = outputs.iter().flatten().copied().collect();
        for (i, a) in outputs.iter().enumerate() {
            if let Some(b) = outputs[i + 1..].iter().find(|b| b.resolved == a.resolved) {
                return Err(Error::Input(format!(
                    "{} {} and {} {} name the same file; give each output its own path",
                    a.flag,
                    a.path.display(),
                    b.flag,
                    b.path.display()
                )));
            }
        }
        Ok(())
    }

    /// A new temporary beside the target, `<name>.<6 random characters>.partial`.
    fn new_temp(&self) -> Result<(File, TempPath), Error> {
        use std::os::unix::fs::PermissionsExt;
        let prefix = format!(
            "{}.",
            self.path
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default()
        );
        tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(".partial")
            .rand_bytes(6)
            // What `File::create` gives (0666 less the umask), not tempfile's private 0600.
            .permissions(std::fs::Permissions::from_mode(0o666))
            .tempfile_in(&self.parent)
            .map(|t| t.into_parts())
            .map_err(|e| self.io_error(e))
    }

    /// Creates the temporary and opens it for writing.
    pub fn create(&mut self) -> Result<File, Error> {
        let (file, path) = self.new_temp()?;
        self.temp = Some(path);
        Ok(file)
    }

    /// A write error on this output: names the flag and the file (exit 1). The temporary is
    /// removed when the `Staged` is dropped.
    pub fn io_error(&self, e: impl std::fmt::Display) -> Error {
        Error::Run(format!("{} {}: {e}", self.flag, self.path.display()))
    }

    /// Publishes the finished temporary under its name: without `--force` only if nothing
    /// has appeared there meanwhile (link + unlink, `persist_noclobber`; otherwise the
    /// output is kept under its temporary name and the run fails), with `--force` replacing
    /// a regular file only.
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let temp = self
            .temp
            .take()
            .ok_or_else(|| self.io_error("nothing was written"))?;
        if self.force {
            if let Err(e) = refuse_unless_replaceable(&self.path, self.flag, true) {
                let kept = self.kept_name(temp.keep().ok());
                return Err(Error::Run(format!("{e}; the output is kept as {kept}")));
            }
            temp.persist(&self.path)
                .map_err(|e| self.io_error(e.error))?;
        } else if let Err(e) = temp.persist_noclobber(&self.path) {
            let appeared = e.error.kind() == std::io::ErrorKind::AlreadyExists;
            let kept = self.kept_name(e.path.keep().ok());
            return Err(if appeared {
                Error::Run(format!(
                    "{} {}: a file appeared there while this ran; not replaced (--force would); the output is kept as {kept}",
                    self.flag,
                    self.path.display()
                ))
            } else {
                self.io_error(format!("{}; the output is kept as {kept}", e.error))
            });
        }
        Ok(self.path.clone())
    }

    /// A kept temporary named as the user named the output (`out/run.mcap.Xy12Ab.partial`).
    fn kept_name(&self, kept: Option<PathBuf>) -> String {
        match kept.as_deref().and_then(Path::file_name) {
            Some(name) => self.path.with_file_name(name).display().to_string(),
            None => "(lost)".into(),
        }
    }

    /// Writes `text` to the file the way every output is written (for whole-text outputs
    /// such as the friction laboratory's CSV).
    pub fn write_all(mut self, text: &[u8]) -> Result<PathBuf, Error> {
        let mut file = self.create()?;
        file.write_all(text)
            .and_then(|()| file.sync_data())
            .map_err(|e| self.io_error(e))?;
        self.commit()
    }
}

/// The kinematic chain of a stage for `/tf`: base, each carriage on its parent, the payload.
/// Directions are the ones the rigid stack moves the carriages along (non-orthogonality
/// applied, [`resodrive::sim::stage::StageConfig::travel_direction`]), offsets the
/// carriages' `offset_m`, rotary axes revolute; so `/tf` shows the poses rapier holds.
pub fn chain(stage: &LoadedStage) -> KinematicChain {
    let config = &stage.config;
    let axes = config
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| AxisLink {
            name: a.name.clone(),
            frame_id: format!("{}_carriage", a.name),
            parent_frame_id: if a.parent == "base" {
                "base".into()
            } else {
                format!("{}_carriage", a.parent)
            },
            direction: config.travel_direction(i),
            offset_m: a.offset_m,
            joint: match a.kind {
                AxisKind::Linear => JointKind::Prismatic,
                AxisKind::Rotary => JointKind::Revolute,
            },
            signals: a.motor.signals(),
        })
        .collect();
    let payload = config
        .payload
        .as_ref()
        .zip(config.top_axis())
        .map(|(p, top)| FixedLink {
            frame_id: "payload".into(),
            parent_frame_id: format!("{}_carriage", config.axes[top].name),
            offset_m: p.offset_m,
        });
    KinematicChain {
        axes,
        payload,
        ..KinematicChain::default()
    }
}

/// The sinks of one run, on a writer thread ([`BackgroundSink`]) so that JSON formatting,
/// zstd and I/O stay off the simulation thread; nothing at all (no thread) when no output
/// was asked for.
pub struct Sinks {
    writer: Option<BackgroundSink<Outputs>>,
}

/// The output files: each optional, combined without boxing.
struct Outputs {
    mcap: Option<(McapSink<BufWriter<File>>, Staged)>,
    csv: Option<(CsvSink<File>, Staged)>,
    wav: Option<(WavSpool<BufWriter<File>>, WavConfig, Staged)>,
}

/// What the user asked to record.
pub struct Requests<'a> {
    /// `--mcap F`.
    pub mcap: Option<&'a Path>,
    /// `--csv F`.
    pub csv: Option<&'a Path>,
    /// `--wav F`.
    pub wav: Option<&'a Path>,
    /// `--substep-every N` for MCAP.
    pub substep_every: u32,
    /// `--tf-every N` for MCAP ([`McapConfig::tf_every`]).
    pub tf_every: u32,
    /// `--mcap-zstd-level L` ([`McapConfig::zstd_level`]).
    pub zstd_level: i32,
    /// `--force`.
    pub force: bool,
    /// The document the MCAP's `/resodrive/metrics` will carry (its schema's fields).
    pub metrics: MetricsKind,
}

impl Sinks {
    /// Checks every path first (exit 2 before any file is created), then opens the sinks
    /// on their temporaries.
    pub fn open(req: &Requests<'_>, stage: &LoadedStage, seed: u64) -> Result<Self, Error> {
        let mcap = req
            .mcap
            .map(|p| Staged::check(p, "--mcap", req.force))
            .transpose()?;
        let csv = req
            .csv
            .map(|p| Staged::check(p, "--csv", req.force))
            .transpose()?;
        let wav = req
            .wav
            .map(|p| Staged::check(p, "--wav", req.force))
            .transpose()?;
        Staged::distinct(&[mcap.as_ref(), csv.as_ref(), wav.as_ref()])?;
        let columns: Vec<_> = stage
            .config
            .axes
            .iter()
            .map(|a| (a.name.as_str(), a.motor.signals()))
            .collect();
        let mcap = match mcap {
            Some(mut staged) => {
                let info = RunInfo {
                    stage_toml: stage.self_contained_source(),
                    command_line: command_line(),
                    version: env!("CARGO_PKG_VERSION").to_string(),
                    seed,
                };
                let config = McapConfig {
                    substep_every: req.substep_every,
                    tf_every: req.tf_every,
                    zstd_level: req.zstd_level,
                    metrics: req.metrics,
                    ..McapConfig::default()
                };
                let file = BufWriter::with_capacity(1 << 20, staged.create()?);
                let sink = McapSink::new(file, &info, &chain(stage), &config)
                    .map_err(|e| staged.io_error(e))?;
                Some((sink, staged))
            }
            None => None,
        };
        let csv = match csv {
            Some(mut staged) => {
                let sink = CsvSink::new(staged.create()?, &columns, &CsvConfig::default())
                    .map_err(|e| staged.io_error(e))?;
                Some((sink, staged))
            }
            None => None,
        };
        let wav = match wav {
            Some(mut staged) => {
                let config = WavConfig {
                    servo_rate_hz: stage.config.servo_rate_hz,
                    gain: Default::default(),
                    axis: None,
                    expected_cycles: 0,
                };
                let file = BufWriter::with_capacity(64 * 1024, staged.create()?);
                let spool = WavSpool::new(file, &config).map_err(|e| staged.io_error(e))?;
                Some((spool, config, staged))
            }
            None => None,
        };
        let outputs = Outputs { mcap, csv, wav };
        let writer = if outputs.mcap.is_some() || outputs.csv.is_some() || outputs.wav.is_some() {
            Some(BackgroundSink::new(outputs).map_err(|e| Error::Run(e.to_string()))?)
        } else {
            None
        };
        Ok(Self { writer })
    }

    /// Waits for the writer thread, closes every file (valid even after an interrupt) and
    /// moves it into place; returns a line per file for the summary. The MCAP's
    /// `/resodrive/metrics` message is `metrics` without its wall-clock figures
    /// ([`WALL_CLOCK_KEYS`]), so the file stays deterministic.
    pub fn close(self, metrics: &serde_json::Value) -> Result<Vec<String>, Error> {
        match self.writer {
            Some(writer) => writer
                .into_inner()
                .map_err(|e| Error::Run(e.to_string()))?
                .close(metrics),
            None => Ok(Vec::new()),
        }
    }
}

impl TraceSink for Sinks {
    #[inline]
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        self.writer.servo(cycle, t_s, axes);
    }
    fn wants_substeps(&self) -> bool {
        self.writer.wants_substeps()
    }
    #[inline]
    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        self.writer.substep(axis, frame);
    }
}

impl Outputs {
    fn close(self, metrics: &serde_json::Value) -> Result<Vec<String>, Error> {
        let mut lines = Vec::new();
        if let Some((sink, staged)) = self.mcap {
            let cycles = sink.cycles();
            let w = sink
                .finish(&without_wall_clock(metrics))
                .map_err(|e| staged.io_error(e))?;
            let file = w.into_inner().map_err(|e| staged.io_error(e.error()))?;
            file.sync_data().map_err(|e| staged.io_error(e))?;
            let path = staged.commit()?;
            lines.push(format!("mcap: {} ({cycles} servo cycles)", path.display()));
        }
        if let Some((sink, staged)) = self.csv {
            let rows = sink.rows();
            let file = sink.finish().map_err(|e| staged.io_error(e))?;
            file.sync_data().map_err(|e| staged.io_error(e))?;
            let path = staged.commit()?;
            lines.push(format!("csv: {} ({rows} rows)", path.display()));
        }
        if let Some((spool, config, mut staged)) = self.wav {
            let (w, info) = spool.finish().map_err(|e| staged.io_error(e))?;
            let spool_file = w.into_inner().map_err(|e| staged.io_error(e.error()))?;
            // The 16-bit file goes to a second temporary; the spool is removed once it is
            // published (or when `staged` drops on an error).
            let spool_path = staged.temp.take();
            let out = staged.create()?;
            let mut out = BufWriter::with_capacity(64 * 1024, out);
            let report = write_wav_from_spool(&spool_file, &info, &config, &mut out)
                .map_err(|e| staged.io_error(e))?;
            let out = out.into_inner().map_err(|e| staged.io_error(e.error()))?;
            out.sync_data().map_err(|e| staged.io_error(e))?;
            let path = staged.commit()?;
            drop(spool_path);
            lines.push(format!(
                "wav: {} ({:.2} s at 48 kHz, gain {:.4e} full scale per m/s)",
                path.display(),
                report.duration_s,
                report.gain_full_scale_per_m_s
            ));
        }
        Ok(lines)
    }
}

impl TraceSink for Outputs {
    #[inline]
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        if let Some((s, _)) = &mut self.mcap {
            s.servo(cycle, t_s, axes);
        }
        if let Some((s, _)) = &mut self.csv {
            s.servo(cycle, t_s, axes);
        }
        if let Some((s, _, _)) = &mut self.wav {
            s.servo(cycle, t_s, axes);
        }
    }
    fn wants_substeps(&self) -> bool {
        self.mcap.as_ref().is_some_and(|(s, _)| s.wants_substeps())
    }
    fn substep(&mut self, axis: usize, frame: &SubstepFrame) {
        if let Some((s, _)) = &mut self.mcap {
            s.substep(axis, frame);
        }
    }
}

/// Keys of the run summary that depend on the wall clock or the machine (`wall_s`,
/// `servo_steps_per_s`, `realtime_factor`, `peak_rss_mb`): left out of the MCAP metrics so
/// that the same inputs and seed give the same bytes. `run --json` still prints them.
pub const WALL_CLOCK_KEYS: [&str; 4] = [
    "wall_s",
    "servo_steps_per_s",
    "realtime_factor",
    "peak_rss_mb",
];

/// `metrics` without the [`WALL_CLOCK_KEYS`] at its top level.
pub fn without_wall_clock(metrics: &serde_json::Value) -> serde_json::Value {
    let mut m = metrics.clone();
    if let Some(object) = m.as_object_mut() {
        for key in WALL_CLOCK_KEYS {
            object.remove(key);
        }
    }
    m
}

/// The command line as one string (for the MCAP metadata).
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}
