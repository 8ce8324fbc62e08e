//! `resodrive serve --foxglove`: a Foxglove WebSocket client (tests/python/serve_foxglove.py,
//! Python's `websockets`, installed by `tools/test`) connects, subscribes to every channel and
//! watches a GCS move of axis 1. The live view advertises the MCAP's servo and `/tf` channels
//! with their schemas, sends servo messages decimated to the live rate whose log time is the
//! simulated time, shows the commanded move and the carriage following it, and `/tf` moves the
//! x carriage. Missing `websockets` fails the test, never skips it.

use crate::common::{python, workspace_root};
use crate::serve_robustness::Server;
use resodrive::record::schemas;
use serde_json::Value;

/// Messages a second per live topic (the CLI's live rate).
const LIVE_RATE_HZ: f64 = 100.0;
/// The move axis 1 makes while the client watches [mm].
const DISTANCE_MM: f64 = 0.5;

#[test]
fn a_websocket_client_receives_the_servo_and_tf_messages_of_a_gcs_move() {
    let server = Server::start_at("127.0.0.1:0", "1", &["--foxglove", "127.0.0.1:0"]);
    let url = server.live.clone().expect("the live view's address");
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let out = python()
        .arg(workspace_root().join("tests/python/serve_foxglove.py"))
        .arg(&url)
        .arg(server.addr.to_string())
        .arg(DISTANCE_MM.to_string())
        .arg("/resodrive/x/servo")
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}): `tools/test` makes the venv"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        out.status.code(),
        Some(3),
        "websockets is missing: run the tests with `tools/test`, which installs \
         tools/requirements-test.txt. python said: {stderr}"
    );
    assert!(out.status.success(), "serve_foxglove.py failed: {stderr}");
    let report: Value = serde_json::from_slice(&out.stdout).expect("one JSON line");
    let (code, err) = server.terminate();
    assert_eq!(code, Some(0), "{err}");

    assert_eq!(report["subprotocol"], "foxglove.sdk.v1");
    assert_eq!(report["gcs_errors"], serde_json::json!([0, 0, 0, 0]));
    // The MCAP's channels, schemas and encodings.
    let channels = report["channels"].as_array().expect("channels");
    let mut topics: Vec<&str> = channels
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    topics.sort_unstable();
    assert_eq!(topics, ["/resodrive/x/servo", "/resodrive/y/servo", "/tf"]);
    let servo_schema = schemas::servo_schema(resodrive::motor::ResonantPlate::SIGNALS);
    for c in channels {
        let (name, text) = if c["topic"] == "/tf" {
            (
                schemas::FRAME_TRANSFORMS_SCHEMA_NAME,
                schemas::FRAME_TRANSFORMS_SCHEMA,
            )
        } else {
            (schemas::SERVO_SCHEMA_NAME, servo_schema.as_str())
        };
        assert_eq!(c["encoding"], "json", "{c}");
        assert_eq!(c["schemaEncoding"], "jsonschema", "{c}");
        assert_eq!(c["schemaName"], name, "{c}");
        assert_eq!(c["schema"], text, "{c}");
    }

    let stage: toml::Value = toml::from_str(
        &std::fs::read_to_string(workspace_root().join("stages/u781-xy.toml")).unwrap(),
    )
    .unwrap();
    let servo_rate_hz = match &stage["servo_rate_hz"] {
        toml::Value::Integer(n) => *n as f64,
        v => v.as_float().expect("servo_rate_hz"),
    };
    let every = (servo_rate_hz / LIVE_RATE_HZ).round() as u64;
    let schema: Value = serde_json::from_str(&servo_schema).unwrap();
    let mut fields: Vec<&String> = schema["properties"].as_object().unwrap().keys().collect();
    fields.sort_unstable();
    let received = &report["received"];
    for topic in ["/resodrive/x/servo", "/resodrive/y/servo"] {
        let msgs = received[topic].as_array().expect(topic);
        assert!(msgs.len() >= 10, "{topic}: {} messages", msgs.len());
        let mut last_cycle = None;
        for m in msgs {
            let msg = &m["message"];
            let mut keys: Vec<&String> = msg.as_object().unwrap().keys().collect();
            keys.sort_unstable();
            assert_eq!(keys, fields, "{topic}: the MCAP's servo message");
            let cycle = msg["cycle"].as_u64().unwrap();
            assert_eq!(
                cycle % every,
                0,
                "{topic}: decimated to every {every}th cycle"
            );
            assert!(last_cycle.is_none_or(|c| cycle > c), "{topic}: cycles rise");
            last_cycle = Some(cycle);
            let t_s = msg["t_s"].as_f64().unwrap();
            assert_eq!(
                m["log_time_ns"].as_u64().unwrap(),
                (t_s * 1e9).round() as u64,
                "{topic}: log time = simulated time"
            );
        }
    }

    // Axis 1 (x) moves by DISTANCE_MM and its carriage follows; y stays.
    let x = received["/resodrive/x/servo"].as_array().unwrap();
    let v = |m: &Value| m["message"]["command_velocity_m_s"].as_f64().unwrap();
    let first_moving = x
        .iter()
        .position(|m| v(m) != 0.0)
        .expect("a moving command");
    assert!(first_moving > 0, "messages at rest before the move");
    let before = x[first_moving - 1]["message"]["command_m"]
        .as_f64()
        .unwrap();
    let last = &x.last().unwrap()["message"];
    assert_eq!(v(x.last().unwrap()), 0.0, "the move is over");
    let moved = last["command_m"].as_f64().unwrap() - before;
    assert!(
        (moved - DISTANCE_MM * 1e-3).abs() < 1e-9,
        "commanded {moved} m, asked {DISTANCE_MM} mm"
    );
    let lag = last["command_m"].as_f64().unwrap() - last["position_m"].as_f64().unwrap();
    assert!(lag.abs() < 1e-6, "the carriage follows: {lag} m behind");
    let y = received["/resodrive/y/servo"].as_array().unwrap();
    let y_command = |m: &Value| m["message"]["command_m"].as_f64().unwrap();
    assert_eq!(
        y_command(&y[0]),
        y_command(y.last().unwrap()),
        "y is not moved"
    );

    // /tf carries the x carriage along.
    let tf = received["/tf"].as_array().expect("/tf");
    assert!(tf.len() >= 10, "{} /tf messages", tf.len());
    let carriage = |m: &Value| -> Vec<f64> {
        let t = m["message"]["transforms"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["child_frame_id"] == "x_carriage")
            .expect("x_carriage");
        ["x", "y", "z"]
            .iter()
            .map(|k| t["translation"][k].as_f64().unwrap())
            .collect()
    };
    let (a, b) = (carriage(&tf[0]), carriage(tf.last().unwrap()));
    let shift = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (q - p).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        (shift - DISTANCE_MM * 1e-3).abs() < 2e-6,
        "x_carriage moved {shift} m in /tf"
    );
}
