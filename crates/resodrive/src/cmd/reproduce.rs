//! `resodrive reproduce`: the paper's experiments, both drives, into a report directory.
//!
//! The experiments and the report text are library code (`resodrive::sim::reproduce`);
//! this command parses the flags, shows progress, and writes the files: `report.md`,
//! `results.json`, the PNG (and SVG) figures and the WAV files.
//!
//! The output directory belongs to the command: files it writes there are overwritten on
//! every run. It is created if its parent exists (otherwise bad input, exit 2); a path that
//! is a file is refused; a non-empty directory that holds no earlier reproduction
//! (`results.json` or `report.md`) is refused unless `--force`, so a typo cannot scatter
//! figures into an unrelated directory.

mod figures;

use super::common::{Progress, print_json};
use resodrive::core::{Error, Real};
use resodrive::record::{WAV_SAMPLE_RATE_HZ, auto_gain, resample_linear, write_wav_mono_16};
use resodrive::sim::reproduce::{
    self, Configuration, Drive, ExperimentKind, Options, Reproduction, report,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Arguments of `resodrive reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory (created if its parent exists).
    #[arg(long, default_value = "reproduction")]
    pub out: PathBuf,
    /// Shorter runs and fewer sensitivity points (what CI runs; under 5 minutes on 2 cores).
    #[arg(long)]
    pub quick: bool,
    /// Print results.json on standard output too.
    #[arg(long)]
    pub json: bool,
    /// Stage file; default `stages/piline-single-axis.toml` (current directory, else the
    /// repository this binary was built from).
    #[arg(long)]
    pub stage: Option<PathBuf>,
    /// Override a stage key on every run (`x.friction.mu_static=0.28`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Base seed of every seeded quantity.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write into a non-empty output directory that holds no earlier reproduction.
    #[arg(long)]
    pub force: bool,
    /// Run only these experiments (comma-separated: constant_velocity, sine, noise,
    /// force_waveforms, sensitivity).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Configurations of the constant-velocity, sine and noise tables, comma-separated, each
    /// `DRIVE[+CONTROLLER]` (registered type names, `resodrive plugins`): e.g.
    /// `single_source,dsdf,single_source+lugre_compensated`. Default the paper's pair.
    #[arg(long, value_delimiter = ',')]
    pub compare: Vec<String>,
    /// Multiply every run's duration (for tests; 1 = as documented).
    #[arg(long, default_value_t = 1.0, hide = true)]
    pub duration_scale: Real,
}

fn bad(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Checks or creates the output directory (see the module docs).
fn prepare_out(out: &Path, force: bool) -> Result<(), Error> {
    if out.is_file() {
        return Err(bad(format!(
            "--out {}: is a file, not a directory",
            out.display()
        )));
    }
    if out.is_dir() {
        let earlier = out.join("results.json").is_file() || out.join("report.md").is_file();
        let empty = std::fs::read_dir(out).map_err(io(out))?.next().is_none();
        if !empty && !earlier && !force {
            return Err(bad(format!(
                "--out {}: a non-empty directory without an earlier reproduction in it; \
                 pass --force to write into it anyway",
                out.display()
            )));
        }
        return Ok(());
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !parent.is_dir() {
        return Err(bad(format!(
            "--out {}: its parent {} does not exist",
            out.display(),
            parent.display()
        )));
    }
    std::fs::create_dir(out).map_err(io(out))
}

/// The command line as it would reproduce this output.
fn invocation(args: &Args, stage: &Path) -> String {
    let mut s = format!("resodrive reproduce --out {}", args.out.display());
    if args.quick {
        s.push_str(" --quick");
    }
    s.push_str(&format!(
        " --stage {} --seed {}",
        stage.display(),
        args.seed
    ));
    for o in &args.sets {
        s.push_str(&format!(" --set '{o}'"));
    }
    if !args.only.is_empty() {
        s.push_str(&format!(" --only {}", args.only.join(",")));
    }
    if !args.compare.is_empty() {
        s.push_str(&format!(" --compare {}", args.compare.join(",")));
    }
    if args.duration_scale != 1.0 {
        s.push_str(&format!(" --duration-scale {}", args.duration_scale));
    }
    s
}

/// The `--compare` list, every name checked against the registry (bad input, exit 2, with
/// the registered names), no configuration twice.
fn parse_compare(items: &[String]) -> Result<Vec<Configuration>, Error> {
    let registry = super::plugins::registry();
    let mut out: Vec<Configuration> = Vec::new();
    for item in items {
        let c = Configuration::parse(item).map_err(|e| bad(format!("--compare {e}")))?;
        if !registry.drive_schemes.contains(&c.drive) {
            return Err(bad(format!(
                "--compare {item}: `{}` is not a registered drive scheme; allowed: {}",
                c.drive,
                quoted(&registry.drive_schemes)
            )));
        }
        if let Some(ctrl) = &c.controller
            && !registry.controllers.contains(ctrl)
        {
            return Err(bad(format!(
                "--compare {item}: `{ctrl}` is not a registered controller; allowed: {}",
                quoted(&registry.controllers)
            )));
        }
        if out.contains(&c) {
            return Err(bad(format!("--compare {item}: given twice")));
        }
        out.push(c);
    }
    Ok(out)
}

fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs `resodrive reproduce`.
pub fn run(args: Args) -> Result<(), Error> {
    let repo_root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let stage = args
        .stage
        .clone()
        .unwrap_or_else(|| reproduce::default_stage_path(&repo_root));
    let mut only = Vec::new();
    for name in &args.only {
        let kind = ExperimentKind::parse(name).ok_or_else(|| {
            let names: Vec<_> = ExperimentKind::ALL
                .iter()
                .map(|k| format!("`{}`", k.as_str()))
                .collect();
            bad(format!(
                "--only {name}: no such experiment; allowed: {}",
                names.join(", ")
            ))
        })?;
        only.push(kind);
    }
    let compare = if args.compare.is_empty() {
        Configuration::paper_pair()
    } else {
        parse_compare(&args.compare)?
    };
    let options = Options {
        stage_path: stage.clone(),
        sets: args.sets.clone(),
        seed: args.seed,
        quick: args.quick,
        only,
        duration_scale: args.duration_scale,
        compare,
    };
    let plan = reproduce::plan(&options)?;
    prepare_out(&args.out, args.force)?;

    let bar = Progress::new(plan.total_cycles(), "reproduce: servo cycles");
    let stop = AtomicBool::new(false);
    let mut outcome = reproduce::execute(&plan, &|done, _| bar.set(done), &stop);
    bar.finish();

    let sounds = write_sounds(&args.out, &mut outcome)?;
    let figure_errors = figures::draw_all(&args.out, &outcome);
    let stage_text = plan.stage.self_contained_source();
    let inputs = report::ReportInputs {
        stage_source: &stage_text,
        invocation: &invocation(&args, &stage),
        sounds,
        figure_errors,
    };
    let text = report::markdown(&outcome.results, &inputs);
    let report_path = args.out.join("report.md");
    std::fs::write(&report_path, text).map_err(io(&report_path))?;
    let json =
        serde_json::to_string_pretty(&outcome.results).map_err(|e| Error::Run(e.to_string()))?;
    let json_path = args.out.join("results.json");
    std::fs::write(&json_path, format!("{json}\n")).map_err(io(&json_path))?;

    if args.json {
        print_json(&outcome.results)?;
    } else {
        let r = &outcome.results;
        let met = r.targets.iter().filter(|t| t.pass).count();
        crate::outln!(
            "{}: {} runs in {:.1} s; {met} of {} targets met; report in {}",
            r.meta.stage,
            r.meta.runs,
            r.meta.wall_s,
            r.targets.len(),
            report_path.display()
        )?;
        for t in &r.targets {
            crate::outln!(
                "  {:7} {}: {}",
                if t.pass { "meets" } else { "MISSES" },
                t.id,
                t.simulation
            )?;
        }
    }
    if outcome.results.meta.interrupted {
        return Err(Error::Interrupted);
    }
    Ok(())
}

/// The velocity whose vibrator noise is written as sound [mm/s] (the issue: 0.2 mm/s).
const SOUND_VELOCITY_MM_S: Real = 0.2;

/// WAV file name of one drive's noise.
fn wav_name(drive: &Drive) -> String {
    format!(
        "noise_{}mm_s_{}.wav",
        reproduce::num(SOUND_VELOCITY_MM_S),
        drive.as_str()
    )
}

/// Writes the 0.2 mm/s vibrator noise of both drives as 48 kHz WAVs with one gain (the
/// louder signal peaks at −1 dBFS), records the files and gain in the noise rows, and
/// returns a line per file for the report.
fn write_sounds(out: &Path, outcome: &mut Reproduction) -> Result<Vec<(String, String)>, Error> {
    let Some(plot) = outcome
        .plots
        .noise
        .iter()
        .find(|p| p.velocity_mm_s == SOUND_VELOCITY_MM_S)
    else {
        return Ok(Vec::new());
    };
    let peak = plot
        .drives
        .iter()
        .flat_map(|(_, s, _)| s.iter())
        .fold(0.0, |m: Real, v| m.max(v.abs()));
    let gain = auto_gain(peak);
    let mut lines = Vec::new();
    let mut resampled = Vec::new();
    for (drive, signal, _) in &plot.drives {
        resample_linear(
            signal,
            plot.sample_rate_hz,
            Real::from(WAV_SAMPLE_RATE_HZ),
            &mut resampled,
        );
        let name = wav_name(drive);
        let path = out.join(&name);
        let comment = format!(
            "resodrive reproduce: vibrator tip velocity, {} drive at {} mm/s; gain {gain:e} full scale per m/s \
             (the same for both drives); servo rate {} Hz linearly resampled to {WAV_SAMPLE_RATE_HZ} Hz",
            drive.as_str(),
            reproduce::num(SOUND_VELOCITY_MM_S),
            plot.sample_rate_hz
        );
        let file = std::fs::File::create(&path).map_err(io(&path))?;
        write_wav_mono_16(file, &resampled, WAV_SAMPLE_RATE_HZ, gain, &comment)
            .map_err(|e| Error::Run(format!("{}: {e}", path.display())))?;
        let own_peak = signal.iter().fold(0.0, |m: Real, v| m.max(v.abs()));
        lines.push((
            name.clone(),
            format!(
                "{} vibrator noise at {} mm/s, {:.2} s, gain {gain:.4e} full scale per m/s (both files), peak {:.1} dBFS",
                drive.label(),
                reproduce::num(SOUND_VELOCITY_MM_S),
                resampled.len() as Real / Real::from(WAV_SAMPLE_RATE_HZ),
                if own_peak > 0.0 { 20.0 * (own_peak * gain).log10() } else { -120.0 }
            ),
        ));
        for row in outcome.results.noise.iter_mut().filter(|r| {
            r.axis == plot.axis && r.velocity_mm_s == SOUND_VELOCITY_MM_S && r.drive == *drive
        }) {
            row.wav_file = Some(name.clone());
            row.wav_gain_full_scale_per_m_s = Some(gain);
        }
    }
    Ok(lines)
}
