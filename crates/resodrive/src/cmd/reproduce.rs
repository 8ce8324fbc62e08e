//! `resodrive reproduce`: the paper's experiments, both drives, into a report directory.
//!
//! The experiments, the report, the figures and the sounds are library code
//! (`resodrive-reproduce`, [`output::write`] writes the directory and says which one it
//! accepts); this command parses the flags, shows progress and prints the summary.

use super::common::{Progress, print_json};
use resodrive::core::{Error, Real};
use resodrive::reproduce::{self, Configuration, ExperimentKind, Options, output};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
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
    // The bar is made on the first report, which brings the plan's total.
    let bar: OnceLock<Progress> = OnceLock::new();
    let progress = |done, total| {
        bar.get_or_init(|| Progress::new(total, "reproduce: servo cycles"))
            .set(done)
    };
    let stop = AtomicBool::new(false);
    let written = output::write(
        &options,
        &args.out,
        args.force,
        &invocation(&args, &stage),
        &progress,
        &stop,
    );
    if let Some(bar) = bar.get() {
        bar.finish();
    }
    let outcome = written?;
    let report_path = args.out.join(output::REPORT_FILE);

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
