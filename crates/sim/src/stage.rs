//! Stage files: the schema, command-line overrides (`--set`), validation, and error
//! messages that name the file, line:column, key path and allowed values.
//!
//! A stage file is TOML (JSON is accepted too), one stage a file, one `[[axis]]` table per
//! axis, every plugin table chosen by `type`. Loading goes:
//! 1. parse the text into a tree (syntax errors carry line:column);
//! 2. apply `--set KEY=VALUE` overrides to the tree;
//! 3. deserialize into [`StageConfig`] (typetag picks each plugin by `type`; an unknown
//!    `type` lists the registered ones), tracking the key path of any error;
//! 4. [`StageConfig::validate`] every value (physical ranges, clock constraints).
//!
//! Any error on the way is located back in the original text by its key path.

use crate::encoder::EncoderConfig;
use resodrive_control::Controller;
use resodrive_core::{Error, ParamError, Real, ServoClock, Validate};
use resodrive_drive::DriveScheme;
use resodrive_friction::FrictionLaw;
use resodrive_motor::MotorModel;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A whole stage: its axes, how they stack, its servo clock.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    /// Human-readable name (`"U-781 XY microscopy stage"`).
    pub name: String,
    /// Servo rate [Hz]: the C-867.2U2 runs its servo loop at 20 kHz (paper, Sec. IV).
    #[serde(default = "default_servo_rate")]
    pub servo_rate_hz: Real,
    /// Mechanical substeps per servo period (default 256 ≈ 33 samples per 155 kHz carrier
    /// cycle; at least 16 per carrier period is required).
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// Gravitational acceleration [m/s²] (default 9.81) acting along −z of the base frame.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: Real,
    /// The axes, bottom first (`[[axis]]` tables).
    #[serde(rename = "axis")]
    pub axes: Vec<AxisConfig>,
    /// What rides on the top carriage.
    #[serde(default)]
    pub payload: Option<PayloadConfig>,
    /// How the base is mounted (tilted stages see gravity along their axes); default level.
    #[serde(default)]
    pub mounting: Mounting,
    /// Sinusoidal acceleration of the base (floor vibration), if any.
    #[serde(default)]
    pub base_vibration: Option<BaseVibration>,
}

/// Mounting orientation of the base: the base frame is the world frame (z up, gravity
/// −z) rotated first by `roll_rad` about x, then by `pitch_rad` about y. Gravity in the
/// base frame is g_b = Rᵀ (0, 0, −g) with R = R_y(pitch) R_x(roll).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mounting {
    /// Roll of the base about the world x axis [rad] (0 level; π/2 puts base y vertical).
    #[serde(default)]
    pub roll_rad: Real,
    /// Pitch of the base about the world y axis [rad] (0 level; −π/2 puts base x vertical).
    #[serde(default)]
    pub pitch_rad: Real,
}

/// A sinusoidal translational acceleration of the base, a(t) = A sin(2πft) in the base
/// frame (a floor or a machine frame vibrating under the stage).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseVibration {
    /// Acceleration amplitude A per base axis [m/s²] (a lab floor: 1e-3–1e-2).
    pub amplitude_m_s2: [Real; 3],
    /// Frequency f [Hz] (building floors: 5–30 Hz).
    pub frequency_hz: Real,
}

/// What kind of joint an axis is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisKind {
    /// A prismatic joint: the carriage translates along `direction`; positions in m.
    #[default]
    Linear,
    /// A revolute joint about `direction` through the carriage origin; positions in rad.
    /// The motor pushes tangentially on a friction ring of `friction_ring_radius_m`.
    Rotary,
}

fn default_servo_rate() -> Real {
    20_000.0 // paper Sec. IV: 20 kHz servo on the C-867.2U2
}
fn default_substeps() -> u32 {
    256
}
fn default_gravity() -> Real {
    9.81
}
fn default_parent() -> String {
    "base".to_string()
}
fn default_direction() -> [Real; 3] {
    [1.0, 0.0, 0.0]
}

/// One axis: its carriage, motor, drive, contacts, controller and encoder.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisConfig {
    /// Axis name, unique in the stage (`"x"`); `--set x.drive.type=dsdf` uses it.
    pub name: String,
    /// The body this axis' guide sits on: `"base"` or another axis' name.
    #[serde(default = "default_parent")]
    pub parent: String,
    /// Prismatic (`"linear"`, default) or revolute (`"rotary"`).
    #[serde(default)]
    pub kind: AxisKind,
    /// Direction of travel (rotary: the rotation axis) in the parent's frame (normalized on
    /// load; not zero).
    #[serde(default = "default_direction")]
    pub direction: [Real; 3],
    /// Non-orthogonality γ to the parent axis [rad]: `direction` is turned by γ towards the
    /// parent's direction, in the plane the two span (0 = as given; a good XY stage: a few
    /// tens of µrad). Needs a parent axis not parallel to `direction`.
    #[serde(default)]
    pub non_orthogonality_rad: Real,
    /// Carriage origin in the parent's frame at position 0 [m] (e.g. `[0, 0, 0.02]` for a
    /// carriage 20 mm above its parent's).
    #[serde(default)]
    pub offset_m: [Real; 3],
    /// Travel between the hard stops [m], centred on 0 (a U-781 axis: 25 mm). 0: no stops.
    /// Linear axes only.
    #[serde(default)]
    pub travel_m: Real,
    /// Rotary axes: travel between the hard stops [rad], centred on 0. 0: endless.
    #[serde(default)]
    pub travel_rad: Real,
    /// Rotary axes: radius of the friction ring the motor pushes on [m] (10–30 mm).
    #[serde(default)]
    pub friction_ring_radius_m: Option<Real>,
    /// Mass of this axis' carriage and slider [kg] (a few hundred grams on a U-781 axis).
    pub carriage_mass_kg: Real,
    /// Principal moments of inertia of the carriage about its origin, along the carriage
    /// frame's x, y, z [kg m²]. Default: a point mass for a linear axis, a uniform disc of
    /// the ring radius about `direction` for a rotary one (½ m r² about it, ¼ m r² across).
    #[serde(default)]
    pub carriage_inertia_kg_m2: Option<[Real; 3]>,
    /// Distance between the guide's bearing rows [m]: moments on the carriage load the
    /// guide by |M|/span. 0 (default): moments are not counted.
    #[serde(default)]
    pub guide_span_m: Real,
    /// Extra normal load on the guide bearing beyond the carried weight [N] (bearing preload).
    #[serde(default)]
    pub guide_preload_n: Real,
    /// The motor model (`type = "resonant_plate"`, ...).
    pub motor: Box<dyn MotorModel>,
    /// The drive scheme (`type = "single_source"` or `"dsdf"`, ...).
    pub drive: Box<dyn DriveScheme>,
    /// Friction law of the drive contact (motor tip against the friction bar).
    pub friction: Box<dyn FrictionLaw>,
    /// Friction law of the guide bearing.
    pub guide_friction: Box<dyn FrictionLaw>,
    /// The position controller (`type = "pid"` or `"adaptive_pid"`).
    pub controller: Box<dyn Controller>,
    /// The encoder.
    #[serde(default)]
    pub encoder: EncoderConfig,
}

/// A payload on the top carriage.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadConfig {
    /// Payload mass [kg] (a microscope sample holder: 0.1–0.5 kg).
    pub mass_kg: Real,
    /// Offset of its centre of mass from the top carriage's origin [m].
    #[serde(default)]
    pub offset_m: [Real; 3],
    /// Principal moments of inertia about its centre of mass, along the top carriage's
    /// x, y, z [kg m²]. Default: a point mass.
    #[serde(default)]
    pub inertia_kg_m2: Option<[Real; 3]>,
}

impl StageConfig {
    /// The servo clock of this stage.
    pub fn clock(&self) -> ServoClock {
        ServoClock::new(self.servo_rate_hz, self.substeps)
    }

    /// Index of the axis called `name`.
    pub fn axis_index(&self, name: &str) -> Option<usize> {
        self.axes.iter().position(|a| a.name == name)
    }

    /// Mass carried by axis `i` [kg]: its carriage, every axis stacked on it, and the
    /// payload if it rides on this axis or above.
    pub fn carried_mass_kg(&self, i: usize) -> Real {
        let mut total = self.axes[i].carriage_mass_kg;
        for (j, axis) in self.axes.iter().enumerate() {
            if j != i && self.is_above(j, i) {
                total += axis.carriage_mass_kg;
            }
        }
        if let Some(payload) = &self.payload {
            let top = self.top_axis();
            if top == Some(i) || top.is_some_and(|t| self.is_above(t, i)) {
                total += payload.mass_kg;
            }
        }
        total
    }

    /// Whether axis `j` rides (directly or indirectly) on axis `i`.
    pub fn is_above(&self, j: usize, i: usize) -> bool {
        let mut current = j;
        for _ in 0..self.axes.len() {
            match self.axis_index(&self.axes[current].parent) {
                Some(p) if p == i => return true,
                Some(p) => current = p,
                None => return false,
            }
        }
        false
    }

    /// The axis nothing else rides on (the payload's carrier): the last such axis.
    pub fn top_axis(&self) -> Option<usize> {
        (0..self.axes.len())
            .rev()
            .find(|&i| !self.axes.iter().any(|a| a.parent == self.axes[i].name))
    }

    /// Checks the whole stage; the error's key is a full path (`axis[1].friction.mu_static`).
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::positive("servo_rate_hz", self.servo_rate_hz)?;
        if self.substeps == 0 {
            return Err(ParamError::new("substeps", "must be ≥ 1"));
        }
        ParamError::non_negative("gravity_m_s2", self.gravity_m_s2)?;
        if self.axes.is_empty() {
            return Err(ParamError::new(
                "axis",
                "a stage needs at least one [[axis]] table",
            ));
        }
        let clock = self.clock();
        for (i, axis) in self.axes.iter().enumerate() {
            let at = format!("axis[{i}]");
            axis.validate(&clock, self, i).map_err(|e| e.within(&at))?;
        }
        if let Some(payload) = &self.payload {
            ParamError::non_negative("mass_kg", payload.mass_kg)
                .map_err(|e| e.within("payload"))?;
            for (k, v) in payload.offset_m.iter().enumerate() {
                ParamError::finite(&format!("offset_m[{k}]"), *v)
                    .map_err(|e| e.within("payload"))?;
            }
            if let Some(inertia) = &payload.inertia_kg_m2 {
                for (k, v) in inertia.iter().enumerate() {
                    ParamError::non_negative(&format!("inertia_kg_m2[{k}]"), *v)
                        .map_err(|e| e.within("payload"))?;
                }
            }
        }
        ParamError::finite("roll_rad", self.mounting.roll_rad).map_err(|e| e.within("mounting"))?;
        ParamError::finite("pitch_rad", self.mounting.pitch_rad)
            .map_err(|e| e.within("mounting"))?;
        if let Some(v) = &self.base_vibration {
            for (k, a) in v.amplitude_m_s2.iter().enumerate() {
                ParamError::finite(&format!("amplitude_m_s2[{k}]"), *a)
                    .map_err(|e| e.within("base_vibration"))?;
            }
            ParamError::non_negative("frequency_hz", v.frequency_hz)
                .map_err(|e| e.within("base_vibration"))?;
        }
        Ok(())
    }

    /// Unit direction of travel (rotary: rotation axis) of axis `i` in its parent's frame,
    /// with its non-orthogonality γ applied: d' = cos γ d + sin γ p⊥, where p⊥ is the unit
    /// part of the parent's direction (itself with its γ) perpendicular to d. Without a
    /// parent axis, or with γ = 0, it is [`AxisConfig::unit_direction`].
    pub fn travel_direction(&self, i: usize) -> [Real; 3] {
        let axis = &self.axes[i];
        let d = axis.unit_direction();
        let gamma = axis.non_orthogonality_rad;
        if gamma == 0.0 {
            return d;
        }
        let Some(p) = self.axis_index(&axis.parent).map(|j| {
            // Guard against a cycle of parents (validation reports it): no recursion.
            if self.is_above(j, j) {
                self.axes[j].unit_direction()
            } else {
                self.travel_direction(j)
            }
        }) else {
            return d;
        };
        let along = p[0] * d[0] + p[1] * d[1] + p[2] * d[2];
        let perp = [
            p[0] - along * d[0],
            p[1] - along * d[1],
            p[2] - along * d[2],
        ];
        let n = (perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]).sqrt();
        if n.is_nan() || n <= 1e-9 {
            return d;
        }
        let (s, c) = gamma.sin_cos();
        let out = [
            c * d[0] + s * perp[0] / n,
            c * d[1] + s * perp[1] / n,
            c * d[2] + s * perp[2] / n,
        ];
        let m = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
        [out[0] / m, out[1] / m, out[2] / m]
    }

    /// Gravity in the base frame [m/s²]: g_b = Rᵀ (0, 0, −g) for the [`Mounting`].
    pub fn gravity_in_base(&self) -> [Real; 3] {
        let g = self.gravity_m_s2;
        let (sr, cr) = self.mounting.roll_rad.sin_cos();
        let (sp, cp) = self.mounting.pitch_rad.sin_cos();
        // R = R_y(p) R_x(r); the world z axis in the base frame is the third row of R.
        // R = [[cp, sp sr, sp cr], [0, cr, −sr], [−sp, cp sr, cp cr]].
        [-g * sp * cr, g * sr, -g * cp * cr]
    }
}

impl AxisConfig {
    fn validate(
        &self,
        clock: &ServoClock,
        stage: &StageConfig,
        index: usize,
    ) -> Result<(), ParamError> {
        if self.name.is_empty() || self.name == "base" || self.name.contains(['.', '[', ']', ' ']) {
            return Err(ParamError::new(
                "name",
                format!(
                    "`{}` is not a usable axis name (not empty, not `base`, no `.`, `[`, `]` or spaces)",
                    self.name
                ),
            ));
        }
        if let Some(first) = stage.axis_index(&self.name).filter(|&j| j != index) {
            return Err(ParamError::new(
                "name",
                format!("`{}` is already the name of axis[{first}]", self.name),
            ));
        }
        if self.parent != "base" {
            let names: Vec<&str> = stage
                .axes
                .iter()
                .map(|a| a.name.as_str())
                .filter(|n| *n != self.name)
                .collect();
            match stage.axis_index(&self.parent) {
                None => {
                    let allowed: Vec<&str> = std::iter::once("base").chain(names).collect();
                    return Err(ParamError::new(
                        "parent",
                        format!(
                            "no axis is called `{}`; allowed: {}",
                            self.parent,
                            quoted(&allowed)
                        ),
                    ));
                }
                Some(_) if stage.is_above(index, index) || self.parent == self.name => {
                    return Err(ParamError::new(
                        "parent",
                        format!(
                            "`{}` makes a cycle of parents: an axis cannot ride on itself",
                            self.parent
                        ),
                    ));
                }
                Some(_) => {}
            }
        }
        let norm = self.direction.iter().map(|c| c * c).sum::<Real>().sqrt();
        if !norm.is_finite() || norm < 1e-12 {
            return Err(ParamError::new(
                "direction",
                "must be a finite, non-zero vector [x, y, z]",
            ));
        }
        ParamError::non_negative("travel_m", self.travel_m)?;
        ParamError::non_negative("travel_rad", self.travel_rad)?;
        ParamError::non_negative("guide_span_m", self.guide_span_m)?;
        for (k, v) in self.offset_m.iter().enumerate() {
            ParamError::finite(&format!("offset_m[{k}]"), *v)?;
        }
        if let Some(inertia) = &self.carriage_inertia_kg_m2 {
            for (k, v) in inertia.iter().enumerate() {
                ParamError::non_negative(&format!("carriage_inertia_kg_m2[{k}]"), *v)?;
            }
        }
        match self.kind {
            AxisKind::Linear => {
                if self.friction_ring_radius_m.is_some() {
                    return Err(ParamError::new(
                        "friction_ring_radius_m",
                        "only a `kind = \"rotary\"` axis has a friction ring",
                    ));
                }
                if self.travel_rad != 0.0 {
                    return Err(ParamError::new(
                        "travel_rad",
                        "a linear axis gives its stops as travel_m",
                    ));
                }
            }
            AxisKind::Rotary => {
                match self.friction_ring_radius_m {
                    None => {
                        return Err(ParamError::new(
                            "friction_ring_radius_m",
                            "a rotary axis needs the radius of the ring its motor pushes on",
                        ));
                    }
                    Some(r) => ParamError::positive("friction_ring_radius_m", r)?,
                }
                if self.travel_m != 0.0 {
                    return Err(ParamError::new(
                        "travel_m",
                        "a rotary axis gives its stops as travel_rad",
                    ));
                }
            }
        }
        let gamma = self.non_orthogonality_rad;
        if !(gamma.is_finite() && gamma.abs() < 0.5) {
            return Err(ParamError::new(
                "non_orthogonality_rad",
                format!("must be finite and within ±0.5 rad, got {gamma}"),
            ));
        }
        if gamma != 0.0 {
            let parallel = stage.axis_index(&self.parent).is_none_or(|j| {
                let p = stage.axes[j].unit_direction();
                let d = self.unit_direction();
                let c = p[0] * d[0] + p[1] * d[1] + p[2] * d[2];
                1.0 - c * c < 1e-12
            });
            if parallel {
                return Err(ParamError::new(
                    "non_orthogonality_rad",
                    "needs a parent axis whose direction is not parallel to this one's",
                ));
            }
        }
        ParamError::positive("carriage_mass_kg", self.carriage_mass_kg)?;
        ParamError::non_negative("guide_preload_n", self.guide_preload_n)?;
        self.motor.validate(clock).map_err(|e| e.within("motor"))?;
        self.drive.validate(clock).map_err(|e| e.within("drive"))?;
        let shape = self.drive.shape();
        if let Some(e) =
            resodrive_motor::shape_mismatch(&*self.motor, &shape, self.drive.typetag_name())
        {
            return Err(e);
        }
        let carrier = self.drive.max_frequency_hz(clock);
        let needed = clock.min_substeps_for(carrier);
        if clock.substeps < needed {
            return Err(ParamError::new(
                "substeps",
                format!(
                    "{} substeps per servo period give fewer than {} per period of the {:.0} Hz carrier; \
                     the smallest that works is substeps = {needed}",
                    clock.substeps,
                    ServoClock::MIN_SUBSTEPS_PER_CARRIER,
                    carrier
                ),
            ));
        }
        self.friction.validate().map_err(|e| e.within("friction"))?;
        self.guide_friction
            .validate()
            .map_err(|e| e.within("guide_friction"))?;
        self.controller
            .validate()
            .map_err(|e| e.within("controller"))?;
        self.encoder.validate().map_err(|e| e.within("encoder"))?;
        Ok(())
    }

    /// Metres of slider travel per joint unit: 1 for a linear axis, the friction ring
    /// radius r [m/rad] for a rotary one (the motor's slider moves s = r θ at the ring).
    pub fn joint_scale_m(&self) -> Real {
        match self.kind {
            AxisKind::Linear => 1.0,
            AxisKind::Rotary => self.friction_ring_radius_m.unwrap_or(1.0),
        }
    }

    /// Unit direction of travel as given (before non-orthogonality).
    pub fn unit_direction(&self) -> [Real; 3] {
        let n = self.direction.iter().map(|c| c * c).sum::<Real>().sqrt();
        [
            self.direction[0] / n,
            self.direction[1] / n,
            self.direction[2] / n,
        ]
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A stage as loaded: the configuration and where it came from (for records and errors).
#[derive(Clone, Debug)]
pub struct LoadedStage {
    /// The validated configuration (overrides applied).
    pub config: StageConfig,
    /// The stage file's text as read.
    pub source: String,
    /// The file name used in messages.
    pub file: String,
    /// The overrides applied, as given (`x.friction.type=stribeck`).
    pub overrides: Vec<String>,
}

/// Reads, overrides, deserializes and validates a stage file.
pub fn load_stage(path: &Path, overrides: &[String]) -> Result<LoadedStage, Error> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path)
        .map_err(|e| Error::Input(format!("{file}: cannot read: {e}")))?;
    parse_stage(&source, &file, overrides)
}

/// Parses a stage from text; `file` names it in messages. JSON if it starts with `{`.
pub fn parse_stage(source: &str, file: &str, overrides: &[String]) -> Result<LoadedStage, Error> {
    let is_json = source.trim_start().starts_with('{');
    let locator = Locator::new(source, file, is_json);
    let mut tree: toml::Table = if is_json {
        serde_json::from_str(source).map_err(|e| {
            Error::Input(format!(
                "{file}:{}:{}: {}",
                e.line(),
                e.column(),
                strip_position(&e.to_string())
            ))
        })?
    } else {
        toml::from_str(source).map_err(|e| locator.toml_error(&e, None))?
    };
    let mut set_keys = Vec::new();
    for o in overrides {
        set_keys.push(
            apply_override(&mut tree, o).map_err(|m| Error::Input(format!("--set {o}: {m}")))?,
        );
    }
    let config: StageConfig = deserialize_tracked(tree, &locator, &set_keys)?;
    config
        .validate()
        .map_err(|e| locator.param_error(&e, &set_keys))?;
    Ok(LoadedStage {
        config,
        source: source.to_string(),
        file: file.to_string(),
        overrides: overrides.to_vec(),
    })
}

/// Deserializes the tree, tracking the key path of an error. A table whose `type` an
/// override changed sheds the keys its new type rejects (one at a time, each reported on
/// standard error), so `--set x.friction.type=coulomb` works on a LuGre table.
fn deserialize_tracked(
    mut tree: toml::Table,
    locator: &Locator,
    set_keys: &[Override],
) -> Result<StageConfig, Error> {
    loop {
        let value = toml::Value::Table(tree.clone());
        let mut track = serde_path_to_error::Track::new();
        let de = serde_path_to_error::Deserializer::new(value, &mut track);
        match StageConfig::deserialize(de) {
            Ok(c) => return Ok(c),
            Err(e) => {
                let path = track.path().to_string();
                let path = if path == "." { String::new() } else { path };
                let unknown = e
                    .message()
                    .strip_prefix("unknown field `")
                    .and_then(|r| r.split('`').next());
                let shed = unknown.and_then(|field| {
                    set_keys
                        .iter()
                        .filter_map(|o| o.retyped_table.as_deref())
                        .find_map(|t| {
                            (path == t || path == format!("{t}.{field}"))
                                .then(|| (t.to_string(), field.to_string()))
                        })
                });
                match shed {
                    Some((table, field)) if remove_key(&mut tree, &table, &field) => {
                        eprintln!("note: dropped {table}.{field}: not a key of the new type");
                    }
                    _ => return Err(locator.located(&path, e.message(), set_keys)),
                }
            }
        }
    }
}

fn remove_key(tree: &mut toml::Table, table_path: &str, field: &str) -> bool {
    let mut value: &mut toml::Value = match split_path(table_path).first() {
        Some(Seg::Key(k)) => match tree.get_mut(*k) {
            Some(v) => v,
            None => return false,
        },
        _ => return false,
    };
    for seg in split_path(table_path).into_iter().skip(1) {
        let next = match (value, seg) {
            (toml::Value::Table(t), Seg::Key(k)) => t.get_mut(k),
            (toml::Value::Array(a), Seg::Index(i)) => a.get_mut(i),
            _ => None,
        };
        match next {
            Some(v) => value = v,
            None => return false,
        }
    }
    value
        .as_table_mut()
        .is_some_and(|t| t.remove(field).is_some())
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// One applied `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The key path in `axis[i].…` form.
    pub key: String,
    /// The assignment as given.
    pub given: String,
    /// When the assignment changed a plugin's `type`: the path of that plugin's table.
    pub retyped_table: Option<String>,
}

/// Applies `KEY=VALUE` to the tree.
///
/// The first segment names an axis (`x.friction.type`), an axis by index (`axis[1].…`), or
/// a top-level key (`substeps`). VALUE is a TOML value (`0.3`, `true`, `"text"`,
/// `{ type = "coulomb", mu_static = 0.3 }`); anything that does not parse as one is a string.
/// Setting a plugin's `type` drops the keys the new type does not know.
pub fn apply_override(tree: &mut toml::Table, assignment: &str) -> Result<Override, String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let raw = raw.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut segments: Vec<&str> = key.split('.').collect();
    if segments.iter().any(|s| s.is_empty()) {
        return Err("empty key segment".into());
    }
    let axis_names: Vec<String> = tree
        .get("axis")
        .and_then(|a| a.as_array())
        .map(|a| {
            a.iter()
                .map(|t| {
                    t.get("name")
                        .and_then(|n| n.as_str())
                        .unwrap_or("")
                        .to_string()
                })
                .collect()
        })
        .unwrap_or_default();
    let first = segments.remove(0);
    let (mut table, mut path): (&mut toml::Table, String) = if let Some(i) =
        axis_names.iter().position(|n| n == first)
    {
        (axis_table(tree, i)?, format!("axis[{i}]"))
    } else if let Some(idx) = first
        .strip_prefix("axis[")
        .and_then(|r| r.strip_suffix(']'))
    {
        let i: usize = idx
            .parse()
            .map_err(|_| format!("`{first}`: bad axis index"))?;
        if i >= axis_names.len() {
            return Err(format!(
                "`{first}`: the stage has {} axes",
                axis_names.len()
            ));
        }
        (axis_table(tree, i)?, format!("axis[{i}]"))
    } else if segments.is_empty() || tree.contains_key(first) || TOP_LEVEL_KEYS.contains(&first) {
        segments.insert(0, first);
        (tree, String::new())
    } else {
        return Err(format!(
            "`{first}` is neither an axis ({}) nor a top-level key ({})",
            quoted(&axis_names.iter().map(String::as_str).collect::<Vec<_>>()),
            quoted(TOP_LEVEL_KEYS)
        ));
    };
    let last = segments.pop().ok_or("missing key after the axis name")?;
    for seg in segments {
        path = join(&path, seg);
        let entry = table
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{path}` is not a table"))?;
    }
    let retype = last == "type"
        && table
            .get("type")
            .is_some_and(|old| Some(old) != Some(&value));
    table.insert(last.to_string(), value);
    Ok(Override {
        key: join(&path, last),
        given: assignment.to_string(),
        retyped_table: retype.then_some(path),
    })
}

const TOP_LEVEL_KEYS: &[&str] = &[
    "name",
    "servo_rate_hz",
    "substeps",
    "gravity_m_s2",
    "payload",
    "mounting",
    "base_vibration",
];

fn axis_table(tree: &mut toml::Table, i: usize) -> Result<&mut toml::Table, String> {
    tree.get_mut("axis")
        .and_then(|a| a.as_array_mut())
        .and_then(|a| a.get_mut(i))
        .and_then(|t| t.as_table_mut())
        .ok_or_else(|| format!("axis[{i}] is not a table"))
}

fn join(path: &str, seg: &str) -> String {
    if path.is_empty() {
        seg.to_string()
    } else {
        format!("{path}.{seg}")
    }
}

/// Finds key paths in the source text, for messages with line:column.
struct Locator {
    file: String,
    doc: Option<toml_edit::Document<String>>,
    line_starts: Vec<usize>,
}

impl Locator {
    fn new(source: &str, file: &str, is_json: bool) -> Self {
        let doc = if is_json {
            None
        } else {
            toml_edit::Document::parse(source.to_string()).ok()
        };
        let mut line_starts = vec![0];
        line_starts.extend(source.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            file: file.to_string(),
            doc,
            line_starts,
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset);
        (line, offset - self.line_starts[line - 1] + 1)
    }

    fn toml_error(&self, e: &toml::de::Error, path: Option<&str>) -> Error {
        let at = e.span().map(|s| self.line_col(s.start));
        let msg = e.message().trim();
        let key = path.map(|p| format!(" {p}:")).unwrap_or_default();
        match at {
            Some((l, c)) => Error::Input(format!("{}:{l}:{c}:{key} {msg}", self.file)),
            None => Error::Input(format!("{}:{key} {msg}", self.file)),
        }
    }

    /// Full walk that also descends into inline tables and arrays of tables.
    fn span_in_values(&self, root: &toml_edit::Item, path: &str) -> Option<usize> {
        enum Node<'a> {
            Item(&'a toml_edit::Item),
            Value(&'a toml_edit::Value),
            Table(&'a toml_edit::Table),
        }
        let mut node = Node::Item(root);
        let mut best = None;
        for seg in split_path(path) {
            node = match (node, seg) {
                (Node::Item(toml_edit::Item::Table(t)) | Node::Table(t), Seg::Key(k)) => {
                    match t.get_key_value(k) {
                        Some((key, it)) => {
                            best = key.span().map(|s| s.start).or(best);
                            Node::Item(it)
                        }
                        None => return best,
                    }
                }
                (
                    Node::Item(toml_edit::Item::Value(toml_edit::Value::InlineTable(t))),
                    Seg::Key(k),
                )
                | (Node::Value(toml_edit::Value::InlineTable(t)), Seg::Key(k)) => {
                    match t.get_key_value(k) {
                        Some((key, v)) => {
                            best = key.span().map(|s| s.start).or(best);
                            Node::Item(v)
                        }
                        None => return best,
                    }
                }
                (Node::Item(toml_edit::Item::ArrayOfTables(a)), Seg::Index(i)) => match a.get(i) {
                    Some(t) => {
                        best = t.span().map(|s| s.start).or(best);
                        Node::Table(t)
                    }
                    None => return best,
                },
                (Node::Item(toml_edit::Item::Value(toml_edit::Value::Array(a))), Seg::Index(i))
                | (Node::Value(toml_edit::Value::Array(a)), Seg::Index(i)) => match a.get(i) {
                    Some(v) => {
                        best = v.span().map(|s| s.start).or(best);
                        Node::Value(v)
                    }
                    None => return best,
                },
                _ => return best,
            };
        }
        best
    }

    fn located(&self, path: &str, message: &str, set_keys: &[Override]) -> Error {
        let message = message.trim();
        // Inside a plugin table (typetag buffers it) the tracked path of an unknown key
        // stops at the table: complete it, so the message names and points at the key.
        let completed = self.complete_unknown_field(path, message);
        if let Some(o) = set_keys.iter().find(|o| {
            !path.is_empty() && (path.starts_with(o.key.as_str()) || o.key.starts_with(path))
        }) {
            return Error::Input(format!("--set {}: {path}: {message}", o.given));
        }
        let path = completed.as_deref().unwrap_or(path);
        let at = self.span_in_values(
            self.doc
                .as_ref()
                .map(|d| d.as_item())
                .unwrap_or(&toml_edit::Item::None),
            path,
        );
        let key = if path.is_empty() {
            String::new()
        } else {
            format!(" {path}:")
        };
        match at.map(|o| self.line_col(o)) {
            Some((l, c)) => Error::Input(format!("{}:{l}:{c}:{key} {message}", self.file)),
            None => Error::Input(format!("{}:{key} {message}", self.file)),
        }
    }

    fn param_error(&self, e: &ParamError, set_keys: &[Override]) -> Error {
        // The carrier check runs per axis (the carrier is the axis drive's), but `substeps`
        // is a stage-level key: point at it, and say which drive needs it.
        if let Some((axis, "substeps")) = e.key.split_once('.') {
            let message = format!("{} (the carrier of {axis}.drive)", e.message);
            return self.located("substeps", &message, set_keys);
        }
        self.located(&e.key, &e.message, set_keys)
    }

    /// For "unknown field `f`" at a table's `path`: the full path of the key `f` in the
    /// text below `path` (`axis[0].motor.modes.oblique.f`), else `path.f`; `None` when the
    /// path already ends in `f` or the message is another one.
    fn complete_unknown_field(&self, path: &str, message: &str) -> Option<String> {
        let field = message.strip_prefix("unknown field `")?.split('`').next()?;
        if path == field || path.ends_with(&format!(".{field}")) {
            return None;
        }
        let mut found = Vec::new();
        if let Some(doc) = &self.doc {
            walk_table(doc.as_table(), "", field, &mut found);
        }
        let below: Vec<&String> = found
            .iter()
            .filter(|p| {
                path.is_empty()
                    || p.strip_prefix(path)
                        .is_some_and(|rest| rest.starts_with(['.', '[']))
            })
            .collect();
        Some(match below.as_slice() {
            [only] => (*only).clone(),
            _ => join(path, field),
        })
    }
}

/// Collects the full path of every key called `name` in `table` (at `path`).
fn walk_table(table: &toml_edit::Table, path: &str, name: &str, out: &mut Vec<String>) {
    for (key, item) in table.iter() {
        let here = join(path, key);
        if key == name {
            out.push(here.clone());
        }
        match item {
            toml_edit::Item::Table(t) => walk_table(t, &here, name, out),
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    walk_table(t, &format!("{here}[{i}]"), name, out);
                }
            }
            toml_edit::Item::Value(v) => walk_value(v, &here, name, out),
            toml_edit::Item::None => {}
        }
    }
}

/// [`walk_table`] for inline tables and arrays.
fn walk_value(value: &toml_edit::Value, path: &str, name: &str, out: &mut Vec<String>) {
    match value {
        toml_edit::Value::InlineTable(t) => {
            for (key, v) in t.iter() {
                let here = join(path, key);
                if key == name {
                    out.push(here.clone());
                }
                walk_value(v, &here, name, out);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                walk_value(v, &format!("{path}[{i}]"), name, out);
            }
        }
        _ => {}
    }
}

enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

fn split_path(path: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Seg::Key(name));
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                out.push(Seg::Index(i));
            }
        }
    }
    out
}

/// Reads a stage for `check`: the same as [`load_stage`].
pub fn check_stage(path: &Path) -> Result<StageConfig, Error> {
    load_stage(path, &[]).map(|s| s.config)
}
