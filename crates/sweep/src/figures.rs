//! The merged sweep's figures, drawn into PNG and SVG with the scaffolding of every resodrive
//! figure (`resodrive-plot`: DejaVu Sans compiled in, so no system font is needed). A positive
//! axis that spans more than a factor of 30 is drawn on a log scale.

use resodrive_core::Real;
use resodrive_plot::plotters::coord::Shift;
use resodrive_plot::plotters::prelude::*;
use resodrive_plot::{DrawResult, chart_builder, legend, line_key, mesh};
use std::path::Path;

/// The spread of a point: its lowest and highest value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Lowest value.
    pub lo: Real,
    /// Highest value.
    pub hi: Real,
}

/// One line: (x, y, band) points in x order.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text (the drive).
    pub label: String,
    /// The points; x is the value, or the category's index.
    pub points: Vec<(Real, Real, Option<Band>)>,
}

/// One figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem (`<name>.png`, `<name>.svg`).
    pub name: String,
    /// Caption.
    pub title: String,
    /// X-axis label (the varied key).
    pub x_label: String,
    /// Y-axis label (the metric).
    pub y_label: String,
    /// Category labels when x is not numeric (x = 0, 1, … index them).
    pub categories: Option<Vec<String>>,
    /// The lines.
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(200, 60, 40),
    RGBColor(30, 90, 200),
    RGBColor(40, 150, 120),
    RGBColor(230, 140, 30),
    RGBColor(90, 60, 160),
    RGBColor(60, 60, 60),
];

/// Whether values (all finite) span a positive range wide enough for a log axis.
fn wants_log(values: &[Real]) -> bool {
    let lo = values.iter().copied().fold(Real::INFINITY, Real::min);
    let hi = values.iter().copied().fold(Real::NEG_INFINITY, Real::max);
    lo > 0.0 && hi / lo > 30.0
}

/// Draws `fig` into `dir/<name>.png` and `.svg`.
pub fn draw(fig: &Figure, dir: &Path) -> Result<(), String> {
    if fig.series.iter().all(|s| s.points.is_empty()) {
        return Err("no ok case has a value of this metric".into());
    }
    resodrive_plot::figure!(dir, &format!("{}.png", fig.name), (1000, 640), chart, fig)
}

fn chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let xs: Vec<Real> = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let mut ys: Vec<Real> = Vec::new();
    for s in &fig.series {
        for (_, y, band) in &s.points {
            ys.push(*y);
            if let Some(b) = band {
                ys.push(b.lo);
                ys.push(b.hi);
            }
        }
    }
    ys.retain(|v| v.is_finite());
    let log_x = fig.categories.is_none() && wants_log(&xs);
    let log_y = wants_log(&ys);
    // Log axes are drawn as log10 of the value with 10^v tick labels.
    let tx = |x: Real| if log_x { x.log10() } else { x };
    let ty = |y: Real| if log_y { y.log10() } else { y };
    let span = |v: Vec<Real>| {
        let lo = v.iter().copied().fold(Real::INFINITY, Real::min);
        let hi = v.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5_f64.max(lo.abs() * 0.1)
        };
        (lo - pad, hi + pad)
    };
    let (x0, x1) = match &fig.categories {
        Some(c) => (-0.5, c.len() as Real - 0.5),
        None => span(xs.iter().map(|&x| tx(x)).collect()),
    };
    let (y0, y1) = span(ys.iter().map(|&y| ty(y)).collect());
    let mut chart = chart_builder(root, &fig.title)
        .margin(12)
        .x_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let categories = fig.categories.clone();
    let x_fmt = move |x: &Real| match &categories {
        Some(c) => {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < c.len() {
                c[i as usize].clone()
            } else {
                String::new()
            }
        }
        None if log_x => short(10f64.powf(*x)),
        None => short(*x),
    };
    let y_fmt = move |y: &Real| {
        if log_y {
            short(10f64.powf(*y))
        } else {
            short(*y)
        }
    };
    let n_cat = fig.categories.as_ref().map_or(8, |c| c.len().max(1));
    let mut mesh = mesh(&mut chart, fig.x_label.as_str(), fig.y_label.as_str());
    mesh.x_label_formatter(&x_fmt).y_label_formatter(&y_fmt);
    if fig.categories.is_some() {
        mesh.x_labels(n_cat * 2 + 1).disable_x_mesh();
    }
    mesh.draw()?;
    for (k, s) in fig.series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let banded: Vec<(Real, Band)> = s
            .points
            .iter()
            .filter_map(|(x, _, b)| b.map(|b| (*x, b)))
            .collect();
        if banded.len() >= 2 {
            let mut poly: Vec<(Real, Real)> =
                banded.iter().map(|(x, b)| (tx(*x), ty(b.lo))).collect();
            poly.extend(banded.iter().rev().map(|(x, b)| (tx(*x), ty(b.hi))));
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))?;
        } else {
            for (x, b) in &banded {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(tx(*x), ty(b.lo)), (tx(*x), ty(b.hi))],
                    c.mix(0.5).stroke_width(6),
                )))?;
            }
        }
        let pts: Vec<(Real, Real)> = s.points.iter().map(|(x, y, _)| (tx(*x), ty(*y))).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
            .label(s.label.as_str())
            .legend(line_key(c.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
    }
    legend(&mut chart).draw()?;
    Ok(())
}

/// A tick label: three significant digits, an exponent outside [0.01, 10⁵).
fn short(v: Real) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    }
}
