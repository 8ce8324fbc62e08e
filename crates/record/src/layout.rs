//! The Foxglove / Lichtblick layout of a recording: a 3-D view of `/tf` scaled to the stage,
//! the metrics message, and each axis's following error and effort.

use crate::chain::KinematicChain;
use crate::mcap_sink::{METRICS_TOPIC, TF_TOPIC, servo_topic};
use resodrive_core::Real;
use serde_json::{Value, json};

/// Plot colours, one pair (error, effort) per axis, cycling (matplotlib's tab10).
const COLOURS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The 3-D view's vertical field of view [deg] (Foxglove's default).
const FOVY_DEG: Real = 45.0;

/// Length of a frame-axis arrow at `axisScale` 1 [m] (Foxglove Studio's 3-D panel: shaft
/// 0.154 m + head 0.046 m); `axisScale` multiplies it.
const AXIS_ARROW_M: Real = 0.2;

/// The smallest 1-2-5 × 10^k [m] at or above `span_m` (a round grid size).
fn round_up_125(span_m: Real) -> Real {
    let decade = 10f64.powf(span_m.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&size| size >= span_m * (1.0 - 1e-12))
        .unwrap_or(10.0 * decade)
}

/// A length as the grid's label: `25 mm`, `500 µm`, `2 cm`.
fn length_label(m: Real) -> String {
    let (value, unit) = if m >= 1e-2 {
        (m * 1e2, "cm")
    } else if m >= 1e-3 {
        (m * 1e3, "mm")
    } else {
        (m * 1e6, "µm")
    };
    format!("{} {unit}", (value * 1e6).round() / 1e6)
}

/// Rounds to 9 significant digits, so the layout's numbers read as typed (0.0025, not
/// 0.0025000000000000005).
fn tidy(x: Real) -> Real {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(8 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

fn plot(axis: &str, field: &str, title: &str, colour: &str) -> Value {
    json!({
        "foxglovePanelTitle": title,
        "paths": [{
            "value": format!("{}.{field}", servo_topic(axis)),
            "enabled": true,
            "timestampMethod": "receiveTime",
            "label": format!("{axis} {field}"),
            "color": colour,
            "showLine": true
        }],
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": true,
        "isSynced": true,
        "xAxisVal": "timestamp",
        "sidebarDimension": 240
    })
}

/// Splits `items` into a balanced binary mosaic tree in `direction`.
fn mosaic(items: &[Value], direction: &str) -> Value {
    match items {
        [] => Value::Null,
        [one] => one.clone(),
        _ => {
            let half = items.len().div_ceil(2);
            json!({
                "first": mosaic(&items[..half], direction),
                "second": mosaic(&items[half..], direction),
                "direction": direction,
                "splitPercentage": tidy(100.0 * half as Real / items.len() as Real)
            })
        }
    }
}

/// What the 3-D view of [`foxglove_layout`] looks at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LayoutView {
    /// The whole stage: the view centred halfway up the stack (base to the top frame at
    /// home), at a distance that shows the larger of `span_m` (normally the largest travel)
    /// and the stack's height.
    Stage {
        /// Extent of the motion [m].
        span_m: Real,
    },
    /// A close-up of the top frame (the payload, else the top carriage) around its home
    /// position, where the axes' motions add up, scaled to `span_m` (a micrometre move
    /// wants its own few micrometres).
    Top {
        /// Extent of the motion [m].
        span_m: Real,
    },
}

/// Home position [m] of the chain's top frame (the payload, else the last axis) in the base
/// frame: the offsets of its links down to the base, every axis at 0.
fn top_home_m(chain: &KinematicChain) -> [Real; 3] {
    let link = |frame: &str| -> Option<(String, [Real; 3])> {
        if let Some(p) = chain.payload.as_ref().filter(|p| p.frame_id == frame) {
            return Some((p.parent_frame_id.clone(), p.offset_m));
        }
        chain
            .axes
            .iter()
            .find(|a| a.frame_id == frame)
            .map(|a| (a.parent_frame_id.clone(), a.offset_m))
    };
    let top = match (&chain.payload, chain.axes.last()) {
        (Some(p), _) => p.frame_id.clone(),
        (None, Some(a)) => a.frame_id.clone(),
        (None, None) => return [0.0; 3],
    };
    let mut home = [0.0; 3];
    let mut frame = top;
    // A valid chain is a tree rooted at the base: at most one step per link.
    for _ in 0..=chain.axes.len() + 1 {
        let Some((parent, offset)) = link(&frame) else {
            break;
        };
        for (h, o) in home.iter_mut().zip(offset) {
            *h += o;
        }
        frame = parent;
    }
    home
}

/// The layout for a recording of a stage whose kinematic chain is `chain`, its 3-D view as
/// `view` says: the camera 1.5 extents from its target (the extent fills about 80 % of the
/// view's height), the frame axes a tenth of the span long, their labels a thirtieth of the extent high, the
/// grid (on the base) the extent rounded up to 1-2-5 with ten cells. Plots show each
/// axis's `error_nm` and `effort` over log time (simulated time).
///
/// The span must be finite and positive.
pub fn foxglove_layout(chain: &KinematicChain, view: LayoutView) -> Value {
    let home = top_home_m(chain);
    let (span_m, extent_m, target) = match view {
        LayoutView::Stage { span_m } => {
            let height = home.iter().map(|h| h * h).sum::<Real>().sqrt();
            (span_m, span_m.max(height), home.map(|h| tidy(h / 2.0)))
        }
        LayoutView::Top { span_m } => (span_m, span_m, home.map(tidy)),
    };
    assert!(span_m.is_finite() && span_m > 0.0, "span {span_m} m");
    let base = chain
        .base
        .as_ref()
        .map_or("world".to_owned(), |b| b.frame_id.clone());
    // Visible height at distance d is 2 d tan(fovy / 2) = 0.83 d at 45°: 1.5 extents show
    // the extent with a margin.
    let distance = 1.5 * extent_m;
    let grid = round_up_125(extent_m);
    let mut config = serde_json::Map::new();
    config.insert(
        "3D!resodrive".into(),
        json!({
            "foxglovePanelTitle": "Stage (/tf)",
            "followTf": base,
            "followMode": "follow-pose",
            "cameraState": {
                "perspective": true,
                "distance": tidy(distance),
                "phi": 55,
                "thetaOffset": 45,
                "targetOffset": target,
                "target": [0, 0, 0],
                "targetOrientation": [0, 0, 0, 1],
                "fovy": FOVY_DEG,
                "near": tidy(distance / 1000.0),
                "far": tidy(distance * 100.0)
            },
            "scene": {
                "transforms": {
                    "showLabel": true,
                    "axisScale": tidy(span_m / 10.0 / AXIS_ARROW_M),
                    "labelSize": tidy(extent_m / 30.0),
                    "lineWidth": 1
                }
            },
            "transforms": {},
            "topics": { TF_TOPIC: { "visible": true } },
            "layers": {
                "grid": {
                    "layerId": "foxglove.Grid",
                    "instanceId": "grid",
                    "label": format!("Grid ({} cells)", length_label(grid / 10.0)),
                    "visible": true,
                    "frameLocked": true,
                    "frameId": base,
                    "size": tidy(grid),
                    "divisions": 10,
                    "lineWidth": 1,
                    "color": "#248eff",
                    "position": [0, 0, 0],
                    "rotation": [0, 0, 0],
                    "order": 1
                }
            }
        }),
    );
    config.insert(
        "RawMessages!metrics".into(),
        json!({
            "foxglovePanelTitle": "Run metrics",
            "topicPath": METRICS_TOPIC,
            "diffEnabled": false,
            "diffMethod": "custom",
            "diffTopicPath": "",
            "showFullMessageForDiff": false,
            "expansion": "all"
        }),
    );
    let mut columns = Vec::new();
    for (i, link) in chain.axes.iter().enumerate() {
        let axis = link.name.as_str();
        let error_id = format!("Plot!{axis}-error");
        let effort_id = format!("Plot!{axis}-effort");
        let error_colour = COLOURS[(2 * i) % COLOURS.len()];
        let effort_colour = COLOURS[(2 * i + 1) % COLOURS.len()];
        config.insert(
            error_id.clone(),
            plot(
                axis,
                "error_nm",
                &format!("{axis} following error [nm]"),
                error_colour,
            ),
        );
        config.insert(
            effort_id.clone(),
            plot(axis, "effort", &format!("{axis} effort"), effort_colour),
        );
        columns.push(json!({
            "first": error_id,
            "second": effort_id,
            "direction": "column"
        }));
    }
    let left = json!({
        "first": "3D!resodrive",
        "second": "RawMessages!metrics",
        "direction": "column",
        "splitPercentage": 70
    });
    let layout = if columns.is_empty() {
        left
    } else {
        json!({
            "first": left,
            "second": mosaic(&columns, "row"),
            "direction": "row",
            "splitPercentage": 40
        })
    };
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": layout
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_sizes_round_up_to_one_two_five() {
        assert_eq!(round_up_125(0.025), 0.05);
        assert_eq!(round_up_125(0.02), 0.02);
        assert_eq!(round_up_125(0.013), 0.02);
        assert!((round_up_125(3e-6) - 5e-6).abs() < 1e-18);
        assert_eq!(length_label(0.005), "5 mm");
        assert_eq!(length_label(2e-7), "0.2 µm");
    }

    #[test]
    fn three_axes_get_three_plot_columns_and_the_view_scales_with_the_span() {
        let chain = KinematicChain::stacked(
            &[
                ("x", [1.0, 0.0, 0.0], [0.0; 3]),
                ("y", [0.0, 1.0, 0.0], [0.0; 3]),
                ("z", [0.0, 0.0, 1.0], [0.0; 3]),
            ],
            [0.0; 3],
        );
        let wide = foxglove_layout(&chain, LayoutView::Stage { span_m: 0.025 });
        let narrow = foxglove_layout(&chain, LayoutView::Top { span_m: 25e-6 });
        let config = wide["configById"].as_object().expect("config");
        for axis in ["x", "y", "z"] {
            let error = &config[&format!("Plot!{axis}-error")];
            assert_eq!(
                error["paths"][0]["value"],
                format!("/resodrive/{axis}/servo.error_nm")
            );
        }
        let camera = |l: &Value| l["configById"]["3D!resodrive"]["cameraState"]["distance"].clone();
        assert_eq!(camera(&wide), json!(0.0375));
        assert_eq!(camera(&narrow), json!(3.75e-5));
        let axes = &narrow["configById"]["3D!resodrive"]["scene"]["transforms"]["axisScale"];
        assert_eq!(axes, &json!(1.25e-5), "2.5 µm arrows of 0.2 m at scale 1");
    }

    #[test]
    fn the_view_centres_on_the_stack_or_its_top_and_takes_in_its_height() {
        // x on the base, y 15 mm above x's carriage, the payload 20 mm above y's.
        let chain = KinematicChain::stacked(
            &[
                ("x", [1.0, 0.0, 0.0], [0.0; 3]),
                ("y", [0.0, 1.0, 0.0], [0.0, 0.0, 0.015]),
            ],
            [0.0, 0.0, 0.02],
        );
        assert_eq!(top_home_m(&chain), [0.0, 0.0, 0.035]);
        let camera = |view| {
            foxglove_layout(&chain, view)["configById"]["3D!resodrive"]["cameraState"].clone()
        };
        let whole = camera(LayoutView::Stage { span_m: 0.025 });
        assert_eq!(whole["targetOffset"], json!([0.0, 0.0, 0.0175]));
        assert_eq!(
            whole["distance"],
            json!(0.0525),
            "the 35 mm stack is taller than 25 mm"
        );
        let top = camera(LayoutView::Top { span_m: 0.001 });
        assert_eq!(top["targetOffset"], json!([0.0, 0.0, 0.035]));
        assert_eq!(top["distance"], json!(0.0015));
    }
}
