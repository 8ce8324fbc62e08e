//! `resodrive sweep plan|run|merge`: parameter sweeps (the work is in `resodrive-sweep`).

use resodrive::core::Error;
use resodrive_sweep::{MergeOptions, Plan, RunOptions, Shard, SweepFile};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `resodrive sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand, Debug)]
enum Command {
    /// Print the case count and the first cases without running anything.
    Plan {
        /// Sweep file (TOML).
        sweep: PathBuf,
        /// How many cases to list.
        #[arg(long, default_value_t = 10)]
        first: usize,
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run this shard's cases (all by default); rerunning skips the finished ones.
    Run {
        /// Sweep file (TOML).
        sweep: PathBuf,
        /// Output directory (manifest.json, results.jsonl, records/).
        #[arg(long)]
        out: PathBuf,
        /// `K/N`: the cases with index mod N = K; `slurm`: from SLURM_ARRAY_TASK_ID and
        /// SLURM_ARRAY_TASK_COUNT. Kubernetes indexed Jobs: `$JOB_COMPLETION_INDEX/N`.
        #[arg(long, default_value = "0/1")]
        shard: String,
        /// Threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
    },
    /// Merge run directories into tables, figures and summary.md.
    Merge {
        /// Run directories (one per shard).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier merge's files in --out.
        #[arg(long)]
        force: bool,
    },
}

/// A flag set by SIGINT (Ctrl-C): cases in flight stop and write no row; rerun to resume.
fn interrupt_flag() -> &'static AtomicBool {
    static FLAG: OnceLock<&'static AtomicBool> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
        flag
    })
}

/// Runs `resodrive sweep`.
pub fn run(args: Args) -> Result<(), Error> {
    match args.command {
        Command::Plan { sweep, first, json } => {
            let plan = Plan::new(SweepFile::load(&sweep)?)?;
            let shown: Vec<_> = plan
                .cases
                .iter()
                .take(first)
                .map(|c| serde_json::json!({"index": c.index, "id": c.id, "params": c.params}))
                .collect();
            if json {
                let doc = serde_json::json!({
                    "sweep": plan.sweep.name,
                    "sweep_hash": plan.sweep.sweep_hash(),
                    "case_count": plan.cases.len(),
                    "varied": plan.varied,
                    "metrics": plan.metrics,
                    "cases": shown,
                });
                return super::common::print_json(&doc);
            }
            println!(
                "{}: {} cases; varied: {}",
                plan.sweep.name,
                plan.cases.len(),
                plan.varied.join(", ")
            );
            for c in plan.cases.iter().take(first) {
                println!(
                    "  {:>5} {} {}",
                    c.index,
                    c.id,
                    serde_json::to_string(&c.params).unwrap_or_default()
                );
            }
            if plan.cases.len() > first {
                println!("  … {} more", plan.cases.len() - first);
            }
            Ok(())
        }
        Command::Run {
            sweep,
            out,
            shard,
            jobs,
        } => {
            let shard = Shard::parse(&shard, &|name| std::env::var(name).ok())?;
            let plan = Plan::new(SweepFile::load(&sweep)?)?;
            let stop = interrupt_flag();
            let bar = std::io::stderr().is_terminal().then(|| {
                let bar = indicatif::ProgressBar::new(0);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "cases [{bar:40}] {pos}/{len} {msg} ({eta} left)",
                    )
                    .expect("static template")
                    .progress_chars("=> "),
                );
                bar
            });
            let progress = |p: resodrive_sweep::Progress| {
                if let Some(bar) = &bar {
                    bar.set_length(p.total as u64);
                    bar.set_position(p.done as u64);
                    bar.set_message(format!("{} failed", p.failed));
                }
            };
            let report = resodrive_sweep::run_shard(
                &plan,
                &RunOptions {
                    out: out.clone(),
                    shard,
                    jobs,
                },
                &progress,
                stop,
            );
            if let Some(bar) = &bar {
                bar.finish_and_clear();
            }
            let report = report?;
            println!(
                "shard {shard}: {} cases ({} run now, {} finished earlier), {} failed; results in {}",
                report.shard_cases,
                report.ran,
                report.skipped,
                report.failed.len(),
                out.join(resodrive_sweep::run::RESULTS).display()
            );
            if report.interrupted {
                eprintln!(
                    "interrupted: {} of {} cases have no result yet; rerun the same command to resume",
                    report.shard_cases - report.ran - report.skipped,
                    report.shard_cases
                );
                return Err(Error::Interrupted);
            }
            if let Some((id, error)) = report.failed.first() {
                return Err(Error::Run(format!(
                    "{} of {} cases failed (first: {id}: {error})",
                    report.failed.len(),
                    report.shard_cases
                )));
            }
            Ok(())
        }
        Command::Merge { dirs, out, force } => {
            let report = resodrive_sweep::merge(&MergeOptions {
                inputs: dirs,
                out: out.clone(),
                force,
            })?;
            println!(
                "{} cases: {} ok, {} failed, {} missing, {} duplicated; {} figures; written to {}",
                report.cases,
                report.ok,
                report.failed,
                report.missing.len(),
                report.duplicated.len(),
                report.figures.len(),
                out.display()
            );
            for e in &report.figure_errors {
                eprintln!("figure not drawn: {e}");
            }
            if !report.missing.is_empty() || !report.duplicated.is_empty() {
                return Err(Error::Run(format!(
                    "merged with gaps: missing {} [{}], duplicated {} [{}]",
                    report.missing.len(),
                    report.missing.join(", "),
                    report.duplicated.len(),
                    report.duplicated.join(", ")
                )));
            }
            Ok(())
        }
    }
}
