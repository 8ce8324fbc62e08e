//! `report.md`, composed from the results alone: every number and every verdict in it is
//! one of [`Results`]'s, and the section "What agrees and what does not" is generated from
//! the verdicts, so it can claim no agreement the numbers do not show.

use super::experiments::{
    CV_DURATION_FULL_S, NOISE_DURATION_FULL_S, RAMP_ACCELERATION_M_S2, REVERSAL_WINDOW_S,
    SETTLE_EXTRA_S, SINES,
};
use super::{Drive, Results, Verdict, num, steady};
use resodrive_core::Real;
use std::fmt::Write;

/// File name of the sensitivity figure.
pub const SENSITIVITY_FIGURE: &str = "sensitivity.png";

/// What the report needs besides the results.
#[derive(Clone, Debug, Default)]
pub struct ReportInputs<'a> {
    /// The stage file's text as read (quoted whole: its comments give the reasons).
    pub stage_source: &'a str,
    /// The command line that produced the report.
    pub invocation: &'a str,
    /// Files written besides the figures (WAVs), with a line each.
    pub sounds: Vec<(String, String)>,
    /// Figures that could not be drawn, with why.
    pub figure_errors: Vec<String>,
}

fn verdict(v: Verdict) -> &'static str {
    match v {
        Verdict::Meets => "meets",
        Verdict::Misses => "**misses**",
        Verdict::NoTarget => "no target",
    }
}

fn opt(v: Option<Real>, digits: usize) -> String {
    v.map_or("—".into(), |v| format!("{v:.digits$}"))
}

/// `report.md`.
pub fn markdown(results: &Results, inputs: &ReportInputs<'_>) -> String {
    let mut md = String::new();
    let m = &results.meta;
    let met = results.targets.iter().filter(|t| t.pass).count();
    let _ = writeln!(md, "# Reproduction of the DSDF paper in simulation\n");
    let _ = writeln!(
        md,
        "Stage **{}** (`{}`), {} `{}`, seed {}, {} mode{}. {} of {} decidable targets met: \
         **{} of {} predictions hold**; {} of {} fitted targets met (the controller was calibrated on the \
         paper's single-source data only, `tools/fit_controller.py`; fitted targets are not evidence).\n",
        m.stage,
        m.stage_file,
        if m.axes.len() > 1 { "axes" } else { "axis" },
        if m.axes.is_empty() {
            m.axis.clone()
        } else {
            m.axes.join("`, `")
        },
        m.seed,
        if m.quick { "quick" } else { "full" },
        if m.duration_scale != 1.0 {
            format!(" (durations ×{})", num(m.duration_scale))
        } else {
            String::new()
        },
        met,
        results.targets.len(),
        m.predictions_held,
        m.predictions,
        m.fitted_met,
        m.fitted
    );
    let _ = writeln!(
        md,
        "Made by `{}` (resodrive {}): {} distinct simulation runs, {} servo cycles, {:.1} s wall-clock ({:.1} s of run time summed over threads).{}\n",
        inputs.invocation,
        m.version,
        m.runs,
        m.servo_cycles,
        m.wall_s,
        m.cpu_s,
        if m.interrupted {
            " **Interrupted: some runs stopped early; the numbers cover what ran.**"
        } else {
            ""
        }
    );
    let _ = writeln!(
        md,
        "Both drives run the same stage, controller and gains: the two runs of every pair differ only in \
         the override `<axis>.drive.type=single_source` or `=dsdf` (the loader drops the DSDF-only keys \
         when the type changes). Each row's `run.stage_fingerprint` in `results.json` is a hash of the \
         loaded stage without its drive tables: equal within a pair.\n"
    );
    if !m.compare.is_empty() {
        let _ = writeln!(
            md,
            "With `--compare`, the constant-velocity, sine and noise tables hold a row per configuration; \
             a `DRIVE+CONTROLLER` configuration also replaces the controller table (section \
             \"Comparison of configurations\"). The force waveforms and the sensitivity spread run the pair.\n"
        );
    }

    // The table against the paper.
    let _ = writeln!(md, "## Paper against simulation\n");
    if results.targets.is_empty() {
        let _ = writeln!(md, "No target could be decided with the experiments run.\n");
    } else {
        let _ = writeln!(
            md,
            "| target | role | paper | rule | simulation | verdict |\n|---|---|---|---|---|---|"
        );
        for t in &results.targets {
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {} | {} | {} |",
                t.id,
                t.role.as_str(),
                t.paper,
                t.rule,
                t.simulation,
                verdict(t.verdict)
            );
        }
        md.push('\n');
    }

    agreement_section(&mut md, results);
    model_changes_section(&mut md);
    if !results.meta.compare.is_empty() {
        comparison_section(&mut md, results);
    }

    if !results.constant_velocity.is_empty() {
        let _ = writeln!(md, "## Constant velocity (Figs. 18–23): the steady state\n");
        let seeds = results.constant_velocity[0].seeds.len();
        let _ = writeln!(
            md,
            "Ramp from rest at {} mm/s² to the velocity. Each run is measured from its own settle point: the later of {} s and {} stick-slip periods after the first stick→slip onset (module `steady`), to the end; the start-up before it is the next table. Errors are command − encoder, the mean over {seeds} seed{} with the smallest and largest seed's in brackets. ω0 is the steady stick→slip rate (mean over the seeds that stick-slip), beside the friction force's fundamental (its cross-check) and the vibrator spectrum's peak (which locks onto ω_n or a harmonic and is not ω0).\n",
            num(RAMP_ACCELERATION_M_S2 * 1e3),
            num(steady::T_MIN_S),
            num(steady::STEADY_PERIODS),
            if seeds == 1 { "" } else { "s" }
        );
        let _ = writeln!(
            md,
            "| axis | mm/s | drive | max error nm [seeds] | rms nm | paper | rule | verdict | steady from s | periods | ω0 rad/s | friction fundamental rad/s | spectrum peak rad/s | mean mm/s | ripple |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &results.constant_velocity {
            let paper = match (r.paper_nm, r.paper_relation.as_deref()) {
                (Some(p), Some(rel)) => format!("{rel} {} nm", num(p)),
                _ => "—".into(),
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} [{:.1}–{:.1}] | {:.1} | {} | {} | {} | {:.3} | {:.1} | {} | {} | {} | {:.6} | {:.3} |",
                r.axis,
                num(r.velocity_mm_s),
                r.drive.label(),
                r.max_abs_error_nm,
                r.max_abs_error_nm_min,
                r.max_abs_error_nm_max,
                r.rms_error_nm,
                paper,
                r.target,
                verdict(r.verdict),
                r.steady_from_s,
                r.stick_slip_periods,
                opt(r.stick_slip_rad_s, 0),
                opt(r.friction_fundamental_rad_s, 0),
                opt(r.spectrum_peak_rad_s, 0),
                r.mean_velocity_mm_s,
                r.velocity_ripple,
            );
        }
        md.push('\n');
        let _ = writeln!(md, "### Start-up (first seed)\n");
        let _ = writeln!(
            md,
            "| axis | mm/s | drive | first breakaway s | peak error before the steady state nm | within 10 nm from s |\n|---|---|---|---|---|---|"
        );
        for r in &results.constant_velocity {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.1} | {} |",
                r.axis,
                num(r.velocity_mm_s),
                r.drive.label(),
                opt(r.startup.first_breakaway_s, 4),
                r.startup.peak_error_nm,
                r.startup
                    .settled_within_10nm_s
                    .map_or("never".into(), |t| format!("{t:.3}")),
            );
        }
        md.push('\n');
        let mut seen = Vec::new();
        for r in &results.constant_velocity {
            if !seen.contains(&r.figure) {
                let _ = writeln!(
                    md,
                    "![{} mm/s, both drives]({})\n",
                    num(r.velocity_mm_s),
                    r.figure
                );
                seen.push(r.figure.clone());
            }
        }
    }

    if !results.sine.is_empty() {
        let _ = writeln!(md, "## Sines (Figs. 24–27)\n");
        let _ = writeln!(
            md,
            "`reversal_error_nm` is the largest |error| within ±{} ms of each direction change after the start (the runs start at rest at −A, a reversal that is excluded).\n",
            num(REVERSAL_WINDOW_S * 1e3)
        );
        let _ = writeln!(
            md,
            "| axis | amplitude mm | f Hz | peak mm/s | drive | reversal error nm | reversal rms nm | reversals | max error nm | rms nm |\n|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &results.sine {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.2} | {} | {:.1} | {:.1} | {} | {:.1} | {:.1} |",
                r.axis,
                num(r.amplitude_mm),
                num(r.frequency_hz),
                r.peak_velocity_mm_s,
                r.drive.label(),
                r.reversal_error_nm,
                r.reversal_rms_nm,
                r.reversals,
                r.max_abs_error_nm,
                r.rms_error_nm
            );
        }
        md.push('\n');
        let mut seen = Vec::new();
        for r in &results.sine {
            if !seen.contains(&r.figure) {
                let _ = writeln!(md, "![{} mm sine]({})\n", num(r.amplitude_mm), r.figure);
                if r.reversals > 0 {
                    let zoom = r.figure.replace(".png", "_reversal.png");
                    let _ = writeln!(
                        md,
                        "![{} mm sine at the first counted reversal]({zoom})\n",
                        num(r.amplitude_mm)
                    );
                }
                seen.push(r.figure.clone());
            }
        }
    }

    if !results.noise.is_empty() {
        let _ = writeln!(md, "## Noise (Sec. II-D)\n");
        let _ = writeln!(
            md,
            "Level: A-weighted vibrator tip velocity θ̇·l/2, dB re 1 nm/s, 20 Hz – 10 kHz (the signal is sampled once per servo cycle, so content at and above 10 kHz, DSDF's servo-rate excitation included, is not in it). Both from the run's steady state. ω0: the stick→slip rate; beside it the friction force's fundamental and the spectrum's strongest peak 5–2000 Hz.\n"
        );
        let _ = writeln!(
            md,
            "| axis | mm/s | drive | level dB | ω0 rad/s | friction fundamental rad/s | spectrum peak rad/s | paper ω0 | F_a N | eq. 15 A rad | measured A rad | measured/eq. 15 |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &results.noise {
            let f = r.forced_amplitude.as_ref();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.axis,
                num(r.velocity_mm_s),
                r.drive.label(),
                r.noise_level_db,
                opt(r.stick_slip_rad_s, 0),
                opt(r.friction_fundamental_rad_s, 0),
                opt(r.dominant_rad_s, 0),
                r.paper_dominant_rad_s
                    .map_or("—".into(), |w| format!("≈ {w:.0}")),
                f.map_or("—".into(), |f| format!("{:.3}", f.f_a_n)),
                f.map_or("—".into(), |f| format!(
                    "{:.2e}",
                    f.predicted_amplitude_rad
                )),
                f.map_or("—".into(), |f| format!(
                    "{:.2e}",
                    f.measured_amplitude_rad
                )),
                f.map_or("—".into(), |f| opt(f.measured_over_predicted, 2)),
            );
        }
        md.push('\n');
        let _ = writeln!(
            md,
            "Eq. 15: A = F_a (d − w/2) / (k_θ (1 − (ω0/ω_n)²)) with ω0 the run's stick→slip rate, F_a the P99 − P1 spread of the servo-cycle mean tip friction force after settling (the paper's F_a is the difference between the static friction level and the lowest vibrator force, eq. 10), k_θ and ω_n from the motor figures below, and d − w/2 from the motor table; the measured A is half the P99 − P1 spread of the rocking angle. Eq. 15 has no damping and a sinusoidal forcing, so it is an order-of-magnitude check.\n"
        );
        let mut seen = Vec::new();
        for r in &results.noise {
            if !seen.contains(&r.figure) {
                let _ = writeln!(
                    md,
                    "![vibrator spectra at {} mm/s]({})\n",
                    num(r.velocity_mm_s),
                    r.figure
                );
                seen.push(r.figure.clone());
            }
        }
        for (file, line) in &inputs.sounds {
            let _ = writeln!(md, "- [{file}]({file}): {line}");
        }
        if !inputs.sounds.is_empty() {
            md.push('\n');
        }
    }

    if !results.force_waveforms.is_empty() {
        let _ = writeln!(md, "## Force waveforms (Figs. 9, 10, 13–16)\n");
        let _ = writeln!(
            md,
            "Substep by substep over two servo cycles after a steady run.\n"
        );
        let _ = writeln!(
            md,
            "| mm/s | drive | start s | substeps | max drive N | mean drive N | mean friction N | normal load N | max |a| m/s² | stuck fraction |\n|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &results.force_waveforms {
            let _ = writeln!(
                md,
                "| {} ({}) | {} | {:.4} | {} | {:.3} | {:.3} | {:.3} | {:.2}–{:.2} | {:.3} | {:.2} |",
                num(r.velocity_mm_s),
                r.speed,
                r.drive.label(),
                r.start_s,
                r.substeps,
                r.max_drive_force_n,
                r.mean_drive_force_n,
                r.mean_friction_n,
                r.min_normal_load_n,
                r.max_normal_load_n,
                r.max_abs_acceleration_m_s2,
                r.stuck_fraction
            );
        }
        md.push('\n');
        for r in &results.force_waveforms {
            let _ = writeln!(
                md,
                "![{} at {} mm/s]({})\n",
                r.drive.label(),
                num(r.velocity_mm_s),
                r.figure
            );
        }
    }

    if !results.sensitivity.is_empty() {
        let _ = writeln!(md, "## Sensitivity: the DSDF advantage over a spread\n");
        let _ = writeln!(
            md,
            "Advantage = single-source steady max error / DSDF steady max error, on constant-velocity runs of one seed each; the issue's rule is ≥ 10 at ≥ 80 % of the points.\n"
        );
        let _ = writeln!(
            md,
            "| parameter | point | mm/s | single-source nm | single-source ω0 rad/s | DSDF nm | advantage | ≥ 10× |\n|---|---|---|---|---|---|---|---|"
        );
        for r in &results.sensitivity {
            let _ = writeln!(
                md,
                "| {} | {}{} | {} | {:.1} | {} | {:.1} | {} | {} |",
                r.parameter,
                r.label,
                if r.baseline { " (baseline)" } else { "" },
                num(r.velocity_mm_s),
                r.single_source_max_abs_error_nm,
                opt(r.single_source_stick_slip_rad_s, 0),
                r.dsdf_max_abs_error_nm,
                opt(r.advantage, 2),
                if r.meets_10x { "yes" } else { "no" }
            );
        }
        md.push('\n');
        let _ = writeln!(md, "![sensitivity]({SENSITIVITY_FIGURE})\n");
        let _ = writeln!(md, "Overrides of each point:\n");
        let mut seen: Vec<&str> = Vec::new();
        for r in &results.sensitivity {
            if !seen.contains(&r.label.as_str()) {
                seen.push(&r.label);
                let o = if r.overrides.is_empty() {
                    "none".to_string()
                } else {
                    r.overrides
                        .iter()
                        .map(|o| format!("`--set {o}`"))
                        .collect::<Vec<_>>()
                        .join(" ")
                };
                let _ = writeln!(md, "- {} / {}: {o}, seed {}", r.parameter, r.label, r.seed);
            }
        }
        md.push('\n');
    }

    for e in &inputs.figure_errors {
        let _ = writeln!(md, "- figure not drawn: {e}");
    }

    choices_section(&mut md, results, inputs);
    runs_section(&mut md, results);
    md
}

/// The paper's bound on DSDF's constant-velocity error [nm] (abstract, Figs. 21–23: "less
/// than 10 nm" from 0.001 to 1 mm/s): what "precise low-speed motion" means in the claims.
const PAPER_PRECISION_NM: Real = 10.0;

/// The `--compare` section: a column per configuration for the constant-velocity, sine and
/// noise results, and what they show about the paper's claims, every sentence a comparison
/// of two numbers in the tables.
/// One row of a comparison table: its (axis, velocity or amplitude) and each
/// configuration's result there.
type ComparisonRow<'a, R> = ((String, Real), Vec<Option<&'a R>>);

/// The rows of one comparison table: each distinct (axis, value) in order of first
/// appearance, with the result of every configuration at it (`None` where one is missing).
fn by_configuration<'a, R>(
    rows: &'a [R],
    configs: &[Drive],
    key: impl Fn(&R) -> (&str, Real),
    drive: impl Fn(&R) -> &Drive,
) -> Vec<ComparisonRow<'a, R>> {
    let mut keys: Vec<(String, Real)> = Vec::new();
    for r in rows {
        let (axis, value) = key(r);
        if !keys.iter().any(|(a, v)| a == axis && *v == value) {
            keys.push((axis.to_string(), value));
        }
    }
    keys.into_iter()
        .map(|(axis, value)| {
            let found = configs
                .iter()
                .map(|c| {
                    rows.iter()
                        .find(|r| key(r) == (axis.as_str(), value) && drive(r) == c)
                })
                .collect();
            ((axis, value), found)
        })
        .collect()
}

/// One line of a comparison table: `| axis, value |`, then each configuration's cell (`—`
/// where it has no result).
fn table_line<R>(
    axis: &str,
    value: Real,
    rows: &[Option<&R>],
    cell: impl Fn(&R) -> String,
) -> String {
    let mut line = format!("| {axis}, {} |", num(value));
    for r in rows {
        match r {
            Some(r) => {
                let _ = write!(line, " {} |", cell(r));
            }
            None => line.push_str(" — |"),
        }
    }
    line
}

/// The finding of a configuration's `value` against DSDF's, both in `unit`, smaller being
/// better: the paper's claim (`paper`) is not borne out where the other configuration is as
/// small or smaller, borne out (`won` says how) where DSDF is smaller.
fn against_dsdf(
    what: &str,
    label: &str,
    value: Real,
    dsdf: Real,
    unit: &str,
    paper: &str,
    won: &str,
) -> String {
    let claim = if value <= dsdf {
        format!("**not borne out** (the paper: {paper})")
    } else {
        format!("borne out ({won})")
    };
    format!("{what}: {label} {value:.1} {unit} against DSDF {dsdf:.1} {unit}: {claim}.")
}

fn comparison_section(md: &mut String, results: &Results) {
    let configs = &results.meta.compare;
    let _ = writeln!(
        md,
        "## Comparison of configurations
"
    );
    let _ = writeln!(
        md,
        "Configurations (`--compare`): {}. Every run of a configuration is the stage as given with only \
         `<axis>.drive.type=DRIVE` and, for `DRIVE+CONTROLLER`, the axis' controller table replaced \
         (for `lugre_compensated`: the stage's fitted PID core kept as its `feedback`, the observer sized \
         from the axis' friction law; the exact table is in each row's `run.overrides`).\n",
        configs
            .iter()
            .map(|c| format!("`{c}` ({})", c.label()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let header = |first: &str| {
        let mut h = format!("| {first} |");
        let mut rule = String::from("|---|");
        for c in configs {
            let _ = write!(h, " {} |", c.label());
            rule.push_str("---|");
        }
        format!("{h}\n{rule}")
    };
    let dsdf = Drive::dsdf();
    let mut findings: Vec<String> = Vec::new();

    // Constant velocity: steady max error (rms).
    let cv = by_configuration(
        &results.constant_velocity,
        configs,
        |r| (r.axis.as_str(), r.velocity_mm_s),
        |r| &r.drive,
    );
    if !cv.is_empty() {
        let _ = writeln!(
            md,
            "Constant velocity, steady state: max |error| nm (rms nm), mean over the seeds.\n\n{}",
            header("axis, mm/s")
        );
        for ((axis, v), rows) in &cv {
            let line = table_line(axis, *v, rows, |r| {
                format!("{:.1} ({:.1})", r.max_abs_error_nm, r.rms_error_nm)
            });
            let _ = writeln!(md, "{line}");
            let present: Vec<_> = rows.iter().flatten().collect();
            if let Some(best) = present
                .iter()
                .min_by(|a, b| a.max_abs_error_nm.total_cmp(&b.max_abs_error_nm))
            {
                findings.push(format!(
                    "{} mm/s ({axis}): smallest steady max error {} ({:.1} nm).",
                    num(*v),
                    best.drive.label(),
                    best.max_abs_error_nm
                ));
            }
            let d = present.iter().find(|r| r.drive == dsdf);
            for r in &present {
                if r.drive.is_dsdf() {
                    continue;
                }
                if let Some(d) = d {
                    findings.push(against_dsdf(
                        &format!("{} mm/s", num(*v)),
                        &r.drive.label(),
                        r.max_abs_error_nm,
                        d.max_abs_error_nm,
                        "nm",
                        "DSDF beats the conventional methods",
                        "DSDF smaller",
                    ));
                }
                if r.drive.controller.is_some() {
                    let plain = Drive::drive(&r.drive.drive);
                    if let Some(p) = present.iter().find(|x| x.drive == plain) {
                        findings.push(format!(
                            "{} mm/s: {} {:.1} nm against {} with the stage's controller {:.1} nm: the controller {} the steady max error (×{:.2}).",
                            num(*v),
                            r.drive.label(),
                            r.max_abs_error_nm,
                            p.drive.label(),
                            p.max_abs_error_nm,
                            if r.max_abs_error_nm < p.max_abs_error_nm { "lowers" } else { "does not lower" },
                            if p.max_abs_error_nm > 0.0 { r.max_abs_error_nm / p.max_abs_error_nm } else { Real::NAN }
                        ));
                    }
                    let precise = r.max_abs_error_nm < PAPER_PRECISION_NM;
                    findings.push(format!(
                        "{} mm/s: the paper says model-based control cannot reach precise low-speed motion; {} reaches {:.1} nm, {} the {} nm DSDF bound: {}.",
                        num(*v),
                        r.drive.label(),
                        r.max_abs_error_nm,
                        if precise { "inside" } else { "outside" },
                        num(PAPER_PRECISION_NM),
                        if precise { "**not borne out**" } else { "borne out" }
                    ));
                }
            }
        }
        md.push('\n');
    }

    // Sines: the reversal error.
    let sines = by_configuration(
        &results.sine,
        configs,
        |r| (r.axis.as_str(), r.amplitude_mm),
        |r| &r.drive,
    );
    if !sines.is_empty() {
        let _ = writeln!(
            md,
            "Sines: max |error| within ±{} ms of a reversal nm (max |error| over the run nm).\n\n{}",
            num(REVERSAL_WINDOW_S * 1e3),
            header("axis, amplitude mm")
        );
        for ((axis, a), rows) in &sines {
            let line = table_line(axis, *a, rows, |r| {
                if r.reversals > 0 {
                    format!("{:.1} ({:.1})", r.reversal_error_nm, r.max_abs_error_nm)
                } else {
                    format!("no reversal ({:.1})", r.max_abs_error_nm)
                }
            });
            let _ = writeln!(md, "{line}");
            // A sine without a counted reversal has no reversal error to compare.
            let present: Vec<_> = rows.iter().flatten().filter(|r| r.reversals > 0).collect();
            if let Some(d) = present.iter().find(|r| r.drive == dsdf) {
                for r in present.iter().filter(|r| !r.drive.is_dsdf()) {
                    findings.push(against_dsdf(
                        &format!("sine {} mm: reversal error", num(*a)),
                        &r.drive.label(),
                        r.reversal_error_nm,
                        d.reversal_error_nm,
                        "nm",
                        "DSDF reverses with the smaller error",
                        "DSDF smaller",
                    ));
                }
            }
        }
        md.push('\n');
    }

    // Noise: the A-weighted level.
    let noise = by_configuration(
        &results.noise,
        configs,
        |r| (r.axis.as_str(), r.velocity_mm_s),
        |r| &r.drive,
    );
    if !noise.is_empty() {
        let _ = writeln!(
            md,
            "Noise: A-weighted vibrator tip velocity level dB re 1 nm/s (steady ω0 rad/s, — without stick-slip).\n\n{}",
            header("axis, mm/s")
        );
        for ((axis, v), rows) in &noise {
            let line = table_line(axis, *v, rows, |r| {
                format!("{:.1} ({})", r.noise_level_db, opt(r.stick_slip_rad_s, 0))
            });
            let _ = writeln!(md, "{line}");
            let present: Vec<_> = rows.iter().flatten().collect();
            if let Some(d) = present.iter().find(|r| r.drive == dsdf) {
                for r in present.iter().filter(|r| !r.drive.is_dsdf()) {
                    findings.push(against_dsdf(
                        &format!("noise {} mm/s", num(*v)),
                        &r.drive.label(),
                        r.noise_level_db,
                        d.noise_level_db,
                        "dB",
                        "the conventional drives stay noisy, DSDF is quiet",
                        "DSDF quieter",
                    ));
                }
            }
        }
        md.push('\n');
    }
    if !findings.is_empty() {
        let _ = writeln!(
            md,
            "What the comparison shows (each line two numbers of the tables above):\n"
        );
        for f in &findings {
            let _ = writeln!(md, "- {f}");
        }
        md.push('\n');
    }
}

fn agreement_section(md: &mut String, results: &Results) {
    let _ = writeln!(md, "## What agrees and what does not\n");
    let (pass, fail): (Vec<_>, Vec<_>) = results.targets.iter().partition(|t| t.pass);
    let role = |t: &super::targets::Target| t.role.as_str();
    if pass.is_empty() {
        let _ = writeln!(md, "**Agrees:** none of the paper's targets is met.\n");
    } else {
        let _ = writeln!(
            md,
            "**Agrees** ({} of {}):\n",
            pass.len(),
            results.targets.len()
        );
        for t in &pass {
            let _ = writeln!(
                md,
                "- [{}] {}: {} (rule: {}).",
                role(t),
                t.paper,
                t.simulation,
                t.rule
            );
        }
        md.push('\n');
    }
    if fail.is_empty() {
        let _ = writeln!(md, "**Does not agree:** no target is missed.\n");
    } else {
        let _ = writeln!(
            md,
            "**Does not agree** ({} of {}):\n",
            fail.len(),
            results.targets.len()
        );
        for t in &fail {
            let _ = writeln!(
                md,
                "- [{}] {}: {} — misses (rule: {}).",
                role(t),
                t.paper,
                t.simulation,
                t.rule
            );
            if let Some(note) = super::targets::miss_note(&t.id) {
                let _ = writeln!(md, "  - Tried: {}.", note.tried);
                let _ = writeln!(md, "  - Why it misses: {}.", note.why);
            }
        }
        md.push('\n');
    }
    // ω0 and eq. 15: comparisons the issue asks for, without a pass/fail rule of its own.
    let mut notes = Vec::new();
    for r in results
        .noise
        .iter()
        .filter(|r| r.drive == Drive::single_source())
    {
        if let (Some(w), Some(p)) = (r.dominant_rad_s, r.paper_dominant_rad_s) {
            notes.push(format!(
                "single-source vibrator spectrum peak at {} mm/s: {w:.0} rad/s (the paper's ω0 ≈ {p:.0} rad/s is compared with the stick→slip rate above; the spectrum peak sits near ω_n)",
                num(r.velocity_mm_s),
            ));
        }
        if let Some(f) = &r.forced_amplitude
            && let Some(q) = f.measured_over_predicted
        {
            notes.push(format!(
                "eq. 15 at {} mm/s (single-source): measured rocking {:.2e} rad against {:.2e} rad predicted (×{q:.2})",
                num(r.velocity_mm_s), f.measured_amplitude_rad, f.predicted_amplitude_rad
            ));
        }
    }
    let mut velocities: Vec<Real> = results
        .sensitivity
        .iter()
        .map(|r| r.velocity_mm_s)
        .collect();
    velocities.sort_by(Real::total_cmp);
    velocities.dedup();
    for v in velocities {
        let rows: Vec<_> = results
            .sensitivity
            .iter()
            .filter(|r| r.velocity_mm_s == v)
            .collect();
        let ok = rows.iter().filter(|r| r.meets_10x).count();
        let misses: Vec<&str> = rows
            .iter()
            .filter(|r| !r.meets_10x)
            .map(|r| r.label.as_str())
            .collect();
        notes.push(if misses.is_empty() {
            format!(
                "sensitivity at {} mm/s: the 10× advantage holds at all {} points",
                num(v),
                rows.len()
            )
        } else if ok == 0 {
            format!(
                "sensitivity at {} mm/s: the 10× advantage holds at none of the {} points",
                num(v),
                rows.len()
            )
        } else {
            format!(
                "sensitivity at {} mm/s: the 10× advantage holds at {ok} of {} points; not at {}",
                num(v),
                rows.len(),
                misses.join(", ")
            )
        });
    }
    if !notes.is_empty() {
        let _ = writeln!(
            md,
            "**Other comparisons** (no pass/fail rule in the issue):\n"
        );
        for n in notes {
            let _ = writeln!(md, "- {n}.");
        }
        md.push('\n');
    }
}

/// The model changes the findings pointed to, each a stage key, and why the preset has it
/// or not. Their runs (commands, numbers) are in docs/reproduction.md.
fn model_changes_section(md: &mut String) {
    let _ = writeln!(
        md,
        "## Model changes tried
"
    );
    let _ = writeln!(
        md,
        "Each is an option of the stage file, tested against a plain reference computation, and was evaluated on the fitted preset with both drives in steady state (`--set` as shown; the runs, commands and numbers are in docs/reproduction.md). None is in the preset:
"
    );
    for (what, key, verdict) in [
        (
            "(a) DSDF's f2 tone as a two-sided tangential dither under the f1 push (paper Sec. III)",
            "x.motor.averaged_tangential=\"dither\"",
            "dropped: single-source unchanged (one tone reads the same), DSDF better under Stribeck at 0.025 mm/s but worse at 1 mm/s and at both sine reversals; the dither averages to zero over each servo-rate beat, so the servo-scale breakaway (effort ≈ 0.41) stays",
        ),
        (
            "(b) friction falling with slip speed at the tip (Stribeck, LuGre)",
            "x.friction={ type = \"stribeck\", … }",
            "dropped: with v_s above the commanded speed single-source loses its stick-slip, and for every v_s DSDF stick-slips at 0.1 mm/s through its dead zone, contradicting the paper's DSDF; the sensitivity table keeps both laws' rows",
        ),
        (
            "(c) the rocking θ changing the normal load through the prestress springs' lever (eqs. 1 and 11: N = 2F_p ∓ 2k_p l_p θ − F_acy, spring rate k_p assumed)",
            "x.motor.rocking_normal_load=\"lever\" (or \"lever_mirrored\"), x.motor.preload_spring_rate_n_per_m",
            "dropped: the prediction count is unchanged at k_p = 5000 N/m with either sign and falls by one at 2e4 N/m; the rocking swings only while the slider slips (stuck, the net tip force is zero), so it modulates the load at ω_n during slip — DSDF's error at 0.1 and 1 mm/s and single-source's 0.1 mm sine reversal grow — and it cannot touch the stuck reversal or the dead zone",
        ),
        (
            "(d) a reversal / dead-band feed-forward, the same for both drives",
            "x.controller.deadband_compensation=…",
            "dropped: an offset near DSDF's breakaway effort halves its sine-reversal error but makes it limit-cycle at 0.1 mm/s; no offset reaches the ×5 contrast",
        ),
    ] {
        let _ = writeln!(md, "- {what}: `--set {key}` — {verdict}.");
    }
    let _ = writeln!(
        md,
        "\nWhat the model still lacks for the paper's picture: a contact in which DSDF's fast tangential dither lowers the servo-scale breakaway itself (friction averaged over the dither), so that DSDF has no dead zone at its reversals and under a falling friction law.\n"
    );
}

fn choices_section(md: &mut String, results: &Results, inputs: &ReportInputs<'_>) {
    let _ = writeln!(md, "## Parameter choices and their reasons\n");
    let _ = writeln!(md, "Experiment choices (the paper does not give them):\n");
    let cv: Vec<String> = super::CV_VELOCITIES_MM_S
        .iter()
        .zip(CV_DURATION_FULL_S)
        .map(|(v, d)| format!("{} mm/s: {} s", num(*v), num(d)))
        .collect();
    let _ = writeln!(
        md,
        "- Constant-velocity durations (full; quick runs half): {}. After the settle point at least ten single-source stick-slip periods remain in full mode (the `periods` column counts them); five seeds in full mode, two in quick.",
        cv.join(", ")
    );
    let _ = writeln!(
        md,
        "- Ramps accelerate at {} mm/s² (1 mm/s in 10 ms). The steady state starts at the later of the acceleration phase plus {} ms, 0.25 s, and five stick-slip periods after the first onset (the start-up is reported apart), since the paper's figures show steady motion.",
        num(RAMP_ACCELERATION_M_S2 * 1e3),
        num(SETTLE_EXTRA_S * 1e3)
    );
    let sines: Vec<String> = SINES
        .iter()
        .map(|s| {
            format!(
                "{} mm at {} Hz (peak {:.2} mm/s)",
                num(s.amplitude_mm),
                num(s.frequency_hz),
                s.peak_velocity_mm_s()
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "- Sines: {}. The paper gives amplitudes but not frequencies; these sweep through its slow range (0.001–1 mm/s) at every reversal, stay far below the U-781's 10 mm/s, and have the seconds-long periods of Figs. 24 and 26. They start at rest at −A (phase −π/2). Full mode: two periods; quick: one (two reversals each), plus {} ms so the last window is complete.",
        sines.join("; "),
        num(REVERSAL_WINDOW_S * 1e3 + 5.0)
    );
    let _ = writeln!(
        md,
        "- Reversal window ±{} ms (400 servo cycles): long enough to hold a stick at the reversal and its recovery.",
        num(REVERSAL_WINDOW_S * 1e3)
    );
    let _ = writeln!(
        md,
        "- Noise runs: {} s full (0.5 Hz spectral resolution; ω0 ≈ 150 rad/s is 24 Hz), half in quick mode. WAV files: the 0.2 mm/s vibrator signal of both drives, linearly resampled to 48 kHz, with one gain for both (the louder file peaks at −1 dBFS), so loudness compares.",
        num(NOISE_DURATION_FULL_S)
    );
    let _ = writeln!(
        md,
        "- Force waveforms: 0.025 mm/s (low) and 1 mm/s (high); recorded for two servo cycles starting 0.2 s into the run (steady motion)."
    );
    let _ = writeln!(
        md,
        "- Sensitivity: μs 0.25–0.35 (MODEL.md §2, alumina on alumina); carriage mass ×0.5 and ×2; friction laws Coulomb, Stribeck (v_s = 1 mm/s, δ = 2: Canudas de Wit 1995, Table I) and LuGre (σ0 = 1e7 N/m, DESIGN.md's stage example; σ1 = 2√(σ0 m), the bristle on the moving mass critically damped; v_s = 1 mm/s), each with the stage's μs and μd; friction scatter 0, 1 and 3 % (the motor's seeded `scatter`); mode Q ×0, ×1, ×2 of the stage's (50 and 100 when the stage's modes are ideal: 50 is two servo cycles of envelope time constant); encoder 0.1, 1 and 10 nm; seeds base to base + 4. Quick mode drops the stage's own value from each group (it is the baseline row), the Coulomb row and all seeds but base + 1.\n"
    );

    if !results.meta.motor_figures.is_empty() {
        let _ = writeln!(
            md,
            "Motor figures of the base stage (`resodrive inspect`):\n\n| key | value | what |\n|---|---|---|"
        );
        for f in &results.meta.motor_figures {
            let _ = writeln!(md, "| `{}` | {:.6} | {} |", f.key, f.value, f.doc);
        }
        md.push('\n');
    }
    if !results.meta.sets.is_empty() {
        let _ = writeln!(
            md,
            "User overrides on every run: {}\n",
            results
                .meta
                .sets
                .iter()
                .map(|s| format!("`--set {s}`"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    let _ = writeln!(
        md,
        "The stage file as read (its comments give the reason of every value):\n\n```toml\n{}\n```\n",
        inputs.stage_source.trim_end()
    );
}

fn runs_section(md: &mut String, results: &Results) {
    let _ = writeln!(md, "## Every run\n");
    let _ = writeln!(
        md,
        "The equivalent `resodrive run` command where `run` can express the trajectory; otherwise the trajectory and overrides.\n"
    );
    let mut lines: Vec<String> = Vec::new();
    let mut add = |what: String, run: &super::RunInfo| {
        let line = match &run.command {
            Some(c) => format!("- {what}: `{c}`"),
            None => format!(
                "- {what}: {}, {} s, seed {}, overrides {}",
                run.trajectory,
                num(run.duration_s),
                run.seed,
                run.overrides
                    .iter()
                    .map(|o| format!("`{o}`"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        };
        if !lines.contains(&line) {
            lines.push(line);
        }
    };
    for r in &results.constant_velocity {
        add(
            format!(
                "constant velocity {} mm/s, {}",
                num(r.velocity_mm_s),
                r.drive.label()
            ),
            &r.run,
        );
    }
    for r in &results.sine {
        add(
            format!("sine {} mm, {}", num(r.amplitude_mm), r.drive.label()),
            &r.run,
        );
    }
    for r in &results.noise {
        add(
            format!("noise {} mm/s, {}", num(r.velocity_mm_s), r.drive.label()),
            &r.run,
        );
    }
    for r in &results.force_waveforms {
        add(
            format!(
                "force waveform {} mm/s, {} (substeps of cycles from {:.4} s)",
                num(r.velocity_mm_s),
                r.drive.label(),
                r.start_s
            ),
            &r.run,
        );
    }
    for l in lines {
        let _ = writeln!(md, "{l}");
    }
    md.push('\n');
}
