//! Independent high-accuracy integrations of the LuGre equations (Canudas de Wit et al.
//! 1995) for the laboratory tests: classic fixed-step RK4 written from the paper's
//! equations, sharing no code with `resodrive::friction`.
#![allow(dead_code)]

/// Table I of Canudas de Wit, Olsson, Åström, Lischinsky (1995).
#[derive(Clone, Copy, Debug)]
pub struct TableOne {
    /// σ0 [N/m]
    pub sigma0: f64,
    /// σ1 [N s/m]
    pub sigma1: f64,
    /// σ2 [N s/m]
    pub sigma2: f64,
    /// F_c [N]
    pub fc: f64,
    /// F_s [N]
    pub fs: f64,
    /// v_s [m/s]
    pub vs: f64,
    /// m [kg]
    pub m: f64,
}

pub const TABLE_I: TableOne = TableOne {
    sigma0: 1e5,                    // Table I
    sigma1: 316.227_766_016_837_94, // √1e5, Table I
    sigma2: 0.4,                    // Table I
    fc: 1.0,                        // Table I
    fs: 1.5,                        // Table I
    vs: 1e-3,                       // Table I
    m: 1.0,                         // Table I
};

/// The Table I law file, as a user would write it (N = 1 makes the levels Table I's).
pub const TABLE_I_TOML: &str = include_str!("../../../../stages/friction/lugre-canudas.toml");

impl TableOne {
    /// g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²)   (eq. 4)
    pub fn g(&self, v: f64) -> f64 {
        self.fc + (self.fs - self.fc) * (-(v / self.vs).powi(2)).exp()
    }
    /// ż = v − σ0 |v| z / g(v)   (eq. 2)
    pub fn zdot(&self, v: f64, z: f64) -> f64 {
        v - self.sigma0 * v.abs() * z / self.g(v)
    }
    /// F = σ0 z + σ1 ż + σ2 v   (eq. 3)
    pub fn force(&self, v: f64, z: f64) -> f64 {
        self.sigma0 * z + self.sigma1 * self.zdot(v, z) + self.sigma2 * v
    }
}

/// Bristle state under an imposed velocity `v(t)`: RK4 of ż; returns F at each `times[i]`
/// (sorted, starting at t = 0 with z = 0), stepping at most `h`.
pub fn imposed_velocity(p: &TableOne, v: impl Fn(f64) -> f64, times: &[f64], h: f64) -> Vec<f64> {
    let mut z = 0.0;
    let mut t = 0.0;
    let mut out = Vec::with_capacity(times.len());
    for &target in times {
        let span = target - t;
        if span > 0.0 {
            let n = (span / h).ceil() as usize;
            let dt = span / n as f64;
            for _ in 0..n {
                let k1 = p.zdot(v(t), z);
                let k2 = p.zdot(v(t + dt / 2.0), z + dt / 2.0 * k1);
                let k3 = p.zdot(v(t + dt / 2.0), z + dt / 2.0 * k2);
                let k4 = p.zdot(v(t + dt), z + dt * k3);
                z += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                t += dt;
            }
        }
        t = target;
        out.push(p.force(v(t), z));
    }
    out
}

/// State of a mass on the LuGre contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MassState {
    pub x: f64,
    pub v: f64,
    pub z: f64,
}

/// A mass (at rest at x = 0, z = 0) pushed by `applied(t, x)`: RK4 of (x, v, z).
/// Calls `observe(t, state)` at t = 0 and after every step; steps of `h`, `n` of them.
pub fn mass(
    p: &TableOne,
    applied: impl Fn(f64, f64) -> f64,
    h: f64,
    n: usize,
    mut observe: impl FnMut(f64, &MassState),
) {
    let deriv = |t: f64, s: &MassState| -> MassState {
        let zdot = p.zdot(s.v, s.z);
        let f = p.sigma0 * s.z + p.sigma1 * zdot + p.sigma2 * s.v;
        MassState {
            x: s.v,
            v: (applied(t, s.x) - f) / p.m,
            z: zdot,
        }
    };
    let add = |s: &MassState, k: &MassState, c: f64| MassState {
        x: s.x + c * k.x,
        v: s.v + c * k.v,
        z: s.z + c * k.z,
    };
    let mut s = MassState::default();
    observe(0.0, &s);
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = deriv(t, &s);
        let k2 = deriv(t + h / 2.0, &add(&s, &k1, h / 2.0));
        let k3 = deriv(t + h / 2.0, &add(&s, &k2, h / 2.0));
        let k4 = deriv(t + h, &add(&s, &k3, h));
        s = MassState {
            x: s.x + h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
            v: s.v + h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
            z: s.z + h / 6.0 * (k1.z + 2.0 * k2.z + 2.0 * k3.z + k4.z),
        };
        observe((i + 1) as f64 * h, &s);
    }
}

/// Linear interpolation of `ys` (at sorted `xs`) at `x`.
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x).clamp(1, xs.len() - 1);
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    if x1 == x0 {
        y1
    } else {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }
}
