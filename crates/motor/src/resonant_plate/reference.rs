//! The plain reference of the lumped contact: one servo cycle as one substep loop, in
//! MODEL.md's order (modes → eq. 2 → slider with friction → rocking), to be read against the
//! paper line by line.
//!
//! It shares nothing with the fast kernel (`lumped.rs`: grid tables, held runs, the cycle's
//! rocking map, lane sums, the kernel table) but the mode resonators stepped substep by
//! substep (`ModeBank::advance`, the recurrence the grid tables replace) and the friction
//! laws' `step`. The `motor_reference` property test holds the fast kernel to it. It calls
//! both laws at every substep and vectorizes nothing: slow, and never used by a run.

use super::{AveragedTangential, ContactKind, NormalLoad, ResonantPlate};
use crate::rocking::RockingState;
use crate::{Contacts, CycleInput, CycleOutput, MotorModel, SubstepProbe};
use resodrive_core::{AxisState, Real, SubstepFrame, Waveform};
use resodrive_friction::ContactInput;
use std::f64::consts::PI;

impl ResonantPlate {
    /// [`crate::MotorModel::integrate_cycle`] computed plainly, substep by substep: the
    /// same model, state and outputs, within rounding (the `motor_reference` test states
    /// the bounds). The tip contact has no fast kernel (its loop is already a substep loop)
    /// and runs it. Panics for a rocking damping ratio ζ ≥ 1 (the closed form below is the
    /// underdamped one; MODEL.md's ζ is 0.01–0.05).
    pub fn integrate_cycle_reference(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        contacts: Contacts<'_>,
        probe: &mut dyn SubstepProbe,
    ) -> CycleOutput {
        let Contacts { drive, guide } = contacts;
        let clock = input.clock;
        if self.contact == ContactKind::Tip || clock.substeps == 0 || !(clock.servo_rate_hz > 0.0) {
            return self.integrate_cycle_with(input, waveform, state, drive, guide, probe);
        }
        if !self.state.ready {
            self.reset(0);
        }
        self.state.held = false; // the fast kernel's held-run flag: not known after this cycle
        let (n, h, t0) = (
            clock.substeps,
            clock.substep_s(),
            clock.cycle_start_s(input.cycle),
        );
        let (m, travel, a) = (input.moving_mass_kg, input.travel, self.direction_asymmetry);
        let press = 2.0 * self.preload_n; // eq. 2: the tip is pressed with 2F_p
        let lever = self.cog_distance_m - 0.5 * self.vibrator_width_m; // eq. 11: d − w/2
        let rocking = ClosedFormRocking::new(self, h);
        // Eq. 1 with the prestress springs' rate: ΔN(θ) = ∓2k_p l_p θ (`RockingNormalLoad`).
        let load_slope = self.rocking_load_slope_n_per_rad();
        let want = probe.wants_substeps();
        let angle_start = self.state.rocking.angle_rad;
        // The modes, read at the substep midpoints t0 + (j + ½)h (forces held over a substep).
        let period = clock.servo_period_s();
        let modes = &mut self.state.modes;
        modes.begin_cycle(waveform, &self.modes, t0, h, period, 0.5 * h);
        // The drive law sees the guide friction of the last substep (0 at a cycle start).
        let mut guide_last = 0.0;
        let (mut sum_push, mut sum_normal, mut sum_friction, mut sum_guide) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..n {
            // The springs press with 2F_p + ΔN(θ), θ the rocking at the substep's start.
            let press = if load_slope != 0.0 {
                press + load_slope * self.state.rocking.angle_rad
            } else {
                press
            };
            // 1. Modes: w_x of electrode A's tones, of electrode B's, and w_y (MODEL.md §2);
            // 2. eq. 2 in the stage's reading: F_acx = s·max(0, w_x), N = max(0, 2F_p − F_acy).
            let averaged = self.normal_load == NormalLoad::Averaged;
            let (f_acx, normal) =
                if averaged && self.averaged_tangential == AveragedTangential::Dither {
                    // The tangential motion X's carrier mean over the push window of the normal
                    // motion Y, Re(X Ȳ)/(π|Y|) (none without normal motion), and the load's.
                    let (projection, ey) = modes.lumped_window();
                    let push = if ey > 0.0 { projection / ey / PI } else { 0.0 };
                    (push, (press - ey / PI).max(0.0))
                } else if averaged {
                    // Carrier means of the rectified push and load: envelope E/π.
                    let (ea, eb, ey) = modes.lumped_envelopes();
                    ((ea - eb) / PI, (press - ey / PI).max(0.0))
                } else {
                    let (wa, wb, wy) = modes.lumped();
                    match self.normal_load {
                        NormalLoad::Signed => (wa - wb, (press - wy).max(0.0)),
                        NormalLoad::Gated if wy < 0.0 => (0.0, 0.0), // tip lifted off
                        _ => (wa.max(0.0) - wb.max(0.0), (press - wy.max(0.0)).max(0.0)),
                    }
                };
            modes.advance();
            // 3. Slider with friction, eq. 6: m ẍ = F_acx + F_ext − F_f(ẋ, N) − F_guide.
            let (x, v) = (state.position_m, state.velocity_m_s);
            let applied = f_acx + input.external_force_n;
            // Friction levels ×(1 + T(x) + S(x))⁺ (texture, scatter) ×(1 ± a) by the direction
            // of motion, or of the push at rest (MODEL.md §2, friction that is not one number).
            let dir = if v != 0.0 { v } else { applied };
            let asym = if dir > 0.0 {
                1.0 + a
            } else if dir < 0.0 {
                1.0 - a
            } else {
                1.0
            };
            let level = (1.0 + self.state.texture.variation(x)).max(0.0) * asym;
            // Each contact's law sees the force the other leaves (stick is decided per contact).
            let tip = drive.step(&ContactInput {
                velocity_m_s: v,
                normal_load_n: normal * level,
                applied_force_n: applied - guide_last,
                mass_kg: m,
                dt_s: h,
            });
            let (f_f, tip_stuck) = (tip.friction_force_n, tip.stuck);
            let bearing = guide.step(&ContactInput {
                velocity_m_s: v,
                normal_load_n: input.guide_normal_load_n,
                applied_force_n: applied - f_f,
                mass_kg: m,
                dt_s: h,
            });
            let f_g = bearing.friction_force_n;
            guide_last = f_g;
            let mut v_new = if tip_stuck || bearing.stuck {
                0.0 // a law that sticks holds the slider
            } else {
                v + (applied - f_f - f_g) * h / m
            };
            let mut x_new = x + 0.5 * (v + v_new) * h; // trapezoid: exact at constant ẍ
            if x_new > travel.max_m {
                (x_new, v_new) = (travel.max_m, v_new.min(0.0)); // hard stop, plastic
            } else if x_new < travel.min_m {
                (x_new, v_new) = (travel.min_m, v_new.max(0.0));
            }
            (state.position_m, state.velocity_m_s) = (x_new, v_new);
            // 4. Rocking, eqs. 11–16: the net tip force F_acx − F_f at the lever d − w/2.
            rocking.step(&mut self.state.rocking, (f_acx - f_f) * lever);
            sum_push += f_acx;
            sum_normal += normal;
            sum_friction += f_f;
            sum_guide += f_g;
            if want {
                probe.substep(&SubstepFrame {
                    t_s: t0 + (j + 1) as Real * h,
                    position_m: x_new,
                    velocity_m_s: v_new,
                    acceleration_m_s2: (v_new - v) / h,
                    drive_force_n: f_acx,
                    normal_load_n: normal,
                    friction_n: f_f,
                    guide_friction_n: f_g,
                    channels: ResonantPlate::substep_channels(self.state.rocking.angle_rad),
                });
            }
        }
        let (nr, angle_end) = (n as Real, self.state.rocking.angle_rad);
        CycleOutput {
            drive_force_n: sum_push / nr,
            normal_load_n: sum_normal / nr,
            friction_n: sum_friction / nr,
            guide_friction_n: sum_guide / nr,
            reaction_force_n: -(sum_push - sum_friction) / nr,
            // The cycle mean of the vibrator tip velocity θ̇·l/2 (§3) is Δθ/T·l/2.
            channels: ResonantPlate::cycle_channels(
                angle_end,
                (angle_end - angle_start) / period * (0.5 * self.vibrator_length_m),
            ),
            substeps: n,
        }
    }
}

/// Eq. 11, `I_IC θ̈ + c θ̇ + k_θ θ = M` with `c = 2ζ√(k_θ I_IC)`, over one substep `h` of a
/// held moment M, in closed form (underdamped, ζ < 1). With ω_n = √(k_θ/I_IC) (eq. 12),
/// ω_d = ω_n√(1 − ζ²), `e = exp(−ζω_n h)` and the deviation `u = θ − M/k_θ` from the static
/// angle:
///
/// ```text
/// u(h) = e [(cos ω_d h + ζω_n/ω_d sin ω_d h) u(0) + (sin ω_d h / ω_d) u̇(0)]
/// u̇(h) = e [(−ω_n²/ω_d sin ω_d h) u(0) + (cos ω_d h − ζω_n/ω_d sin ω_d h) u̇(0)]
/// ```
struct ClosedFormRocking {
    /// The 2×2 map of `(u, u̇)` over one substep.
    map: [[Real; 2]; 2],
    /// k_θ [N m/rad].
    stiffness: Real,
}

impl ClosedFormRocking {
    fn new(plate: &ResonantPlate, h: Real) -> Self {
        let zeta = plate.rocking_damping_ratio;
        assert!(
            zeta < 1.0,
            "the reference rocking is the underdamped closed form (ζ < 1)"
        );
        let stiffness = 2.0
            * (plate.side_spring_force_n * plate.side_spring_lever_m
                + plate.preload_n * plate.preload_lever_m); // eq. 11: k_θ = 2(F_s l_s + F_p l_p)
        let (l, w, d, m_v) = (
            plate.vibrator_length_m,
            plate.vibrator_width_m,
            plate.cog_distance_m,
            plate.vibrator_mass_kg,
        );
        let inertia = m_v * (l * l + w * w) / 12.0 + m_v * d * d; // I_IC of the plate (MODEL.md §3)
        let omega_n = (stiffness / inertia).sqrt(); // eq. 12
        let omega_d = omega_n * (1.0 - zeta * zeta).sqrt();
        let (s, c) = (omega_d * h).sin_cos();
        let e = (-zeta * omega_n * h).exp();
        let k = zeta * omega_n / omega_d;
        Self {
            map: [
                [e * (c + k * s), e * s / omega_d],
                [-e * omega_n * omega_n / omega_d * s, e * (c - k * s)],
            ],
            stiffness,
        }
    }

    fn step(&self, rocking: &mut RockingState, moment_n_m: Real) {
        let rest = moment_n_m / self.stiffness;
        let (u, du) = (rocking.angle_rad - rest, rocking.rate_rad_s);
        rocking.angle_rad = self.map[0][0] * u + self.map[0][1] * du + rest;
        rocking.rate_rad_s = self.map[1][0] * u + self.map[1][1] * du;
    }
}
