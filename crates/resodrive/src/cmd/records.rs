//! Output files of a run (`--mcap`, `--csv`, `--wav`): checked before any simulation runs,
//! written to a `.partial` file beside the target and renamed into place when closed, so
//! nothing existing is overwritten silently and nothing is left half-written under its name.

use resodrive::core::{AxisFrame, Error, Real, SubstepFrame, TraceSink};
use resodrive::record::{
    AxisLink, BackgroundSink, CsvConfig, CsvSink, FixedLink, JointKind, KinematicChain, McapConfig,
    McapSink, RunInfo, WavConfig, WavSink,
};
use resodrive::sim::stage::{AxisKind, LoadedStage};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// An output file being written: its final path and the temporary it is written to.
#[derive(Debug)]
pub struct Staged {
    /// Where the file ends up.
    pub path: PathBuf,
    partial: PathBuf,
    /// `path` with its directory canonicalized: two outputs with equal `resolved` are one file.
    resolved: PathBuf,
    flag: &'static str,
}

impl Staged {
    /// Checks `path` (parent directory exists; existing file only with `force`) and names
    /// the temporary. Bad paths are bad input (exit 2).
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
        if path.is_dir() {
            return Err(Error::Input(format!(
                "{flag} {}: is a directory",
                path.display()
            )));
        }
        if path.exists() && !force {
            return Err(Error::Input(format!(
                "{flag} {}: file exists; pass --force to overwrite it",
                path.display()
            )));
        }
        let file_name = path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        let resolved = parent
            .canonicalize()
            .unwrap_or_else(|_| parent.clone())
            .join(&file_name);
        let mut name = file_name;
        name.push(".partial");
        Ok(Self {
            path: path.to_path_buf(),
            partial: parent.join(name),
            resolved,
            flag,
        })
    }

    /// Bad input if two outputs name the same file (they would share the `.partial`).
    fn distinct(outputs: &[Option<&Self>]) -> Result<(), Error> {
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

    fn create(&self) -> Result<BufWriter<File>, Error> {
        File::create(&self.partial)
            .map(|f| BufWriter::with_capacity(1 << 20, f))
            .map_err(|e| Error::Io {
                path: self.partial.display().to_string(),
                source: e,
            })
    }

    /// Moves the finished temporary into place.
    pub fn commit(&self) -> Result<(), Error> {
        std::fs::rename(&self.partial, &self.path).map_err(|e| Error::Io {
            path: self.path.display().to_string(),
            source: e,
        })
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
    csv: Option<(CsvSink<BufWriter<File>>, Staged)>,
    wav: Option<(WavSink, Staged)>,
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
    /// `--force`.
    pub force: bool,
}

impl Sinks {
    /// Checks every path first (exit 2 before any file is created), then opens the sinks.
    pub fn open(
        req: &Requests<'_>,
        stage: &LoadedStage,
        seed: u64,
        expected_cycles: usize,
    ) -> Result<Self, Error> {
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
        let names: Vec<&str> = stage.config.axes.iter().map(|a| a.name.as_str()).collect();
        let rec = |e: resodrive::record::RecordError| Error::Run(e.to_string());
        let mcap = match mcap {
            Some(staged) => {
                let info = RunInfo {
                    stage_toml: stage.self_contained_source(),
                    command_line: command_line(),
                    version: env!("CARGO_PKG_VERSION").to_string(),
                    seed,
                };
                let config = McapConfig {
                    substep_every: req.substep_every,
                    ..McapConfig::default()
                };
                Some((
                    McapSink::new(staged.create()?, &info, &chain(stage), &config).map_err(rec)?,
                    staged,
                ))
            }
            None => None,
        };
        let csv = match csv {
            Some(staged) => Some((
                CsvSink::new(staged.create()?, &names, &CsvConfig::default()).map_err(rec)?,
                staged,
            )),
            None => None,
        };
        let wav = match wav {
            Some(staged) => {
                let config = WavConfig {
                    servo_rate_hz: stage.config.servo_rate_hz,
                    gain: Default::default(),
                    axis: None,
                    expected_cycles,
                };
                Some((WavSink::new(&config).map_err(rec)?, staged))
            }
            None => None,
        };
        let outputs = Outputs { mcap, csv, wav };
        let writer = if outputs.mcap.is_some() || outputs.csv.is_some() || outputs.wav.is_some() {
            Some(BackgroundSink::new(outputs).map_err(rec)?)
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
        let rec = |e: resodrive::record::RecordError| Error::Run(e.to_string());
        let mut lines = Vec::new();
        if let Some((sink, staged)) = self.mcap {
            let cycles = sink.cycles();
            let w = sink.finish(&without_wall_clock(metrics)).map_err(rec)?;
            w.into_inner().map_err(|e| Error::Run(e.to_string()))?;
            staged.commit()?;
            lines.push(format!(
                "mcap: {} ({cycles} servo cycles)",
                staged.path.display()
            ));
        }
        if let Some((sink, staged)) = self.csv {
            let rows = sink.rows();
            let w = sink.finish().map_err(rec)?;
            w.into_inner().map_err(|e| Error::Run(e.to_string()))?;
            staged.commit()?;
            lines.push(format!("csv: {} ({rows} rows)", staged.path.display()));
        }
        if let Some((sink, staged)) = self.wav {
            let mut w = staged.create()?;
            let report = sink.finish(&mut w).map_err(rec)?;
            w.into_inner().map_err(|e| Error::Run(e.to_string()))?;
            staged.commit()?;
            lines.push(format!(
                "wav: {} ({:.2} s at 48 kHz, gain {:.4e} full scale per m/s)",
                staged.path.display(),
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
        if let Some((s, _)) = &mut self.wav {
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

/// Keys of the run summary that depend on the wall clock (`wall_s`, `servo_steps_per_s`,
/// `realtime_factor`): left out of the MCAP metrics so that the same inputs and seed give
/// the same bytes (issue 6). `run --json` still prints them.
pub const WALL_CLOCK_KEYS: [&str; 3] = ["wall_s", "servo_steps_per_s", "realtime_factor"];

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
