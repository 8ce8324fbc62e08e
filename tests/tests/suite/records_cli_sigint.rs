//! Ctrl-C in the middle of a long recorded run: the run stops at a servo boundary, the MCAP
//! is closed (summary, footer, metrics) and renamed into place, stderr says where it
//! stopped, the exit status is 130; the file holds exactly the cycles it says.

use crate::common;
use crate::records_cli_support;

use records_cli_support::*;
use std::time::Duration;

const DURATION_S: f64 = 60.0;

#[test]
fn sigint_stops_at_a_servo_boundary_and_leaves_a_readable_mcap() {
    let dir = scratch_dir("sigint");
    let target = dir.join("long.mcap");
    // The run's temporary: `long.mcap.<6 random characters>.partial`.
    let partial_of = |dir: &std::path::Path| partials(dir, "long.mcap").into_iter().next();
    let mut child = spawn_run(
        &dir,
        &[
            "--duration-s",
            &DURATION_S.to_string(),
            "--mcap",
            "long.mcap",
        ],
    );

    // Wait until the servo loop is writing: the .partial exists and has grown by whole chunks.
    let mut first_size = None;
    let what = "the MCAP's temporary grew past its first chunk";
    common::poll_until(&mut child, Duration::from_secs(120), what, || {
        let size = partial_of(&dir)
            .and_then(|p| std::fs::metadata(p).ok())
            .map_or(0, |m| m.len());
        match first_size {
            None if size > 0 => first_size = Some(size),
            Some(first) => return size > first,
            None => {}
        }
        false
    });
    assert!(
        !target.exists(),
        "the file is staged under .partial while running"
    );
    send(&child, "INT");
    let status = wait_for(&mut child, Duration::from_secs(60), "after SIGINT");
    let stderr = read_stderr(&mut child);
    assert_eq!(
        status.code(),
        Some(130),
        "exit 130 after SIGINT; stderr: {stderr}"
    );

    // "interrupted at t = 1.234500 s (servo cycle 24690 of 1200000); files closed: …"
    let total = cycles_for(DURATION_S);
    let cycle: u64 = number_after(&stderr, "servo cycle ")
        .unwrap_or_else(|| panic!("stderr says where it stopped: {stderr}"));
    assert!(stderr.contains("interrupted at t = "), "{stderr}");
    assert!(stderr.contains(&format!("of {total})")), "{stderr}");
    assert!(stderr.contains("long.mcap"), "names the file: {stderr}");
    assert!(
        cycle > 0 && cycle < total,
        "stopped at cycle {cycle} of {total}"
    );
    let t_s: f64 = number_after(&stderr, "interrupted at t = ").expect("time in stderr");
    assert!(
        (t_s - cycle as f64 / servo_rate_hz()).abs() < 1e-6,
        "t = {t_s} s at cycle {cycle}"
    );

    // Renamed into place, valid, and holding exactly the cycles run.
    assert!(partial_of(&dir).is_none(), ".partial renamed away");
    let bytes = std::fs::read(&target).expect("the MCAP is in place");
    let summary = common::mcap_summary(&bytes);
    let messages = messages(&bytes);
    let counts = counts(&messages);
    assert_eq!(
        counts.get("/resodrive/x/servo").copied(),
        Some(cycle),
        "{counts:?}"
    );
    assert_eq!(
        summary.stats.as_ref().expect("statistics").message_count,
        messages.len() as u64
    );
    let last = messages.last().expect("messages");
    assert_eq!(last.topic, "/resodrive/metrics");
    let metrics: serde_json::Value = serde_json::from_str(&last.text).expect("metrics JSON");
    assert_eq!(metrics["interrupted"], true);
    assert_eq!(metrics["servo_steps"], cycle);
    let period_ns = (1e9 / servo_rate_hz()).round() as u64;
    assert_eq!(
        last.log_time,
        cycle * period_ns,
        "metrics at the last servo time"
    );
    std::fs::remove_dir_all(&dir).ok();
}
