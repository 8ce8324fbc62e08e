//! Shared set-ups of the inertia-drive tests: friction laws from TOML, the stage file's
//! motor and drive, and a near-kinematic stack for the ideal-step formula.
#![allow(dead_code)]

use resodrive::core::{Real, ServoClock};
use resodrive::friction::FrictionLaw;
use resodrive::plugins::inertia_drive::{InertiaStack, OpenLoop, Sawtooth};
use std::path::PathBuf;

/// The stage file under test.
pub fn stage_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../stages/inertia-linear.toml")
}

/// A friction law from its TOML table.
pub fn law(toml_text: &str) -> Box<dyn FrictionLaw> {
    resodrive::link_plugins();
    toml::from_str::<Box<dyn FrictionLaw>>(toml_text).expect("a valid friction table")
}

/// Coulomb with stiction, no viscous term.
pub fn coulomb(mu_static: Real, mu_dynamic: Real) -> Box<dyn FrictionLaw> {
    law(&format!(
        "type = \"coulomb\"\nmu_static = {mu_static:?}\nmu_dynamic = {mu_dynamic:?}"
    ))
}

/// A frictionless guide (so the slider's only force is the contact's).
pub fn no_guide() -> Box<dyn FrictionLaw> {
    coulomb(0.0, 0.0)
}

/// The `[axis]` table of the stage file, as TOML.
pub fn stage_axis() -> toml::Table {
    let text = std::fs::read_to_string(stage_path()).expect("stage file readable");
    let mut root: toml::Table = toml::from_str(&text).expect("stage file is TOML");
    let axes = root.remove("axis").expect("[[axis]]");
    axes.as_array().expect("array of axes")[0]
        .as_table()
        .expect("axis table")
        .clone()
}

/// A plugin table without its `type` tag (to deserialize the concrete type).
fn untagged(value: &toml::Value) -> toml::Value {
    let mut t = value.as_table().expect("a plugin table").clone();
    t.remove("type");
    toml::Value::Table(t)
}

/// The stage file's motor, drive, contact law, slider mass and clock as an open-loop axis,
/// with a frictionless guide; the drive's frequency replaced by `frequency_hz`.
pub fn stage_open_loop(frequency_hz: Real) -> OpenLoop {
    resodrive::link_plugins();
    let axis = stage_axis();
    let motor: InertiaStack = untagged(&axis["motor"])
        .try_into()
        .expect("inertia_stack table");
    let mut drive: Sawtooth = untagged(&axis["drive"]).try_into().expect("sawtooth table");
    drive.frequency_hz = frequency_hz;
    let friction =
        toml::from_str::<Box<dyn FrictionLaw>>(&toml::to_string(&axis["friction"]).unwrap())
            .unwrap();
    let text = std::fs::read_to_string(stage_path()).unwrap();
    let root: toml::Table = toml::from_str(&text).unwrap();
    let substeps = root["substeps"].as_integer().unwrap() as u32;
    let servo = root["servo_rate_hz"].as_integer().unwrap() as Real;
    OpenLoop {
        motor,
        drive,
        friction,
        guide: no_guide(),
        clock: ServoClock::new(servo, substeps),
        slider_mass_kg: axis["carriage_mass_kg"].as_float().unwrap(),
        external_force_n: 0.0,
        guide_normal_load_n: 0.0,
    }
}

/// Parameters of the near-kinematic stack: stiff (1e9 N/m), light element (0.1 g),
/// well damped (ζ = 0.7), so the element follows the voltage within τ = 2ζ/ω_e ≈ 0.44 µs.
pub const STIFF_K_N_PER_M: Real = 1e9;
/// Element mass of the near-kinematic stack [kg].
pub const STIFF_ELEMENT_KG: Real = 1e-4;
/// Damping ratio of the near-kinematic stack.
pub const STIFF_ZETA: Real = 0.7;
/// Free stroke [m].
pub const STROKE_M: Real = 1.5e-6;
/// Contact preload [N].
pub const PRELOAD_N: Real = 2.0;
/// Rise fraction.
pub const RISE: Real = 0.9;
/// Substeps per 50 µs servo cycle: 62.5 ns, 32 per 2 µs element period.
pub const STIFF_SUBSTEPS: u32 = 800;

/// The near-kinematic axis: Coulomb contact (μs = μd + 0.1), slider `mass_kg`.
pub fn stiff_open_loop(frequency_hz: Real, mu_dynamic: Real, mass_kg: Real) -> OpenLoop {
    OpenLoop {
        motor: InertiaStack::new(
            STIFF_K_N_PER_M,
            STROKE_M,
            STIFF_ELEMENT_KG,
            STIFF_ZETA,
            PRELOAD_N,
        ),
        drive: Sawtooth::new(frequency_hz, RISE),
        friction: coulomb(mu_dynamic + 0.1, mu_dynamic),
        guide: no_guide(),
        clock: ServoClock::new(20e3, STIFF_SUBSTEPS),
        slider_mass_kg: mass_kg,
        external_force_n: 0.0,
        guide_normal_load_n: 0.0,
    }
}

/// The step of a kinematic element (crate docs of `inertia_drive`):
/// `S/r − a_d T_f²`, a_d = μd N/m, T_f = (1 − r)/f; 0 when friction drags the slider
/// through the whole fall (a_d T_f ≥ S/T_r + S/T_f).
pub fn ideal_step_m(
    stroke_m: Real,
    rise: Real,
    frequency_hz: Real,
    mu_dynamic: Real,
    preload_n: Real,
    mass_kg: Real,
) -> Real {
    let a_d = mu_dynamic * preload_n / mass_kg;
    let t_f = (1.0 - rise) / frequency_hz;
    let t_r = rise / frequency_hz;
    if a_d * t_f >= stroke_m / t_r + stroke_m / t_f {
        0.0
    } else {
        stroke_m / rise - a_d * t_f * t_f
    }
}

/// How far the near-kinematic simulation may sit from [`ideal_step_m`] [m]:
/// the element's lag τ = 2ζ/ω_e shifts the ends of the slip (2 a_d T_f τ), the friction
/// compresses the stack by μd N/k at each stick–slip change (2 μd N/k), and a substep h
/// locates each slip end within h at the element's speeds (h (v_r + |v_f|)).
pub fn ideal_step_tolerance_m(frequency_hz: Real, mu_dynamic: Real, mass_kg: Real) -> Real {
    let omega_e = (STIFF_K_N_PER_M / STIFF_ELEMENT_KG).sqrt();
    let tau = 2.0 * STIFF_ZETA / omega_e;
    let a_d = mu_dynamic * PRELOAD_N / mass_kg;
    let t_f = (1.0 - RISE) / frequency_hz;
    let h = 50e-6 / STIFF_SUBSTEPS as Real;
    let v_r = STROKE_M * frequency_hz / RISE;
    let v_f = STROKE_M / t_f;
    2.0 * a_d * t_f * tau + 2.0 * mu_dynamic * PRELOAD_N / STIFF_K_N_PER_M + h * (v_r + v_f)
}
