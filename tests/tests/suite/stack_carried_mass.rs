//! MODEL.md §6: the bottom axis carries the sum of what rides on it, exactly; rapier's
//! bodies hold the same masses; `inspect --json` reports them.

use crate::stack_support;

use resodrive::sim::stack::{JointMotion, Stack};
use stack_support::{resodrive, stage};

#[test]
fn carried_masses_are_the_sums_of_what_rides_on_each_axis() {
    let st = stage("xyz-stack.toml", &[]);
    let rest = vec![JointMotion::default(); st.axes.len()];
    let stack = Stack::new(&st, &rest);
    let m = |i: usize| st.axes[i].carriage_mass_kg;
    let payload = st.payload.as_ref().expect("payload").mass_kg;
    // Bottom first: x carries y, z and the payload; z only itself and the payload.
    let expected = [
        m(0) + m(1) + m(2) + payload,
        m(1) + m(2) + payload,
        m(2) + payload,
    ];
    for (i, want) in expected.iter().enumerate() {
        let got = stack.carried_mass_kg(i);
        assert!(
            (got - want).abs() <= 4.0 * f64::EPSILON * want,
            "axis {i}: {got} vs {want}"
        );
        assert_eq!(got, st.carried_mass_kg(i), "stack and stage agree exactly");
        let rapier = stack.rapier_carried_mass_kg(i);
        assert!(
            (rapier - want).abs() <= 1e-12 * want,
            "rapier holds {rapier} kg on axis {i}, expected {want}"
        );
        // Linear axes move what they carry.
        assert_eq!(stack.loads()[i].moving_mass_kg, got);
    }
    assert!(expected[0] > expected[1] && expected[1] > expected[2]);
}

#[test]
fn inspect_json_reports_the_carried_masses() {
    let st = stage("u781-xy.toml", &[]);
    let out = resodrive(&["inspect", "stages/u781-xy.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for (i, axis) in st.axes.iter().enumerate() {
        let got = json["axes"][&axis.name]["carried_mass_kg"]
            .as_f64()
            .expect("carried_mass_kg");
        assert_eq!(got, st.carried_mass_kg(i), "axis {}", axis.name);
    }
    let x = json["axes"]["x"]["carried_mass_kg"].as_f64().unwrap();
    let y = json["axes"]["y"]["carried_mass_kg"].as_f64().unwrap();
    assert!(
        (x - y - st.axes[0].carriage_mass_kg).abs() < 1e-12,
        "x carries y"
    );
}
