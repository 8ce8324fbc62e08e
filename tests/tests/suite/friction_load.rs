//! Loading law tables and traces: bad input names the file, the line and the key; an
//! unknown `type` lists the registered laws; every example law file loads.
use resodrive::stage::friction::{law_from_toml, trace_from_csv};

const LUGRE: &str = "type = \"lugre\"\nmu_static = 1.5\nmu_dynamic = 1\nsigma0_n_per_m = 1e5\nsigma1_n_s_per_m = 316\nstribeck_velocity_m_s = 1e-3\n";

fn law_error(text: &str) -> String {
    match law_from_toml(text, "law.toml") {
        Err(e) => e.to_string(),
        Ok(law) => panic!("expected an error, got {law:?}"),
    }
}

fn trace_error(text: &str, column: &str) -> String {
    match trace_from_csv(text, "in.csv", column) {
        Err(e) => e.to_string(),
        Ok(points) => panic!("expected an error, got {points:?}"),
    }
}

#[test]
fn every_example_law_file_loads() {
    let dir = format!("{}/../stages/friction", env!("CARGO_MANIFEST_DIR"));
    let mut types = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("stages/friction") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).expect("read");
        let law =
            law_from_toml(&text, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
        let json = serde_json::to_value(&law).expect("serialize");
        types.push(json["type"].as_str().expect("type").to_string());
        // A law round-trips through its serialized form.
        let again = law_from_toml(&toml::to_string(&law).expect("to toml"), "again.toml")
            .expect("round trip");
        assert_eq!(serde_json::to_value(&again).expect("serialize"), json);
    }
    types.sort();
    assert_eq!(types, ["coulomb", "dahl", "gms", "lugre", "stribeck"]);
}

#[test]
fn unknown_type_lists_the_registered_laws() {
    let m = law_error("type = \"lugrex\"\nmu_static = 1\n");
    assert!(
        m.starts_with("law.toml:1:1: type: unknown variant `lugrex`"),
        "{m}"
    );
    for name in ["coulomb", "stribeck", "lugre", "dahl", "gms"] {
        assert!(m.contains(&format!("`{name}`")), "{m}");
    }
    let m = law_error("mu_static = 1\n");
    assert!(
        m.contains("type: missing field `type`") && m.contains("(allowed: `coulomb`"),
        "{m}"
    );
}

#[test]
fn missing_and_unknown_keys_name_themselves() {
    let m = law_error(&LUGRE.replace("sigma1_n_s_per_m = 316\n", ""));
    assert!(
        m.starts_with("law.toml:1:1: sigma1_n_s_per_m: missing field `sigma1_n_s_per_m`"),
        "{m}"
    );
    let m = law_error(&format!("{LUGRE}sigma3_n_s_per_m = 2\n"));
    assert!(
        m.starts_with("law.toml:7:1:") && m.contains("unknown field `sigma3_n_s_per_m`"),
        "{m}"
    );
    let m = law_error(&LUGRE.replace("mu_static = 1.5", "mu_static = \"a lot\""));
    // A value of the wrong type is pointed at itself (column 13, after `mu_static = `).
    assert!(
        m.starts_with("law.toml:2:13: mu_static: expected a number, found the string \"a lot\""),
        "{m}"
    );
    let m = law_error("type = \"coulomb\"\nmu_static = 0.3\nmu_dynamic = = 0.2\n");
    assert!(m.starts_with("law.toml:3:14:"), "{m}");
}

#[test]
fn bad_values_name_their_key() {
    for (from, to, key, line) in [
        (
            "sigma0_n_per_m = 1e5",
            "sigma0_n_per_m = -1e5",
            "sigma0_n_per_m",
            4,
        ),
        ("mu_static = 1.5", "mu_static = 0.5", "mu_static", 2),
        ("mu_dynamic = 1", "mu_dynamic = nan", "mu_dynamic", 3),
        (
            "stribeck_velocity_m_s = 1e-3",
            "stribeck_velocity_m_s = inf",
            "stribeck_velocity_m_s",
            6,
        ),
        (
            "sigma1_n_s_per_m = 316",
            "sigma1_n_s_per_m = -1",
            "sigma1_n_s_per_m",
            5,
        ),
    ] {
        let m = law_error(&LUGRE.replace(from, to));
        assert!(
            m.starts_with(&format!("law.toml:{line}:1:")) && m.contains(&format!("{key}:")),
            "{m}"
        );
    }
    let m = law_error("type = \"dahl\"\nmu_dynamic = 1\nmu_static = 1.5\nsigma0_n_per_m = 1e5\n");
    assert!(m.contains("mu_static") && m.contains("no stiction"), "{m}");
    let m = law_error(
        "type = \"gms\"\nmu_static = 1.5\nmu_dynamic = 1\nstribeck_velocity_m_s = 1e-3\nelement_stiffness_n_per_m = [1e4, -1]\nelement_capacity_fractions = [0.5, 0.5]\nattraction_velocity_m_s = 1e-3\n",
    );
    assert!(
        m.starts_with("law.toml:5:35: element_stiffness_n_per_m[1]: "),
        "{m}"
    );
}

#[test]
fn bad_traces_name_the_file_and_line() {
    let m = trace_error("t_s,v_m_s\n0,1\n1,x\n", "v_m_s");
    assert_eq!(m, "in.csv:3:3: v_m_s: malformed number `x`");
    let m = trace_error("t_s,v\n0,1\n", "v_m_s");
    assert!(
        m.starts_with("in.csv:1:1: v_m_s: missing column `v_m_s`"),
        "{m}"
    );
    let m = trace_error("# comment\nt_s,force_n\n0,1\n2,1\n\n1,1\n", "force_n");
    assert!(m.starts_with("in.csv:6:1: t_s: time runs backwards"), "{m}");
    let m = trace_error("t_s,force_n\n0,1\n1\n", "force_n");
    assert!(m.starts_with("in.csv:3:3: force_n: missing field"), "{m}");
    let m = trace_error("t_s,force_n\n0,inf\n", "force_n");
    assert!(m.starts_with("in.csv:2:") && m.contains("finite"), "{m}");
    let m = trace_error("t_s,force_n\n", "force_n");
    assert!(m.contains("no data rows"), "{m}");
    // Column order is free, extra columns are ignored, equal times are allowed.
    let points = trace_from_csv(
        "force_n,note,t_s\n1,a,0\n2,b,0\n3,c,1\n",
        "in.csv",
        "force_n",
    )
    .expect("trace");
    assert_eq!(
        points.iter().map(|p| (p.t_s, p.value)).collect::<Vec<_>>(),
        [(0.0, 1.0), (0.0, 2.0), (1.0, 3.0)]
    );
}
