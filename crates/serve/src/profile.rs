//! The motion profile of one axis: an online trapezoidal generator, advanced once per servo
//! cycle, that can be given a new target (or told to stop) at any cycle.
//!
//! From rest it is the trapezoid of [`resodrive_sim::trajectory::Trajectory::PointToPoint`]
//! sampled at the servo clock: accelerate at `a`, cruise at `v_max`, brake at `d` so as to
//! stop on the target. Each cycle the velocity moves towards the largest velocity from
//! which the distance left after the cycle can still be braked (≈ √(2 d |e|), exactly
//! so for the trapezoidal rule the position integrates with), changing by at most `a T`
//! (speeding up) or `d T` (slowing down). When the target is within one cycle's braking
//! the profile lands on it exactly and stops. A target behind a moving axis is reached by
//! braking first.
//!
//! Units: the axis' joint units (m or rad) and seconds.

use resodrive_core::{Real, Setpoint};

/// One axis' profile state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    position: Real,
    velocity: Real,
    acceleration: Real,
    target: Real,
    active: bool,
}

/// The limits of a move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Cruise velocity [joint units/s], > 0 (`VEL`).
    pub velocity: Real,
    /// Acceleration [joint units/s²], > 0.
    pub acceleration: Real,
    /// Deceleration [joint units/s²], > 0.
    pub deceleration: Real,
}

impl Profile {
    /// At rest at `position`.
    pub fn at_rest(position: Real) -> Self {
        Self {
            position,
            velocity: 0.0,
            acceleration: 0.0,
            target: position,
            active: false,
        }
    }

    /// The setpoint for the coming servo cycle.
    pub fn setpoint(&self) -> Setpoint {
        Setpoint {
            position_m: self.position,
            velocity_m_s: self.velocity,
            acceleration_m_s2: self.acceleration,
        }
    }

    /// Where the profile is heading.
    pub fn target(&self) -> Real {
        self.target
    }

    /// Whether the profile is still moving towards its target.
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Heads for `target` from wherever the profile is now (moving or not).
    pub fn move_to(&mut self, target: Real) {
        self.target = target;
        self.active = self.position != target || self.velocity != 0.0;
    }

    /// Stops at once where the command is (`STP`, 0x18, servo off): velocity 0.
    pub fn stop_abruptly(&mut self) {
        self.velocity = 0.0;
        self.acceleration = 0.0;
        self.target = self.position;
        self.active = false;
    }

    /// Brakes at `deceleration` to a stop (`HLT`): the new target is the stopping point.
    pub fn halt(&mut self, deceleration: Real) {
        let v = self.velocity;
        self.target = self.position + v * v.abs() / (2.0 * deceleration);
        self.active = v != 0.0;
        if !self.active {
            self.target = self.position;
        }
    }

    /// Advances by one servo period `dt` [s] under `limits`.
    pub fn step(&mut self, dt: Real, limits: &Limits) {
        if !self.active {
            self.velocity = 0.0;
            self.acceleration = 0.0;
            return;
        }
        let (a, d) = (limits.acceleration, limits.deceleration);
        let v0 = self.velocity;
        let e = self.target - self.position;
        // Work towards the target: distance left E ≥ 0, velocity towards it V0.
        let s = if e >= 0.0 { 1.0 } else { -1.0 };
        let (big_e, big_v0) = (e.abs(), v0 * s);
        // Within this cycle's braking: land on the target and stop.
        if big_v0 <= d * dt && big_e <= 0.5 * big_v0.max(0.0) * dt + 0.5 * d * dt * dt {
            self.acceleration = -v0 / dt;
            self.position = self.target;
            self.velocity = 0.0;
            self.active = false;
            return;
        }
        // The largest V1 after which the rest can still be braked at d: with the
        // trapezoidal rule, E1 = E − (V0 + V1)·dt/2 must hold V1²/(2d), so
        // V1²/(2d) + V1·dt/2 ≤ E − V0·dt/2. On that curve V drops by exactly d·dt a cycle.
        let h = 0.5 * d * dt;
        let room = big_e - 0.5 * big_v0 * dt;
        let reach = (h * h + 2.0 * d * room).max(0.0).sqrt() - h;
        let wanted = limits.velocity.min(reach);
        let rate = if big_v0 >= 0.0 && wanted > big_v0 {
            a
        } else {
            d
        };
        let big_v1 = big_v0 + (wanted - big_v0).clamp(-rate * dt, rate * dt);
        let v1 = big_v1 * s;
        self.acceleration = (v1 - v0) / dt;
        self.position += 0.5 * (v0 + v1) * dt;
        self.velocity = v1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: Real = 5e-5;

    fn run(p: &mut Profile, limits: &Limits, max_cycles: usize) -> Vec<Setpoint> {
        let mut out = Vec::new();
        for _ in 0..max_cycles {
            if !p.is_active() {
                break;
            }
            p.step(DT, limits);
            out.push(p.setpoint());
        }
        out
    }

    fn limits(v: Real, a: Real) -> Limits {
        Limits {
            velocity: v,
            acceleration: a,
            deceleration: a,
        }
    }

    #[test]
    fn moves_from_rest_land_on_target_within_limits_without_overshoot() {
        for &(distance, v, a) in &[
            (1e-3, 1e-3, 0.1),   // trapezoid: 1 mm at 1 mm/s
            (1e-5, 2.5e-5, 0.1), // 10 µm at 0.025 mm/s
            (-2e-4, 1e-2, 0.1),  // triangular (v²/a = 1 mm > 0.2 mm), backwards
            (3e-9, 1e-3, 0.1),   // a few nm
            (0.0125, 0.1, 1.0),  // half the U-781 travel, fast
        ] {
            let mut p = Profile::at_rest(0.0);
            p.move_to(distance);
            let lim = limits(v, a);
            let path = run(&mut p, &lim, 10_000_000);
            assert!(!p.is_active(), "{distance}: did not finish");
            assert_eq!(p.setpoint().position_m, distance);
            assert_eq!(p.setpoint().velocity_m_s, 0.0);
            let mut last = 0.0;
            for s in &path {
                assert!(
                    s.velocity_m_s.abs() <= v * (1.0 + 1e-12),
                    "{distance}: {s:?}"
                );
                assert!(
                    s.acceleration_m_s2.abs() <= a * (1.0 + 1e-9),
                    "{distance}: {s:?}"
                );
                assert!(
                    s.velocity_m_s * distance >= 0.0,
                    "{distance}: reverses: {s:?}"
                );
                let progress = s.position_m * distance.signum();
                assert!(
                    progress >= last - 1e-12 * distance.abs(),
                    "{distance}: goes back: {s:?} after {last}"
                );
                assert!(
                    progress <= distance.abs() * (1.0 + 1e-12),
                    "{distance}: overshoots"
                );
                last = progress;
            }
            // Duration close to the analytic trapezoid's (a few cycles of discretisation).
            let d = distance.abs();
            let analytic = if v * v >= d * a {
                2.0 * (d / a).sqrt()
            } else {
                d / v + v / a
            };
            let took = path.len() as Real * DT;
            assert!(
                (took - analytic).abs() <= 4.0 * DT + 0.01 * analytic,
                "{distance}: {took} s against {analytic} s"
            );
        }
    }

    #[test]
    fn cruise_is_exactly_at_the_velocity_limit() {
        let mut p = Profile::at_rest(0.0);
        p.move_to(1e-5);
        let path = run(&mut p, &limits(2.5e-5, 0.1), 1_000_000);
        let cruising = path.iter().filter(|s| s.velocity_m_s == 2.5e-5).count();
        // 0.4 s at 20 kHz minus the ramps (0.25 ms each).
        assert!(cruising > 7900, "{cruising}");
    }

    #[test]
    fn a_new_target_behind_a_moving_axis_brakes_first_then_lands() {
        let mut p = Profile::at_rest(0.0);
        p.move_to(1e-3);
        let lim = limits(1e-3, 0.1);
        for _ in 0..4000 {
            p.step(DT, &lim);
        }
        assert!(p.setpoint().velocity_m_s > 0.9e-3);
        p.move_to(-1e-4);
        let path = run(&mut p, &lim, 1_000_000);
        assert!(
            path.iter()
                .all(|s| s.acceleration_m_s2.abs() <= 0.1 * (1.0 + 1e-9))
        );
        assert_eq!(p.setpoint().position_m, -1e-4);
    }

    #[test]
    fn halt_brakes_to_the_stopping_point_and_stop_is_immediate() {
        let mut p = Profile::at_rest(0.0);
        p.move_to(1.0);
        let lim = limits(1e-3, 0.1);
        for _ in 0..4000 {
            p.step(DT, &lim);
        }
        let (x, v) = (p.setpoint().position_m, p.setpoint().velocity_m_s);
        p.halt(0.1);
        let path = run(&mut p, &lim, 1_000_000);
        let stop = p.setpoint().position_m;
        assert!((stop - (x + v * v / 0.2)).abs() < 1e-9, "{stop}");
        assert!(path.len() as Real * DT <= v / 0.1 + 3.0 * DT);
        p.move_to(1.0);
        p.step(DT, &lim);
        p.stop_abruptly();
        assert!(!p.is_active());
        assert_eq!(p.setpoint().velocity_m_s, 0.0);
        assert_eq!(p.target(), p.setpoint().position_m);
    }
}
