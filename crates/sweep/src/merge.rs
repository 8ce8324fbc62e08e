//! `resodrive sweep merge DIR... --out DIR`: the shards of one sweep, checked against its
//! plan and combined.
//!
//! Refused (bad input, nothing written): directories of different sweep files (their
//! manifests' sweep or stage fingerprints or plans differ), and a case two shards report
//! with different results. Reported, and merged anyway with exit status 1: cases of the
//! plan no shard has (missing) and cases several shards have with the same result
//! (duplicated; one copy kept).
//!
//! The output directory gets `results.jsonl` and `results.csv` (one row per case in plan
//! order, no wall-clock time: byte-identical whatever the sharding and thread counts),
//! `wall_s.csv` (each case's wall time and the directory that ran it), `summary.md`,
//! `figures/` (PNG and SVG, [`crate::figures`]) and `merge.json` (the inputs, missing and
//! duplicated ids).

use crate::figures::{self, Band, Figure, Series};
use crate::params::{canonical, label};
use crate::run::{Manifest, RESULTS, Row, Status, read_rows, write_atomically};
use resodrive_core::{Error, Real};
use serde::Serialize;
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What to merge.
#[derive(Clone, Debug)]
pub struct MergeOptions {
    /// Run directories (one per shard).
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// Replace an earlier merge's files in `out`.
    pub force: bool,
}

/// What a merge found.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MergeReport {
    /// Cases in the plan.
    pub cases: usize,
    /// Cases merged with status ok.
    pub ok: usize,
    /// Cases merged with status failed.
    pub failed: usize,
    /// Ids of the plan no input has.
    pub missing: Vec<String>,
    /// Ids more than one input (or line) has, with the same result.
    pub duplicated: Vec<String>,
    /// Figures written (file names under `figures/`, PNG; an SVG beside each).
    pub figures: Vec<String>,
    /// Figures that could not be drawn, with why.
    pub figure_errors: Vec<String>,
}

/// One input directory in `merge.json`.
#[derive(Clone, Debug, Serialize)]
struct Input {
    dir: String,
    shard: crate::Shard,
    rows: usize,
}

/// Merges the shards (module docs).
pub fn merge(opts: &MergeOptions) -> Result<MergeReport, Error> {
    let Some(first_dir) = opts.inputs.first() else {
        return Err(Error::Input(
            "sweep merge: give at least one run directory".into(),
        ));
    };
    let first = Manifest::read(first_dir)?;
    let mut inputs = Vec::new();
    let mut by_id: HashMap<String, Vec<(usize, Row)>> = HashMap::new();
    let in_plan: HashMap<&str, usize> = first
        .plan
        .iter()
        .enumerate()
        .map(|(i, id)| (id.as_str(), i))
        .collect();
    for (k, dir) in opts.inputs.iter().enumerate() {
        let m = Manifest::read(dir)?;
        if m.sweep_hash != first.sweep_hash
            || m.stage_hash != first.stage_hash
            || m.plan != first.plan
        {
            return Err(Error::Input(format!(
                "sweep merge: refusing shards of different sweep files: {} is sweep `{}` ({}, stage {} {}), {} is sweep `{}` ({}, stage {} {})",
                first_dir.display(),
                first.sweep,
                first.sweep_hash,
                first.stage_file,
                first.stage_hash,
                dir.display(),
                m.sweep,
                m.sweep_hash,
                m.stage_file,
                m.stage_hash
            )));
        }
        if m.resodrive_version != first.resodrive_version {
            eprintln!(
                "note: {} ran resodrive {}, {} ran {}",
                first_dir.display(),
                first.resodrive_version,
                dir.display(),
                m.resodrive_version
            );
        }
        let (rows, _, bad) = read_rows(&dir.join(RESULTS))?;
        if bad > 0 {
            eprintln!(
                "note: {}: {bad} line(s) are not result rows; ignored",
                dir.join(RESULTS).display()
            );
        }
        inputs.push(Input {
            dir: dir.display().to_string(),
            shard: m.shard,
            rows: rows.len(),
        });
        for row in rows {
            if !in_plan.contains_key(row.id.as_str()) {
                eprintln!(
                    "note: {}: case {} is not in the plan; ignored",
                    dir.display(),
                    row.id
                );
                continue;
            }
            by_id.entry(row.id.clone()).or_default().push((k, row));
        }
    }
    let mut report = MergeReport {
        cases: first.plan.len(),
        ..MergeReport::default()
    };
    let mut merged: Vec<(Row, Option<Real>, usize)> = Vec::new();
    let mut conflicts = Vec::new();
    for id in &first.plan {
        let Some(entries) = by_id.get(id) else {
            report.missing.push(id.clone());
            continue;
        };
        let strip = |r: &Row| Row {
            wall_s: None,
            ..r.clone()
        };
        let (k, row) = &entries[0];
        let kept = strip(row);
        if entries.len() > 1 {
            if entries.iter().all(|(_, r)| strip(r) == kept) {
                report.duplicated.push(id.clone());
            } else {
                let dirs: Vec<String> = entries
                    .iter()
                    .map(|(k, _)| opts.inputs[*k].display().to_string())
                    .collect();
                conflicts.push(format!("{id} ({})", dirs.join(", ")));
            }
        }
        match kept.status {
            Status::Ok => report.ok += 1,
            Status::Failed => report.failed += 1,
        }
        merged.push((kept, row.wall_s, *k));
    }
    if !conflicts.is_empty() {
        return Err(Error::Run(format!(
            "sweep merge: cases with different results in different directories (nothing written): {}",
            conflicts.join("; ")
        )));
    }
    let out = &opts.out;
    if opts.inputs.iter().any(|d| same_dir(d, out)) {
        return Err(Error::Input(format!(
            "--out {}: is one of the inputs",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.display().to_string(),
        source: e,
    })?;
    for name in ["results.jsonl", "results.csv", "summary.md"] {
        if out.join(name).exists() && !opts.force {
            return Err(Error::Input(format!(
                "--out {}: holds {name} already; pass --force to replace it",
                out.display()
            )));
        }
    }
    let rows: Vec<&Row> = merged.iter().map(|(r, _, _)| r).collect();
    let mut jsonl = String::new();
    for r in &rows {
        jsonl.push_str(&serde_json::to_string(r).map_err(|e| Error::Run(e.to_string()))?);
        jsonl.push('\n');
    }
    write_atomically(&out.join("results.jsonl"), jsonl.as_bytes())?;
    write_atomically(
        &out.join("results.csv"),
        csv_table(&first, &rows).as_bytes(),
    )?;
    let mut wall = String::from("index,id,wall_s,dir\n");
    for (r, w, k) in &merged {
        let _ = writeln!(
            wall,
            "{},{},{},{}",
            r.index,
            r.id,
            w.map(|w| w.to_string()).unwrap_or_default(),
            csv_field(&opts.inputs[*k].display().to_string())
        );
    }
    write_atomically(&out.join("wall_s.csv"), wall.as_bytes())?;

    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| Error::Io {
        path: fig_dir.display().to_string(),
        source: e,
    })?;
    for fig in figure_specs(&first, &rows) {
        match figures::draw(&fig, &fig_dir) {
            Ok(()) => report.figures.push(format!("{}.png", fig.name)),
            Err(e) => report.figure_errors.push(format!("{}: {e}", fig.name)),
        }
    }
    write_atomically(
        &out.join("summary.md"),
        summary(&first, &rows, &report).as_bytes(),
    )?;
    let info = serde_json::json!({
        "sweep": first.sweep,
        "sweep_hash": first.sweep_hash,
        "stage_file": first.stage_file,
        "stage_hash": first.stage_hash,
        "resodrive_version": first.resodrive_version,
        "inputs": inputs,
        "report": report,
    });
    let text = serde_json::to_string_pretty(&info).map_err(|e| Error::Run(e.to_string()))? + "\n";
    write_atomically(&out.join("merge.json"), text.as_bytes())?;
    Ok(report)
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// A CSV field: quoted when it holds a comma, quote, newline or edge space.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) || text.starts_with(' ') || text.ends_with(' ') {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A JSON value in a CSV cell: strings bare, null empty, numbers as JSON prints them,
/// tables and arrays as canonical JSON.
fn csv_value(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => String::new(),
        Some(Value::String(s)) => csv_field(s),
        Some(other) => csv_field(&canonical(other)),
    }
}

/// `index,id,<varied keys>,status,<metrics>,servo_steps,simulated_s,error`.
fn csv_table(m: &Manifest, rows: &[&Row]) -> String {
    let mut out = String::from("index,id");
    for k in &m.varied {
        out.push(',');
        out.push_str(&csv_field(k));
    }
    out.push_str(",status");
    for metric in &m.metrics {
        out.push(',');
        out.push_str(metric);
    }
    out.push_str(",servo_steps,simulated_s,error\n");
    for r in rows {
        let _ = write!(out, "{},{}", r.index, r.id);
        for k in &m.varied {
            out.push(',');
            out.push_str(&csv_value(r.params.get(k)));
        }
        out.push_str(match r.status {
            Status::Ok => ",ok",
            Status::Failed => ",failed",
        });
        for metric in &m.metrics {
            out.push(',');
            out.push_str(&csv_value(r.metrics.get(metric)));
        }
        let _ = writeln!(
            out,
            ",{},{},{}",
            r.servo_steps,
            Value::from(r.simulated_s),
            csv_field(r.error.as_deref().unwrap_or(""))
        );
    }
    out
}

/// The levels of `key` in plan order of first appearance (numbers sorted ascending).
fn levels(rows: &[&Row], key: &str) -> Vec<Value> {
    let mut out: Vec<Value> = Vec::new();
    for r in rows {
        if let Some(v) = r.params.get(key)
            && !out.contains(v)
        {
            out.push(v.clone());
        }
    }
    if out.iter().all(Value::is_number) {
        out.sort_by(|a, b| {
            a.as_f64()
                .unwrap_or(0.0)
                .total_cmp(&b.as_f64().unwrap_or(0.0))
        });
    }
    out
}

fn metric(r: &Row, name: &str) -> Option<Real> {
    if r.status != Status::Ok {
        return None;
    }
    r.metrics
        .get(name)
        .and_then(Value::as_f64)
        .filter(|v| v.is_finite())
}

fn mean(values: &[Real]) -> Option<Real> {
    (!values.is_empty()).then(|| values.iter().sum::<Real>() / values.len() as Real)
}

/// Each metric against each varied key (seed and drive excepted): one series per drive,
/// the mean over the other keys; with a seed axis, the line is the mean of the per-seed
/// means and the band their range.
fn figure_specs(m: &Manifest, rows: &[&Row]) -> Vec<Figure> {
    let drives = if m.varied.iter().any(|k| k == "drive") {
        levels(rows, "drive")
    } else {
        vec![Value::Null]
    };
    let seeds = if m.varied.iter().any(|k| k == "seed") {
        levels(rows, "seed")
    } else {
        vec![Value::Null]
    };
    let mut figs = Vec::new();
    for key in plotted_keys(m, rows) {
        let xs = levels(rows, key);
        let numeric = xs.iter().all(Value::is_number);
        for name in &m.metrics {
            let mut series = Vec::new();
            for drive in &drives {
                let mut points = Vec::new();
                for (i, x) in xs.iter().enumerate() {
                    let mut seed_means = Vec::new();
                    for seed in &seeds {
                        let values: Vec<Real> = rows
                            .iter()
                            .filter(|r| r.params.get(key) == Some(x))
                            .filter(|r| drive.is_null() || r.params.get("drive") == Some(drive))
                            .filter(|r| seed.is_null() || r.params.get("seed") == Some(seed))
                            .filter_map(|r| metric(r, name))
                            .collect();
                        if let Some(v) = mean(&values) {
                            seed_means.push(v);
                        }
                    }
                    let Some(y) = mean(&seed_means) else { continue };
                    let band = (seed_means.len() > 1).then(|| Band {
                        lo: seed_means.iter().copied().fold(Real::INFINITY, Real::min),
                        hi: seed_means
                            .iter()
                            .copied()
                            .fold(Real::NEG_INFINITY, Real::max),
                    });
                    let xv = if numeric {
                        x.as_f64().unwrap_or(i as Real)
                    } else {
                        i as Real
                    };
                    points.push((xv, y, band));
                }
                series.push(Series {
                    label: if drive.is_null() {
                        "all cases".into()
                    } else {
                        label(drive)
                    },
                    points,
                });
            }
            figs.push(Figure {
                name: format!("{name}__{}", file_safe(key)),
                title: format!(
                    "{name} against {key}{}",
                    if seeds.len() > 1 {
                        format!("; band: range over {} seeds", seeds.len())
                    } else {
                        String::new()
                    }
                ),
                x_label: key.clone(),
                y_label: name.clone(),
                categories: (!numeric).then(|| xs.iter().map(label).collect()),
                series,
            });
        }
    }
    figs
}

/// The varied keys worth a figure or a table: not `drive` or `seed` (they are the lines
/// and the band), and not a key whose value follows from an earlier varied key's (a zipped
/// `duration_s` beside its `velocity_mm_s`), which would repeat that key's figure.
fn plotted_keys<'a>(m: &'a Manifest, rows: &[&Row]) -> Vec<&'a String> {
    let mut out: Vec<&String> = Vec::new();
    for key in m.varied.iter().filter(|k| *k != "drive" && *k != "seed") {
        let follows = out.iter().any(|earlier| {
            let mut seen: Vec<(&Value, &Value)> = Vec::new();
            rows.iter()
                .all(|r| match (r.params.get(earlier), r.params.get(key)) {
                    (Some(e), Some(v)) => match seen.iter().find(|(x, _)| *x == e) {
                        Some((_, w)) => *w == v,
                        None => {
                            seen.push((e, v));
                            true
                        }
                    },
                    (None, None) => true,
                    _ => false,
                })
        });
        if !follows {
            out.push(key);
        }
    }
    out
}

fn file_safe(key: &str) -> String {
    key.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn fmt_num(v: Real) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// `summary.md`: counts, varied keys, per-drive means, the DSDF advantage, failures.
fn summary(m: &Manifest, rows: &[&Row], report: &MergeReport) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Sweep `{}`\n", m.sweep);
    // File names only: the shards may have been given other paths to the same files.
    let base = |p: &str| {
        Path::new(p)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let _ = writeln!(
        md,
        "- sweep file `{}` ({}), stage `{}` ({}), resodrive {}",
        base(&m.sweep_file),
        m.sweep_hash,
        base(&m.stage_file),
        m.stage_hash,
        m.resodrive_version
    );
    let _ = writeln!(
        md,
        "- cases: {} planned, {} merged ({} ok, {} failed), {} missing, {} duplicated",
        report.cases,
        rows.len(),
        report.ok,
        report.failed,
        report.missing.len(),
        report.duplicated.len()
    );
    for key in &m.varied {
        let lv: Vec<String> = levels(rows, key).iter().map(label).collect();
        let _ = writeln!(md, "- `{key}`: {} values: {}", lv.len(), lv.join(", "));
    }
    let _ = writeln!(md);
    let drives = if m.varied.iter().any(|k| k == "drive") {
        levels(rows, "drive")
    } else {
        vec![Value::Null]
    };
    let _ = writeln!(md, "## Mean of each metric over the ok cases\n");
    let heads: Vec<String> = drives
        .iter()
        .map(|d| if d.is_null() { "all".into() } else { label(d) })
        .collect();
    let _ = writeln!(md, "| metric | {} |", heads.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(heads.len()));
    for name in &m.metrics {
        let cells: Vec<String> = drives
            .iter()
            .map(|d| {
                let v: Vec<Real> = rows
                    .iter()
                    .filter(|r| d.is_null() || r.params.get("drive") == Some(d))
                    .filter_map(|r| metric(r, name))
                    .collect();
                mean(&v)
                    .map(|x| format!("{} (n = {})", fmt_num(x), v.len()))
                    .unwrap_or_else(|| "–".into())
            })
            .collect();
        let _ = writeln!(md, "| {name} | {} |", cells.join(" | "));
    }
    let _ = writeln!(md);
    advantage(m, rows, &mut md);
    let failed: Vec<&&Row> = rows.iter().filter(|r| r.status == Status::Failed).collect();
    if !failed.is_empty() {
        let _ = writeln!(
            md,
            "## Failed cases\n\n| index | id | parameters | error |\n|---|---|---|---|"
        );
        for r in failed {
            let _ = writeln!(
                md,
                "| {} | {} | `{}` | {} |",
                r.index,
                r.id,
                serde_json::to_string(&r.params).unwrap_or_default(),
                r.error.as_deref().unwrap_or("").replace('|', "\\|")
            );
        }
        let _ = writeln!(md);
    }
    if !report.missing.is_empty() {
        let _ = writeln!(md, "## Missing cases\n\n{}\n", report.missing.join(", "));
    }
    if !report.duplicated.is_empty() {
        let _ = writeln!(
            md,
            "## Duplicated cases (same result; one kept)\n\n{}\n",
            report.duplicated.join(", ")
        );
    }
    if !report.figures.is_empty() || !report.figure_errors.is_empty() {
        let _ = writeln!(
            md,
            "## Figures\n\nEach metric against each varied key, one line per drive (mean over the other keys); with several seeds the band is the range of the per-seed means. PNG and SVG in `figures/`.\n"
        );
        for f in &report.figures {
            let _ = writeln!(md, "- [{f}](figures/{f})");
        }
        for e in &report.figure_errors {
            let _ = writeln!(md, "- not drawn: {e}");
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "Wall-clock times are in `wall_s.csv`, outside this summary and the results tables, which depend only on the sweep file, the stage and resodrive's version."
    );
    md
}

/// Single-source max error over DSDF max error for every pair of ok cases equal in every
/// parameter but `drive` (the paper's claim: ≥ 10 at low speed).
fn advantage(m: &Manifest, rows: &[&Row], md: &mut String) {
    let metric_name = "max_abs_error_nm";
    if !m.metrics.iter().any(|x| x == metric_name) {
        return;
    }
    let others = |r: &Row| -> String {
        let v: Vec<String> = r
            .params
            .0
            .iter()
            .filter(|(k, _)| k != "drive")
            .map(|(k, v)| format!("{k}={}", canonical(v)))
            .collect();
        v.join(";")
    };
    let mut dsdf: HashMap<String, Real> = HashMap::new();
    for r in rows
        .iter()
        .filter(|r| r.params.get("drive").and_then(Value::as_str) == Some("dsdf"))
    {
        if let Some(v) = metric(r, metric_name) {
            dsdf.insert(others(r), v);
        }
    }
    let mut pairs: Vec<(&Row, Real)> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.params.get("drive").and_then(Value::as_str) == Some("single_source"))
    {
        if let (Some(s), Some(d)) = (metric(r, metric_name), dsdf.get(&others(r)))
            && *d > 0.0
        {
            pairs.push((r, s / d));
        }
    }
    if pairs.is_empty() {
        return;
    }
    let ratios: Vec<Real> = pairs.iter().map(|p| p.1).collect();
    let _ = writeln!(
        md,
        "## DSDF advantage\n\nSingle-source `{metric_name}` over DSDF `{metric_name}` for each pair of ok cases equal in every other parameter ({} pairs): median {}, min {}, max {}; at least 10× in {} of {}.\n",
        ratios.len(),
        fmt_num(median(&ratios)),
        fmt_num(ratios.iter().copied().fold(Real::INFINITY, Real::min)),
        fmt_num(ratios.iter().copied().fold(Real::NEG_INFINITY, Real::max)),
        ratios.iter().filter(|r| **r >= 10.0).count(),
        ratios.len()
    );
    for key in plotted_keys(m, rows)
        .into_iter()
        .chain(m.varied.iter().filter(|k| *k == "seed"))
    {
        let lv = levels(rows, key);
        if lv.len() < 2 {
            continue;
        }
        let _ = writeln!(
            md,
            "| `{key}` | pairs | median | min | ≥ 10× |\n|---|---|---|---|---|"
        );
        for x in &lv {
            let r: Vec<Real> = pairs
                .iter()
                .filter(|(row, _)| row.params.get(key) == Some(x))
                .map(|p| p.1)
                .collect();
            if r.is_empty() {
                continue;
            }
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} |",
                label(x),
                r.len(),
                fmt_num(median(&r)),
                fmt_num(r.iter().copied().fold(Real::INFINITY, Real::min)),
                r.iter().filter(|v| **v >= 10.0).count()
            );
        }
        let _ = writeln!(md);
    }
}

fn median(v: &[Real]) -> Real {
    let mut s = v.to_vec();
    s.sort_by(Real::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}
