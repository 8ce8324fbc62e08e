//! `resodrive layout STAGE [--span-mm S]`: the Foxglove / Lichtblick layout for a stage's
//! recordings, its 3-D view scaled to the stage, printed as JSON.

use super::common::{load, print_json};
use super::records::chain;
use resodrive::core::{Error, Real};
use resodrive::record::{LayoutView, foxglove_layout};

/// The span [m] of a stage with no linear travel (a rotary stage, or axes without hard
/// stops): a U-781 axis's 25 mm travel.
const DEFAULT_SPAN_M: Real = 0.025;

/// Arguments of `resodrive layout`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stage file (TOML or JSON).
    pub stage: std::path::PathBuf,
    /// Override a stage key (`x.travel_m=0.013`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Extent of the motion to look at [mm]: a close-up of the top frame (the payload, where
    /// the axes' motions add up) at 1.5 spans, frame axes a tenth of it. Default: the whole
    /// stage, scaled to its largest linear travel and its height.
    #[arg(long = "span-mm")]
    pub span_mm: Option<Real>,
}

/// Runs `resodrive layout`.
pub fn run(args: Args) -> Result<(), Error> {
    if let Some(span) = args.span_mm
        && !(span.is_finite() && span > 0.0)
    {
        return Err(Error::Input(format!(
            "--span-mm {span}: allowed a finite length > 0 [mm]"
        )));
    }
    let stage = load(&args.stage, &args.sets, None)?;
    let travel_m = stage
        .config
        .axes
        .iter()
        .map(|a| a.travel_m)
        .fold(0.0, Real::max);
    let view = match args.span_mm {
        Some(mm) => LayoutView::Top { span_m: mm * 1e-3 },
        None if travel_m > 0.0 => LayoutView::Stage { span_m: travel_m },
        None => LayoutView::Stage {
            span_m: DEFAULT_SPAN_M,
        },
    };
    print_json(&foxglove_layout(&chain(&stage), view))
}
