//! The hardening reproducers of outputs, memory and signals, each as it was found: flat
//! memory in the duration (`peak_rss_mb`), a run as long as `--duration-s 1e308` that starts
//! at all, SIGTERM and SIGHUP handled like SIGINT, a SIGKILLed run recovered by `resodrive
//! recover` into a file the official Python reader opens, two runs racing for one output,
//! `--force` refusing devices, FIFOs, directories and symlinks to them, a write error that
//! names the file and leaves nothing behind, broken pipes and a full standard output, and
//! the exit status of each kind of bad input.

use crate::common;
use crate::records_cli_support;

use records_cli_support::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn stage_arg() -> String {
    stage().to_str().expect("UTF-8 path").to_string()
}

/// Waits until output `name`'s temporary exists and holds at least `bytes`.
fn wait_for_partial(child: &mut Child, dir: &Path, name: &str, bytes: u64) -> PathBuf {
    let mut found = None;
    let what = format!("its {name}'s temporary grew to {bytes} bytes");
    common::poll_until(child, Duration::from_secs(180), &what, || {
        found = partials(dir, name)
            .into_iter()
            .next()
            .filter(|p| std::fs::metadata(p).map_or(0, |m| m.len()) >= bytes);
        found.is_some()
    });
    found.expect("polled until found")
}

/// A 120 s run in `dir` recording `long.mcap`, `long.csv` and `long.wav`, to be stopped.
fn spawn_long_recorded_run(dir: &Path) -> Child {
    spawn_run(
        dir,
        &[
            "--duration-s",
            "120",
            "--mcap",
            "long.mcap",
            "--csv",
            "long.csv",
            "--wav",
            "long.wav",
        ],
    )
}

/// Peak RSS [MB] of a `run --json` of `duration_s` (the `peak_rss_mb` field).
fn peak_rss_mb(duration_s: &str) -> f64 {
    let json = common::resodrive_json(["run", &stage_arg(), "--duration-s", duration_s, "--json"]);
    json["peak_rss_mb"]
        .as_f64()
        .unwrap_or_else(|| panic!("run --json has a numeric peak_rss_mb: {json}"))
}

#[test]
fn peak_memory_does_not_grow_with_the_simulated_duration() {
    // 12 s is past several Welch segments of the noise spectrum (3.3 s each), so every
    // metric is in its steady state; a memory growing like the old series (1.1 MB per
    // simulated second) would add 12 MB; the Welch segment and its FFT scratch add about 4.
    let short = peak_rss_mb("1");
    let long = peak_rss_mb("12");
    assert!(short > 1.0 && short < 200.0, "1 s run: {short} MB");
    assert!(
        long < 2.0 * short && long - short < 8.0,
        "peak RSS {long:.1} MB after 12 s against {short:.1} MB after 1 s"
    );
}

#[test]
fn a_years_long_duration_runs_until_stopped_instead_of_aborting() {
    // `--duration-s 1e308` reserved its series up front and panicked (101); 1e6 aborted
    // (134). A run of three simulated years (within the limit of 2^42 servo cycles) now
    // simply runs: still alive after a second, stopped cleanly by SIGINT.
    let dir = scratch_dir("absurd-duration");
    let mut child = spawn_run(&dir, &["--duration-s", "1e8"]);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        child.try_wait().expect("try_wait").is_none(),
        "still running after 1.5 s: {}",
        read_stderr(&mut child)
    );
    send(&child, "INT");
    let status = wait_for(&mut child, Duration::from_secs(60), "after SIGINT");
    let stderr = read_stderr(&mut child);
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("SIGINT: interrupted at t = "), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// SIGTERM and SIGHUP: stop at a servo boundary, close every file validly under its name,
/// say where, exit 128 + the signal.
fn stops_cleanly_on(signal: &str, code: i32) {
    let dir = scratch_dir(&format!("signal-{signal}"));
    let mut child = spawn_long_recorded_run(&dir);
    wait_for_partial(&mut child, &dir, "long.csv", 200_000);
    send(&child, signal);
    let status = wait_for(&mut child, Duration::from_secs(60), signal);
    let stderr = read_stderr(&mut child);
    assert_eq!(status.code(), Some(code), "SIG{signal}: {stderr}");
    assert!(
        stderr.contains(&format!("SIG{signal}: interrupted at t = ")),
        "{stderr}"
    );
    let cycle: u64 = number_after(&stderr, "servo cycle ")
        .unwrap_or_else(|| panic!("stderr says where it stopped: {stderr}"));
    for name in ["long.mcap", "long.csv", "long.wav"] {
        assert!(stderr.contains(name), "names {name}: {stderr}");
        assert!(partials(&dir, name).is_empty(), "{name}: temporaries left");
    }
    let bytes = std::fs::read(dir.join("long.mcap")).expect("MCAP in place");
    common::mcap_summary(&bytes);
    let counts = counts(&messages(&bytes));
    assert_eq!(counts.get("/resodrive/x/servo").copied(), Some(cycle));
    let csv = std::fs::read_to_string(dir.join("long.csv")).expect("CSV in place");
    assert_eq!(
        csv.lines().count() as u64,
        cycle + 1,
        "header + one row per cycle"
    );
    let wav = std::fs::read(dir.join("long.wav")).expect("WAV in place");
    assert_eq!(&wav[..4], b"RIFF");
    assert_eq!(&wav[8..12], b"WAVE");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sigterm_closes_the_files_and_exits_143() {
    stops_cleanly_on("TERM", 143);
}

#[test]
fn sighup_closes_the_files_and_exits_129() {
    stops_cleanly_on("HUP", 129);
}

#[test]
fn a_killed_run_leaves_files_that_recover_and_read() {
    let dir = scratch_dir("sigkill");
    let mut child = spawn_long_recorded_run(&dir);
    // The MCAP is flushed every 10 000 cycles (0.5 s): wait for a few flushed chunks.
    let partial = wait_for_partial(&mut child, &dir, "long.mcap", 3_000_000);
    send(&child, "KILL");
    wait_for(&mut child, Duration::from_secs(30), "after SIGKILL");

    // The MCAP as the kill left it does not read; `recover` makes it valid.
    let out = resodrive_in(&dir, &["recover", partial.to_str().expect("UTF-8")]);
    assert_success(&out, "recover");
    let stdout = common::stdout(&out);
    assert!(stdout.contains("complete chunks"), "{stdout}");
    let recovered = dir.join("long.mcap");
    let bytes = std::fs::read(&recovered).expect("recovered into long.mcap");
    common::mcap_summary(&bytes);
    let messages = messages(&bytes);
    let servo: Vec<u64> = messages
        .iter()
        .filter(|m| m.topic == "/resodrive/x/servo")
        .map(|m| m.log_time)
        .collect();
    assert!(servo.len() >= 10_000, "{} servo messages kept", servo.len());
    let period_ns = (1e9 / servo_rate_hz()).round() as u64;
    for (k, &t) in servo.iter().enumerate() {
        assert_eq!(
            t,
            // Cycle k's message is stamped at the end of the cycle, (k + 1) T.
            (k as u64 + 1) * period_ns,
            "servo message {k}: no gaps from the start"
        );
    }
    // The official Python reader opens it.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/read_mcap.py");
    let python = common::python()
        .arg(&script)
        .arg(&recovered)
        .output()
        .expect("run python3 (tools/test sets up its venv)");
    assert!(
        python.status.success(),
        "the Python reader reads the recovered file: {}",
        String::from_utf8_lossy(&python.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&python.stdout).expect("JSON");
    assert_eq!(
        summary["topics"]["/resodrive/x/servo"]["count"].as_u64(),
        Some(servo.len() as u64),
        "{summary}"
    );

    // The CSV reads to its last row, and every row is whole.
    let csv_partial = partials(&dir, "long.csv")
        .pop()
        .expect("CSV temporary left");
    let csv = std::fs::read_to_string(&csv_partial).expect("CSV text");
    assert!(csv.ends_with('\n'), "the CSV ends at a row boundary");
    let columns = csv.lines().next().expect("header").split(',').count();
    let rows = csv.lines().skip(1).count();
    assert!(rows > 1000, "{rows} rows");
    for (i, line) in csv.lines().enumerate() {
        assert_eq!(line.split(',').count(), columns, "line {i}: {line}");
    }

    // The WAV spool is a float WAV at the servo rate, its header no later than its data.
    let wav_partial = partials(&dir, "long.wav")
        .pop()
        .expect("WAV temporary left");
    let wav = std::fs::read(&wav_partial).expect("WAV spool");
    assert_eq!(&wav[..4], b"RIFF");
    assert_eq!(u16::from_le_bytes([wav[20], wav[21]]), 3, "IEEE float");
    assert_eq!(u16::from_le_bytes([wav[34], wav[35]]), 64, "64-bit samples");
    let data_len = u32::from_le_bytes(wav[40..44].try_into().expect("4 bytes")) as usize;
    assert!(data_len.is_multiple_of(8) && data_len <= wav.len() - 44);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn recover_refuses_what_is_not_an_mcap() {
    let dir = scratch_dir("recover-bad");
    std::fs::write(dir.join("x.partial"), "not an mcap at all").expect("write");
    let out = resodrive_in(&dir, &["recover", "x.partial"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(common::stderr(&out).contains("x.partial: not an MCAP file"));
    assert!(!dir.join("x").exists(), "nothing written");
    let out = resodrive_in(&dir, &["recover", "missing.partial"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_runs_on_one_output_never_both_claim_it() {
    // Both start before either has published; the second to finish finds the file there.
    let dir = scratch_dir("race");
    let mut slow = spawn_run(&dir, &["--duration-s", "4", "--mcap", "out.mcap"]);
    let mut fast = spawn_run(&dir, &["--duration-s", "0.2", "--mcap", "out.mcap"]);
    let fast_status = wait_for(&mut fast, Duration::from_secs(120), "the short run");
    let slow_status = wait_for(&mut slow, Duration::from_secs(300), "the long run");
    let slow_err = read_stderr(&mut slow);
    assert!(fast_status.success(), "{}", read_stderr(&mut fast));
    assert_eq!(slow_status.code(), Some(1), "{slow_err}");
    assert!(
        slow_err.contains("out.mcap: a file appeared there while this ran"),
        "{slow_err}"
    );
    // The published file is the short run's, whole; the long run's output is kept aside.
    let bytes = std::fs::read(dir.join("out.mcap")).expect("out.mcap");
    let counts = counts(&messages(&bytes));
    assert_eq!(
        counts.get("/resodrive/x/servo").copied(),
        Some(cycles_for(0.2))
    );
    let kept = partials(&dir, "out.mcap");
    assert_eq!(kept.len(), 1, "the long run's output is kept: {kept:?}");
    let kept_name = kept[0].file_name().and_then(|n| n.to_str()).expect("UTF-8");
    assert!(
        slow_err.contains(&format!("kept as {kept_name}")),
        "{slow_err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn force_replaces_regular_files_only() {
    let dir = scratch_dir("force-special");
    let fifo = dir.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo")
            .success()
    );
    std::fs::create_dir(dir.join("sub")).expect("dir");
    std::os::unix::fs::symlink(dir.join("sub"), dir.join("to-dir")).expect("symlink");
    std::os::unix::fs::symlink("/dev/null", dir.join("to-null")).expect("symlink");
    for (flag, target, says) in [
        (
            "--csv",
            "/dev/stdout",
            "--force replaces only regular files",
        ),
        ("--csv", "/dev/null", "character device"),
        ("--mcap", "fifo", "is a FIFO"),
        ("--wav", "to-dir", "is a directory"),
        ("--csv", "to-null", "a symlink to a character device"),
    ] {
        let out = run_in(&dir, &["--duration-s", "0.05", flag, target, "--force"]);
        let stderr = common::refused(&out, format_args!("{flag} {target}"));
        assert!(stderr.contains(says) && stderr.contains(target), "{stderr}");
        assert!(
            stderr.contains("--force replaces only regular files"),
            "{stderr}"
        );
    }
    let meta = std::fs::symlink_metadata(&fifo).expect("fifo still there");
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()));
    assert!(
        std::fs::symlink_metadata(dir.join("to-null"))
            .expect("link")
            .file_type()
            .is_symlink()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_write_error_names_the_file_removes_the_temporary_and_exits_1() {
    // A file-size limit makes writes fail with EFBIG (SIGXFSZ ignored, as a full disk
    // fails with ENOSPC) once the CSV passes 64 kB.
    let dir = scratch_dir("write-error");
    let script = format!(
        "trap '' XFSZ; ulimit -f 128; exec '{}' run '{}' --duration-s 0.5 --csv big.csv",
        common::binary().display(),
        stage_arg()
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .current_dir(&dir)
        .output()
        .expect("run sh");
    let stderr = common::stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--csv big.csv"), "names the file: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    assert!(left.is_empty(), "nothing left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_friction_laboratory_csv_follows_the_same_rules() {
    let dir = scratch_dir("friction-csv");
    let law = common::workspace_root().join("stages/friction/lugre-canudas.toml");
    let law = law.to_str().expect("UTF-8");
    let drag = |extra: &[&str]| {
        let mut args = vec![
            "friction",
            law,
            "drag",
            "--normal-load-n",
            "10",
            "--mass-kg",
            "1",
            "--stiffness-n-per-m",
            "2",
            "--pull-velocity-m-s",
            "0.1",
            "--duration-s",
            "1",
        ];
        args.extend_from_slice(extra);
        resodrive_in(&dir, &args)
    };
    // A rate that once reserved 48 GB is refused, naming the flag.
    let out = drag(&["--output-rate-hz", "1e9"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(common::stderr(&out).contains("--output-rate-hz"));
    // A missing directory is bad input.
    let out = drag(&["--csv", "no/such/dir/drag.csv"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    // An existing file is kept without --force, replaced with it.
    std::fs::write(dir.join("drag.csv"), "keep me\n").expect("write");
    let out = drag(&["--csv", "drag.csv"]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(common::stderr(&out).contains("pass --force"));
    assert_eq!(
        std::fs::read_to_string(dir.join("drag.csv")).expect("csv"),
        "keep me\n"
    );
    let out = drag(&["--csv", "drag.csv", "--force"]);
    assert_success(&out, "friction drag --force");
    let csv = std::fs::read_to_string(dir.join("drag.csv")).expect("csv");
    assert!(csv.starts_with("t_s,x_m,"), "{}", &csv[..40.min(csv.len())]);
    assert!(partials(&dir, "drag.csv").is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn closed_pipes_end_quietly_and_a_full_stdout_exits_1() {
    for args in [
        vec![
            "run".to_string(),
            stage_arg(),
            "--duration-s".into(),
            "0.05".into(),
        ],
        vec!["plugins".into(), "--json".into()],
    ] {
        // The reader is gone before anything is printed (`| true`).
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader);
        let mut child = Command::new(common::binary())
            .args(&args)
            .stdin(Stdio::null())
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .expect("start resodrive");
        let status = wait_for(&mut child, Duration::from_secs(60), "closed pipe");
        let stderr = read_stderr(&mut child);
        assert_eq!(status.code(), Some(141), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?} is quiet: {stderr}");
    }
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = Command::new(common::binary())
        .args(["plugins", "--json"])
        .stdout(full)
        .output()
        .expect("run resodrive");
    let stderr = common::stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("standard output") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn each_kind_of_bad_input_exits_2_and_says_what() {
    let dir = scratch_dir("exit-codes");
    let case = |args: &[&str], says: &[&str]| {
        let out = run_in(&dir, args);
        let stderr = common::refused(&out, format_args!("{args:?}"));
        for s in says {
            assert!(stderr.contains(s), "{args:?} says {s:?}: {stderr}");
        }
    };
    case(
        &["--trajectory", "csv", "--file", "missing.csv"],
        &["--file", "missing.csv"],
    );
    case(
        &["--duration-s", "0.01"],
        &["default settle time", "0.021", "--duration-s 0.01"],
    );
    case(&["--substep-every", "5"], &["--substep-every 5", "--mcap"]);
    // --substep-every 1 runs, with a warning of the size.
    let out = run_in(
        &dir,
        &[
            "--duration-s",
            "0.03",
            "--mcap",
            "sub.mcap",
            "--substep-every",
            "1",
        ],
    );
    assert_success(&out, "--substep-every 1");
    assert!(
        common::stderr(&out).contains("MB of MCAP per simulated second"),
        "{}",
        common::stderr(&out)
    );
    std::fs::remove_dir_all(&dir).ok();
}
