//! The stage schema: [`StageConfig`] and its tables, with the validation of every value.

use crate::encoder::EncoderConfig;
use resodrive_control::Controller;
use resodrive_core::{ParamError, Real, ServoClock, Validate, WaveformTraits};
use resodrive_drive::DriveScheme;
use resodrive_friction::FrictionLaw;
use resodrive_motor::MotorModel;
use serde::{Deserialize, Serialize};

/// A whole stage: its axes, how they stack, its servo clock.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseVibration {
    /// Acceleration amplitude A per base axis [m/s²] (a lab floor: 1e-3–1e-2).
    pub amplitude_m_s2: [Real; 3],
    /// Frequency f [Hz] (building floors: 5–30 Hz).
    pub frequency_hz: Real,
}

/// What kind of joint an axis is.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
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
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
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
        self.clock().validate()?;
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
        // R = R_y(p) R_x(r); the world z axis in the base frame is Rᵀ e_z, the third row
        // of R = [[cp, sp sr, sp cr], [0, cr, −sr], [−sp, cp sr, cp cr]]: a positive pitch
        // tips the base's +x end down, so gravity along base x is +g sin p.
        [g * sp, -g * cp * sr, -g * cp * cr]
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
        self.motor
            .signals()
            .validate("type")
            .map_err(|e| e.within("motor"))?;
        self.drive.validate(clock).map_err(|e| e.within("drive"))?;
        let traits = WaveformTraits {
            shape: self.drive.shape(),
            both_electrodes: self.drive.drives_both_electrodes(),
        };
        if let Some(e) = resodrive_motor::mismatch(&*self.motor, &traits, self.drive.typetag_name())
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

pub(crate) fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
