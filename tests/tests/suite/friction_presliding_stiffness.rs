//! Presliding stiffness: a tiny force F ≪ F_c on a mass settles it at x = F/k, with k the
//! law's rest stiffness (LuGre and Dahl σ0, GMS Σ k_i); stick-slip laws (Coulomb, Stribeck)
//! do not move at all.
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::load::law_from_toml;

const LOAD_N: f64 = 1e-4; // 1e-4 of F_c
const LAWS: [(&str, &str, f64); 3] = [
    (
        "lugre-canudas.toml",
        include_str!("../../../stages/friction/lugre-canudas.toml"),
        1e5,
    ),
    // Dahl has no micro-damping: a viscous σ2 = √(σ0 m) lets the mass settle.
    (
        "dahl with sigma2 = 316 N s/m",
        "type = \"dahl\"\nmu_dynamic = 1.0\nsigma0_n_per_m = 1e5\nsigma2_n_s_per_m = 316.0\n",
        1e5,
    ),
    (
        "gms.toml",
        include_str!("../../../stages/friction/gms.toml"),
        6e4 + 3e4 + 1e4,
    ),
];

fn settle(text: &str, name: &str) -> (f64, f64) {
    let mut law = law_from_toml(text, name).expect("law");
    let trace: Vec<TracePoint> = (0..=100)
        .map(|i| TracePoint {
            t_s: i as f64 * 0.02,
            value: LOAD_N,
        })
        .collect();
    let run = lab::imposed_force(&mut *law, 1.0, 1.0, &trace).expect("force run");
    let last = run.rows.last().copied().expect("rows");
    (last.x_m, last.v_m_s)
}

#[test]
fn tiny_loads_see_the_rest_stiffness() {
    for (name, text, stiffness) in LAWS {
        let (x, v) = settle(text, name);
        let expected = LOAD_N / stiffness;
        println!(
            "{name}: x = {x:.6e} m, F/k = {expected:.6e} m, ratio {:.6}",
            x / expected
        );
        // Bristle-type laws are softer than k by about k x/(2 F_c) = 5e-5 at this load.
        assert!(
            (x / expected - 1.0).abs() < 1e-3,
            "{name}: x = {x}, F/k = {expected}"
        );
        assert!(v.abs() < 1e-9, "{name}: not at rest, v = {v}");
    }
}

#[test]
fn stick_slip_laws_do_not_move_below_breakaway() {
    for name in ["coulomb.toml", "stribeck.toml"] {
        let text = std::fs::read_to_string(format!(
            "{}/../stages/friction/{name}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("law file");
        let (x, v) = settle(&text, name);
        assert_eq!((x, v), (0.0, 0.0), "{name}");
    }
}
