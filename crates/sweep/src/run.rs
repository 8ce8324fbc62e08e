//! `resodrive sweep run`: one shard of a plan on J threads, resumable.
//!
//! The output directory holds:
//! - `manifest.json` ([`Manifest`]): sweep name and file fingerprints, resodrive version,
//!   the shard, every case id of the plan and this shard's;
//! - `results.jsonl`: one [`Row`] per finished case, appended in completion order;
//! - `records/<id>.csv`: the servo-rate CSV of each case, when `records = ["csv"]`.
//!
//! # Resuming
//!
//! A row is appended with one `write` of the whole line, newline last, then synced. On
//! start, the lines of `results.jsonl` that end in a newline and parse as a row of this
//! shard are the finished cases; anything after the last newline (a row cut short by a
//! kill) is cut off before appending, so a half-written row is never taken for a result.
//! Finished cases are skipped, the others run. Cases stopped by an interrupt write no row.

use crate::params::Ordered;
use crate::plan::{Case, Plan, RecordKind};
use crate::shard::Shard;
use resodrive_core::{AxisFrame, Error, Real, TraceSink};
use resodrive_record::{CsvConfig, CsvSink, RecordError};
use resodrive_sim::batch::{run_members_each, with_threads};
use resodrive_sim::experiment::RunOutcome;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// File name of the manifest in a run directory.
pub const MANIFEST: &str = "manifest.json";
/// File name of the result rows in a run directory.
pub const RESULTS: &str = "results.jsonl";
/// Directory of the per-case records in a run directory.
pub const RECORDS: &str = "records";
/// `format` of a run directory's manifest.
pub const FORMAT: &str = "resodrive-sweep/1";

/// What a run directory holds (`manifest.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The sweep's name.
    pub sweep: String,
    /// The sweep file as given on the command line.
    pub sweep_file: String,
    /// Fingerprint of the sweep file's text ([`crate::SweepFile::sweep_hash`]).
    pub sweep_hash: String,
    /// The base stage file.
    pub stage_file: String,
    /// Fingerprint of the base stage's text.
    pub stage_hash: String,
    /// resodrive version that ran it.
    pub resodrive_version: String,
    /// This directory's shard.
    pub shard: Shard,
    /// Cases in the whole plan.
    pub case_count: usize,
    /// Metrics each row reports, in order.
    pub metrics: Vec<String>,
    /// Varied keys, in plan order.
    pub varied: Vec<String>,
    /// Every case id of the plan, in plan order.
    pub plan: Vec<String>,
    /// This shard's case ids, in plan order.
    pub cases: Vec<String>,
}

impl Manifest {
    /// The manifest of shard `shard` of `plan`.
    pub fn new(plan: &Plan, shard: Shard) -> Self {
        Self {
            format: FORMAT.into(),
            sweep: plan.sweep.name.clone(),
            sweep_file: plan.sweep.file.clone(),
            sweep_hash: plan.sweep.sweep_hash(),
            stage_file: plan.sweep.stage_file(),
            stage_hash: plan.sweep.stage_hash(),
            resodrive_version: crate::VERSION.into(),
            shard,
            case_count: plan.cases.len(),
            metrics: plan.metrics.clone(),
            varied: plan.varied.clone(),
            plan: plan.ids(),
            cases: plan
                .cases
                .iter()
                .filter(|c| shard.owns(c.index))
                .map(|c| c.id.clone())
                .collect(),
        }
    }

    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<Self, Error> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            Error::Input(format!(
                "{}: cannot read ({e}): not a `resodrive sweep run` directory?",
                path.display()
            ))
        })?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| Error::Input(format!("{}: not a sweep manifest: {e}", path.display())))?;
        if m.format != FORMAT {
            return Err(Error::Input(format!(
                "{}: format `{}`, this resodrive reads `{FORMAT}`",
                path.display(),
                m.format
            )));
        }
        Ok(m)
    }
}

/// Outcome of a case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran to the end; metrics are valid.
    Ok,
    /// Failed (non-finite state, a panic, a record that could not be written); see `error`.
    Failed,
}

/// One line of `results.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Plan index.
    pub index: usize,
    /// Case id.
    pub id: String,
    /// Case parameters, in plan order.
    pub params: Ordered,
    /// `ok` or `failed`.
    pub status: Status,
    /// Why it failed (`null` when ok).
    pub error: Option<String>,
    /// Servo cycles simulated.
    pub servo_steps: u64,
    /// Simulated time reached [s].
    pub simulated_s: Real,
    /// The metrics of the measured axis (`null` values for a failed case).
    pub metrics: Ordered,
    /// Wall-clock time of the case [s] (left out of the merged table, which must not depend
    /// on the machine; the merge keeps it in `wall_s.csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<Real>,
}

/// How to run a shard.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory (created if missing; a directory of another sweep or shard is refused).
    pub out: PathBuf,
    /// Which cases.
    pub shard: Shard,
    /// Threads (0: one per core).
    pub jobs: usize,
}

/// Progress of a shard, for a progress bar.
#[derive(Clone, Copy, Debug, Default)]
pub struct Progress {
    /// Cases of the shard finished (skipped ones included).
    pub done: usize,
    /// Of which failed.
    pub failed: usize,
    /// Cases of the shard.
    pub total: usize,
    /// Finished in an earlier run and skipped.
    pub skipped: usize,
}

/// What a shard run did.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// Cases of the shard.
    pub shard_cases: usize,
    /// Finished earlier, skipped.
    pub skipped: usize,
    /// Run now.
    pub ran: usize,
    /// Failed, now or earlier: (id, error).
    pub failed: Vec<(String, String)>,
    /// Whether `stop` ended the run early (some cases have no row yet).
    pub interrupted: bool,
}

/// The complete rows of a `results.jsonl` and the byte length they span (everything after
/// is a row cut short). Lines that end in a newline but are not rows are left out too and
/// counted.
pub fn read_rows(path: &Path) -> Result<(Vec<Row>, u64, usize), Error> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0, 0)),
        Err(e) => {
            return Err(Error::Io {
                path: path.display().to_string(),
                source: e,
            });
        }
    };
    let mut rows = Vec::new();
    let mut complete = 0usize;
    let mut bad = 0;
    while let Some(n) = bytes[complete..].iter().position(|&b| b == b'\n') {
        let line = &bytes[complete..complete + n];
        complete += n + 1;
        match serde_json::from_slice::<Row>(line) {
            Ok(row) => rows.push(row),
            Err(_) => bad += 1,
        }
    }
    Ok((rows, complete as u64, bad))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.display().to_string(),
        source: e,
    }
}

/// Writes `bytes` to `path` through `path.partial` and a rename (never half a file).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    std::fs::write(&partial, bytes).map_err(io(&partial))?;
    std::fs::rename(&partial, path).map_err(io(path))
}

/// The records of one case: a CSV written beside its final name and renamed when done.
struct CaseSink {
    csv: Option<(CsvSink<BufWriter<File>>, PathBuf, PathBuf)>,
    error: Option<String>,
}

impl TraceSink for CaseSink {
    fn servo(&mut self, cycle: u64, t_s: Real, axes: &[AxisFrame]) {
        if let Some((s, _, _)) = &mut self.csv {
            s.servo(cycle, t_s, axes);
        }
    }
}

impl CaseSink {
    fn open(case: &Case, dir: &Path) -> Self {
        let mut sink = CaseSink {
            csv: None,
            error: None,
        };
        if case.records.contains(&RecordKind::Csv) {
            let path = dir.join(format!("{}.csv", case.id));
            let partial = dir.join(format!("{}.csv.partial", case.id));
            let names: Vec<_> = case
                .stage
                .config
                .axes
                .iter()
                .map(|a| (a.name.as_str(), a.motor.signals()))
                .collect();
            let opened = File::create(&partial)
                .map_err(RecordError::from)
                .and_then(|f| CsvSink::new(BufWriter::new(f), &names, &CsvConfig::default()));
            match opened {
                Ok(s) => sink.csv = Some((s, partial, path)),
                Err(e) => sink.error = Some(format!("records: {}: {e}", partial.display())),
            }
        }
        sink
    }

    /// Closes the files; an interrupted case's are removed (its row is not written either).
    fn close(self, keep: bool) -> Result<(), String> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some((sink, partial, path)) = self.csv {
            let finished = sink
                .finish()
                .map_err(|e| e.to_string())
                .and_then(|w| w.into_inner().map_err(|e| e.to_string()).map(drop));
            if !keep {
                let _ = std::fs::remove_file(&partial);
                return Ok(());
            }
            finished.map_err(|e| format!("records: {}: {e}", partial.display()))?;
            std::fs::rename(&partial, &path)
                .map_err(|e| format!("records: {}: {e}", path.display()))?;
        }
        Ok(())
    }
}

/// The row of a finished case.
fn row_of(
    case: &Case,
    metrics: &[String],
    result: Result<(RunOutcome, CaseSink), String>,
) -> Option<Row> {
    let null_metrics = || {
        Ordered(
            metrics
                .iter()
                .map(|m| (m.clone(), serde_json::Value::Null))
                .collect(),
        )
    };
    let (outcome, sink) = match result {
        Ok(r) => r,
        Err(panic) => {
            return Some(Row {
                index: case.index,
                id: case.id.clone(),
                params: case.params.clone(),
                status: Status::Failed,
                error: Some(format!("panic: {panic}")),
                servo_steps: 0,
                simulated_s: 0.0,
                metrics: null_metrics(),
                wall_s: None,
            });
        }
    };
    if outcome.interrupted {
        let _ = sink.close(false);
        return None;
    }
    let records = sink.close(true).err();
    let error = outcome.failure.clone().or(records);
    let metrics = if error.is_none() {
        let summary = serde_json::to_value(outcome.axis_summary(case.axis)).unwrap_or_default();
        Ordered(
            metrics
                .iter()
                .map(|m| (m.clone(), summary.get(m).cloned().unwrap_or_default()))
                .collect(),
        )
    } else {
        null_metrics()
    };
    Some(Row {
        index: case.index,
        id: case.id.clone(),
        params: case.params.clone(),
        status: if error.is_none() {
            Status::Ok
        } else {
            Status::Failed
        },
        error,
        servo_steps: outcome.servo_steps,
        simulated_s: outcome.simulated_s,
        metrics,
        wall_s: Some(outcome.wall_s),
    })
}

/// Runs this shard's unfinished cases of `plan` (see the module docs); `progress` is
/// called after every case (from worker threads), `stop` ends the run early (cases in
/// flight stop at a servo boundary and write nothing).
pub fn run_shard(
    plan: &Plan,
    opts: &RunOptions,
    progress: &(dyn Fn(Progress) + Sync),
    stop: &AtomicBool,
) -> Result<RunReport, Error> {
    let out = &opts.out;
    if out.exists() && !out.is_dir() {
        return Err(Error::Input(format!(
            "--out {}: is not a directory",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let manifest = Manifest::new(plan, opts.shard);
    let manifest_path = out.join(MANIFEST);
    if manifest_path.exists() {
        let old = Manifest::read(out)?;
        let same = old.sweep_hash == manifest.sweep_hash
            && old.stage_hash == manifest.stage_hash
            && old.shard == manifest.shard
            && old.plan == manifest.plan;
        if !same {
            return Err(Error::Input(format!(
                "--out {}: holds shard {} of sweep `{}` ({}, stage {}); this is shard {} of `{}` ({}, stage {}): give each sweep and shard its own directory",
                out.display(),
                old.shard,
                old.sweep,
                old.sweep_hash,
                old.stage_hash,
                manifest.shard,
                manifest.sweep,
                manifest.sweep_hash,
                manifest.stage_hash
            )));
        }
    } else {
        let text =
            serde_json::to_string_pretty(&manifest).map_err(|e| Error::Run(e.to_string()))? + "\n";
        write_atomically(&manifest_path, text.as_bytes())?;
    }
    let results = out.join(RESULTS);
    let (rows, complete, bad) = read_rows(&results)?;
    if bad > 0 {
        eprintln!(
            "note: {}: {bad} line(s) are not result rows; ignored",
            results.display()
        );
    }
    let mine: HashSet<&str> = manifest.cases.iter().map(String::as_str).collect();
    let mut finished: HashSet<String> = HashSet::new();
    let mut report = RunReport {
        shard_cases: manifest.cases.len(),
        ..RunReport::default()
    };
    for row in &rows {
        if mine.contains(row.id.as_str())
            && finished.insert(row.id.clone())
            && row.status == Status::Failed
        {
            report
                .failed
                .push((row.id.clone(), row.error.clone().unwrap_or_default()));
        }
    }
    report.skipped = finished.len();
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&results)
        .map_err(io(&results))?;
    if file.metadata().map_err(io(&results))?.len() > complete {
        // A row cut short by a kill: drop it so the next row starts on a line of its own.
        file.set_len(complete).map_err(io(&results))?;
    }
    let pending: Vec<&Case> = plan
        .cases
        .iter()
        .filter(|c| opts.shard.owns(c.index) && !finished.contains(&c.id))
        .collect();
    let records_dir = out.join(RECORDS);
    if pending.iter().any(|c| !c.records.is_empty()) {
        std::fs::create_dir_all(&records_dir).map_err(io(&records_dir))?;
    }
    let members: Vec<_> = pending
        .iter()
        .map(|c| (c.stage.config.clone(), c.spec.clone()))
        .collect();
    let done = AtomicUsize::new(report.skipped);
    let failed = AtomicUsize::new(report.failed.len());
    let writer = Mutex::new((file, Vec::<(String, String)>::new(), None::<Error>, 0usize));
    let total = report.shard_cases;
    progress(Progress {
        done: report.skipped,
        failed: report.failed.len(),
        total,
        skipped: report.skipped,
    });
    let run = || {
        run_members_each(
            &members,
            stop,
            |i| CaseSink::open(pending[i], &records_dir),
            |i, result| {
                let Some(row) = row_of(pending[i], &plan.metrics, result) else {
                    return;
                };
                let mut line = serde_json::to_string(&row).unwrap_or_default();
                line.push('\n');
                let mut w = writer.lock().unwrap_or_else(|p| p.into_inner());
                let (file, fails, error, ran) = &mut *w;
                if error.is_none()
                    && let Err(e) = file
                        .write_all(line.as_bytes())
                        .and_then(|()| file.sync_data())
                {
                    *error = Some(io(&results)(e));
                }
                *ran += 1;
                if row.status == Status::Failed {
                    fails.push((row.id.clone(), row.error.clone().unwrap_or_default()));
                    failed.fetch_add(1, Ordering::Relaxed);
                }
                drop(w);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(Progress {
                    done: d,
                    failed: failed.load(Ordering::Relaxed),
                    total,
                    skipped: report.skipped,
                });
            },
        )
    };
    with_threads(opts.jobs, run).map_err(Error::Run)?;
    let (_, fails, error, ran) = writer.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = error {
        return Err(e);
    }
    report.ran = ran;
    report.failed.extend(fails);
    report.interrupted = report.skipped + report.ran < report.shard_cases;
    Ok(report)
}
