//! `sweep plan` lists the cases in the documented order — named cases outermost, then the
//! zip index, then the grid with its last key fastest — and a case's id depends only on its
//! own parameters: adding a value to an axis adds cases and keeps every other id.

use crate::common;
use crate::sweep_support::*;

fn plan(dir: &std::path::Path, file: &str) -> serde_json::Value {
    let out = resodrive_in(dir, &["sweep", "plan", file, "--json", "--first", "1000"]);
    expect_code(&out, 0, "sweep plan");
    serde_json::from_slice(&out.stdout).expect("plan --json is JSON")
}

#[test]
fn cases_come_in_the_documented_order_with_ids_of_their_own() {
    let dir = scratch("plan");
    let body = |mus: &str| {
        format!(
            r#"
[experiment]
duration_s = 0.05

[zip]
velocity_mm_s = [0.025, 0.1]
duration_s = [0.1, 0.05]

[grid]
drive = ["single_source", "dsdf"]
"x.friction.mu_static" = [{mus}]

[[case]]
name = "light"
"x.carriage_mass_kg" = 0.15

[[case]]
name = "heavy"
"x.carriage_mass_kg" = 0.6
"#
        )
    };
    sweep_file(&dir, "a.toml", &body("0.25, 0.35"));
    sweep_file(&dir, "b.toml", &body("0.25, 0.3, 0.35"));
    let a = plan(&dir, "a.toml");
    assert_eq!(a["case_count"], 2 * 2 * 2 * 2);
    let cases = a["cases"].as_array().expect("cases");
    let key = |c: &serde_json::Value| {
        let p = &c["params"];
        (
            p["case"].as_str().unwrap_or("").to_string(),
            p["velocity_mm_s"].as_f64().unwrap_or(f64::NAN),
            p["drive"].as_str().unwrap_or("").to_string(),
            p["x.friction.mu_static"].as_f64().unwrap_or(f64::NAN),
        )
    };
    let mut expected = Vec::new();
    for case in ["light", "heavy"] {
        for v in [0.025, 0.1] {
            for drive in ["single_source", "dsdf"] {
                for mu in [0.25, 0.35] {
                    expected.push((case.to_string(), v, drive.to_string(), mu));
                }
            }
        }
    }
    let got: Vec<_> = cases.iter().map(key).collect();
    assert_eq!(got, expected);
    for (i, c) in cases.iter().enumerate() {
        assert_eq!(c["index"], i);
        // The zip partner travels with its velocity.
        let d = c["params"]["duration_s"].as_f64().expect("duration");
        let v = c["params"]["velocity_mm_s"].as_f64().expect("velocity");
        assert_eq!(d, if v == 0.025 { 0.1 } else { 0.05 });
    }

    let b = plan(&dir, "b.toml");
    assert_eq!(b["case_count"], 2 * 2 * 2 * 3);
    let ids_b: Vec<&str> = b["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| c["id"].as_str().expect("id"))
        .collect();
    for c in cases {
        let id = c["id"].as_str().expect("id");
        assert!(
            ids_b.contains(&id),
            "adding μs 0.3 changed the id of {}",
            c["params"]
        );
    }
    let mut unique = ids_b.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), ids_b.len(), "ids are unique");
    assert!(common::workspace_root().join("sweeps/tiny.toml").is_file());
}
