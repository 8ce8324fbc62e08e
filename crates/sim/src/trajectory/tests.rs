use super::*;

/// Checks that the reported velocity and acceleration are the derivatives of the position
/// (central differences with step `h_s`) at `t_s`, to a relative tolerance of `rel` of
/// `scale_v` / `scale_a`.
fn assert_consistent(traj: &Trajectory, t_s: Real, h_s: Real, scale_v: Real, scale_a: Real) {
    let sp = traj.setpoint(t_s);
    let before = traj.setpoint(t_s - h_s);
    let after = traj.setpoint(t_s + h_s);
    let v_fd = (after.position_m - before.position_m) / (2.0 * h_s);
    let a_fd = (after.velocity_m_s - before.velocity_m_s) / (2.0 * h_s);
    assert!(
        (v_fd - sp.velocity_m_s).abs() <= 1e-6 * scale_v,
        "t = {t_s}: velocity {} but d/dt position {v_fd}",
        sp.velocity_m_s
    );
    assert!(
        (a_fd - sp.acceleration_m_s2).abs() <= 1e-6 * scale_a,
        "t = {t_s}: acceleration {} but d/dt velocity {a_fd}",
        sp.acceleration_m_s2
    );
}

#[test]
fn ramp_reaches_velocity_after_v_over_a_with_the_right_position() {
    let (v, a, x0) = (1e-4, 0.01, 2e-3);
    let traj = Trajectory::Ramp {
        start_m: x0,
        velocity_m_s: v,
        acceleration_m_s2: a,
    };
    traj.validate().unwrap();
    let t_a = v / a; // 10 ms
    assert_eq!(traj.setpoint(-1.0), rest(x0));
    assert_eq!(traj.setpoint(0.0), rest(x0));
    let mid = traj.setpoint(0.5 * t_a);
    assert!((mid.velocity_m_s - 0.5 * v).abs() < 1e-15);
    assert_eq!(mid.acceleration_m_s2, a);
    assert!(traj.setpoint(0.999 * t_a).velocity_m_s < v);
    let reached = traj.setpoint(t_a);
    assert_eq!(reached.velocity_m_s, v);
    assert_eq!(reached.acceleration_m_s2, 0.0);
    // x(t_a) = v²/(2a) = 0.5 µm.
    assert!((reached.position_m - x0 - v * v / (2.0 * a)).abs() < 1e-15);
    // After: x0 + v²/(2a) + v (t − t_a).
    let late = traj.setpoint(2.0);
    assert!((late.position_m - (x0 + v * v / (2.0 * a) + v * (2.0 - t_a))).abs() < 1e-15);
    for t in [0.001, 0.004, 0.009, 0.02, 0.5] {
        assert_consistent(&traj, t, 1e-5, v, a);
    }
    // Backwards: mirror image.
    let back = Trajectory::Ramp {
        start_m: x0,
        velocity_m_s: -v,
        acceleration_m_s2: a,
    };
    let p = back.setpoint(2.0);
    assert!((p.position_m - (2.0 * x0 - late.position_m)).abs() < 1e-15);
    assert_eq!(p.velocity_m_s, -v);
    assert_eq!(back.setpoint(0.5 * t_a).acceleration_m_s2, -a);
    assert!(traj.reversals(0.0, 10.0).is_empty());
    assert_eq!(traj.end_time_s(), None);
}

#[test]
fn ramp_with_infinite_acceleration_is_a_pure_ramp() {
    let traj = Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: 1e-6,
        acceleration_m_s2: Real::INFINITY,
    };
    traj.validate().unwrap();
    let p = traj.setpoint(0.25);
    assert_eq!(
        p,
        Setpoint {
            position_m: 0.25e-6,
            velocity_m_s: 1e-6,
            acceleration_m_s2: 0.0
        }
    );
    assert!(traj.setpoint(1e-9).position_m.is_finite());
}

fn trapezoid(start_m: Real, end_m: Real) -> Trajectory {
    Trajectory::PointToPoint {
        start_m,
        end_m,
        max_velocity_m_s: 1e-3,
        max_acceleration_m_s2: 0.1,
        start_time_s: 0.5,
    }
}

#[test]
fn trapezoid_ends_exactly_at_the_end_at_rest() {
    // 1 mm at ≤ 1 mm/s and ≤ 0.1 m/s²: 10 ms ramps (5 µm each), 0.99 s cruise.
    let traj = trapezoid(1e-3, 2e-3);
    traj.validate().unwrap();
    let end = traj.end_time_s().unwrap();
    assert!(
        (end - (0.5 + 0.01 + 0.99 + 0.01)).abs() < 1e-12,
        "end {end}"
    );
    assert_eq!(traj.setpoint(0.4), rest(1e-3));
    assert_eq!(traj.setpoint(end), rest(2e-3));
    assert_eq!(traj.setpoint(end + 5.0), rest(2e-3));
    // Just before the end: approaching at rest from below.
    let almost = traj.setpoint(end - 1e-6);
    assert!(almost.velocity_m_s > 0.0 && almost.velocity_m_s < 1.01e-7);
    assert!((almost.position_m - 2e-3).abs() < 1e-12 && almost.position_m < 2e-3);
    assert_eq!(almost.acceleration_m_s2, -0.1);
    // Cruise at the limit, halfway in position at the middle (symmetric profile).
    let middle = traj.setpoint(0.5 * (0.5 + end));
    assert_eq!(middle.velocity_m_s, 1e-3);
    assert!((middle.position_m - 1.5e-3).abs() < 1e-15);
    // Position is the integral of velocity, velocity of acceleration.
    for t in [0.501, 0.505, 0.509, 0.6, 1.2, 1.505, 1.509] {
        assert_consistent(&traj, t, 1e-6, 1e-3, 0.1);
    }
    // Continuous at the phase boundaries: across ±1 ns the position moves by v·2 ns
    // (to rounding) and the velocity by at most a·2 ns.
    for t in [0.51, end - 0.01] {
        let (a, b) = (traj.setpoint(t - 1e-9), traj.setpoint(t + 1e-9));
        assert!((b.position_m - a.position_m - 1e-3 * 2e-9).abs() < 1e-15);
        assert!((a.velocity_m_s - b.velocity_m_s).abs() <= 0.1 * 2e-9 + 1e-18);
    }
    // Downwards mirrors upwards.
    let down = trapezoid(2e-3, 1e-3);
    let (u, d) = (traj.setpoint(0.7), down.setpoint(0.7));
    assert!((u.position_m - 1e-3 + d.position_m - 2e-3).abs() < 1e-15);
    assert_eq!(u.velocity_m_s, -d.velocity_m_s);
    assert_eq!(down.setpoint(end), rest(1e-3));
    assert!(traj.reversals(0.0, 10.0).is_empty());
}

#[test]
fn short_moves_are_triangular() {
    // 4 µm < v²/a = 10 µm: peak sqrt(a d) = 0.632 mm/s after sqrt(d/a) = 6.32 ms.
    let d = 4e-6;
    let traj = trapezoid(0.0, d);
    let t_peak = (d / 0.1).sqrt();
    let end = traj.end_time_s().unwrap();
    assert!((end - 0.5 - 2.0 * t_peak).abs() < 1e-12);
    let peak = traj.setpoint(0.5 + t_peak);
    assert!((peak.velocity_m_s - (0.1 * d).sqrt()).abs() < 1e-12);
    assert!(peak.velocity_m_s < 1e-3);
    assert!((peak.position_m - 0.5 * d).abs() < 1e-15);
    let mut v_max: Real = 0.0;
    let mut t = 0.5;
    while t < end {
        v_max = v_max.max(traj.setpoint(t).velocity_m_s);
        t += 1e-5;
    }
    assert!(v_max <= peak.velocity_m_s + 1e-15);
    assert_eq!(traj.setpoint(end), rest(d));
    // A zero-length move is a hold.
    let none = trapezoid(1e-3, 1e-3);
    assert_eq!(none.end_time_s(), Some(0.5));
    assert_eq!(none.setpoint(0.6), rest(1e-3));
}

#[test]
fn sine_values_and_reversals() {
    let (c, amp, f, phi) = (1e-3, 1e-4, 2.0, 0.3);
    let traj = Trajectory::Sine {
        centre_m: c,
        amplitude_m: amp,
        frequency_hz: f,
        phase_rad: phi,
    };
    traj.validate().unwrap();
    let p = traj.setpoint(0.0);
    assert!((p.position_m - (c + amp * phi.sin())).abs() < 1e-18);
    assert!((p.velocity_m_s - TAU * f * amp * phi.cos()).abs() < 1e-15);
    for t in [0.0, 0.1, 0.33, 1.7] {
        assert_consistent(&traj, t, 1e-6, TAU * f * amp, (TAU * f).powi(2) * amp);
    }
    let reversals = traj.reversals(0.0, 3.0);
    // 2 per period: 12 in 3 s (none exactly at the ends for φ = 0.3).
    assert_eq!(reversals.len(), 12, "{reversals:?}");
    for pair in reversals.windows(2) {
        assert!((pair[1] - pair[0] - 0.25).abs() < 1e-12);
    }
    for &t in &reversals {
        let before = traj.setpoint(t - 1e-6).velocity_m_s;
        let after = traj.setpoint(t + 1e-6).velocity_m_s;
        assert!(before * after < 0.0, "no sign change at {t}");
        assert!(traj.setpoint(t).velocity_m_s.abs() < 1e-12);
    }
    // A window that starts at a reversal includes it.
    assert_eq!(traj.reversals(reversals[3], reversals[3])[0], reversals[3]);
    assert!(traj.reversals(2.0, 1.0).is_empty());
}

#[test]
fn spin_up_sine_starts_at_rest_and_stays_on_the_path() {
    let (amp, f, spin) = (5e-4, 0.5, 0.5);
    let traj = Trajectory::SineSpinUp {
        centre_m: 0.0,
        amplitude_m: amp,
        frequency_hz: f,
        phase_rad: 0.2,
        spin_up_s: spin,
    };
    traj.validate().unwrap();
    let start = traj.setpoint(0.0);
    assert_eq!(start.velocity_m_s, 0.0);
    assert!((start.position_m - amp * 0.2f64.sin()).abs() < 1e-18);
    // Velocity continuous at t = 0 and t = T.
    assert!(traj.setpoint(1e-7).velocity_m_s.abs() < 1e-9);
    let (a, b) = (traj.setpoint(spin - 1e-9), traj.setpoint(spin + 1e-9));
    assert!((a.velocity_m_s - b.velocity_m_s).abs() < 1e-10);
    // After the spin-up it is the sine delayed by T/2.
    let plain = Trajectory::Sine {
        centre_m: 0.0,
        amplitude_m: amp,
        frequency_hz: f,
        phase_rad: 0.2,
    };
    let (s, p) = (traj.setpoint(3.0), plain.setpoint(3.0 - 0.5 * spin));
    assert!((s.position_m - p.position_m).abs() < 1e-15);
    assert!((s.velocity_m_s - p.velocity_m_s).abs() < 1e-15);
    let omega = TAU * f;
    for t in [0.1, 0.3, 0.49, 0.7, 2.2] {
        assert_consistent(&traj, t, 1e-6, omega * amp, omega * omega * amp);
    }
    let reversals = traj.reversals(0.0, 5.0);
    assert!(!reversals.is_empty());
    for &t in &reversals {
        let before = traj.setpoint(t - 1e-6).velocity_m_s;
        let after = traj.setpoint(t + 1e-6).velocity_m_s;
        assert!(before * after < 0.0, "no sign change at {t}");
    }
    // Counting sign changes on a fine grid agrees.
    let mut changes = 0;
    let mut last = traj.setpoint(1e-4).velocity_m_s;
    let mut t = 2e-4;
    while t <= 5.0 {
        let v = traj.setpoint(t).velocity_m_s;
        if v * last < 0.0 {
            changes += 1;
        }
        last = v;
        t += 1e-4;
    }
    assert_eq!(changes, reversals.len());
}

#[test]
fn circles_are_circles() {
    let (r, f, c) = (5e-4, 0.5, [1e-3, -2e-3]);
    for [x, y] in [circle(r, f, c), circle_smooth(r, f, c, 0.25 / f)] {
        x.validate().unwrap();
        y.validate().unwrap();
        for t in [0.0, 0.1, 0.37, 0.5, 1.0, 1.9] {
            let (px, py) = (x.setpoint(t), y.setpoint(t));
            let radius = (px.position_m - c[0]).hypot(py.position_m - c[1]);
            assert!((radius - r).abs() < 1e-15, "t = {t}: radius {radius}");
            // Velocity tangent: (p − c)·v = 0.
            let radial =
                (px.position_m - c[0]) * px.velocity_m_s + (py.position_m - c[1]) * py.velocity_m_s;
            assert!(radial.abs() < 1e-18);
        }
        // Starts at (cx + r, cy).
        assert!((x.setpoint(0.0).position_m - c[0] - r).abs() < 1e-18);
        assert!((y.setpoint(0.0).position_m - c[1]).abs() < 1e-18);
    }
    let [_, y] = circle(r, f, c);
    assert!((y.setpoint(0.0).velocity_m_s - TAU * f * r).abs() < 1e-15);
    let [xs, ys] = circle_smooth(r, f, c, 0.5);
    assert_eq!(xs.setpoint(0.0).velocity_m_s, 0.0);
    assert_eq!(ys.setpoint(0.0).velocity_m_s, 0.0);
    // Full speed after the spin-up.
    let (vx, vy) = (xs.setpoint(1.2).velocity_m_s, ys.setpoint(1.2).velocity_m_s);
    assert!((vx.hypot(vy) - TAU * f * r).abs() < 1e-15);
}

fn sample_table() -> Trajectory {
    Trajectory::from_csv_str(
        "# a test table\nt_s, position_m\n0.0, 0.0\n1.0, 1e-6\n\n3.0, 5e-6\n5.0, 4e-6\n",
        "test.csv",
    )
    .unwrap()
}

#[test]
fn table_interpolates_and_holds() {
    let traj = sample_table();
    traj.validate().unwrap();
    assert_eq!(traj.setpoint(-1.0), rest(0.0));
    let p = traj.setpoint(0.5);
    assert!((p.position_m - 0.5e-6).abs() < 1e-21);
    let p = traj.setpoint(2.0);
    assert!((p.position_m - 3e-6).abs() < 1e-21);
    assert_eq!(traj.setpoint(1.0).position_m, 1e-6);
    assert_eq!(traj.setpoint(5.0), rest(4e-6));
    assert_eq!(traj.setpoint(100.0), rest(4e-6));
    assert_eq!(traj.end_time_s(), Some(5.0));
    let Trajectory::Table { velocities_m_s, .. } = &traj else {
        panic!("not a table")
    };
    // Ends one-sided; interior the parabola through three samples: at t = 1 the slopes
    // are 1e-6 (before, over 1 s) and 2e-6 (after, over 2 s), weighted 2:1 and 1:1.
    assert!((velocities_m_s[0] - 1e-6).abs() < 1e-21);
    assert!((velocities_m_s[1] - (2.0 * 1e-6 + 1.0 * 2e-6) / 3.0).abs() < 1e-21);
    assert!((velocities_m_s[2] - 0.75e-6).abs() < 1e-21);
    assert!((velocities_m_s[3] + 0.5e-6).abs() < 1e-21);
    // One reversal, between t = 3 (v > 0) and t = 5 (v < 0), at the zero crossing of the
    // interpolated velocity: 3 + 2 · 0.75/1.25.
    let reversals = traj.reversals(0.0, 10.0);
    assert_eq!(reversals.len(), 1);
    assert!((reversals[0] - 4.2).abs() < 1e-12, "{reversals:?}");
    assert!(traj.reversals(0.0, 3.0).is_empty());
}

#[test]
fn table_finite_differences_are_exact_for_parabolas() {
    // x = t² on an uneven grid: v = 2t at interior samples, a = 2 where both neighbours
    // have exact velocities.
    let times: Vec<Real> = vec![0.0, 0.1, 0.25, 0.3, 0.7, 1.0, 1.6];
    let positions: Vec<Real> = times.iter().map(|t| t * t).collect();
    let traj = Trajectory::from_samples(times.clone(), positions, None, None).unwrap();
    let Trajectory::Table {
        velocities_m_s,
        accelerations_m_s2,
        ..
    } = &traj
    else {
        panic!()
    };
    for i in 1..times.len() - 1 {
        assert!((velocities_m_s[i] - 2.0 * times[i]).abs() < 1e-12, "v[{i}]");
    }
    for (i, a) in accelerations_m_s2
        .iter()
        .enumerate()
        .take(times.len() - 2)
        .skip(2)
    {
        assert!((a - 2.0).abs() < 1e-9, "a[{i}] = {a}");
    }
}

#[test]
fn table_given_columns_are_used() {
    let traj = Trajectory::from_csv_str(
        "velocity_m_s,t_s,position_m\n0,0,0\n2e-6,1,1e-6\n0,2,2e-6\n",
        "given.csv",
    )
    .unwrap();
    let p = traj.setpoint(0.5);
    assert!((p.velocity_m_s - 1e-6).abs() < 1e-21);
    // Acceleration from differences of the given velocity: 2e-6 m/s² at t = 0, 0 at t = 1.
    assert!(
        (p.acceleration_m_s2 - 1e-6).abs() < 1e-18,
        "{}",
        p.acceleration_m_s2
    );
    assert!(traj.reversals(0.0, 2.0).is_empty());
}

#[test]
fn table_dwell_reversal_is_in_the_middle() {
    let traj = Trajectory::from_samples(
        vec![0.0, 1.0, 2.0, 3.0, 4.0],
        vec![0.0; 5],
        Some(vec![1.0, 0.0, 0.0, 0.0, -1.0]),
        None,
    )
    .unwrap();
    assert_eq!(traj.reversals(0.0, 4.0), vec![2.0]);
}

fn csv_error(text: &str) -> String {
    match Trajectory::from_csv_str(text, "traj.csv") {
        Err(e @ Error::Located(_)) => e.to_string(),
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn csv_errors_name_file_and_line() {
    // (CSV text, how its error begins)
    let cases = [
        (
            "# comment\nt_s,velocity_m_s\n0,0\n",
            "traj.csv:2:1: missing column `position_m`",
        ),
        (
            "t_s,position_m\n0,0\n\n# c\n1,abc\n",
            "traj.csv:5:3: position_m: malformed number `abc`",
        ),
        (
            "t_s,position_m\n0,0\n1,1e-6\n0.5,2e-6\n",
            "traj.csv:4:1: time runs backwards",
        ),
        (
            "t_s,position_m\n0,0\n0,1e-6\n",
            "traj.csv:3:1: time repeats",
        ),
        (
            "t_s,position_mm\n0,0\n",
            "traj.csv:1:1: unknown column `position_mm`",
        ),
        (
            "t_s,position_m,t_s\n",
            "traj.csv:1:1: column `t_s` appears twice",
        ),
        (
            "t_s,position_m\n0,0\n1\n",
            "traj.csv:3:1: expected 2 fields, found 1",
        ),
        (
            "t_s,position_m\n0,0,5\n",
            "traj.csv:2:1: expected 2 fields, found 3",
        ),
        (
            "t_s,position_m\n0,NaN\n",
            "traj.csv:2:3: position_m: must be finite, got `NaN`",
        ),
        ("t_s,position_m\n# nothing\n", "traj.csv:1:1: no data rows"),
        // The column of a field counts the characters before it, leading blanks included.
        (
            "t_s, position_m\n  0.5,  1e-6x\n",
            "traj.csv:2:9: position_m: malformed number `1e-6x`",
        ),
        ("", "traj.csv:1:1: empty file"),
    ];
    for (text, begins) in cases {
        let e = csv_error(text);
        assert!(e.starts_with(begins), "{text:?}: {e}");
    }
    let e = csv_error("t_s,position_mm\n0,0\n");
    assert!(e.contains("velocity_m_s"), "lists the allowed columns: {e}");
}

#[test]
fn csv_file_errors() {
    match Trajectory::from_csv_file("/nonexistent/dir/traj.csv") {
        Err(e @ Error::Io { .. }) => {
            assert!(e.to_string().contains("/nonexistent/dir/traj.csv"));
            assert_eq!(e.exit_code(), 1);
        }
        other => panic!("expected an I/O error, got {other:?}"),
    }
    let dir = std::env::temp_dir().join(format!("resodrive-traj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ok.csv");
    std::fs::write(&path, "t_s,position_m\n0,0\n1,1e-6\n").unwrap();
    let traj = Trajectory::from_csv_file(&path).unwrap();
    assert!((traj.setpoint(0.25).position_m - 0.25e-6).abs() < 1e-21);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn validation_refuses_bad_parameters() {
    let key = |t: Trajectory| t.validate().unwrap_err().key;
    assert_eq!(
        key(Trajectory::Ramp {
            start_m: 0.0,
            velocity_m_s: 1e-3,
            acceleration_m_s2: 0.0
        }),
        "acceleration_m_s2"
    );
    assert_eq!(
        key(Trajectory::Ramp {
            start_m: Real::NAN,
            velocity_m_s: 1e-3,
            acceleration_m_s2: 1.0
        }),
        "start_m"
    );
    assert_eq!(
        key(Trajectory::Sine {
            centre_m: 0.0,
            amplitude_m: 1e-3,
            frequency_hz: -1.0,
            phase_rad: 0.0
        }),
        "frequency_hz"
    );
    assert_eq!(
        key(Trajectory::PointToPoint {
            start_m: 0.0,
            end_m: 1.0,
            max_velocity_m_s: Real::INFINITY,
            max_acceleration_m_s2: Real::INFINITY,
            start_time_s: 0.0,
        }),
        "max_velocity_m_s"
    );
    assert_eq!(
        key(Trajectory::Table {
            times_s: vec![0.0, 1.0],
            positions_m: vec![0.0],
            velocities_m_s: vec![0.0, 0.0],
            accelerations_m_s2: vec![0.0, 0.0],
        }),
        "position_m"
    );
    let e = Trajectory::from_samples(vec![0.0, 1.0, 1.0], vec![0.0; 3], None, None).unwrap_err();
    assert_eq!(e.key, "t_s[2]");
    assert!(Trajectory::from_samples(vec![], vec![], None, None).is_err());
}
