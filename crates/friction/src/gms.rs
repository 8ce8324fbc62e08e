//! The Generalized Maxwell-Slip model (Al-Bender, Lampaert, Swevers 2005).

use crate::common::{
    coefficient_accessors, default_stribeck_exponent, exp_relax_increments, limit, sgn,
    sliding_steady_state, stribeck_decay, stribeck_level, validate_common, validate_stribeck,
};
use crate::{ContactInput, ContactOutput, FrictionLaw};
use resodrive_core::{ParamError, Real};
use serde::{Deserialize, Serialize};

/// Most elements a [`Gms`] law accepts.
pub const MAX_GMS_ELEMENTS: usize = 64;

/// Generalized Maxwell-Slip friction, registered as `type = "gms"`.
///
/// `M` elementary spring–slider elements in parallel, element `i` with stiffness `k_i` and a
/// share `α_i` (`Σ α_i = 1`) of the Stribeck level
/// `s(v) = F_c + (F_s − F_c) exp(−(|v|/v_s)^δ)`, `F_s = μs N`, `F_c = μd N`:
///
/// ```text
/// stick:  ż_i = v                       while k_i |z_i| < α_i s(v), or the motion unloads it
/// slip:   ż_i = sgn(v) C (1 − sgn(v) k_i z_i / (α_i s(v)))   at or above capacity
/// F = Σ (k_i z_i + σ1_i ż_i) + σ2 v
/// ```
///
/// (Al-Bender 2005 writes the slip law with the direction folded into s(v); the explicit
/// `sgn(v)` inside makes it symmetric.) An element in the direction of motion below its
/// capacity sticks and stretches with the body until it reaches capacity, then slips there
/// (`ż_i = 0`); above capacity (the level fell as the speed rose, the frictional lag) it
/// relaxes towards capacity at the attraction velocity C. Steady sliding gives
/// `F = s(v) sgn(v) + σ2 v`; the largest static force is `F_s`; presliding is the Masing
/// hysteresis of the elements, with initial stiffness `Σ k_i`.
///
/// **Update.** With `v` frozen over the step both phases are solved exactly (the stick phase
/// piecewise linear up to the capacity, the slip phase exponential), and the returned force
/// is the exact step mean. No `exp` while every element is below or at capacity.
/// `v = 0` leaves the elements alone. A falling load limits each element to its static
/// capacity `α_i F_s/k_i`; `N = 0`: no friction and every `z_i = 0`. Never reports `stuck`.
///
/// ```toml
/// type = "gms"
/// mu_static = 1.5
/// mu_dynamic = 1.0
/// stribeck_velocity_m_s = 1e-3
/// element_stiffness_n_per_m = [2e5, 5e4, 1e4]     # k_i [N/m] (typical 1e3–1e8 each, 2–10 elements)
/// element_capacity_fractions = [0.5, 0.3, 0.2]    # α_i, sum 1
/// element_damping_n_s_per_m = [100, 50, 20]       # σ1_i [N s/m] (optional, default 0)
/// attraction_velocity_m_s = 1e-3                  # C [m/s] (typical 1e-4–1e-1)
/// sigma2_n_s_per_m = 0.4
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(from = "GmsParams", into = "GmsParams")]
pub struct Gms {
    params: GmsParams,
    /// Element deflections z_i [m].
    z: Vec<Real>,
}

/// The keys of a [`Gms`] law (what the stage file holds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GmsParams {
    /// Static friction coefficient μs (`F_s = μs N`).
    pub mu_static: Real,
    /// Dynamic friction coefficient μd (`F_c = μd N`); ≤ μs.
    pub mu_dynamic: Real,
    /// Stribeck velocity v_s [m/s]; typical 1e-4–1e-2.
    pub stribeck_velocity_m_s: Real,
    /// Stribeck exponent δ, default 2.
    #[serde(default = "default_stribeck_exponent")]
    pub stribeck_exponent: Real,
    /// Viscous coefficient σ2 [N s/m], absolute; default 0.
    #[serde(default)]
    pub sigma2_n_s_per_m: Real,
    /// Element stiffnesses k_i [N/m], each > 0; typical 1e3–1e8, 2–10 elements (at most 64).
    pub element_stiffness_n_per_m: Vec<Real>,
    /// Element capacity fractions α_i of s(v), each ≥ 0, summing to 1 (within 1e-9).
    pub element_capacity_fractions: Vec<Real>,
    /// Element damping σ1_i [N s/m], each ≥ 0; empty (the default) means none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub element_damping_n_s_per_m: Vec<Real>,
    /// Attraction velocity C [m/s] of the slip law, > 0; typical 1e-4–1e-1. Sets how fast an
    /// over-capacity element drops to capacity: relaxation time ≈ capacity deflection / C.
    pub attraction_velocity_m_s: Real,
}

impl From<GmsParams> for Gms {
    fn from(params: GmsParams) -> Self {
        let z = vec![0.0; params.element_stiffness_n_per_m.len()];
        Self { params, z }
    }
}

impl From<Gms> for GmsParams {
    fn from(law: Gms) -> Self {
        law.params
    }
}

impl Gms {
    /// A GMS law from its keys.
    pub fn new(params: GmsParams) -> Self {
        params.into()
    }

    /// The keys of this law.
    pub fn params(&self) -> &GmsParams {
        &self.params
    }

    /// Element deflections z_i [m].
    pub fn deflections(&self) -> &[Real] {
        &self.z
    }

    /// The Stribeck level s(|v|) [N] at normal load `normal_load_n`.
    #[inline]
    pub fn level(&self, speed_m_s: Real, normal_load_n: Real) -> Real {
        stribeck_level!(self.params, speed_m_s, normal_load_n)
    }
}

resodrive_core::register_plugin_schema!("friction", "gms", Gms);

#[typetag::serde(name = "gms")]
impl FrictionLaw for Gms {
    #[inline]
    fn step(&mut self, input: &ContactInput) -> ContactOutput {
        let n = input.normal_load_n;
        if !(n > 0.0) {
            self.z.iter_mut().for_each(|z| *z = 0.0);
            return ContactOutput::default();
        }
        let p = &self.params;
        let f_static = p.mu_static * n;
        let v = input.velocity_m_s;
        let h = input.dt_s;
        let dir = sgn(v);
        let speed = v.abs();
        let level = if v == 0.0 {
            f_static
        } else {
            self.level(speed, n)
        };
        let travel = speed * h;
        let mut force = 0.0;
        for (i, z) in self.z.iter_mut().enumerate() {
            let (Some(&k), Some(&alpha)) = (
                p.element_stiffness_n_per_m.get(i),
                p.element_capacity_fractions.get(i),
            ) else {
                break;
            };
            let damping = p.element_damping_n_s_per_m.get(i).copied().unwrap_or(0.0);
            let z0 = limit(*z, alpha * f_static / k);
            if v == 0.0 {
                *z = z0;
                force += k * z0;
                continue;
            }
            // Deflection along the motion and the capacity deflection at this speed.
            let u = dir * z0;
            let capacity = alpha * level / k;
            // (u_end, u_mean, u_end − u): the damping rate from the increment itself, since
            // u_end − u would round at ulp(u) (a presliding element at 1 nm/s and h = 0.2 µs
            // moves 2e-16 m a step against ulp(1 µm) = 2e-22 m).
            let (u_end, u_mean, du) = if u < capacity {
                if u + travel <= capacity {
                    (u + travel, u + 0.5 * travel, travel)
                } else {
                    // Sticks until it reaches capacity at t1, then slips there.
                    let t1 = (capacity - u) / speed;
                    (
                        capacity,
                        (0.5 * (u + capacity) * t1 + capacity * (h - t1)) / h,
                        capacity - u,
                    )
                }
            } else if u == capacity {
                (u, u, 0.0)
            } else if capacity > 0.0 {
                let a = p.attraction_velocity_m_s * h / capacity;
                let (to_end, to_mean) = exp_relax_increments(u, capacity, a);
                (u + to_end, u + to_mean, to_end)
            } else {
                (0.0, 0.0, -u)
            };
            let z_end = dir * u_end;
            force += k * dir * u_mean + damping * (dir * du) / h;
            *z = z_end;
        }
        ContactOutput::unstuck(force + p.sigma2_n_s_per_m * v)
    }

    fn steady_state(&self, velocity_m_s: Real, normal_load_n: Real) -> Real {
        // sgn(v) is ±1 or 0, so taking the share into the level changes no bit.
        let share: Real = self.params.element_capacity_fractions.iter().sum();
        let sigma2 = self.params.sigma2_n_s_per_m;
        sliding_steady_state(velocity_m_s, normal_load_n, sigma2, |speed| {
            share * self.level(speed, normal_load_n)
        })
    }

    coefficient_accessors!(params);

    fn validate(&self) -> Result<(), ParamError> {
        let p = &self.params;
        validate_common(p.mu_static, p.mu_dynamic, p.sigma2_n_s_per_m)?;
        validate_stribeck(p.stribeck_velocity_m_s, p.stribeck_exponent)?;
        ParamError::positive("attraction_velocity_m_s", p.attraction_velocity_m_s)?;
        let m = p.element_stiffness_n_per_m.len();
        if m == 0 || m > MAX_GMS_ELEMENTS {
            return Err(ParamError::new(
                "element_stiffness_n_per_m",
                format!("needs 1 to {MAX_GMS_ELEMENTS} elements, got {m}"),
            ));
        }
        let stiffness = &p.element_stiffness_n_per_m;
        check_each("element_stiffness_n_per_m", stiffness, ParamError::positive)?;
        let fractions = &p.element_capacity_fractions;
        check_per_element("element_capacity_fractions", fractions.len(), m, false)?;
        check_each("element_capacity_fractions", fractions, |key, a| {
            ParamError::in_range(key, a, 0.0, 1.0)
        })?;
        let sum: Real = p.element_capacity_fractions.iter().sum();
        if (sum - 1.0).abs() > 1e-9 {
            return Err(ParamError::new(
                "element_capacity_fractions",
                format!("must sum to 1, got {sum}"),
            ));
        }
        let damping = &p.element_damping_n_s_per_m;
        check_per_element("element_damping_n_s_per_m", damping.len(), m, true)?;
        check_each(
            "element_damping_n_s_per_m",
            damping,
            ParamError::non_negative,
        )
    }

    fn reset(&mut self) {
        self.z.iter_mut().for_each(|z| *z = 0.0);
    }

    fn state(&self) -> Real {
        if self.z.is_empty() {
            0.0
        } else {
            self.z.iter().sum::<Real>() / self.z.len() as Real
        }
    }
}

/// `Ok` if the list `key` has `len` = `m` entries, one per element (or none, where
/// `optional`).
fn check_per_element(key: &str, len: usize, m: usize, optional: bool) -> Result<(), ParamError> {
    if len == m || (optional && len == 0) {
        return Ok(());
    }
    let or_none = if optional { " or none" } else { "" };
    Err(ParamError::new(
        key,
        format!("needs one entry per element ({m}){or_none}, got {len}"),
    ))
}

/// `check` on every entry of the list `key`, each named by its index (`key[3]`).
fn check_each(
    key: &str,
    values: &[Real],
    check: impl Fn(&str, Real) -> Result<(), ParamError>,
) -> Result<(), ParamError> {
    for (i, &value) in values.iter().enumerate() {
        check(&format!("{key}[{i}]"), value)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One damped element in presliding at 1 nm/s, both directions: its damping force is
    /// σ1 v to within 1e-9 of itself (it is read as the force less the spring's k·u_mean,
    /// whose rounding at 1 N is 2e-10 of it). Taken as σ1 (u_end − u)/h it would round at
    /// ulp(u)/travel ≈ 1e-6 of itself.
    #[test]
    fn damping_force_is_exact_in_presliding() {
        let (k, c, h) = (1e6, 1e3, 1.0 / (20_000.0 * 256.0));
        for v in [1e-9, -1e-9] {
            let mut law = Gms::new(GmsParams {
                mu_static: 0.3,
                mu_dynamic: 0.2,
                stribeck_velocity_m_s: 1e-3,
                stribeck_exponent: 2.0,
                sigma2_n_s_per_m: 0.0,
                element_stiffness_n_per_m: vec![k],
                element_capacity_fractions: vec![1.0],
                element_damping_n_s_per_m: vec![c],
                attraction_velocity_m_s: 1e-2,
            });
            let z0 = 1e-6_f64.copysign(v); // under the capacity μs N/k = 3e-6 m at N = 10 N
            law.z[0] = z0;
            let out = law.step(&ContactInput {
                velocity_m_s: v,
                normal_load_n: 10.0,
                applied_force_n: 0.0,
                mass_kg: 0.3,
                dt_s: h,
            });
            let travel = v.abs() * h;
            let spring = k * v.signum() * (z0.abs() + 0.5 * travel);
            let damping = out.friction_force_n - spring;
            assert!(
                (damping - c * v).abs() <= 1e-9 * (c * v).abs(),
                "v = {v}: {damping} against {}",
                c * v
            );
            assert_eq!(law.deflections()[0], v.signum() * (z0.abs() + travel));
        }
    }
}
