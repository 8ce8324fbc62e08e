//! The figures of `reproduce`, drawn with plotters into PNG (embedded in the report) and
//! SVG. Text uses DejaVu Sans compiled into the binary (`assets/fonts/`), so no system font
//! is needed.

use crate::{
    Drive, DriveTrace, ForcePlot, NoisePlot, Reproduction, Results, SinePlot, VelocityPlot, num,
    report::SENSITIVITY_FIGURE,
};
use resodrive_core::Real;
use resodrive_plot::plotters::coord::Shift;
use resodrive_plot::plotters::prelude::*;
use resodrive_plot::{
    DrawResult, FAMILY, box_key, chart_builder, figure, legend, line_key, mesh, register_font,
    vertical,
};
use std::path::Path;

const SINGLE: RGBColor = RGBColor(200, 60, 40);
const DSDF: RGBColor = RGBColor(30, 90, 200);
const COMMAND: RGBColor = RGBColor(60, 60, 60);

/// Colours of further `--compare` configurations (green, orange, purple, teal, brown).
const OTHERS: [RGBColor; 5] = [
    RGBColor(40, 150, 60),
    RGBColor(230, 140, 20),
    RGBColor(130, 60, 170),
    RGBColor(20, 150, 150),
    RGBColor(140, 90, 40),
];

/// The paper's pair keeps its colours; any other configuration gets one of [`OTHERS`] chosen
/// by its name (so a configuration has the same colour in every figure and run).
fn color(d: &Drive) -> RGBColor {
    if d.is_single_source() {
        SINGLE
    } else if d.is_dsdf() {
        DSDF
    } else {
        let h = d.as_str().bytes().fold(0usize, |h, b| {
            h.wrapping_mul(31).wrapping_add(usize::from(b))
        });
        OTHERS[h % OTHERS.len()]
    }
}

/// Draws every figure; returns the ones that failed, with why (the report lists them).
pub fn draw_all(dir: &Path, r: &Reproduction) -> Vec<String> {
    if let Err(e) = register_font() {
        return vec![e];
    }
    let mut errors = Vec::new();
    let mut keep = |res: Result<(), String>| {
        if let Err(e) = res {
            errors.push(e);
        }
    };
    for p in &r.plots.constant_velocity {
        keep(figure!(dir, &p.figure, (1200, 800), draw_velocity, p));
    }
    for p in &r.plots.sine {
        keep(figure!(dir, &p.figure, (1200, 800), draw_sine, p, None));
        if let Some(&first) = p.reversals_s.first() {
            keep(figure!(
                dir,
                &p.zoom_figure,
                (1200, 800),
                draw_sine,
                p,
                Some(first)
            ));
        }
    }
    for p in &r.plots.noise {
        keep(figure!(dir, &p.figure, (1200, 700), draw_noise, p));
    }
    for p in &r.plots.force {
        keep(figure!(dir, &p.figure, (1200, 800), draw_force, p));
    }
    if !r.results.sensitivity.is_empty() {
        // 100 px per point label ("encoder 0.1 nm" at 12 px is ≈ 90 px), at least 1400.
        let points = r
            .results
            .sensitivity
            .iter()
            .map(|s| (&s.parameter, &s.label))
            .collect::<std::collections::BTreeSet<_>>()
            .len() as u32;
        keep(figure!(
            dir,
            SENSITIVITY_FIGURE,
            ((100 * points + 180).max(1400), 700),
            draw_sensitivity,
            &r.results
        ));
    }
    errors
}

fn range(values: impl Iterator<Item = Real>) -> (Real, Real) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12 + 1e-9 * hi.abs().max(lo.abs()));
    (lo - pad, hi + pad)
}

/// Bucket width of a trace [ms].
fn bucket_ms(t: &crate::Trace) -> Real {
    match (t.t_s.first(), t.t_s.get(1)) {
        (Some(a), Some(b)) => (b - a) * 1e3,
        _ => 0.0,
    }
}

/// The drives' traces over the time window `[t0, t1]` [s]: what both panels of a figure
/// show.
#[derive(Clone, Copy)]
struct Shown<'a> {
    drives: &'a [DriveTrace],
    t0: Real,
    t1: Real,
}

impl<'a> Shown<'a> {
    /// From 0 to the end of the longest trace.
    fn whole(drives: &'a [DriveTrace]) -> Self {
        let t1 = drives
            .iter()
            .filter_map(|d| d.trace.t_s.last().copied())
            .fold(0.0, Real::max);
        Self {
            drives,
            t0: 0.0,
            t1: t1.max(1e-6),
        }
    }
}

fn error_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    shown: Shown,
    title: &str,
    marks: &[Real],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Shown { drives, t0, t1 } = shown;
    let in_window = |d: &DriveTrace| {
        let t = &d.trace.t_s;
        (0..t.len())
            .filter(move |&i| t[i] >= t0 && t[i] <= t1)
            .flat_map(move |i| [d.trace.error_min_m[i] * 1e9, d.trace.error_max_m[i] * 1e9])
            .collect::<Vec<_>>()
    };
    let (lo, hi) = range(drives.iter().flat_map(in_window));
    let mut chart = chart_builder(area, title).build_cartesian_2d(t0..t1, lo..hi)?;
    mesh(&mut chart, "time [s]", "command − encoder [nm]").draw()?;
    for d in drives {
        let c = color(&d.drive);
        let tr = &d.trace;
        let idx: Vec<usize> = (0..tr.t_s.len())
            .filter(|&i| tr.t_s[i] >= t0 && tr.t_s[i] <= t1)
            .collect();
        // Each bucket's min–max as a vertical stroke, then the two edges as lines.
        chart.draw_series(idx.iter().map(|&i| {
            PathElement::new(
                vec![
                    (tr.t_s[i], tr.error_min_m[i] * 1e9),
                    (tr.t_s[i], tr.error_max_m[i] * 1e9),
                ],
                c.mix(0.5),
            )
        }))?;
        chart.draw_series(LineSeries::new(
            idx.iter().map(|&i| (tr.t_s[i], tr.error_min_m[i] * 1e9)),
            c,
        ))?;
        chart
            .draw_series(LineSeries::new(
                idx.iter().map(|&i| (tr.t_s[i], tr.error_max_m[i] * 1e9)),
                c,
            ))?
            .label(format!(
                "{} (min–max per {:.2} ms)",
                d.drive.label(),
                bucket_ms(tr)
            ))
            .legend(box_key(c));
    }
    for &m in marks.iter().filter(|&&m| m >= t0 && m <= t1) {
        chart.draw_series(std::iter::once(vertical(m, lo, hi, BLACK.mix(0.5))))?;
    }
    legend(&mut chart).draw()?;
    Ok(())
}

fn position_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    shown: Shown,
    title: &str,
    unit: (&str, Real),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Shown { drives, t0, t1 } = shown;
    let Some(first) = drives.first() else {
        return Ok(());
    };
    let sel = |t: &[Real], x: &[Real]| -> Vec<(Real, Real)> {
        t.iter()
            .zip(x)
            .filter(|(t, _)| **t >= t0 && **t <= t1)
            .map(|(t, x)| (*t, x * unit.1))
            .collect()
    };
    let command = sel(&first.trace.t_s, &first.trace.command_m);
    let series: Vec<(Drive, Vec<(Real, Real)>)> = drives
        .iter()
        .map(|d| (d.drive.clone(), sel(&d.trace.t_s, &d.trace.position_m)))
        .collect();
    let (lo, hi) = range(
        command
            .iter()
            .chain(series.iter().flat_map(|s| s.1.iter()))
            .map(|p| p.1),
    );
    let mut chart = chart_builder(area, title).build_cartesian_2d(t0..t1, lo..hi)?;
    mesh(&mut chart, "time [s]", format!("position [{}]", unit.0)).draw()?;
    chart
        .draw_series(LineSeries::new(command, COMMAND.stroke_width(3)))?
        .label("command")
        .legend(line_key(COMMAND.stroke_width(3)));
    for (d, pts) in series {
        let c = color(&d);
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(1)))?
            .label(d.label())
            .legend(line_key(c));
    }
    legend(&mut chart)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    Ok(())
}

fn draw_velocity<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &VelocityPlot) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (top, bottom) = root.split_vertically(360);
    let shown = Shown::whole(&p.drives);
    let unit = if p.velocity_mm_s * shown.t1 < 0.01 {
        ("µm", 1e6)
    } else {
        ("mm", 1e3)
    };
    position_panel(
        &top,
        shown,
        &format!("{} mm/s: command and true position", num(p.velocity_mm_s)),
        unit,
    )?;
    error_panel(
        &bottom,
        shown,
        &format!(
            "following error (settle time until {:.3} s, excluded from the statistics)",
            p.settle_s
        ),
        &[p.settle_s],
    )
}

fn draw_sine<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &SinePlot,
    zoom: Option<Real>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (top, bottom) = root.split_vertically(360);
    let mut shown = Shown::whole(&p.drives);
    let mut title = format!(
        "{} mm at {} Hz",
        num(p.case.amplitude_mm),
        num(p.case.frequency_hz)
    );
    if let Some(r) = zoom {
        shown.t0 = (r - 2.5 * p.window_s).max(0.0);
        shown.t1 = r + 2.5 * p.window_s;
        title.push_str(&format!(": around the reversal at {r:.3} s"));
    }
    let unit = if zoom.is_some() {
        ("µm", 1e6)
    } else {
        ("mm", 1e3)
    };
    position_panel(&top, shown, &title, unit)?;
    error_panel(
        &bottom,
        shown,
        &format!(
            "following error; vertical lines: reversals (window ±{} ms)",
            num(p.window_s * 1e3)
        ),
        &p.reversals_s,
    )
}

fn draw_noise<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &NoisePlot) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let f_hi = 0.5 * p.sample_rate_hz;
    let (lo, hi) = range(
        p.drives
            .iter()
            .flat_map(|(_, _, s)| s.level_db.iter().copied()),
    );
    let mut chart = chart_builder(
        root,
        &format!(
            "vibrator tip velocity spectrum at {} mm/s (amplitude, dB re 1 nm/s)",
            num(p.velocity_mm_s)
        ),
    )
    .build_cartesian_2d((5.0..f_hi.max(10.0)).log_scale(), lo..hi)?;
    mesh(&mut chart, "frequency [Hz]", "amplitude [dB re 1 nm/s]").draw()?;
    for (d, _, s) in &p.drives {
        let c = color(d);
        chart
            .draw_series(LineSeries::new(
                s.frequency_hz
                    .iter()
                    .copied()
                    .zip(s.level_db.iter().copied()),
                c,
            ))?
            .label(d.label())
            .legend(line_key(c));
    }
    // The marked frequencies: ω_n and the paper's ω0, where known and within the axis.
    let marks = [
        p.omega_n_rad_s.map(|w| {
            (
                w,
                format!("ω_n = {w:.0} rad/s (eq. 12)"),
                RGBColor(0, 140, 0),
            )
        }),
        p.paper_omega0_rad_s
            .map(|w| (w, format!("paper ω0 ≈ {w:.0} rad/s"), RGBColor(150, 0, 150))),
    ];
    for (w, what, c) in marks.into_iter().flatten() {
        let f_hz = w / std::f64::consts::TAU;
        if f_hz > 5.0 && f_hz < f_hi {
            chart
                .draw_series(std::iter::once(vertical(f_hz, lo, hi, c.stroke_width(2))))?
                .label(what)
                .legend(line_key(c.stroke_width(2)));
        }
    }
    legend(&mut chart).draw()?;
    Ok(())
}

/// Reads one quantity of a substep frame.
type Field = fn(&resodrive_core::SubstepFrame) -> Real;

fn draw_force<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &ForcePlot) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (top, bottom) = root.split_vertically(420);
    let t: Vec<Real> = p.frames.iter().map(|f| f.t_s * 1e6).collect();
    let (t0, t1) = range(t.iter().copied());
    let series: [(&str, RGBColor, Field); 3] = [
        (
            "drive force F_acx (averaged reading: carrier mean) [N]",
            RGBColor(200, 60, 40),
            |f| f.drive_force_n,
        ),
        ("tip friction [N]", RGBColor(30, 90, 200), |f| f.friction_n),
        ("normal load N [N]", RGBColor(0, 140, 0), |f| {
            f.normal_load_n
        }),
    ];
    // In the averaged reading the substep force is the carrier mean E/π of the rectified
    // push; the pulses under it are E·max(0, sin 2πf1t): their heights are the model's, their
    // timing follows f1 alone (the DSDF carrier's phase drift against f1 is not kept).
    let pulses: Option<Vec<(Real, Real)>> = match (p.carrier_averaged, p.carrier_hz) {
        (true, Some(f1)) => Some(
            p.frames
                .iter()
                .map(|fr| {
                    let e = std::f64::consts::PI * fr.drive_force_n.abs();
                    let phase = (std::f64::consts::TAU * f1 * fr.t_s).sin();
                    (fr.t_s * 1e6, fr.drive_force_n.signum() * e * phase.max(0.0))
                })
                .collect(),
        ),
        _ => None,
    };
    let (lo, hi) = range(
        series
            .iter()
            .flat_map(|(_, _, g)| p.frames.iter().map(g))
            .chain(pulses.iter().flatten().map(|(_, y)| *y)),
    );
    let mut chart = chart_builder(
        &top,
        &format!(
            "{} at {} mm/s ({} speed): forces over two servo cycles",
            p.drive.label(),
            num(p.velocity_mm_s),
            p.speed
        ),
    )
    .build_cartesian_2d(t0..t1, lo..hi)?;
    mesh(&mut chart, "time in the window [µs]", "force [N]").draw()?;
    if let Some(pulses) = &pulses {
        let c = RGBColor(240, 170, 150);
        chart
            .draw_series(LineSeries::new(pulses.iter().copied(), c))?
            .label("carrier pulses E·max(0, sin 2πf1t) under the averaged push [N]")
            .legend(line_key(c));
    }
    for (name, c, g) in series {
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(p.frames.iter().map(g)),
                c,
            ))?
            .label(name)
            .legend(line_key(c));
    }
    let boundary = p.servo_period_s * 1e6;
    chart.draw_series(std::iter::once(vertical(boundary, lo, hi, BLACK.mix(0.5))))?;
    legend(&mut chart).draw()?;
    let (alo, ahi) = range(p.frames.iter().map(|f| f.acceleration_m_s2));
    let mut chart =
        chart_builder(&bottom, "slider acceleration").build_cartesian_2d(t0..t1, alo..ahi)?;
    mesh(&mut chart, "time in the window [µs]", "acceleration [m/s²]").draw()?;
    chart.draw_series(LineSeries::new(
        t.iter()
            .copied()
            .zip(p.frames.iter().map(|f| f.acceleration_m_s2)),
        color(&p.drive),
    ))?;
    chart.draw_series(std::iter::once(vertical(
        boundary,
        alo,
        ahi,
        BLACK.mix(0.5),
    )))?;
    Ok(())
}

fn draw_sensitivity<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &Results) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut labels: Vec<(String, String)> = Vec::new();
    for row in &r.sensitivity {
        let key = (row.parameter.clone(), row.label.clone());
        if !labels.contains(&key) {
            labels.push(key);
        }
    }
    let mut velocities: Vec<Real> = r.sensitivity.iter().map(|s| s.velocity_mm_s).collect();
    velocities.sort_by(Real::total_cmp);
    velocities.dedup();
    const CAP: Real = 1e4;
    const FLOOR: Real = 0.1;
    let value = |row: &crate::SensitivityRow| row.advantage.unwrap_or(CAP).clamp(FLOOR, CAP);
    // Headroom of a decade and a half above the tallest bar keeps the legend off the bars.
    let top = r.sensitivity.iter().map(value).fold(20.0, Real::max) * 30.0;
    let bottom = r.sensitivity.iter().map(value).fold(1.0, Real::min) / 2.0;
    let n = labels.len() as Real;
    let mut chart = chart_builder(
        root,
        "DSDF advantage: single-source max error / DSDF max error (target ≥ 10)",
    )
    .build_cartesian_2d(0.0..n, (bottom..top).log_scale())?;
    let names = labels.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(labels.len() * 2 + 1)
        .x_label_formatter(&|x| {
            let i = x.floor() as usize;
            if (x - x.floor() - 0.5).abs() < 0.26 && i < names.len() {
                names[i].1.clone()
            } else {
                String::new()
            }
        })
        .x_label_style((FAMILY, 12))
        .y_desc("advantage [×]")
        .label_style((FAMILY, 14))
        .draw()?;
    let palette = [
        RGBColor(230, 140, 30),
        RGBColor(90, 60, 160),
        RGBColor(40, 150, 120),
    ];
    let width = 0.8 / velocities.len().max(1) as Real;
    for (k, &v) in velocities.iter().enumerate() {
        let c = palette[k % palette.len()];
        let bars: Vec<_> = r
            .sensitivity
            .iter()
            .filter(|row| row.velocity_mm_s == v)
            .filter_map(|row| {
                let i = labels
                    .iter()
                    .position(|l| l.0 == row.parameter && l.1 == row.label)?
                    as Real;
                let x0 = i + 0.1 + k as Real * width;
                Some(Rectangle::new(
                    [(x0, bottom), (x0 + width * 0.9, value(row))],
                    c.filled(),
                ))
            })
            .collect();
        chart
            .draw_series(bars)?
            .label(format!("{} mm/s", num(v)))
            .legend(box_key(c));
    }
    // A thin rule between parameters (μs, mass, friction law, ...) groups their points.
    let groups: Vec<Real> = (1..labels.len())
        .filter(|&i| labels[i].0 != labels[i - 1].0)
        .map(|i| i as Real)
        .collect();
    chart.draw_series(
        groups
            .into_iter()
            .map(|x| vertical(x, bottom, top, BLACK.mix(0.25))),
    )?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 10.0), (n, 10.0)],
            BLACK.stroke_width(2),
        )))?
        .label("10× target")
        .legend(line_key(BLACK.stroke_width(2)));
    legend(&mut chart)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}
