//! The figure scaffolding every resodrive figure shares (the reproduction's, the merged
//! sweep's, `inspect --push-figure`): plotters with DejaVu Sans compiled in
//! (`assets/fonts/`, so no system font is needed), one drawing function rendered into PNG
//! and SVG, and the chart, mesh and legend styles the figures have in common.
//!
//! Coordinates are whatever the caller plots (seconds, Hz, N, …); sizes are pixels.
#![warn(missing_docs)]

/// plotters itself, so the figure code of other crates draws with this one version.
pub use plotters;

use plotters::chart::{MeshStyle, SeriesLabelStyle};
use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The font family every figure asks for (the embedded font is registered under it).
pub const FAMILY: &str = "sans-serif";

/// What a drawing function returns.
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Registers the embedded font under [`FAMILY`] (once per process; later calls return the
/// first call's outcome). Every figure function calls it before drawing text.
pub fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| "the embedded font does not parse".to_string())
    })
    .clone()
}

/// Draws one figure into `<dir>/<png_name>` and the same stem with `.svg`, `size` pixels,
/// on white. plotters' backends are distinct types, so the caller passes its drawing
/// function twice (the [`figure!`] macro does that); an error names the file.
pub fn render(
    dir: &Path,
    png_name: &str,
    size: (u32, u32),
    draw_png: &dyn Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
    draw_svg: &dyn Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), String> {
    register_font()?;
    let png = dir.join(png_name);
    let svg = png.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw_png(&root).map_err(|e| format!("{png_name}: {e}"))?;
        root.present().map_err(|e| format!("{png_name}: {e}"))?;
    }
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    draw_svg(&root).map_err(|e| format!("{png_name} (svg): {e}"))?;
    root.present()
        .map_err(|e| format!("{png_name} (svg): {e}"))?;
    Ok(())
}

/// `figure!(dir, png_name, size, draw, args…)`: [`render`] of `draw(root, args…)` into both
/// backends, where `draw` is generic over the backend.
#[macro_export]
macro_rules! figure {
    ($dir:expr, $name:expr, $size:expr, $f:path, $($arg:expr),*) => {
        $crate::render($dir, $name, $size, &|root| $f(root, $($arg),*), &|root| $f(root, $($arg),*))
    };
}

/// A chart on `area` with `title` as its caption (20 px), a 10 px margin and label areas of
/// 40 px (x) and 80 px (y); callers change any of them by calling the setter again.
pub fn chart_builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, (FAMILY, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80);
    builder
}

/// The axes of `chart`: a mesh with 14 px tick labels and the two axis descriptions; the
/// caller may configure it further, then draws it.
pub fn mesh<'a, 'b, DB, XT, YT, X, Y>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x_desc: impl Into<String>,
    y_desc: impl Into<String>,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = XT> + ValueFormatter<XT>,
    Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
{
    let mut style = chart.configure_mesh();
    style
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, 14));
    style
}

/// The legend box of `chart`: 14 px labels on a white, mostly opaque background with a black
/// border; the caller may set its position, then draws it.
pub fn legend<'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &'b mut ChartContext<'a, DB, CT>,
) -> SeriesLabelStyle<'a, 'b, DB, CT> {
    let mut style = chart.configure_series_labels();
    style
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK);
    style
}

/// A legend key drawn as a 20 px line in `style`.
pub fn line_key(style: impl Into<ShapeStyle>) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let style = style.into();
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

/// A legend key drawn as a filled 20 × 10 px box of `color`.
pub fn box_key(color: RGBColor) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.filled())
}

/// A vertical line at `x` from `y0` to `y1` in `style` (a marker: a reversal, a frequency, a
/// cycle boundary).
pub fn vertical(x: f64, y0: f64, y1: f64, style: impl Into<ShapeStyle>) -> PathElement<(f64, f64)> {
    PathElement::new(vec![(x, y0), (x, y1)], style)
}

/// One line of a [`lines_svg`] figure.
pub struct Line {
    /// Legend text.
    pub label: String,
    /// The (x, y) points in the figure's units.
    pub points: Vec<(f64, f64)>,
}

/// Colours of [`lines_svg`]'s lines, in order (blue, red, green, purple).
const LINE_COLORS: [RGBColor; 4] = [
    RGBColor(30, 90, 200),
    RGBColor(200, 60, 40),
    RGBColor(40, 150, 70),
    RGBColor(120, 60, 160),
];

/// A 900 × 600 SVG of `lines` over x in `x_range`, y spanning the finite points with 5 %
/// padding (±1 around 0 when they span nothing), axes labelled `x_desc` and `y_desc`.
pub fn lines_svg(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    x_range: std::ops::Range<f64>,
    lines: &[Line],
) -> DrawResult {
    register_font()?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, y) in lines.iter().flat_map(|l| l.points.iter()) {
        if y.is_finite() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !(lo < hi) {
        (lo, hi) = (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    for (k, line) in lines.iter().enumerate() {
        let color = LINE_COLORS[k % LINE_COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                line.points.iter().copied(),
                color.stroke_width(2),
            ))?
            .label(line.label.as_str())
            .legend(line_key(color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
