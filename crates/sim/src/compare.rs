//! `--compare`: how a `DRIVE+CONTROLLER` configuration changes the stage's controller.
//!
//! A configuration's drive is the override `<axis>.drive.type=DRIVE` on every axis, as for
//! the paper's pair. A controller replaces each axis' controller table with one override,
//! `<axis>.controller={ … }`, computed from the stage as loaded with the user's `--set`s:
//!
//! - `lugre_compensated`: the stage's controller (a `pid` or `adaptive_pid` table, with the
//!   gains the reproduction fitted) becomes its `feedback` core unchanged, and the observer
//!   gets its parameters from the axis' own friction law ([`lugre_compensated_table`]);
//! - any other registered controller: `<axis>.controller.type=NAME`, keeping the keys the
//!   new type knows (the loader drops the others, as for any retyped table).

use crate::stage::{InputError, LoadedStage, StageConfig};
use resodrive_core::{Error, Real};
use serde_json::Value;

/// The controller type that wraps the stage's PID core with a LuGre friction observer.
pub const LUGRE_COMPENSATED: &str = "lugre_compensated";

/// Observer bristle stiffness when the plant's law is not LuGre [N/m]: 1e7, the stage
/// example of DESIGN.md and the reproduction's LuGre sensitivity point (a stiff alumina
/// contact: 6 N of friction at 0.6 µm of presliding).
pub const DEFAULT_OBSERVER_SIGMA0_N_PER_M: Real = 1e7;

/// Observer Stribeck velocity when the plant's law has none [m/s]: 1e-3, Canudas de Wit
/// 1995, Table I (MODEL.md §4).
pub const DEFAULT_OBSERVER_STRIBECK_VELOCITY_M_S: Real = 1e-3;

/// The overrides that install controller `name` on every axis of `base`.
pub fn controller_overrides(base: &LoadedStage, name: &str) -> Result<Vec<String>, Error> {
    let mut out = Vec::new();
    for (i, axis) in base.config.axes.iter().enumerate() {
        if name == LUGRE_COMPENSATED {
            let table = lugre_compensated_table(&base.config, i).map_err(|e| {
                InputError::new(
                    &base.file,
                    format!("--compare …+{name}: axis `{}`: {e}", axis.name),
                )
            })?;
            out.push(format!("{}.controller={}", axis.name, inline_toml(&table)));
        } else {
            out.push(format!("{}.controller.type={name}", axis.name));
        }
    }
    Ok(out)
}

/// The `lugre_compensated` table for axis `index` of `stage`:
///
/// - `feedback`: the stage's controller table as it is (`pid` or `adaptive_pid`);
/// - `force_per_effort_n`: the motor's `breakaway_force_n / breakaway_effort` (`resodrive
///   inspect`; for the resonant plate that is `max_amplitude_n`, its push being linear in
///   effort above the dead zone), else its `max_amplitude_n`;
/// - `observer.static_friction_n`: the motor's `breakaway_force_n` (the tip force to break
///   away, the paper's eqs. 2 and 4: 2F_pμs/(1+μs)); `coulomb_friction_n` the same with μd,
///   2F_pμd/(1+μd) = F_s·μd(1+μs)/(μs(1+μd)), the tip force that keeps it sliding;
/// - σ0, σ1, σ2, v_s, δ: the friction law's own when it has them (LuGre: all; Stribeck: v_s
///   and δ; any: σ2), else σ0 = [`DEFAULT_OBSERVER_SIGMA0_N_PER_M`], σ1 = 2√(σ0 m) (the
///   bristle on the carried mass critically damped, as the sensitivity spread's LuGre point),
///   v_s = [`DEFAULT_OBSERVER_STRIBECK_VELOCITY_M_S`], δ = 2;
/// - the observer runs on the measured velocity at full gain (the controller's defaults).
///
/// The guide's friction is left out (a rolling guide's is under 2 % of the tip's on the
/// reference stage); the PID's integral takes it.
pub fn lugre_compensated_table(stage: &StageConfig, index: usize) -> Result<Value, String> {
    let axis = &stage.axes[index];
    let mass = stage.carried_mass_kg(index);
    let feedback = serde_json::to_value(&axis.controller).map_err(|e| e.to_string())?;
    let core = feedback.get("type").and_then(Value::as_str).unwrap_or("");
    if core != "pid" && core != "adaptive_pid" {
        return Err(format!(
            "its controller is `{core}`; lugre_compensated wraps a `pid` or `adaptive_pid` core"
        ));
    }
    let figures = axis.motor.figures(mass, axis.friction.as_ref());
    let figure = |key: &str| {
        figures
            .iter()
            .find(|f| f.key == key)
            .map(|f| f.value)
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let static_n = figure("breakaway_force_n")
        .ok_or("the motor reports no breakaway_force_n figure to size the observer")?;
    let force_per_effort = match (figure("breakaway_effort"), figure("max_amplitude_n")) {
        (Some(effort), _) => static_n / effort,
        (None, Some(a)) => a,
        (None, None) => {
            return Err(
                "the motor reports neither breakaway_effort nor max_amplitude_n: no force per effort"
                    .into(),
            );
        }
    };
    let (mu_s, mu_d) = (axis.friction.mu_static(), axis.friction.mu_dynamic());
    let coulomb_n = if mu_s > 0.0 {
        static_n * mu_d * (1.0 + mu_s) / (mu_s * (1.0 + mu_d))
    } else {
        static_n
    };
    let law = serde_json::to_value(&axis.friction).map_err(|e| e.to_string())?;
    let key = |k: &str| law.get(k).and_then(Value::as_f64);
    let sigma0 = key("sigma0_n_per_m").unwrap_or(DEFAULT_OBSERVER_SIGMA0_N_PER_M);
    let sigma1 = key("sigma1_n_s_per_m").unwrap_or(2.0 * (sigma0 * mass).sqrt());
    let observer = serde_json::json!({
        "static_friction_n": static_n,
        "coulomb_friction_n": coulomb_n.min(static_n),
        "sigma0_n_per_m": sigma0,
        "sigma1_n_s_per_m": sigma1,
        "sigma2_n_s_per_m": key("sigma2_n_s_per_m").unwrap_or(0.0),
        "stribeck_velocity_m_s": key("stribeck_velocity_m_s")
            .unwrap_or(DEFAULT_OBSERVER_STRIBECK_VELOCITY_M_S),
        "stribeck_exponent": key("stribeck_exponent").unwrap_or(2.0),
    });
    Ok(serde_json::json!({
        "type": LUGRE_COMPENSATED,
        "force_per_effort_n": force_per_effort,
        "feedback": feedback,
        "observer": observer,
    }))
}

/// `value` as a TOML inline value (what `--set KEY=VALUE` reads). Keys in the map's
/// (sorted) order; numbers in serde_json's shortest round-trip form, which TOML reads back
/// to the same f64.
pub fn inline_toml(value: &Value) -> String {
    match value {
        Value::Null => "\"\"".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => {
            let s = n.to_string();
            if n.is_f64() && !s.contains(['.', 'e', 'E']) {
                format!("{s}.0")
            } else {
                s
            }
        }
        Value::String(s) => serde_json::to_string(s).unwrap_or_default(),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(inline_toml).collect::<Vec<_>>().join(", ")
        ),
        Value::Object(m) => format!(
            "{{ {} }}",
            m.iter()
                .map(|(k, v)| format!("{k} = {}", inline_toml(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
