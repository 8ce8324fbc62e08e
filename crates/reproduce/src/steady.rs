//! What the paper measured: the steady state of a constant-velocity run apart from its
//! start-up, and the stick→slip rate ω0 (MODEL.md §7).
//!
//! A run is split at a settle point set by its own state:
//!
//! ```text
//! t_settle = max(t_min, T_MIN_S, t_first_onset + STEADY_PERIODS · 2π/ω_ss)
//! ```
//!
//! with `t_min` the experiment's settle time (ramp plus margin), ω_ss the stick→slip rate
//! measured after `max(t_min, T_MIN_S)` and t_first_onset the first stick→slip onset there,
//! so that the start-up transient (integrator wind-up, first breakaway, the overshoot that
//! follows) is over and the record after it holds whole stick-slip periods. Without
//! stick-slip the settle point is `max(t_min, T_MIN_S)`. It is clamped so that at least
//! [`MIN_MEASURED_FRACTION`] of the run is measured.

use resodrive_core::Real;
use resodrive_sim::metrics;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The earliest settle point [s]: 0.25 s, five closed-loop time constants of the softest
/// loop the fit explores and past every start-up the findings showed (DSDF's 0.08–0.2 s).
pub const T_MIN_S: Real = 0.25;

/// Stick-slip periods skipped after the first onset.
pub const STEADY_PERIODS: Real = 5.0;

/// Least fraction of the run kept for the steady state.
pub const MIN_MEASURED_FRACTION: Real = 0.2;

/// Error band of the start-up's settling time [m]: 10 nm, DSDF's target (MODEL.md §7).
pub const SETTLE_BAND_M: Real = 10e-9;

/// The start-up of a run: from rest to its settle point.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StartUp {
    /// Time of the first breakaway: the first sample with |v| ≥ the stick threshold [s]
    /// (`null` if the slider never moved).
    pub first_breakaway_s: Option<Real>,
    /// Largest |error| before the settle point [nm].
    pub peak_error_nm: Real,
    /// The time after which |error| stays within 10 nm to the end of the run [s] (`null` if
    /// it never does).
    pub settled_within_10nm_s: Option<Real>,
}

/// The steady state of a run: everything after its settle point.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Steady {
    /// The settle point [s] (module docs).
    pub from_s: Real,
    /// Largest |error| after it [nm].
    pub max_abs_error_nm: Real,
    /// RMS error after it [nm].
    pub rms_error_nm: Real,
    /// Stick→slip onset rate ×2π after it [rad/s]: the paper's ω0 (`null` without
    /// stick-slip).
    pub stick_slip_rad_s: Option<Real>,
    /// Stick-slip periods measured after the settle point (0 without stick-slip).
    pub periods: Real,
    /// Strongest 5–2000 Hz peak of the servo-cycle mean tip friction after it [rad/s]: the
    /// cross-check of ω0 (eq. 10's force variation), `null` for a constant force.
    pub friction_fundamental_rad_s: Option<Real>,
}

/// The settle point as a sample index (module docs): `velocity_m_s` per servo cycle at
/// `rate_hz`, `min_settle_s` the experiment's own settle time, `threshold_m_s` the stick
/// threshold.
pub fn settle_index(
    velocity_m_s: &[Real],
    rate_hz: Real,
    min_settle_s: Real,
    threshold_m_s: Real,
) -> usize {
    let n = velocity_m_s.len();
    let latest = ((1.0 - MIN_MEASURED_FRACTION) * n as Real).floor() as usize;
    let early = ((min_settle_s.max(T_MIN_S) * rate_hz).round() as usize).min(latest);
    let rest = &velocity_m_s[early..];
    let stuck = |v: Real| v.abs() < threshold_m_s;
    let first_onset = rest
        .windows(2)
        .position(|w| stuck(w[0]) && !stuck(w[1]))
        .map(|i| early + i + 1);
    match (
        first_onset,
        metrics::stick_slip_frequency_rad_s(rest, rate_hz, threshold_m_s),
    ) {
        (Some(first), Some(w)) => {
            let skip = (STEADY_PERIODS * TAU / w * rate_hz).round() as usize;
            (first + skip).clamp(early, latest)
        }
        _ => early,
    }
}

/// The start-up and steady state of one run: `error_m`, `velocity_m_s` and `friction_n`
/// per servo cycle at `rate_hz`, split at `settle`.
pub fn split(
    error_m: &[Real],
    velocity_m_s: &[Real],
    friction_n: &[Real],
    rate_hz: Real,
    settle: usize,
    threshold_m_s: Real,
) -> (StartUp, Steady) {
    let settle = settle.min(error_m.len());
    let after = metrics::following_error(error_m, settle);
    let before = metrics::ErrorStats::of(&error_m[..settle]);
    let first_breakaway_s = velocity_m_s
        .iter()
        .position(|v| v.abs() >= threshold_m_s)
        .map(|i| (i + 1) as Real / rate_hz);
    let last_outside = error_m.iter().rposition(|e| e.abs() > SETTLE_BAND_M);
    let settled_within_10nm_s = match last_outside {
        None => Some(0.0),
        Some(i) if i + 1 < error_m.len() => Some((i + 1) as Real / rate_hz),
        Some(_) => None,
    };
    let v_after = velocity_m_s.get(settle..).unwrap_or(&[]);
    let w = metrics::stick_slip_frequency_rad_s(v_after, rate_hz, threshold_m_s);
    let span_s = v_after.len() as Real / rate_hz;
    let f_after = friction_n.get(settle..).unwrap_or(&[]);
    (
        StartUp {
            first_breakaway_s,
            peak_error_nm: before.max_abs_m * 1e9,
            settled_within_10nm_s,
        },
        Steady {
            from_s: settle as Real / rate_hz,
            max_abs_error_nm: after.max_abs_m * 1e9,
            rms_error_nm: after.rms_m * 1e9,
            stick_slip_rad_s: w,
            periods: w.map_or(0.0, |w| w * span_s / TAU),
            friction_fundamental_rad_s: metrics::dominant_frequency_rad_s(
                f_after,
                rate_hz,
                metrics::DOMINANT_BAND_HZ,
            ),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A velocity record: at rest for `rest_s`, then periodic stick-slip with period
    /// `period_s` (moving for the first half of each period).
    fn stick_slip(rate: Real, total_s: Real, rest_s: Real, period_s: Real) -> Vec<Real> {
        let n = (total_s * rate) as usize;
        (0..n)
            .map(|k| {
                let t = k as Real / rate;
                if t < rest_s || ((t - rest_s) / period_s).fract() >= 0.5 {
                    0.0
                } else {
                    1e-4
                }
            })
            .collect()
    }

    #[test]
    fn the_settle_point_skips_five_periods_after_the_first_onset() {
        let rate = 20_000.0;
        // Onsets at 0.3 s + k·40 ms: the first after 0.25 s is at 0.3 s.
        let v = stick_slip(rate, 2.0, 0.3, 0.04);
        let i = settle_index(&v, rate, 0.06, 1e-8);
        let expected = 0.3 + 5.0 * 0.04;
        assert!(
            (i as Real / rate - expected).abs() < 2.0 / rate,
            "{} s",
            i as Real / rate
        );
    }

    #[test]
    fn without_stick_slip_the_settle_point_is_the_floor() {
        let rate = 20_000.0;
        let v = vec![1e-4; 40_000];
        assert_eq!(settle_index(&v, rate, 0.06, 1e-8), 5000);
        assert_eq!(settle_index(&v, rate, 0.5, 1e-8), 10_000);
        // A short run keeps a fifth of itself.
        assert_eq!(settle_index(&v[..4000], rate, 0.5, 1e-8), 3200);
    }

    #[test]
    fn split_separates_the_start_up_from_the_steady_state() {
        let rate = 1000.0;
        // 30 nm of error until sample 400, then 2 nm; moving from sample 100 on.
        let e: Vec<Real> = (0..1000)
            .map(|k| if k < 400 { 30e-9 } else { 2e-9 })
            .collect();
        let v: Vec<Real> = (0..1000)
            .map(|k| if k < 100 { 0.0 } else { 1e-5 })
            .collect();
        let f = vec![1.0; 1000];
        let (start, steady) = split(&e, &v, &f, rate, 500, 1e-8);
        assert!((start.peak_error_nm - 30.0).abs() < 1e-9);
        assert_eq!(start.first_breakaway_s, Some(0.101));
        assert_eq!(start.settled_within_10nm_s, Some(0.4));
        assert!((steady.max_abs_error_nm - 2.0).abs() < 1e-9);
        assert!((steady.rms_error_nm - 2.0).abs() < 1e-9);
        assert_eq!(steady.from_s, 0.5);
        assert_eq!(steady.stick_slip_rad_s, None);
        assert_eq!(steady.periods, 0.0);
        // An error still outside the band at the end never settled.
        let mut late = e.clone();
        late[999] = 11e-9;
        assert_eq!(
            split(&late, &v, &f, rate, 500, 1e-8)
                .0
                .settled_within_10nm_s,
            None
        );
    }

    #[test]
    fn the_stick_slip_rate_is_counted_on_the_steady_part() {
        let rate = 20_000.0;
        let v = stick_slip(rate, 2.0, 0.3, 0.04);
        let e = vec![0.0; v.len()];
        // The friction force varies at the stick-slip period too.
        let f: Vec<Real> = v.iter().map(|v| if *v > 0.0 { 4.0 } else { 6.0 }).collect();
        let i = settle_index(&v, rate, 0.06, 1e-8);
        let (_, steady) = split(&e, &v, &f, rate, i, 1e-8);
        let w = steady.stick_slip_rad_s.expect("stick-slip");
        assert!((w - TAU / 0.04).abs() < 1e-6 * w, "{w}");
        assert!(
            (steady.periods - 1.5 / 0.04).abs() < 1.5,
            "{}",
            steady.periods
        );
        let wf = steady.friction_fundamental_rad_s.expect("fundamental");
        assert!((wf / w - 1.0).abs() < 0.05, "{wf} against {w}");
    }
}
