//! Helpers shared by the laws: signs, the sliding steady state, the coefficient accessors,
//! the Stribeck decay, the exact exponential relaxation and the Karnopp stick logic.

use crate::{ContactInput, ContactOutput};
use resodrive_core::{ParamError, Real};

/// Sign with `sgn(0) = 0` (unlike `f64::signum`, which gives ±1 at ±0).
#[inline(always)]
pub(crate) fn sgn(v: Real) -> Real {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The steady-state force [N] of a law that slides at velocity `velocity_m_s` [m/s] with
/// the level `level(|v|)` [N] and the viscous coefficient `sigma2_n_s_per_m` [N s/m]:
/// `sgn(v)·level(|v|) + σ2 v`; 0 without a positive normal load `normal_load_n` [N].
#[inline]
pub(crate) fn sliding_steady_state(
    velocity_m_s: Real,
    normal_load_n: Real,
    sigma2_n_s_per_m: Real,
    level: impl FnOnce(Real) -> Real,
) -> Real {
    if !(normal_load_n > 0.0) {
        return 0.0;
    }
    sgn(velocity_m_s) * level(velocity_m_s.abs()) + sigma2_n_s_per_m * velocity_m_s
}

/// [`FrictionLaw::mu_static`](crate::FrictionLaw::mu_static) and
/// [`FrictionLaw::mu_dynamic`](crate::FrictionLaw::mu_dynamic) of a law that keeps them in
/// fields of those names (`coefficient_accessors!()`), or in those of a parameter field
/// (`coefficient_accessors!(params)`).
macro_rules! coefficient_accessors {
    ($($field:ident)?) => {
        fn mu_static(&self) -> Real {
            self$(.$field)?.mu_static
        }

        fn mu_dynamic(&self) -> Real {
            self$(.$field)?.mu_dynamic
        }
    };
}
pub(crate) use coefficient_accessors;

/// [`FrictionLaw::reset`](crate::FrictionLaw::reset),
/// [`FrictionLaw::state`](crate::FrictionLaw::state) (1 stuck, 0 sliding) and
/// [`FrictionLaw::holding_capacity_n`](crate::FrictionLaw::holding_capacity_n) of a law that
/// steps with [`karnopp_step`] and keeps `stuck: bool` and `mu_static` in fields.
macro_rules! karnopp_state {
    () => {
        fn reset(&mut self) {
            self.stuck = false;
        }

        fn state(&self) -> Real {
            if self.stuck { 1.0 } else { 0.0 }
        }

        // Karnopp at rest (`karnopp_step`): held while |applied| ≤ μs N, friction = applied,
        // and the only state, `stuck`, is already true after one held step.
        #[inline(always)]
        fn holding_capacity_n(&self, normal_load_n: Real) -> Option<Real> {
            (normal_load_n > 0.0).then_some(self.mu_static * normal_load_n)
        }
    };
}
pub(crate) use karnopp_state;

/// The Stribeck level `g(|v|) = F_c + (F_s − F_c)·exp(−(|v|/v_s)^δ)` [N] (no viscous part)
/// of a law whose `$law` holds `mu_static`, `mu_dynamic`, `stribeck_velocity_m_s` and
/// `stribeck_exponent`, at speed `$speed` [m/s] and normal load `$load` [N]
/// (`F_s = μs N`, `F_c = μd N`).
macro_rules! stribeck_level {
    ($law:expr, $speed:expr, $load:expr) => {{
        let law = &$law;
        let f_coulomb = law.mu_dynamic * $load;
        let f_static = law.mu_static * $load;
        f_coulomb
            + (f_static - f_coulomb)
                * stribeck_decay($speed, law.stribeck_velocity_m_s, law.stribeck_exponent)
    }};
}
pub(crate) use stribeck_level;

/// Below this argument [`exp_neg`] and [`exp_relax`] take `e^{−x}` and `e^{−x} − 1` from
/// their Taylor polynomials instead of libm (docs/performance.md): 2⁻¹³ ≈ 1.2e-4, where the first term
/// left out is below 2⁻⁵⁵ of the value (under a tenth of an ulp), so the result stays within
/// 2 ulp of libm's (`small_argument_exponentials_match_libm` test). A libm call is ~40
/// cycles on the servo step's critical path (velocity → friction → velocity); slow sliding
/// (|v| ≪ v_s) and the bristle relaxation of one substep (σ0|v|h/g ≪ 1) live down here.
pub(crate) const SMALL_ARGUMENT: Real = 1.0 / 8192.0;

/// Upper end of [`exp_neg`]'s second polynomial: 2⁻⁶.
pub(crate) const MEDIUM_ARGUMENT: Real = 1.0 / 64.0;

/// `e^{−x}` for `x ≥ 0` (0 where it underflows), through its cubic Taylor polynomial below
/// [`SMALL_ARGUMENT`] (Estrin's form `(1 − x) + x²(1/2 − x/6)`: two dependent levels
/// instead of Horner's three).
///
/// Up to [`MEDIUM_ARGUMENT`] a degree-8 Taylor polynomial (Estrin, three levels; the first
/// term left out, x⁹/9!, is under 2⁻⁶³ there): sliding at a few v_s/10 in a Stribeck law
/// otherwise pays a libm call on the velocity chain of every substep.
#[inline(always)]
pub(crate) fn exp_neg(x: Real) -> Real {
    if x < SMALL_ARGUMENT {
        (1.0 - x) + (x * x) * (0.5 - x * (1.0 / 6.0))
    } else if x < MEDIUM_ARGUMENT {
        let x2 = x * x;
        let x4 = x2 * x2;
        let low = ((1.0 - x) + x2 * (0.5 - x * (1.0 / 6.0)))
            + x4 * ((1.0 / 24.0 - x * (1.0 / 120.0)) + x2 * (1.0 / 720.0 - x * (1.0 / 5040.0)));
        low + (x4 * x4) * (1.0 / 40320.0)
    } else if x > 745.2 {
        0.0
    } else {
        (-x).exp()
    }
}

/// `φ(a) = (1 − e^{−a})/a` for `0 ≤ a <` [`SMALL_ARGUMENT`], from its Taylor polynomial
/// `1 − a/2 + a²/6 − a³/24` (the first term left out, a⁴/120, is under 2⁻⁵⁹).
#[inline(always)]
pub(crate) fn relax_phi_small(a: Real) -> Real {
    (1.0 - 0.5 * a) + (a * a) * (1.0 / 6.0 - a * (1.0 / 24.0))
}

/// `ψ(a) = (1 − φ(a))/a`, the weight of the target in the step mean over `a`, for
/// `0 ≤ a <` [`SMALL_ARGUMENT`]: `1/2 − a/6 + a²/24 − a³/120`.
#[inline(always)]
pub(crate) fn relax_psi_small(a: Real) -> Real {
    (0.5 - a * (1.0 / 6.0)) + (a * a) * (1.0 / 24.0 - a * (1.0 / 120.0))
}

/// `e^{−a} − 1` for `a ≥ 0`: `−a·φ(a)` below [`SMALL_ARGUMENT`] ([`relax_phi_small`]).
#[inline(always)]
pub(crate) fn exp_m1_neg(a: Real) -> Real {
    if a < SMALL_ARGUMENT {
        -a * relax_phi_small(a)
    } else {
        (-a).exp_m1()
    }
}

/// Stribeck decay `exp(−(|v|/v_s)^δ)` ∈ (0, 1] for `speed = |v|`.
///
/// `δ = 2` (the usual Gaussian shape) and `δ = 1` avoid `powf`; the exponential is skipped
/// where it underflows to exactly 0 anyway, and is a polynomial for `|v| ≪ v_s`
/// ([`exp_neg`]).
#[inline(always)]
pub(crate) fn stribeck_decay(speed: Real, stribeck_velocity: Real, exponent: Real) -> Real {
    // A reciprocal the caller's loop hoists (within an ulp of the division).
    let r = speed * (1.0 / stribeck_velocity);
    let x = if exponent == 2.0 {
        r * r
    } else if exponent == 1.0 {
        r
    } else {
        r.powf(exponent)
    };
    exp_neg(x)
}

/// Exact solution of `ẋ = λ (target − x)` over a step with `a = λ h ≥ 0`:
/// returns `(x at the end, mean of x over the step)`.
///
/// Written as `x + (target − x)·(…)` so that small `a` loses no digits; `a = ∞` gives the
/// target for both.
#[inline(always)]
pub(crate) fn exp_relax(x: Real, target: Real, a: Real) -> (Real, Real) {
    let (to_end, to_mean) = exp_relax_increments(x, target, a);
    (x + to_end, x + to_mean)
}

/// [`exp_relax`]'s increments `(x_end − x, x_mean − x)`, each a product of `target − x`
/// and a weight, so a rate `(x_end − x)/h` does not round at `ulp(x)` (at h ≈ 0.2 µs and
/// σ1 = 3.5e3 N s/m that rounding alone is 2e-13 N a substep for x ≈ 0.1 µm).
#[inline(always)]
pub(crate) fn exp_relax_increments(x: Real, target: Real, a: Real) -> (Real, Real) {
    if !(a > 0.0) {
        return (0.0, 0.0);
    }
    // e^{−a} − 1 ∈ [−1, 0)
    let em1 = exp_m1_neg(a);
    let gap = target - x;
    (-(gap * em1), gap * relax_mean_weight(a, em1))
}

/// `1 − (1 − e^{−a})/a = a ψ(a)`, the weight of the target in the step mean over `a ≥ 0`
/// (`em1 = e^{−a} − 1`, used from `a = 1` on).
///
/// `1 + em1/a` cancels for small `a`: it is ≈ `a/2` from a difference of two numbers near
/// 1, so its relative error is ≈ 4e-16/a (1e-12 at a = 2⁻¹³, 128 ulp at 2⁻⁶). Below 1 the
/// weight comes from ψ's series instead: the cubic [`relax_psi_small`] below
/// [`SMALL_ARGUMENT`], [`RELAX_PSI`] to a¹⁶ up to 1 (the first term left out, a¹⁷/19!, is
/// under 8.3e-18, a seventh of an ulp of ψ(1) = 1/e). From 1 on the difference loses at
/// most 2 bits. Within 2 ulp of a 40-term reference below 1
/// (`relax_mean_weight_has_no_cancellation`).
#[inline(always)]
pub(crate) fn relax_mean_weight(a: Real, em1: Real) -> Real {
    if a < SMALL_ARGUMENT {
        a * relax_psi_small(a)
    } else if a < 1.0 {
        let mut psi = RELAX_PSI[16];
        for c in RELAX_PSI[..16].iter().rev() {
            psi = psi.mul_add(a, *c);
        }
        a * psi
    } else {
        1.0 + em1 / a
    }
}

/// `ψ(a) = Σ (−a)^k/(k + 2)!`: the coefficients `(−1)^k/(k + 2)!` for k = 0..16 (each
/// factorial exact in a double up to 18!, the quotient rounded once).
const RELAX_PSI: [Real; 17] = {
    let mut c = [0.0; 17];
    let mut factorial = 2.0;
    let mut k = 0;
    while k < 17 {
        c[k] = if k % 2 == 0 { 1.0 } else { -1.0 } / factorial;
        factorial *= (k + 3) as Real;
        k += 1;
    }
    c
};

/// Limits `|x| ≤ bound` without panicking on NaN (unlike `f64::clamp`).
#[inline(always)]
pub(crate) fn limit(x: Real, bound: Real) -> Real {
    // The usual case (within the bound) first: one comparison on the substep path.
    if x.abs() <= bound {
        x
    } else if x > bound {
        bound
    } else if x < -bound {
        -bound
    } else {
        x
    }
}

/// One step of the Karnopp stick logic shared by `coulomb` and `stribeck`, with
/// `f_static = μs N` (`mu_static`) and `breakaway_n` = `mu_breakaway`·N, the sliding curve
/// at `0⁺` (`F_c` for Coulomb, `F_s` for Stribeck).
///
/// * `N ≤ 0` (lifted off, or NaN): no friction at all, the viscous term included.
/// * `v = 0`: stuck while `|F_applied| ≤ f_static` (the friction balances the applied force);
///   otherwise the body breaks away in the direction of the applied force against
///   `breakaway_n`.
/// * `v ≠ 0`: sliding friction `sliding(v, N)`. If the velocity would reach zero or change sign
///   within the step, the zero crossing is located (at `τ·dt`, from the sliding force):
///   - `|F_applied| ≤ f_static`: the contact sticks there, `stuck = true`, with the force
///     that brings the body to exactly `v⁺ = 0` (`F_f = F_applied + m v/dt`);
///   - otherwise the friction cannot hold it: the body passes through rest and slides the
///     other way, and the returned force is the step mean `τ·F(v) + (1 − τ)·breakaway`, each
///     part opposing the motion it acts on.
///
///   So stick means `v = 0` exactly (no velocity band) and nothing chatters: a reversal
///   needs an applied force beyond the static level.
#[inline(always)]
pub(crate) fn karnopp_step(
    input: &ContactInput,
    mu_static: Real,
    mu_breakaway: Real,
    sliding: impl FnOnce(Real, Real) -> Real,
) -> ContactOutput {
    let n = input.normal_load_n;
    if !(n > 0.0) {
        return ContactOutput::default();
    }
    let f_static = mu_static * n;
    let breakaway_n = mu_breakaway * n;
    let v = input.velocity_m_s;
    let applied = input.applied_force_n;
    if v == 0.0 {
        if applied.abs() <= f_static {
            return ContactOutput {
                friction_force_n: applied,
                stuck: true,
            };
        }
        return ContactOutput::unstuck(breakaway_n.copysign(applied));
    }
    let friction = sliding(v, n);
    // `dt/m` is a constant of the run: one division the compiler hoists out of a substep loop
    // (the slider's own update is written the same way, so the two share it).
    let v_next = v + (applied - friction) * (input.dt_s / input.mass_kg);
    // Not strictly the same direction (v ≠ 0 here): at rest or across zero. A product that
    // underflows (|v|·|v_next| < 1e-308, speeds below 1e-154 m/s) counts as reaching rest.
    if !(v_next * v > 0.0) {
        if applied.abs() <= f_static {
            return ContactOutput {
                friction_force_n: applied + input.mass_kg * v / input.dt_s,
                stuck: true,
            };
        }
        // Fraction of the step before the zero crossing; (friction − applied) has the sign of
        // v and |·| ≥ m|v|/dt here, so τ ∈ (0, 1].
        let tau = (v * input.mass_kg / ((friction - applied) * input.dt_s)).clamp(0.0, 1.0);
        return ContactOutput::unstuck(
            tau * friction + (1.0 - tau) * breakaway_n.copysign(applied),
        );
    }
    ContactOutput::unstuck(friction)
}

/// Checks the common keys `mu_static`, `mu_dynamic`, `sigma2_n_s_per_m` and `μs ≥ μd`.
pub(crate) fn validate_common(
    mu_static: Real,
    mu_dynamic: Real,
    sigma2: Real,
) -> Result<(), ParamError> {
    ParamError::non_negative("mu_static", mu_static)?;
    ParamError::non_negative("mu_dynamic", mu_dynamic)?;
    ParamError::non_negative("sigma2_n_s_per_m", sigma2)?;
    if mu_static < mu_dynamic {
        return Err(ParamError::new(
            "mu_static",
            format!(
                "must be ≥ mu_dynamic ({mu_dynamic}): the breakaway level cannot sit below the sliding level, got {mu_static}"
            ),
        ));
    }
    Ok(())
}

/// Checks the Stribeck keys `stribeck_velocity_m_s` (> 0) and `stribeck_exponent` (> 0).
pub(crate) fn validate_stribeck(stribeck_velocity: Real, exponent: Real) -> Result<(), ParamError> {
    ParamError::positive("stribeck_velocity_m_s", stribeck_velocity)?;
    ParamError::in_range("stribeck_exponent", exponent, 1e-3, 100.0)
}

/// Default Stribeck exponent δ = 2 (Canudas de Wit et al. 1995, the Gaussian shape of g(v)).
pub(crate) fn default_stribeck_exponent() -> Real {
    2.0
}

/// What the laws' unit tests share: a fixed pseudo-random sample and an ulp distance.
#[cfg(test)]
pub(crate) mod testing {
    use resodrive_core::Real;

    /// A fixed xorshift sample in [0, 1).
    pub(crate) fn uniform(seed: &mut u64) -> Real {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as Real / (1u64 << 53) as Real
    }

    /// Distance of `a` from `b` in units of the spacing of doubles at `b`.
    pub(crate) fn ulps(a: Real, b: Real) -> Real {
        let spacing = Real::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / spacing
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{ulps, uniform};
    use super::*;

    /// The Taylor branches of `exp_neg` and `exp_m1_neg` against libm over their whole range
    /// (a fixed pseudo-random sample, log-uniform from 1e-30 to 2⁻¹³, and the edges).
    #[test]
    fn small_argument_exponentials_match_libm() {
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || uniform(&mut seed);
        let (mut worst_exp, mut worst_m1): (Real, Real) = (0.0, 0.0);
        let top = SMALL_ARGUMENT.log10();
        let mut xs: Vec<Real> = (0..1_000_000)
            .map(|_| 10.0_f64.powf(-30.0 + (top + 30.0) * next()))
            .collect();
        xs.extend([0.0, 1e-300, Real::from_bits(SMALL_ARGUMENT.to_bits() - 1)]);
        for x in xs {
            assert!(x < SMALL_ARGUMENT);
            worst_exp = worst_exp.max(ulps(exp_neg(x), (-x).exp()));
            worst_m1 = worst_m1.max(ulps(exp_m1_neg(x), (-x).exp_m1()));
        }
        // The second polynomial, [2⁻¹³, 2⁻⁶).
        let mut worst_medium: Real = 0.0;
        let (lo, hi) = (SMALL_ARGUMENT.log10(), MEDIUM_ARGUMENT.log10());
        for _ in 0..1_000_000 {
            let x = 10.0_f64.powf(lo + (hi - lo) * next());
            if x < MEDIUM_ARGUMENT {
                worst_medium = worst_medium.max(ulps(exp_neg(x), (-x).exp()));
            }
        }
        assert!(worst_medium <= 2.0, "e^-x below 2^-6: {worst_medium} ulp");
        assert_eq!(exp_neg(MEDIUM_ARGUMENT), (-MEDIUM_ARGUMENT).exp());
        assert!(worst_exp <= 2.0, "e^-x: {worst_exp} ulp");
        assert!(worst_m1 <= 2.0, "e^-x - 1: {worst_m1} ulp");
        // Continuity at the switch: both sides within 2 ulp of each other's formula.
        let edge = SMALL_ARGUMENT;
        assert_eq!(exp_neg(edge), (-edge).exp());
        assert!(ulps(exp_neg(Real::from_bits(edge.to_bits() - 1)), (-edge).exp()) <= 2.0);
        assert_eq!(exp_m1_neg(0.0), 0.0);
    }

    /// The step mean's weight `1 − (1 − e^{−a})/a` over [2⁻¹³, 4), log-uniform, against
    /// ψ's series to 40 terms, compensated, below 1 (its truncation under 1e-48 there),
    /// and against the direct formula from libm where that is accurate (a ≥ 1/2: the series'
    /// identity checked independently of any series). As measured: 1 ulp from the reference
    /// (to a¹³ only: 813), 5 from libm; the direct formula below 2⁻⁶ is off by up to 11 530
    /// ulp, what the series is there for.
    #[test]
    fn relax_mean_weight_has_no_cancellation() {
        let reference = |a: Real| {
            let mut terms = [0.0; 40];
            let mut term = 0.5; // a⁰/2!
            for (k, t) in terms.iter_mut().enumerate() {
                *t = term;
                term *= -a / (k + 3) as Real;
            }
            // Neumaier's compensated sum, then a·(sum + compensation) with one rounding.
            let (mut sum, mut carry) = (0.0, 0.0);
            for t in terms.iter().rev() {
                let next = sum + t;
                carry += if Real::abs(sum) >= t.abs() {
                    (sum - next) + t
                } else {
                    (t - next) + sum
                };
                sum = next;
            }
            a.mul_add(sum, a * carry)
        };
        let direct = |a: Real| 1.0 + (-a).exp_m1() / a;
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let (lo, hi) = (SMALL_ARGUMENT.log2(), 2.0);
        let (mut worst_series, mut worst_libm, mut worst_direct): (Real, Real, Real) =
            (0.0, 0.0, 0.0);
        for _ in 0..200_000 {
            let a = 2.0_f64.powf(lo + (hi - lo) * uniform(&mut seed));
            let got = relax_mean_weight(a, (-a).exp_m1());
            if a < 1.0 {
                worst_series = worst_series.max(ulps(got, reference(a)));
            }
            if a >= 0.5 {
                worst_libm = worst_libm.max(ulps(got, direct(a)));
            }
            if a < MEDIUM_ARGUMENT {
                worst_direct = worst_direct.max(ulps(direct(a), reference(a)));
            }
        }
        assert!(worst_series <= 2.0, "series: {worst_series} ulp");
        assert!(worst_libm <= 8.0, "against libm from 1/2: {worst_libm} ulp");
        assert!(
            worst_direct > 100.0,
            "the direct formula: {worst_direct} ulp"
        );
        // Both sides of each switch agree.
        for edge in [SMALL_ARGUMENT, 1.0] {
            let below = Real::from_bits(edge.to_bits() - 1);
            let (w0, w1) = (
                relax_mean_weight(below, (-below).exp_m1()),
                relax_mean_weight(edge, (-edge).exp_m1()),
            );
            assert!(ulps(w0, w1) <= 4.0, "at {edge}: {w0} against {w1}");
        }
        assert_eq!(relax_mean_weight(0.0, 0.0), 0.0);
    }
}
