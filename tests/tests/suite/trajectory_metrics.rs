//! Trajectories and metrics through the facade, on an ideal first-order follower whose
//! errors are known in closed form: x' = k (x_cmd − x).

use resodrive::core::Real;
use resodrive::sim::metrics::{
    VELOCITY_RIPPLE_WINDOW_S, circle_contour_error, following_error, mean_velocity, velocity_ripple,
};
use resodrive::sim::trajectory::{Trajectory, circle_smooth};

const SERVO_HZ: Real = 20_000.0;
const SUBSTEPS: usize = 50;
const GAIN_PER_S: Real = 50.0; // follower bandwidth k [1/s]

/// Follows `traj` for `seconds`, returning per-servo-cycle (command, position).
fn follow(traj: &Trajectory, seconds: Real, start_m: Real) -> (Vec<Real>, Vec<Real>) {
    let dt = 1.0 / (SERVO_HZ * SUBSTEPS as Real);
    let cycles = (seconds * SERVO_HZ) as usize;
    let (mut command, mut position) = (Vec::with_capacity(cycles), Vec::with_capacity(cycles));
    let mut x = start_m;
    for cycle in 0..cycles {
        let t0 = cycle as Real / SERVO_HZ;
        command.push(traj.setpoint(t0).position_m);
        position.push(x);
        for sub in 0..SUBSTEPS {
            // Midpoint rule: second order in dt.
            let t = t0 + (sub as Real + 0.5) * dt;
            let x_mid = x + 0.5 * dt * GAIN_PER_S * (traj.setpoint(t - 0.5 * dt).position_m - x);
            x += dt * GAIN_PER_S * (traj.setpoint(t).position_m - x_mid);
        }
    }
    (command, position)
}

#[test]
fn ramp_lags_by_v_over_k_and_keeps_its_mean_velocity() {
    let v = 1e-4; // 0.1 mm/s
    let traj = Trajectory::Ramp {
        start_m: 0.0,
        velocity_m_s: v,
        acceleration_m_s2: 0.01,
    };
    let (command, position) = follow(&traj, 1.5, 0.0);
    let errors: Vec<Real> = command.iter().zip(&position).map(|(c, x)| c - x).collect();
    let settle = (0.7 * SERVO_HZ) as usize; // 35 time constants after the 10 ms ramp-up
    let stats = following_error(&errors, settle);
    let lag = v / GAIN_PER_S; // 2 µm
    assert!((stats.max_abs_m - lag).abs() < 1e-4 * lag, "{stats:?}");
    assert!((stats.rms_m - lag).abs() < 1e-4 * lag, "{stats:?}");
    let mean = mean_velocity(&position, 1.0 / SERVO_HZ, settle);
    assert!((mean - v).abs() < 1e-6 * v, "{mean}");
    let ripple = velocity_ripple(&position, 1.0 / SERVO_HZ, settle, VELOCITY_RIPPLE_WINDOW_S);
    assert!(ripple < 1e-6, "{ripple}");
}

#[test]
fn a_lagging_circle_shrinks_by_the_follower_gain() {
    // Steady state: radius r |H(jω)| with |H| = k / sqrt(k² + ω²).
    let (r, f) = (5e-4, 0.5);
    let [xt, yt] = circle_smooth(r, f, [0.0, 0.0], 0.25 / f);
    let (_, x) = follow(&xt, 2.0, r);
    let (_, y) = follow(&yt, 2.0, 0.0);
    let omega = std::f64::consts::TAU * f;
    let expected = r * (1.0 - GAIN_PER_S / GAIN_PER_S.hypot(omega)); // ≈ 0.98 µm
    let settle = (1.0 * SERVO_HZ) as usize; // spin-up done at 0.5 s, then 25 time constants
    let stats = circle_contour_error(&x, &y, [0.0, 0.0], r, settle);
    assert!(
        (stats.max_abs_m - expected).abs() < 1e-3 * expected,
        "{stats:?} vs {expected}"
    );
    assert!(
        (stats.rms_m - expected).abs() < 1e-3 * expected,
        "{stats:?} vs {expected}"
    );
}

#[test]
fn a_csv_table_reproduces_the_move_it_was_sampled_from() {
    let move_ = Trajectory::PointToPoint {
        start_m: 0.0,
        end_m: 1e-4,
        max_velocity_m_s: 1e-3,
        max_acceleration_m_s2: 0.1,
        start_time_s: 0.01,
    };
    let mut csv = String::from("# sampled at 1 kHz\nt_s,position_m\n");
    for i in 0..=200 {
        let t = i as Real * 1e-3;
        csv.push_str(&format!("{t},{:e}\n", move_.setpoint(t).position_m));
    }
    let dir = std::env::temp_dir().join(format!("resodrive-trajectory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("move.csv");
    std::fs::write(&path, csv).unwrap();
    let table = Trajectory::from_csv_file(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    // Linear interpolation error ≤ a h²/8 = 12.5 nm at h = 1 ms.
    let mut worst: Real = 0.0;
    for i in 0..4000 {
        let t = i as Real * 5e-5;
        worst = worst.max((table.setpoint(t).position_m - move_.setpoint(t).position_m).abs());
    }
    assert!(worst <= 0.1 * 1e-6 / 8.0 * 1.001, "worst {worst}");
    assert_eq!(table.setpoint(1.0).position_m, 1e-4);
    assert_eq!(table.setpoint(1.0).velocity_m_s, 0.0);
}
