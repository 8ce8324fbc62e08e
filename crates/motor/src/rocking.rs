//! The vibrator's rocking mode about its instantaneous centre (MODEL.md §3, paper eqs. 11–16):
//!
//! ```text
//! I_IC θ̈ + c θ̇ + k_θ θ = M(t),   M = (F_acx − F_f)(d − w/2)
//! ```
//!
//! discretized exactly for a moment held constant over each substep (zero-order hold): the
//! state `(θ, θ̇)` is advanced by the 2×2 transition matrix `Φ = e^{A h}` and the input
//! vector `Γ = ∫₀ʰ e^{A s} ds B`, both computed once per substep length from the augmented
//! 3×3 matrix exponential (scaling and squaring with a Taylor series, good to rounding for
//! any damping, including ζ = 0 and ζ ≥ 1).

use resodrive_core::Real;

/// Rocking angle and rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct RockingState {
    /// θ [rad].
    pub angle_rad: Real,
    /// θ̇ [rad/s].
    pub rate_rad_s: Real,
}

/// The exact ZOH discretization of the rocking equation for one substep length.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct RockingZoh {
    /// Substep it was computed for [s] (0: not computed yet).
    pub h: Real,
    phi: [[Real; 2]; 2],
    gamma: [Real; 2],
}

impl RockingZoh {
    /// Discretizes `I θ̈ + c θ̇ + k θ = M` at step `h`.
    pub fn new(stiffness: Real, damping: Real, inertia: Real, h: Real) -> Self {
        let a = [
            [0.0, h, 0.0],
            [
                -stiffness / inertia * h,
                -damping / inertia * h,
                h / inertia,
            ],
            [0.0, 0.0, 0.0],
        ];
        let e = expm3(a);
        Self {
            h,
            phi: [[e[0][0], e[0][1]], [e[1][0], e[1][1]]],
            gamma: [e[0][2], e[1][2]],
        }
    }

    /// Advances `state` by one substep under the moment `moment_n_m` [N m].
    #[inline]
    pub fn step(&self, state: &mut RockingState, moment_n_m: Real) {
        let (th, om) = (state.angle_rad, state.rate_rad_s);
        state.angle_rad = self.phi[0][0] * th + self.phi[0][1] * om + self.gamma[0] * moment_n_m;
        state.rate_rad_s = self.phi[1][0] * th + self.phi[1][1] * om + self.gamma[1] * moment_n_m;
    }
}

/// The ZOH over a whole servo cycle of `n` substeps as one linear map:
/// `x_n = Φⁿ x_0 + Σ_j Φ^{n−1−j} Γ M_j` (the same recurrence as `n` calls of
/// [`RockingZoh::step`], summed in another order: equal within rounding, and independent
/// across substeps, so it vectorizes where the step-by-step chain cannot).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct RockingCycle {
    /// The substep map it was built from.
    zoh: RockingZoh,
    /// Substeps a cycle.
    n: usize,
    /// Φⁿ.
    phi_n: [[Real; 2]; 2],
    /// Angle row of `Φ^{n−1−j} Γ` [rad/(N m)], `j = 0..n`.
    to_angle: Vec<Real>,
    /// Rate row of `Φ^{n−1−j} Γ` [rad/(s N m)].
    to_rate: Vec<Real>,
}

impl RockingCycle {
    /// The cycle map of `n` steps of `zoh`.
    pub fn new(zoh: RockingZoh, n: usize) -> Self {
        let mut to_angle = vec![0.0; n];
        let mut to_rate = vec![0.0; n];
        let mut k = zoh.gamma;
        let mut p = [[1.0, 0.0], [0.0, 1.0]];
        for j in (0..n).rev() {
            to_angle[j] = k[0];
            to_rate[j] = k[1];
            k = mat_vec(&zoh.phi, k);
            p = mat_mul2(&zoh.phi, &p);
        }
        Self {
            zoh,
            n,
            phi_n: p,
            to_angle,
            to_rate,
        }
    }

    /// Whether this is the map of `n` steps of `zoh`.
    pub fn matches(&self, zoh: &RockingZoh, n: usize) -> bool {
        self.n == n && self.zoh == *zoh
    }

    /// Advances `state` over the cycle under the substep moments `moments` [N m] (`n` of them).
    // The AVX2 build after checking the CPU has it (the crate's other `unsafe` is the mode grid's).
    #[allow(unsafe_code)]
    pub fn advance(&self, state: &mut RockingState, moments: &[Real]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.advance_avx2(state, moments) };
            return;
        }
        self.advance_portable(state, moments);
    }

    /// [`RockingCycle::advance`] compiled for AVX2; no FMA, so the same IEEE operations in
    /// the same order as the portable build: bit-identical.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn advance_avx2(&self, state: &mut RockingState, moments: &[Real]) {
        self.advance_portable(state, moments);
    }

    #[inline(always)]
    fn advance_portable(&self, state: &mut RockingState, moments: &[Real]) {
        let (th, om) = (state.angle_rad, state.rate_rad_s);
        let p = &self.phi_n;
        state.angle_rad = p[0][0] * th + p[0][1] * om + crate::lanes::dot(&self.to_angle, moments);
        state.rate_rad_s = p[1][0] * th + p[1][1] * om + crate::lanes::dot(&self.to_rate, moments);
    }
}

fn mat_mul2(a: &[[Real; 2]; 2], b: &[[Real; 2]; 2]) -> [[Real; 2]; 2] {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn mat_vec(m: &[[Real; 2]; 2], x: [Real; 2]) -> [Real; 2] {
    [
        m[0][0] * x[0] + m[0][1] * x[1],
        m[1][0] * x[0] + m[1][1] * x[1],
    ]
}

type M3 = [[Real; 3]; 3];

fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Matrix exponential of a 3×3 matrix: scale to norm ≤ 1/2, Taylor to order 20, square back.
fn expm3(a: M3) -> M3 {
    let norm = a
        .iter()
        .map(|row| row.iter().map(|x| x.abs()).sum::<Real>())
        .fold(0.0, Real::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 200 {
        scale *= 0.5;
        squarings += 1;
    }
    let b = a.map(|row| row.map(|x| x * scale));
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut result = identity;
    let mut term = identity;
    for k in 1..=20 {
        term = mat_mul(&term, &b).map(|row| row.map(|x| x / k as Real));
        for i in 0..3 {
            for j in 0..3 {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        result = mat_mul(&result, &result);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ZOH against the closed form of an undamped oscillator over a long step.
    #[test]
    fn matches_closed_form() {
        let (k, i) = (4.0, 1.0);
        let h = 0.7;
        let zoh = RockingZoh::new(k, 0.0, i, h);
        let mut s = RockingState {
            angle_rad: 1.0,
            rate_rad_s: 0.0,
        };
        zoh.step(&mut s, 2.0);
        // θ(t) = M/k + (θ0 − M/k) cos(ωt), ω = 2.
        let expect = 0.5 + 0.5 * (2.0 * h).cos();
        assert!(
            (s.angle_rad - expect).abs() < 1e-14,
            "{} vs {expect}",
            s.angle_rad
        );
        let expect_rate = -0.5 * 2.0 * (2.0 * h).sin();
        assert!((s.rate_rad_s - expect_rate).abs() < 1e-14);
    }

    /// The cycle map against `n` substep steps, for a damped oscillator under a varying
    /// moment: the same state within rounding (both are the same linear recurrence).
    #[test]
    fn cycle_map_equals_the_steps() {
        let zoh = RockingZoh::new(3.0e3, 0.02, 1.5e-7, 1.0 / (20e3 * 256.0));
        for n in [1, 3, 7, 256] {
            let cycle = RockingCycle::new(zoh, n);
            let moments: Vec<Real> = (0..n)
                .map(|j| 1e-3 * (0.37 * j as Real).sin() - 2e-4)
                .collect();
            let start = RockingState {
                angle_rad: 2e-6,
                rate_rad_s: -3e-3,
            };
            let (mut stepped, mut mapped) = (start, start);
            for &m in &moments {
                zoh.step(&mut stepped, m);
            }
            cycle.advance(&mut mapped, &moments);
            let scale_a = stepped.angle_rad.abs().max(1e-12);
            let scale_r = stepped.rate_rad_s.abs().max(1e-9);
            assert!(
                (mapped.angle_rad - stepped.angle_rad).abs() < 1e-12 * scale_a,
                "n {n}: {mapped:?} vs {stepped:?}"
            );
            assert!(
                (mapped.rate_rad_s - stepped.rate_rad_s).abs() < 1e-12 * scale_r,
                "n {n}: {mapped:?} vs {stepped:?}"
            );
        }
    }
}
