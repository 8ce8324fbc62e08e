//! A reproduction written into its directory: `report.md`, `results.json`, the PNG (and
//! SVG) figures and the WAV files ([`write`], what `resodrive reproduce` calls).
//!
//! The output directory belongs to the reproduction: files it writes there are overwritten
//! on every run. It is created if its parent exists (otherwise bad input); a path that is a
//! file is refused; a non-empty directory that holds no earlier reproduction (`results.json`
//! or `report.md`) is refused unless `force`, so a typo cannot scatter figures into an
//! unrelated directory.

use crate::{Drive, Options, Reproduction, execute, figures, num, plan, report};
use resodrive_core::{Error, Real};
use resodrive_record::{WAV_SAMPLE_RATE_HZ, auto_gain, resample_linear, write_wav_mono_16};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The report's file name in the output directory.
pub const REPORT_FILE: &str = "report.md";

/// The results document's file name in the output directory.
pub const RESULTS_FILE: &str = "results.json";

/// The velocity whose vibrator noise is written as sound [mm/s].
const SOUND_VELOCITY_MM_S: Real = 0.2;

fn bad(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Plans the reproduction of `options`, prepares `out` (see the module docs; a bad plan is
/// refused before the directory is touched), runs it with `progress(done, total)` in servo
/// cycles and `stop` to cancel, and writes every file. `invocation` is the command line the
/// report quotes. Returns the outcome (`results.meta.interrupted` when `stop` was raised);
/// the report is `out/`[`REPORT_FILE`].
pub fn write(
    options: &Options,
    out: &Path,
    force: bool,
    invocation: &str,
    progress: &(dyn Fn(u64, u64) + Sync),
    stop: &AtomicBool,
) -> Result<Reproduction, Error> {
    let plan = plan(options)?;
    prepare_out(out, force)?;
    let mut outcome = execute(&plan, progress, stop);
    let sounds = write_sounds(out, &mut outcome)?;
    let figure_errors = figures::draw_all(out, &outcome);
    let stage_text = plan.stage.self_contained_source();
    let inputs = report::ReportInputs {
        stage_source: &stage_text,
        invocation,
        sounds,
        figure_errors,
    };
    let text = report::markdown(&outcome.results, &inputs);
    let report_path = out.join(REPORT_FILE);
    std::fs::write(&report_path, text).map_err(io(&report_path))?;
    let json =
        serde_json::to_string_pretty(&outcome.results).map_err(|e| Error::Run(e.to_string()))?;
    let json_path = out.join(RESULTS_FILE);
    std::fs::write(&json_path, format!("{json}\n")).map_err(io(&json_path))?;
    Ok(outcome)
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
        let earlier = out.join(RESULTS_FILE).is_file() || out.join(REPORT_FILE).is_file();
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

/// WAV file name of one drive's noise.
fn wav_name(drive: &Drive) -> String {
    format!(
        "noise_{}mm_s_{}.wav",
        num(SOUND_VELOCITY_MM_S),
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
            num(SOUND_VELOCITY_MM_S),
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
                num(SOUND_VELOCITY_MM_S),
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
