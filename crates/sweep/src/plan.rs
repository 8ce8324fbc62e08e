//! The cases of a sweep, in a stable order, each checked against the stage before anything
//! runs.
//!
//! # Order
//!
//! Named cases (`[[case]]`, file order; one implicit empty case without any) are the
//! outermost loop, then the zip index, then the `[grid]` keys as an odometer whose last key
//! varies fastest. Case `i` of that list has index `i`; `--shard K/N` runs the cases with
//! `i mod N = K`.
//!
//! # Ids
//!
//! A case's id is [`case_id`]: FNV-1a 64 of the canonical JSON of its parameters (every
//! key it sets, with its value, `with` keys included). It depends only on the case's own
//! values, so adding a value to an axis adds cases without renumbering the others' ids
//! (their indices do shift). Two cases with the same parameters are refused.

use crate::file::{Level, Seg, SweepFile, VARIABLE_EXPERIMENT_KEYS, at, quoted};
use crate::fnv1a64;
use crate::params::{Ordered, canonical};
use resodrive_core::{Error, Real};
use resodrive_sim::experiment::RunSpec;
use resodrive_sim::stage::{LoadedStage, StageConfig, parse_stage};
use resodrive_sim::trajectory::SliderMove;
use serde::Deserialize;
use serde_json::Value;

/// Every metric a case reports, for its measured axis (the experiment's `axis`); the names
/// and meanings of `resodrive run --json` ([`resodrive_sim::experiment::AxisSummary`]).
pub const METRICS: &[&str] = &[
    "max_abs_error_nm",
    "rms_error_nm",
    "mean_velocity_mm_s",
    "velocity_ripple",
    "noise_level_db",
    "dominant_rad_s",
    "stick_slip_rad_s",
];

/// Trajectory kinds of a sweep's experiment.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryKind {
    /// Constant velocity after an acceleration-limited start.
    #[default]
    Ramp,
    /// Sine about the start.
    Sine,
    /// Hold position.
    Hold,
}

/// Per-case records.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RecordKind {
    /// The servo topic as CSV (`records/<id>.csv`).
    Csv,
    /// MCAP for Foxglove (`records/<id>.mcap`).
    Mcap,
}

/// `[experiment]` with one case's values applied (the file module lists the keys).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Trajectory kind (default `ramp`).
    #[serde(default)]
    pub trajectory: TrajectoryKind,
    /// Ramp velocity [mm/s] (default 0.1).
    #[serde(default = "default_velocity")]
    pub velocity_mm_s: Real,
    /// Ramp acceleration limit [mm/s²] (default 100).
    #[serde(default = "default_acceleration")]
    pub acceleration_mm_s2: Real,
    /// Sine amplitude [mm] (default 0.1).
    #[serde(default = "default_amplitude")]
    pub amplitude_mm: Real,
    /// Sine frequency [Hz] (default 1).
    #[serde(default = "default_frequency")]
    pub frequency_hz: Real,
    /// The axis that moves and is measured (default: the first).
    #[serde(default)]
    pub axis: Option<String>,
    /// Simulated duration [s].
    pub duration_s: Real,
    /// Excluded from the statistics at the start [s] (default: 20 ms after the ramp).
    #[serde(default)]
    pub settle_s: Option<Real>,
    /// Drive scheme of every axis (default: the stage's).
    #[serde(default)]
    pub drive: Option<String>,
    /// Seed of every seeded quantity.
    #[serde(default)]
    pub seed: u64,
    /// Metrics to report (default all of [`METRICS`]).
    #[serde(default)]
    pub metrics: Option<Vec<String>>,
    /// Records per case.
    #[serde(default)]
    pub records: Vec<RecordKind>,
}

fn default_velocity() -> Real {
    0.1
}
fn default_acceleration() -> Real {
    100.0
}
fn default_amplitude() -> Real {
    0.1
}
fn default_frequency() -> Real {
    1.0
}

/// One case: its parameters, its stage and run, ready to go.
#[derive(Clone, Debug)]
pub struct Case {
    /// Position in the plan (0-based).
    pub index: usize,
    /// [`case_id`] of its parameters (16 hex digits).
    pub id: String,
    /// Its parameters in plan order: `case` (the named case, if any), then every varied key.
    pub params: Ordered,
    /// The stage overrides it applies (`--set` form), in the order applied.
    pub overrides: Vec<String>,
    /// The stage with the overrides applied, validated.
    pub stage: LoadedStage,
    /// The run.
    pub spec: RunSpec,
    /// Index of the measured axis.
    pub axis: usize,
    /// Records asked for.
    pub records: Vec<RecordKind>,
}

/// Every case of a sweep file.
#[derive(Debug)]
pub struct Plan {
    /// The sweep file.
    pub sweep: SweepFile,
    /// The cases in plan order.
    pub cases: Vec<Case>,
    /// Metrics every case reports, in [`METRICS`] order.
    pub metrics: Vec<String>,
    /// The varied keys, in plan order (`case` first when there are named cases).
    pub varied: Vec<String>,
}

/// FNV-1a 64 of the canonical JSON ([`canonical`]) of `identity`, as 16 hex digits.
pub fn case_id(identity: &Value) -> String {
    format!("{:016x}", fnv1a64(canonical(identity).as_bytes()))
}

/// The TOML text of a value, for a `--set KEY=VALUE` override.
fn toml_text(value: &toml::Value) -> String {
    match value {
        toml::Value::Table(t) => {
            let items: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{} = {}", toml_key(k), toml_text(v)))
                .collect();
            format!("{{ {} }}", items.join(", "))
        }
        toml::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(toml_text).collect();
            format!("[{}]", items.join(", "))
        }
        toml::Value::String(s) => format!("{s:?}"),
        toml::Value::Float(f) => {
            // TOML needs a decimal point or exponent on a float; Rust's `{:?}` gives both
            // shortest round-trip and `1.0` for integral values.
            format!("{f:?}")
        }
        other => other.to_string(),
    }
}

fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        format!("{k:?}")
    }
}

/// One key set in a case, and where it came from.
struct Setting<'a> {
    key: &'a str,
    level: &'a Level,
}

impl Plan {
    /// Expands `sweep` into its cases and checks each (experiment values, stage overrides,
    /// trajectory) before anything runs: any error is bad input naming the sweep key.
    pub fn new(sweep: SweepFile) -> Result<Self, Error> {
        let stage_file = sweep.stage_file();
        let base = parse_stage(&sweep.stage_source, &stage_file, &[])?;
        let axis_names: Vec<String> = base.config.axes.iter().map(|a| a.name.clone()).collect();
        let metrics = match sweep.experiment.get("metrics") {
            None => METRICS.iter().map(|m| m.to_string()).collect(),
            Some(toml::Value::Array(items)) => {
                let mut names = Vec::new();
                for (i, item) in items.iter().enumerate() {
                    let mut path = at(&["experiment", "metrics"]);
                    path.push(Seg::Index(i));
                    match item.as_str() {
                        Some(m) if METRICS.contains(&m) => names.push(m.to_string()),
                        _ => {
                            return Err(sweep.error(
                                &path,
                                format!("unknown metric {item}; allowed: {}", quoted(METRICS)),
                            ));
                        }
                    }
                }
                if names.is_empty() {
                    return Err(
                        sweep.error(&at(&["experiment", "metrics"]), "needs at least one metric")
                    );
                }
                // Report in METRICS order whatever order they were asked in.
                METRICS
                    .iter()
                    .filter(|m| names.iter().any(|n| n == *m))
                    .map(|m| m.to_string())
                    .collect()
            }
            Some(_) => {
                return Err(sweep.error(
                    &at(&["experiment", "metrics"]),
                    format!("must be a list of metric names: {}", quoted(METRICS)),
                ));
            }
        };
        let named: Vec<Option<usize>> = if sweep.cases.is_empty() {
            vec![None]
        } else {
            (0..sweep.cases.len()).map(Some).collect()
        };
        let zip_len = sweep.zip.first().map_or(1, |a| a.levels.len());
        let grid_sizes: Vec<usize> = sweep.grid.iter().map(|a| a.levels.len()).collect();
        let grid_count: usize = grid_sizes.iter().product();
        let total = named.len() * zip_len * grid_count;
        if total > 1_000_000 {
            return Err(sweep.error(
                &[],
                format!("{total} cases: more than the 1000000 a sweep may have"),
            ));
        }
        let mut varied: Vec<String> = Vec::new();
        if !sweep.cases.is_empty() {
            varied.push("case".into());
        }
        for c in &sweep.cases {
            for (k, _) in &c.settings {
                if !varied.contains(k) {
                    varied.push(k.clone());
                }
            }
        }
        varied.extend(sweep.zip.iter().map(|a| a.key.clone()));
        varied.extend(sweep.grid.iter().map(|a| a.key.clone()));

        let mut cases = Vec::with_capacity(total);
        let mut ids: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
        for named_case in &named {
            for z in 0..zip_len {
                for g in 0..grid_count {
                    let mut settings: Vec<Setting> = Vec::new();
                    if let Some(c) = named_case {
                        for (key, level) in &sweep.cases[*c].settings {
                            settings.push(Setting { key, level });
                        }
                    }
                    for axis in &sweep.zip {
                        settings.push(Setting {
                            key: &axis.key,
                            level: &axis.levels[z],
                        });
                    }
                    // Odometer: the last grid key varies fastest.
                    let mut rest = g;
                    let mut picks = vec![0; sweep.grid.len()];
                    for (k, size) in grid_sizes.iter().enumerate().rev() {
                        picks[k] = rest % size;
                        rest /= size;
                    }
                    for (axis, &p) in sweep.grid.iter().zip(&picks) {
                        settings.push(Setting {
                            key: &axis.key,
                            level: &axis.levels[p],
                        });
                    }
                    let index = cases.len();
                    let case = build_case(
                        &sweep,
                        index,
                        named_case.map(|c| sweep.cases[c].name.as_str()),
                        &settings,
                        &axis_names,
                        &stage_file,
                    )?;
                    if let Some(first) = ids.insert(case.id.clone(), index) {
                        let at = settings
                            .last()
                            .map(|s| s.level.at.clone())
                            .unwrap_or_default();
                        return Err(sweep.error(
                            &at,
                            format!(
                                "cases {first} and {index} have the same parameters ({}); every value of a key must differ",
                                serde_json::to_string(&case.params).unwrap_or_default()
                            ),
                        ));
                    }
                    cases.push(case);
                }
            }
        }
        Ok(Plan {
            sweep,
            cases,
            metrics,
            varied,
        })
    }

    /// Ids of every case, in plan order.
    pub fn ids(&self) -> Vec<String> {
        self.cases.iter().map(|c| c.id.clone()).collect()
    }
}

fn build_case(
    sweep: &SweepFile,
    index: usize,
    name: Option<&str>,
    settings: &[Setting],
    axis_names: &[String],
    stage_file: &str,
) -> Result<Case, Error> {
    let mut params = Vec::new();
    let mut identity = serde_json::Map::new();
    if let Some(name) = name {
        params.push(("case".to_string(), Value::from(name)));
        identity.insert("case".into(), Value::from(name));
    }
    let mut experiment = sweep.experiment.clone();
    // (override, depth, where it came from): applied shallow first, so a whole table
    // (`x.friction = {…}`) is in place before a key inside it is set.
    let mut overrides: Vec<(String, usize, Vec<Seg>)> = Vec::new();
    let mut drive_with: Vec<(String, toml::Value)> = Vec::new();
    let mut drive_at: Option<Vec<Seg>> = None;
    for s in settings {
        params.push((s.key.to_string(), s.level.param()));
        identity.insert(s.key.to_string(), s.level.identity());
        if VARIABLE_EXPERIMENT_KEYS.contains(&s.key) {
            experiment.insert(s.key.to_string(), s.level.value.clone());
            if s.key == "drive" {
                drive_with = s.level.with.clone();
                drive_at = Some(s.level.at.clone());
            } else if !s.level.with.is_empty() {
                return Err(sweep.error(
                    &s.level.at,
                    "`with` sets stage keys beside a stage key; an experiment key has none",
                ));
            }
        } else {
            let depth = s.key.split('.').count();
            overrides.push((
                format!("{}={}", s.key, toml_text(&s.level.value)),
                depth,
                s.level.at.clone(),
            ));
            let parent = s.key.rsplit_once('.').map(|(p, _)| p);
            for (k, v) in &s.level.with {
                let key = match parent {
                    Some(p) => format!("{p}.{k}"),
                    None => k.clone(),
                };
                overrides.push((format!("{key}={}", toml_text(v)), depth, s.level.at.clone()));
            }
        }
    }
    let exp_at = |path: &str| -> Vec<Seg> {
        let key = path.split(['.', '[']).next().unwrap_or("");
        settings
            .iter()
            .find(|s| s.key == key)
            .map(|s| s.level.at.clone())
            .unwrap_or_else(|| {
                if key.is_empty() {
                    at(&["experiment"])
                } else {
                    at(&["experiment", key])
                }
            })
    };
    let value = toml::Value::Table(experiment);
    let mut track = serde_path_to_error::Track::new();
    let exp = Experiment::deserialize(serde_path_to_error::Deserializer::new(value, &mut track))
        .map_err(|e| {
            let path = track.path().to_string();
            let path = if path == "." { String::new() } else { path };
            sweep.error(&exp_at(&path), e.message().trim())
        })?;
    if let Some(drive) = &exp.drive {
        let origin = drive_at.unwrap_or_else(|| at(&["experiment", "drive"]));
        let drive = toml_text(&toml::Value::String(drive.clone()));
        for axis in axis_names {
            overrides.push((format!("{axis}.drive.type={drive}"), 2, origin.clone()));
            for (k, v) in &drive_with {
                overrides.push((
                    format!("{axis}.drive.{k}={}", toml_text(v)),
                    2,
                    origin.clone(),
                ));
            }
        }
    }
    overrides.sort_by_key(|(_, depth, _)| *depth);
    let sets: Vec<String> = overrides.iter().map(|(o, _, _)| o.clone()).collect();
    let stage = parse_stage(&sweep.stage_source, stage_file, &sets).map_err(|e| {
        let msg = e.to_string();
        let culprit = overrides
            .iter()
            .find(|(o, _, _)| msg.starts_with(&format!("--set {o}:")));
        match culprit {
            Some((_, _, path)) => sweep.error(path, msg),
            None => sweep.error(
                &at(&["stage"]),
                format!(
                    "case {index} ({}): {msg}",
                    serde_json::to_string(&Ordered(params.clone())).unwrap_or_default()
                ),
            ),
        }
    })?;
    let (spec, axis) =
        run_spec(&stage.config, &exp).map_err(|(key, msg)| sweep.error(&exp_at(key), msg))?;
    let id = case_id(&Value::Object(identity));
    Ok(Case {
        index,
        id,
        params: Ordered(params),
        overrides: sets,
        stage,
        spec,
        axis,
        records: exp.records.clone(),
    })
}

/// The run of an experiment on `stage`, as `resodrive run` builds it from its flags (ramp,
/// sine or hold on the measured axis, the others holding; flags in mm at the slider); also
/// the measured axis. Errors name the experiment key.
pub fn run_spec(
    stage: &StageConfig,
    e: &Experiment,
) -> Result<(RunSpec, usize), (&'static str, String)> {
    for (key, v) in [
        ("velocity_mm_s", e.velocity_mm_s),
        ("amplitude_mm", e.amplitude_mm),
        ("frequency_hz", e.frequency_hz),
    ] {
        if !v.is_finite() {
            return Err((key, format!("must be a finite number, got {v}")));
        }
    }
    if !(e.duration_s.is_finite() && e.duration_s > 0.0) {
        return Err(("duration_s", format!("must be > 0, got {}", e.duration_s)));
    }
    if !(e.acceleration_mm_s2.is_finite() && e.acceleration_mm_s2 > 0.0) {
        return Err((
            "acceleration_mm_s2",
            format!("must be > 0, got {}", e.acceleration_mm_s2),
        ));
    }
    let moving = match &e.axis {
        Some(name) => stage.axis_index(name).ok_or_else(|| {
            let names: Vec<&str> = stage.axes.iter().map(|a| a.name.as_str()).collect();
            (
                "axis",
                format!("no axis is called `{name}`; allowed: {}", quoted(&names)),
            )
        })?,
        None => 0,
    };
    let single = match e.trajectory {
        TrajectoryKind::Hold => SliderMove::Hold,
        TrajectoryKind::Ramp => SliderMove::Ramp {
            velocity_mm_s: e.velocity_mm_s,
            acceleration_mm_s2: e.acceleration_mm_s2,
        },
        TrajectoryKind::Sine => SliderMove::Sine {
            amplitude_mm: e.amplitude_mm,
            frequency_hz: e.frequency_hz,
        },
    };
    let (trajectories, settle) =
        single.joint_trajectories(stage.axes.len(), moving, stage.axes[moving].joint_scale_m());
    let settle = e.settle_s.unwrap_or(settle);
    if !(settle.is_finite() && settle >= 0.0 && settle < e.duration_s) {
        return Err((
            if e.settle_s.is_some() {
                "settle_s"
            } else {
                "duration_s"
            },
            format!(
                "the settle time {settle} s must lie within [0, duration_s = {} s)",
                e.duration_s
            ),
        ));
    }
    Ok((
        RunSpec {
            trajectories,
            duration_s: e.duration_s,
            settle_s: settle,
            seed: e.seed,
        },
        moving,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_do_not_depend_on_key_order() {
        let a = serde_json::json!({"drive": "dsdf", "x.friction.mu_static": 0.3});
        let b = serde_json::json!({"x.friction.mu_static": 0.3, "drive": "dsdf"});
        assert_eq!(case_id(&a), case_id(&b));
        let c = serde_json::json!({"drive": "dsdf", "x.friction.mu_static": 0.31});
        assert_ne!(case_id(&a), case_id(&c));
        assert_eq!(case_id(&a).len(), 16);
    }

    #[test]
    fn toml_text_round_trips_through_a_set() {
        let v: toml::Table = toml::from_str(
            "v = { type = \"lugre\", sigma0_n_per_m = 1e7, mu_static = 0.3, n = 2, s = [1.0, 2.5] }",
        )
        .expect("TOML");
        let text = toml_text(&v["v"]);
        let back: toml::Table = toml::from_str(&format!("v = {text}")).expect("round trip");
        assert_eq!(back["v"], v["v"]);
    }
}
