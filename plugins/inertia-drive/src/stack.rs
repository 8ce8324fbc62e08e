//! The `inertia_stack` motor: a piezo stack, a friction element on it, and the slider the
//! element carries by friction.

use resodrive_core::{
    AxisState, Channel, ParamError, Real, ServoClock, Signals, SubstepFrame, Waveform,
};
use resodrive_friction::{ContactInput, FrictionLaw};
use resodrive_motor::{Contacts, Cycle, CycleInput, CycleOutput, Figure, MotorModel};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Fewest substeps per period of the unloaded element resonance f_e the integrator accepts:
/// the element's semi-implicit (symplectic) Euler step then has a phase error of
/// (ω_e h)²/24 ≈ 0.16 % per cycle and is far from its stability limit ω_e h = 2.
pub const MIN_SUBSTEPS_PER_ELEMENT_PERIOD: Real = 32.0;

/// A piezo stack that pushes a friction element, which carries the slider by friction
/// (registered as `type = "inertia_stack"`).
///
/// The stack is a force source with a spring and a damper between the motor housing (on the
/// axis' parent) and the element: at the voltage that gives the stack force `F_p(t)` (the
/// drive's waveform, `w_x` of [`Waveform::mode_forces`]; `F_p / k` is the free stroke),
///
/// ```text
/// m_e ẍ_e = F_p(t) − k x_e − c ẋ_e + F_f            element (x_e: stack extension)
/// m_s ẍ_s = F_ext − F_guide − F_f                    slider (the axis)
/// ```
///
/// `F_f` is the drive-contact friction law acting on the slip velocity `ẋ_s − ẋ_e` under the
/// `preload_n` normal load; it opposes the slider's motion relative to the element and pushes
/// the element the other way. The two bodies are integrated together, with the contact law
/// solved in the relative frame: it sees the reduced mass `μ = m_s m_e/(m_s + m_e)` and the
/// applied force `μ (F_s/m_s − F_e/m_e)` (`F_s`, `F_e`: the non-contact forces on slider and
/// element), so a law that reports `stuck` makes slider and element move as one body
/// exactly. [`resodrive_motor::Slider::step`] does not fit: it assumes the drive contact's
/// counter-surface is at rest, while here it is the moving element.
///
/// The guide law sees the slider's absolute velocity. While the contact is stuck it sees
/// the combined body (mass `m_s + m_e`, applied `F_ext + F_e`), so an axis at rest holds
/// exactly still; while the contact slides it sees the contact force of the previous
/// substep (lagged by one substep h ≈ 0.2 µs; the guide force is small next to the
/// contact's).
///
/// Per substep the element's spring and damper are evaluated at the start of the substep
/// and the stack force at its middle; element velocity and position use semi-implicit Euler,
/// the slider's position the trapezoidal rule as in the shared slider.
///
/// ```toml
/// motor = { type = "inertia_stack", stack_stiffness_n_per_m = 5.0e7, free_stroke_m = 1.5e-6,
///           element_mass_kg = 1.0e-3, stack_damping_ratio = 0.1, preload_n = 2.0 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InertiaStack {
    /// Stack stiffness k [N/m] (PICMA stacks: 20–100 N/µm = 2e7–1e8 N/m).
    pub stack_stiffness_n_per_m: Real,
    /// Blocked force F_b at the rated voltage [N] (give this or `free_stroke_m`; F_b = k S).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocked_force_n: Option<Real>,
    /// Free stroke S at the rated voltage [m] (give this or `blocked_force_n`; typical 1–10 µm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_stroke_m: Option<Real>,
    /// Mass of the friction element and the moving half of the stack m_e [kg] (0.5–5 g).
    pub element_mass_kg: Real,
    /// Damping ratio ζ of the stack with the element alone, `c = 2 ζ sqrt(k m_e)` (0.02–0.3).
    pub stack_damping_ratio: Real,
    /// Normal load at the element–slider contact [N] (spring preload, 1–5 N typical).
    pub preload_n: Real,
    #[serde(skip)]
    state: StackState,
}

/// Internal state of the element and the contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct StackState {
    /// Element position (stack extension from rest) x_e [m].
    element_position_m: Real,
    /// Element velocity [m/s].
    element_velocity_m_s: Real,
    /// Whether the contact ended the last substep stuck (slider and element as one body).
    contact_stuck: bool,
    /// Contact force on the slider at the last substep [N] (−F_f).
    contact_force_n: Real,
}

/// One substep of the stack, richer than a [`SubstepFrame`] (element and contact included).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StackSubstep {
    /// Absolute time at the end of the substep [s].
    pub t_s: Real,
    /// Slider position and velocity at the end of the substep.
    pub slider: AxisState,
    /// Element position x_e [m] at the end of the substep.
    pub element_position_m: Real,
    /// Element velocity [m/s] at the end of the substep.
    pub element_velocity_m_s: Real,
    /// Stack force F_p(t) at the middle of the substep [N]; `F_p / k` is the free stroke.
    pub stack_force_n: Real,
    /// Contact friction F_f [N] (opposes the slider's slip relative to the element).
    pub friction_n: Real,
    /// Guide friction [N].
    pub guide_friction_n: Real,
    /// Whether slider and element were stuck together at the end of the substep.
    pub contact_stuck: bool,
}

impl InertiaStack {
    /// The stack's channels ([`MotorModel::signals`]): the friction element's velocity (slot
    /// 0), its noise signal (the element is what makes an inertia drive audible), and its
    /// position, the stack extension x_e (slot 1).
    pub const SIGNALS: &'static Signals = &Signals {
        channels: &[
            Channel {
                name: "element_velocity_m_s",
                unit: "m/s",
                description: "Friction element velocity, mean over the cycle",
                substep: Some("Friction element velocity at the end of the substep"),
            },
            Channel {
                name: "element_position_m",
                unit: "m",
                description: "Friction element position (stack extension) at the end of the cycle",
                substep: Some(
                    "Friction element position (stack extension) at the end of the substep",
                ),
            },
        ],
        noise: Some(0),
    };

    /// A stack of stiffness `k` [N/m] and free stroke `free_stroke_m` [m] with element mass
    /// [kg], damping ratio and preload [N].
    pub fn new(
        stack_stiffness_n_per_m: Real,
        free_stroke_m: Real,
        element_mass_kg: Real,
        stack_damping_ratio: Real,
        preload_n: Real,
    ) -> Self {
        Self {
            stack_stiffness_n_per_m,
            blocked_force_n: None,
            free_stroke_m: Some(free_stroke_m),
            element_mass_kg,
            stack_damping_ratio,
            preload_n,
            state: StackState::default(),
        }
    }

    /// Free stroke S at the rated voltage [m] (from `free_stroke_m` or `blocked_force_n / k`).
    pub fn free_stroke(&self) -> Real {
        match (self.free_stroke_m, self.blocked_force_n) {
            (Some(s), _) => s,
            (None, Some(f)) => f / self.stack_stiffness_n_per_m,
            (None, None) => 0.0,
        }
    }

    /// Blocked force F_b = k S at the rated voltage [N].
    pub fn blocked_force(&self) -> Real {
        match (self.blocked_force_n, self.free_stroke_m) {
            (Some(f), _) => f,
            (None, Some(s)) => s * self.stack_stiffness_n_per_m,
            (None, None) => 0.0,
        }
    }

    /// Stack damping c = 2 ζ sqrt(k m_e) [N s/m].
    pub fn damping_n_s_per_m(&self) -> Real {
        2.0 * self.stack_damping_ratio
            * (self.stack_stiffness_n_per_m * self.element_mass_kg).sqrt()
    }

    /// Resonance of the stack with the element alone f_e = sqrt(k/m_e)/2π [Hz]
    /// (what the element does while the slider slips).
    pub fn element_resonance_hz(&self) -> Real {
        (self.stack_stiffness_n_per_m / self.element_mass_kg).sqrt() / TAU
    }

    /// Resonance of the stack loaded by element and a stuck slider of `slider_mass_kg`:
    /// f_c = sqrt(k/(m_e + m_s))/2π [Hz].
    pub fn loaded_resonance_hz(&self, slider_mass_kg: Real) -> Real {
        (self.stack_stiffness_n_per_m / (self.element_mass_kg + slider_mass_kg)).sqrt() / TAU
    }

    /// Element position x_e [m] (stack extension from rest).
    pub fn element_position_m(&self) -> Real {
        self.state.element_position_m
    }

    /// Element velocity [m/s].
    pub fn element_velocity_m_s(&self) -> Real {
        self.state.element_velocity_m_s
    }

    /// Whether slider and element are stuck together.
    pub fn contact_stuck(&self) -> bool {
        self.state.contact_stuck
    }

    /// [`MotorModel::integrate_cycle`] with every substep handed to `on_substep` (for
    /// measurements that need the element; the trait method passes a probe adapter).
    pub fn integrate_cycle_with(
        &mut self,
        input: &CycleInput,
        waveform: &Waveform,
        state: &mut AxisState,
        contacts: Contacts<'_>,
        mut on_substep: impl FnMut(&StackSubstep),
    ) -> CycleOutput {
        let clock = &input.clock;
        let h = clock.substep_s();
        let n = clock.substeps.max(1);
        let t0 = clock.cycle_start_s(input.cycle);
        let m_s = input.moving_mass_kg;
        let m_e = self.element_mass_kg;
        debug_assert!(m_s > 0.0 && m_e > 0.0 && h > 0.0);
        let m_total = m_s + m_e;
        let mu = m_s * m_e / m_total;
        let k = self.stack_stiffness_n_per_m;
        let c = self.damping_n_s_per_m();
        let f_ext = input.external_force_n;
        let preload = self.preload_n;
        let travel = input.travel;
        let Contacts { drive, guide } = contacts;

        let mut st = self.state;
        let (mut sum_contact, mut sum_friction, mut sum_guide, mut sum_stack, mut sum_ve) =
            (0.0, 0.0, 0.0, 0.0, 0.0);
        for j in 0..n {
            let t_mid = t0 + (j as Real + 0.5) * h;
            let stack_force = waveform.mode_forces(t_mid).0;
            let (x_e, v_e) = (st.element_position_m, st.element_velocity_m_s);
            let v_s = state.velocity_m_s;
            // Non-contact force on the element: the stack's force, spring and damper.
            let f_e = stack_force - k * x_e - c * v_e;
            // Guide: the combined body while the contact is stuck, the slider alone otherwise.
            let guide_in = if st.contact_stuck {
                ContactInput {
                    velocity_m_s: v_s,
                    normal_load_n: input.guide_normal_load_n,
                    applied_force_n: f_ext + f_e,
                    mass_kg: m_total,
                    dt_s: h,
                }
            } else {
                ContactInput {
                    velocity_m_s: v_s,
                    normal_load_n: input.guide_normal_load_n,
                    applied_force_n: f_ext + st.contact_force_n,
                    mass_kg: m_s,
                    dt_s: h,
                }
            };
            let guide_out = guide.step(&guide_in);
            let f_s = f_ext - guide_out.friction_force_n;
            // Contact in the relative frame (slider relative to element, reduced mass).
            let contact_in = ContactInput {
                velocity_m_s: v_s - v_e,
                normal_load_n: preload,
                applied_force_n: mu * (f_s / m_s - f_e / m_e),
                mass_kg: mu,
                dt_s: h,
            };
            let contact_out = drive.step(&contact_in);
            let f_f = contact_out.friction_force_n;
            let (v_s_new, v_e_new) = match (contact_out.stuck, guide_out.stuck) {
                (true, true) => (0.0, 0.0),
                (true, false) => {
                    let v = v_s + (f_s - f_f) * h / m_s;
                    (v, v)
                }
                (false, true) => (0.0, v_e + (f_e + f_f) * h / m_e),
                (false, false) => (v_s + (f_s - f_f) * h / m_s, v_e + (f_e + f_f) * h / m_e),
            };
            let (x_s_new, v_s_new) =
                travel.stop(state.position_m + 0.5 * (v_s + v_s_new) * h, v_s_new);
            state.position_m = x_s_new;
            state.velocity_m_s = v_s_new;
            st.element_velocity_m_s = v_e_new;
            st.element_position_m = x_e + v_e_new * h;
            st.contact_stuck = contact_out.stuck && v_s_new == v_e_new;
            st.contact_force_n = -f_f;

            sum_contact += -f_f;
            sum_friction += f_f;
            sum_guide += guide_out.friction_force_n;
            sum_stack += f_e;
            sum_ve += v_e_new;
            on_substep(&StackSubstep {
                t_s: t0 + (j + 1) as Real * h,
                slider: *state,
                element_position_m: st.element_position_m,
                element_velocity_m_s: v_e_new,
                stack_force_n: stack_force,
                friction_n: f_f,
                guide_friction_n: guide_out.friction_force_n,
                contact_stuck: st.contact_stuck,
            });
        }
        self.state = st;
        let inv = 1.0 / n as Real;
        CycleOutput {
            drive_force_n: sum_contact * inv,
            normal_load_n: preload,
            friction_n: sum_friction * inv,
            guide_friction_n: sum_guide * inv,
            // The stack pushes the element with F_e and its housing (on the parent) with −F_e.
            reaction_force_n: -sum_stack * inv,
            channels: [sum_ve * inv, st.element_position_m, 0.0, 0.0],
            ..CycleOutput::default()
        }
    }
}

resodrive_core::register_plugin_schema!("motor", "inertia_stack", InertiaStack);

#[typetag::serde(name = "inertia_stack")]
impl MotorModel for InertiaStack {
    /// Integrates element and slider.
    fn integrate(&mut self, cycle: Cycle<'_>) -> CycleOutput {
        let (input, waveform, probe) = (cycle.input, cycle.waveform, cycle.probe);
        if !probe.wants_substeps() {
            return self.integrate_cycle_with(input, waveform, cycle.state, cycle.contacts, |_| {});
        }
        let h = input.clock.substep_s();
        let preload = self.preload_n;
        let mut v_prev = cycle.state.velocity_m_s;
        self.integrate_cycle_with(input, waveform, cycle.state, cycle.contacts, |s| {
            probe.substep(&SubstepFrame {
                t_s: s.t_s,
                position_m: s.slider.position_m,
                velocity_m_s: s.slider.velocity_m_s,
                acceleration_m_s2: (s.slider.velocity_m_s - v_prev) / h,
                drive_force_n: -s.friction_n,
                normal_load_n: preload,
                friction_n: s.friction_n,
                guide_friction_n: s.guide_friction_n,
                channels: [s.element_velocity_m_s, s.element_position_m, 0.0, 0.0],
            });
            v_prev = s.slider.velocity_m_s;
        })
    }

    fn signals(&self) -> &'static Signals {
        Self::SIGNALS
    }

    /// Half the blocked force F_b/2 [N]: the amplitude of the stack-force swing when the
    /// voltage swings over the whole rated range (0 to V_rated about its middle).
    fn max_amplitude_n(&self) -> Real {
        0.5 * self.blocked_force()
    }

    fn validate(&self, clock: &ServoClock) -> Result<(), ParamError> {
        ParamError::positive("stack_stiffness_n_per_m", self.stack_stiffness_n_per_m)?;
        match (self.blocked_force_n, self.free_stroke_m) {
            (Some(f), None) => ParamError::positive("blocked_force_n", f)?,
            (None, Some(s)) => ParamError::positive("free_stroke_m", s)?,
            (Some(_), Some(_)) => {
                return Err(ParamError::new(
                    "blocked_force_n",
                    "give either blocked_force_n or free_stroke_m, not both (F_b = k S)",
                ));
            }
            (None, None) => {
                return Err(ParamError::new(
                    "free_stroke_m",
                    "missing: give free_stroke_m [m] or blocked_force_n [N] at the rated voltage",
                ));
            }
        }
        ParamError::positive("element_mass_kg", self.element_mass_kg)?;
        ParamError::in_range("stack_damping_ratio", self.stack_damping_ratio, 0.0, 10.0)?;
        ParamError::positive("preload_n", self.preload_n)?;
        let needed = (MIN_SUBSTEPS_PER_ELEMENT_PERIOD * self.element_resonance_hz()
            / clock.servo_rate_hz)
            .ceil();
        if (clock.substeps as Real) < needed {
            return Err(ParamError::new(
                "element_mass_kg",
                format!(
                    "the element resonance sqrt(k/m_e)/2π = {:.0} Hz needs at least {} substeps per period: \
                     set substeps ≥ {needed} (now {}), or a heavier element / softer stack",
                    self.element_resonance_hz(),
                    MIN_SUBSTEPS_PER_ELEMENT_PERIOD,
                    clock.substeps
                ),
            ));
        }
        Ok(())
    }

    fn reset(&mut self, _seed: u64) {
        self.state = StackState::default();
    }

    fn figures(&self, moving_mass_kg: Real, drive_friction: &dyn FrictionLaw) -> Vec<Figure> {
        let stroke = self.free_stroke();
        let mu_s = drive_friction.mu_static();
        let mu_d = drive_friction.mu_dynamic();
        let slip_deceleration = mu_d * self.preload_n / moving_mass_kg;
        let loaded = self.loaded_resonance_hz(moving_mass_kg);
        vec![
            Figure {
                key: "free_stroke_m",
                value: stroke,
                doc: "stack stroke S at the rated voltage (F_b / k)",
            },
            Figure {
                key: "blocked_force_n",
                value: self.blocked_force(),
                doc: "stack force F_b = k S at the rated voltage",
            },
            Figure {
                key: "ideal_step_m",
                value: stroke,
                doc: "step at full voltage with an instant fall: S (a fall of T_f at rise fraction r: S/r − μd N T_f²/m)",
            },
            Figure {
                key: "element_resonance_hz",
                value: self.element_resonance_hz(),
                doc: "stack with the element alone, sqrt(k/m_e)/2π: the fall cannot be much shorter than half its period",
            },
            Figure {
                key: "loaded_resonance_hz",
                value: loaded,
                doc: "stack with element and stuck slider, sqrt(k/(m_e+m))/2π",
            },
            Figure {
                key: "max_step_frequency_hz",
                value: loaded,
                doc: "= loaded resonance (conservative): below it the slider sticks through the slow phase and steps ≈ S/r − μd N T_f²/m",
            },
            Figure {
                key: "slip_deceleration_m_s2",
                value: slip_deceleration,
                doc: "μd N / m: the slider's acceleration while the element slips under it",
            },
            Figure {
                key: "max_follow_acceleration_m_s2",
                value: mu_s * self.preload_n / moving_mass_kg,
                doc: "μs N / m: the slow phase must keep the element's acceleration below this for the slider to stick",
            },
            Figure {
                key: "max_fall_time_s",
                value: (stroke / slip_deceleration).sqrt(),
                doc: "sqrt(S m / (μd N)): a slower fall drags the slider all the way back (no step)",
            },
            Figure {
                key: "preload_n",
                value: self.preload_n,
                doc: "normal load N at the element–slider contact",
            },
            Figure {
                key: "mu_static",
                value: mu_s,
                doc: "static friction coefficient of the drive contact",
            },
            Figure {
                key: "mu_dynamic",
                value: mu_d,
                doc: "dynamic friction coefficient of the drive contact",
            },
        ]
    }
}
