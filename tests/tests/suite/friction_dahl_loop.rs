//! Dahl's hysteresis loop. For α = 1 along a triangular displacement the force follows
//! F = d F_c − (d F_c − F_0) exp(−σ0 |x − x_0| / F_c) on each branch (d the direction,
//! (x_0, F_0) the last reversal): the law's state matches it to rounding, and the laboratory's
//! force within 1e-4 F_c. For α = 2 and α = 0.5 the law matches an RK4 integration of
//! dF/dx = σ0 |1 − F/F_c sgn v|^α sgn(1 − F/F_c sgn v).
use resodrive::friction::lab::{self, TracePoint};
use resodrive::friction::{ContactInput, Dahl, FrictionLaw};

const SIGMA0: f64 = 1e5; // rest stiffness [N/m]
const MU: f64 = 0.5;
const LOAD_N: f64 = 2.0;
const F_C: f64 = MU * LOAD_N;
const AMPLITUDE_M: f64 = 3e-5; // 3 presliding lengths F_c/σ0 = 1e-5 m
const SPEED_M_S: f64 = 1e-4;

/// Closed-form α = 1 force at position x on the branch that started at (x0, f0), direction d.
fn branch(x: f64, x0: f64, f0: f64, d: f64) -> f64 {
    d * F_C - (d * F_C - f0) * (-SIGMA0 * (x - x0).abs() / F_C).exp()
}

/// Triangular displacement 0 → A → −A → A (velocity ±SPEED).
fn legs() -> [(f64, f64); 3] {
    let t = AMPLITUDE_M / SPEED_M_S;
    [(t, SPEED_M_S), (2.0 * t, -SPEED_M_S), (2.0 * t, SPEED_M_S)]
}

/// One step of `law` sliding at `v` [m/s] for `h` [s] under [`LOAD_N`], the body too heavy
/// to stick.
fn slide(law: &mut Dahl, v: f64, h: f64) {
    law.step(&ContactInput {
        velocity_m_s: v,
        normal_load_n: LOAD_N,
        applied_force_n: 0.0,
        mass_kg: 1e30,
        dt_s: h,
    });
}

#[test]
fn alpha_one_state_follows_the_closed_form() {
    let mut law = Dahl::new(MU, SIGMA0, 1.0, 0.0);
    law.validate().expect("valid");
    let (mut x, mut x0, mut f0, mut worst) = (0.0, 0.0, 0.0, 0.0f64);
    for (duration, v) in legs() {
        let d = v.signum();
        let n = 1000;
        let h = duration / n as f64;
        for _ in 0..n {
            slide(&mut law, v, h);
            x += v * h;
            worst = worst.max((SIGMA0 * law.state() - branch(x, x0, f0, d)).abs());
        }
        x0 = x;
        f0 = SIGMA0 * law.state();
    }
    println!("Dahl α = 1: state vs closed form max |dF| = {worst:.3e} N");
    assert!(worst < 1e-12 * F_C, "{worst}");
}

#[test]
fn alpha_one_laboratory_loop_matches_the_closed_form() {
    // Square-wave velocity: each reversal is two rows at the same time.
    let rows_per_leg = 2000;
    let mut trace = Vec::new();
    let mut t0 = 0.0;
    for (duration, v) in legs() {
        for i in 0..=rows_per_leg {
            trace.push(TracePoint {
                t_s: t0 + duration * i as f64 / rows_per_leg as f64,
                value: v,
            });
        }
        t0 += duration;
    }
    let mut law = Dahl::new(MU, SIGMA0, 1.0, 0.0);
    let run = lab::imposed_velocity(&mut law, LOAD_N, &trace).expect("run");
    let (mut x, mut x0, mut f0, mut worst) = (0.0, 0.0, 0.0, 0.0f64);
    let mut d = 1.0;
    for (i, row) in run.rows.iter().enumerate() {
        if i > 0 {
            x += run.rows[i - 1].v_m_s * (row.t_s - run.rows[i - 1].t_s);
            if row.v_m_s.signum() != d {
                // a reversal: the closed-form branch restarts here
                f0 = branch(x, x0, f0, d);
                x0 = x;
                d = row.v_m_s.signum();
            }
        }
        // The two rows at a reversal carry the average of both sides; skip them.
        let at_reversal = run.rows.get(i + 1).is_some_and(|r| r.t_s == row.t_s)
            || (i > 0 && run.rows[i - 1].t_s == row.t_s);
        if !at_reversal {
            worst = worst.max((row.friction_n - branch(x, x0, f0, d)).abs());
        }
    }
    println!(
        "Dahl α = 1 laboratory loop: max |dF| = {:.3e} F_c (internal step {:.3e} s)",
        worst / F_C,
        run.step_s
    );
    assert!(worst < 1e-4 * F_C, "{worst}");
}

/// RK4 of dF/dx along a monotone travel, from F = f0.
fn rk4_branch(alpha: f64, f0: f64, d: f64, travel: f64) -> f64 {
    let slope = |f: f64| {
        let u = 1.0 - f / F_C * d;
        SIGMA0 * u.abs().powf(alpha) * u.signum() * d
    };
    let n = 200_000;
    let h = travel / n as f64;
    let mut f = f0;
    for _ in 0..n {
        let k1 = slope(f);
        let k2 = slope(f + h / 2.0 * k1);
        let k3 = slope(f + h / 2.0 * k2);
        let k4 = slope(f + h * k3);
        f += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    f
}

#[test]
fn other_exponents_match_rk4() {
    for alpha in [2.0, 0.5] {
        let mut law = Dahl::new(MU, SIGMA0, alpha, 0.0);
        law.validate().expect("valid");
        let mut f_ref = 0.0;
        let mut worst: f64 = 0.0;
        for (duration, v) in legs() {
            // Checkpoints every fifth of a leg, compared with RK4 over the same travel.
            for _ in 0..5 {
                let n = 37;
                let h = duration / 5.0 / n as f64;
                for _ in 0..n {
                    slide(&mut law, v, h);
                }
                f_ref = rk4_branch(alpha, f_ref, v.signum(), v.abs() * duration / 5.0);
                worst = worst.max((SIGMA0 * law.state() - f_ref).abs());
            }
        }
        println!(
            "Dahl α = {alpha}: state vs RK4 max |dF| = {:.3e} F_c",
            worst / F_C
        );
        assert!(worst < 1e-6 * F_C, "α = {alpha}: {worst}");
    }
}
