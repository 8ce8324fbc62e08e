//! The kinematic chain the `/tf` topic publishes: base, one carriage per axis, payload.

use crate::messages::TransformSource;
use crate::{RecordError, RecordResult};
use resodrive_core::{AxisFrame, Real, Signals};
use serde::{Deserialize, Serialize};

/// How an axis moves its carriage frame relative to its parent frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Translation along `direction` by the axis position [m] (the PILine stages).
    #[default]
    Prismatic,
    /// Rotation about `direction` by the axis position [rad].
    Revolute,
}

/// One axis of the chain: the carriage frame it moves and where it sits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisLink {
    /// Axis name as in the stage file (`"x"`, `"y"`); names the topics
    /// `/resodrive/<name>/servo` and `/resodrive/<name>/substep`. Letters, digits, `_`, `-`.
    pub name: String,
    /// Frame moved by this axis (e.g. `"x_carriage"`).
    pub frame_id: String,
    /// Frame the carriage moves in (`"base"` for the bottom axis, the carriage below otherwise).
    pub parent_frame_id: String,
    /// Direction of travel (prismatic) or rotation axis (revolute) in the parent frame; any
    /// non-zero length, normalised by the sink (e.g. `[1, 0, 0]`).
    pub direction: [Real; 3],
    /// Carriage origin in the parent frame at position 0 [m] (e.g. `[0, 0, 0.02]` for an
    /// axis stacked 20 mm above its parent).
    #[serde(default)]
    pub offset_m: [Real; 3],
    /// Prismatic (default) or revolute.
    #[serde(default)]
    pub joint: JointKind,
    /// The channels of the axis' motor (`MotorModel::signals`), which its servo and substep
    /// messages end with; not part of a chain file (default: none).
    #[serde(skip)]
    pub signals: &'static Signals,
}

/// A frame rigidly fixed to its parent (the base in the world, the payload on the top carriage).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedLink {
    /// The fixed frame (e.g. `"base"`, `"payload"`).
    pub frame_id: String,
    /// Its parent (e.g. `"world"`, `"y_carriage"`).
    pub parent_frame_id: String,
    /// Its origin in the parent frame [m].
    #[serde(default)]
    pub offset_m: [Real; 3],
}

/// The chain the MCAP sink publishes on `/tf` as `foxglove.FrameTransforms`, given at
/// construction. Axis `i` here is frame `i` of every [`resodrive_core::TraceSink::servo`] call.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicChain {
    /// The base in the world (default `base` in `world` at the origin); `None` publishes none.
    #[serde(default = "KinematicChain::default_base")]
    pub base: Option<FixedLink>,
    /// One link per axis, in stage order.
    pub axes: Vec<AxisLink>,
    /// The payload on the top carriage; `None` publishes none.
    #[serde(default)]
    pub payload: Option<FixedLink>,
}

impl Default for KinematicChain {
    fn default() -> Self {
        Self {
            base: Self::default_base(),
            axes: Vec::new(),
            payload: None,
        }
    }
}

impl KinematicChain {
    fn default_base() -> Option<FixedLink> {
        Some(FixedLink {
            frame_id: "base".into(),
            parent_frame_id: "world".into(),
            offset_m: [0.0; 3],
        })
    }

    /// A serial stack: `base` in `world`, then axis `i` (frame `<name>_carriage`) on axis
    /// `i − 1`'s carriage (the first on `base`), each with its `(name, direction, offset_m)`,
    /// and a `payload` frame at `payload_offset_m` on the top carriage. The axes declare no
    /// motor channels: set [`AxisLink::signals`] for records that carry them.
    pub fn stacked(axes: &[(&str, [Real; 3], [Real; 3])], payload_offset_m: [Real; 3]) -> Self {
        let mut parent = String::from("base");
        let mut links = Vec::with_capacity(axes.len());
        for &(name, direction, offset_m) in axes {
            let frame_id = format!("{name}_carriage");
            links.push(AxisLink {
                name: name.to_owned(),
                frame_id: frame_id.clone(),
                parent_frame_id: std::mem::replace(&mut parent, frame_id),
                direction,
                offset_m,
                joint: JointKind::Prismatic,
                signals: &Signals::NONE,
            });
        }
        Self {
            base: Self::default_base(),
            axes: links,
            payload: Some(FixedLink {
                frame_id: "payload".into(),
                parent_frame_id: parent,
                offset_m: payload_offset_m,
            }),
        }
    }

    /// Checks names and numbers; returns the unit directions, one per axis.
    pub(crate) fn validate(&self) -> RecordResult<Vec<[Real; 3]>> {
        let mut children: Vec<&str> = Vec::new();
        let mut names: Vec<&str> = Vec::new();
        if let Some(base) = &self.base {
            check_frame(
                &mut children,
                &base.frame_id,
                &base.parent_frame_id,
                &base.offset_m,
            )?;
        }
        let mut units = Vec::with_capacity(self.axes.len());
        for axis in &self.axes {
            let valid_name = !axis.name.is_empty()
                && axis
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !valid_name {
                return Err(RecordError::config(format!(
                    "axis name `{}`: use letters, digits, `_` or `-` (it names MCAP topics)",
                    axis.name
                )));
            }
            if names.contains(&axis.name.as_str()) {
                return Err(RecordError::config(format!(
                    "axis `{}` appears twice",
                    axis.name
                )));
            }
            names.push(&axis.name);
            check_frame(
                &mut children,
                &axis.frame_id,
                &axis.parent_frame_id,
                &axis.offset_m,
            )?;
            let [x, y, z] = axis.direction;
            let norm = (x * x + y * y + z * z).sqrt();
            if !norm.is_finite() || norm == 0.0 {
                return Err(RecordError::config(format!(
                    "axis `{}`: direction {:?} has no length",
                    axis.name, axis.direction
                )));
            }
            units.push([x / norm, y / norm, z / norm]);
        }
        if let Some(payload) = &self.payload {
            check_frame(
                &mut children,
                &payload.frame_id,
                &payload.parent_frame_id,
                &payload.offset_m,
            )?;
        }
        Ok(units)
    }
}

/// Checks one child frame and notes it in `children` (frames must be unique).
fn check_frame<'a>(
    children: &mut Vec<&'a str>,
    id: &'a str,
    parent: &str,
    offset: &[Real; 3],
) -> RecordResult<()> {
    for (what, s) in [("frame_id", id), ("parent_frame_id", parent)] {
        if s.is_empty() {
            return Err(RecordError::config(format!(
                "kinematic chain: empty {what}"
            )));
        }
    }
    if id == parent {
        return Err(RecordError::config(format!(
            "frame `{id}` is its own parent"
        )));
    }
    if children.contains(&id) {
        return Err(RecordError::config(format!("frame `{id}` appears twice")));
    }
    if offset.iter().any(|v| !v.is_finite()) {
        return Err(RecordError::config(format!(
            "frame `{id}`: offset_m not finite"
        )));
    }
    children.push(id);
    Ok(())
}

/// Pose of a child frame in its parent: translation [m] and unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pose {
    pub translation_m: [Real; 3],
    pub rotation: [Real; 4],
}

impl Pose {
    pub(crate) fn fixed(offset_m: [Real; 3]) -> Self {
        Self {
            translation_m: offset_m,
            rotation: [0.0, 0.0, 0.0, 1.0],
        }
    }

    /// The carriage pose for joint position `q` (m or rad) along unit direction `u`.
    pub(crate) fn joint(kind: JointKind, offset_m: [Real; 3], u: [Real; 3], q: Real) -> Self {
        match kind {
            JointKind::Prismatic => Self {
                translation_m: [
                    offset_m[0] + u[0] * q,
                    offset_m[1] + u[1] * q,
                    offset_m[2] + u[2] * q,
                ],
                rotation: [0.0, 0.0, 0.0, 1.0],
            },
            JointKind::Revolute => {
                let (s, c) = (0.5 * q).sin_cos();
                Self {
                    translation_m: offset_m,
                    rotation: [u[0] * s, u[1] * s, u[2] * s, c],
                }
            }
        }
    }
}

/// The chain with the latest joint positions, as `/tf` transforms: base, carriages, payload.
pub(crate) struct ChainFrames {
    base: Option<FixedLink>,
    axes: Vec<(AxisLink, [Real; 3])>,
    payload: Option<FixedLink>,
    positions: Vec<Real>,
}

impl ChainFrames {
    /// The chain at zero joint positions; `units` from [`KinematicChain::validate`].
    pub(crate) fn new(chain: &KinematicChain, units: Vec<[Real; 3]>) -> Self {
        Self {
            base: chain.base.clone(),
            axes: chain.axes.iter().cloned().zip(units).collect(),
            payload: chain.payload.clone(),
            positions: vec![0.0; chain.axes.len()],
        }
    }

    /// Takes each axis's joint position from its servo frame.
    pub(crate) fn update(&mut self, axes: &[AxisFrame]) {
        for (q, frame) in self.positions.iter_mut().zip(axes) {
            *q = frame.position_m;
        }
    }
}

impl TransformSource for ChainFrames {
    fn len(&self) -> usize {
        usize::from(self.base.is_some()) + self.axes.len() + usize::from(self.payload.is_some())
    }

    fn get(&self, mut i: usize) -> (&str, &str, Pose) {
        if let Some(base) = &self.base {
            if i == 0 {
                return (
                    &base.parent_frame_id,
                    &base.frame_id,
                    Pose::fixed(base.offset_m),
                );
            }
            i -= 1;
        }
        if let Some((link, unit)) = self.axes.get(i) {
            let pose = Pose::joint(link.joint, link.offset_m, *unit, self.positions[i]);
            return (&link.parent_frame_id, &link.frame_id, pose);
        }
        match &self.payload {
            Some(p) => (&p.parent_frame_id, &p.frame_id, Pose::fixed(p.offset_m)),
            None => unreachable!("transform index beyond len()"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacked_chain_links_each_carriage_to_the_one_below() {
        let chain = KinematicChain::stacked(
            &[
                ("x", [1.0, 0.0, 0.0], [0.0; 3]),
                ("y", [0.0, 2.0, 0.0], [0.0, 0.0, 0.01]),
            ],
            [0.0, 0.0, 0.005],
        );
        assert_eq!(chain.axes[0].parent_frame_id, "base");
        assert_eq!(chain.axes[1].parent_frame_id, "x_carriage");
        assert_eq!(
            chain.payload.as_ref().map(|p| p.parent_frame_id.as_str()),
            Some("y_carriage")
        );
        let units = chain.validate().expect("valid chain");
        assert_eq!(units[1], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn bad_chains_are_refused() {
        let mut chain = KinematicChain::stacked(&[("x", [0.0; 3], [0.0; 3])], [0.0; 3]);
        assert!(chain.validate().is_err(), "zero direction");
        chain.axes[0].direction = [1.0, 0.0, 0.0];
        assert!(chain.validate().is_ok());
        chain.axes[0].name = "x/y".into();
        assert!(chain.validate().is_err(), "slash in a topic segment");
        chain.axes[0].name = "x".into();
        chain.axes[0].frame_id = "base".into();
        assert!(chain.validate().is_err(), "duplicate frame");
    }

    #[test]
    fn prismatic_pose_moves_along_the_direction_and_revolute_turns() {
        let p = Pose::joint(
            JointKind::Prismatic,
            [0.0, 0.0, 0.02],
            [0.0, 1.0, 0.0],
            1e-3,
        );
        assert_eq!(p.translation_m, [0.0, 1e-3, 0.02]);
        let r = Pose::joint(
            JointKind::Revolute,
            [0.0; 3],
            [0.0, 0.0, 1.0],
            std::f64::consts::PI,
        );
        assert!((r.rotation[2] - 1.0).abs() < 1e-15 && r.rotation[3].abs() < 1e-15);
    }
}
