//! Mode dynamics: every excited vibrator mode is a resonator (MODEL.md §2, "what the ideal
//! lumped model does not show"), advanced through the complex envelope of each tone.
//!
//! # Convention
//!
//! A tone `a sin(θ(t))`, `θ(t) = 2π f t + φ` (absolute time, [`Tone::phase_at`]) excites a
//! mode whose tip-force response is `w(t) = Im(A(t) e^{iθ(t)})`: `A` is the complex envelope
//! in the frame that rotates with the tone. For a resonator of resonance ω_r and quality
//! factor Q driven at ω_d (slowly varying envelope, accurate for Q ≫ 1):
//!
//! ```text
//! dA/dt = (−σ + iΔ) A + σ A_cmd,     σ = ω_r / (2Q),  Δ = ω_r − ω_d,  A_cmd = a
//! ```
//!
//! normalized so that at resonance (Δ = 0) the steady state equals the command; off
//! resonance it is `σ a / (σ − iΔ)` (amplitude `a/√(1 + (Δ/σ)²)`, phase lead `atan(Δ/σ)`).
//! (The sign of `iΔ` belongs to the `Im(A e^{+iθ})` convention: a free envelope then
//! rotates at ω_r in absolute terms.) Q = 0 means ideal: `A = A_cmd` at once.
//!
//! The command is held for the servo cycle (ZOH), so the envelope is advanced exactly:
//! `A(t + τ) = A_ss + (A(t) − A_ss) e^{(−σ + iΔ)τ}`. A step of the command builds to
//! `1 − 1/e` of its value after `τ = 2Q/ω_r` and dies away with the same time constant.
//!
//! # Substep evaluation
//!
//! On the substep grid `t_j = t0 + offset + j h`, with `z_j = e^{iθ(t_j)}`,
//! `U_j = A_ss z_j` rotates by `e^{iω_d h}` and `V_j = (A(t_j) − A_ss) z_j` by
//! `e^{(−σ + iΔ)h} e^{iω_d h}`; `w_j = Im(U_j + V_j)`: two complex multiplies per tone and
//! substep, no `sin`/`exp`. Each cycle re-anchors `z_0` from the exact phase
//! `Tone::phase_at(t0)`, so rounding never accumulates across cycles.
//!
//! # Slots
//!
//! The envelope state lives in slots: one per (driven electrode, tone index). Electrode A's
//! and electrode B's oblique modes push in opposite directions; each tone drives the slot of
//! its own electrode (`Waveform::tone_electrode`: a two-source waveform drives both at once);
//! when the drive switches electrode, the old electrode's modes ring down (command 0) while
//! the new ones build, and
//! a tone that disappears from the waveform rings down at its last frequency. A tone whose
//! frequency or phase changes keeps its mode's displacement continuous: the envelope is
//! re-expressed in the new tone's frame at the cycle start. A tone with a normal component
//! (`cy ≠ 0`) drives the oblique main mode, a purely tangential one (`cy = 0`) the tangential
//! mode (DSDF's second mode near f2).

use resodrive_core::{Electrode, MAX_TONES, ModeDirection, ParamError, Real, Tone, Waveform};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A small complex number (no dependency needed for the few operations used here).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Cx {
    pub re: Real,
    pub im: Real,
}

impl Cx {
    pub const ZERO: Cx = Cx { re: 0.0, im: 0.0 };
    pub const ONE: Cx = Cx { re: 1.0, im: 0.0 };

    #[inline]
    pub const fn new(re: Real, im: Real) -> Self {
        Self { re, im }
    }

    /// `e^{iθ}`.
    #[inline]
    pub fn expi(theta: Real) -> Self {
        let (s, c) = theta.sin_cos();
        Self { re: c, im: s }
    }

    /// `e^{z}`.
    #[inline]
    pub fn exp(self) -> Self {
        let r = self.re.exp();
        let (s, c) = self.im.sin_cos();
        Self {
            re: r * c,
            im: r * s,
        }
    }

    #[inline]
    pub fn mul(self, o: Cx) -> Cx {
        Cx {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }

    #[inline]
    pub fn add(self, o: Cx) -> Cx {
        Cx {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }

    #[inline]
    pub fn sub(self, o: Cx) -> Cx {
        Cx {
            re: self.re - o.re,
            im: self.im - o.im,
        }
    }

    #[inline]
    pub fn scale(self, k: Real) -> Cx {
        Cx {
            re: self.re * k,
            im: self.im * k,
        }
    }

    #[inline]
    pub fn div(self, o: Cx) -> Cx {
        let d = o.re * o.re + o.im * o.im;
        Cx {
            re: (self.re * o.re + self.im * o.im) / d,
            im: (self.im * o.re - self.re * o.im) / d,
        }
    }

    #[inline]
    pub fn abs(self) -> Real {
        self.re.hypot(self.im)
    }

    /// `|z|` as `√(re² + im²)`: within 3 ulp of [`Cx::abs`] (`hypot`, a libm call several
    /// times dearer) for every value a force takes (no overflow below 1e150 N); for the
    /// per-substep envelopes (`modulus_within_three_ulp_of_hypot` test).
    pub fn modulus(self) -> Real {
        (self.re * self.re + self.im * self.im).sqrt()
    }
}

/// Resonance of one vibrator mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModeResonance {
    /// Resonance frequency f_r [Hz]. Absent: the mode is tuned to whatever tone drives it
    /// (no detuning). The PILine main mode of the free vibrator is ≈ 153 kHz and rises by up
    /// to 3 kHz in the housing (paper, Sec. III-A).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resonance_hz: Option<Real>,
    /// Quality factor Q [-]; 0 (default) is the ideal mode whose amplitude follows the
    /// command instantly. The envelope time constant is τ = 2Q/ω_r (Q = 50 at 155 kHz:
    /// ≈ 0.1 ms, two servo cycles at 20 kHz). Not in the paper.
    #[serde(default)]
    pub q: Real,
}

impl ModeResonance {
    /// Checks the values; keys relative to this table.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("q", self.q)?;
        if let Some(f) = self.resonance_hz {
            ParamError::positive("resonance_hz", f)?;
        }
        Ok(())
    }

    /// Envelope time constant τ = 2Q/ω_r [s] for a tone at `drive_hz` (0 when ideal).
    pub fn time_constant_s(&self, drive_hz: Real) -> Real {
        if self.q <= 0.0 {
            0.0
        } else {
            2.0 * self.q / (TAU * self.resonance_hz.unwrap_or(drive_hz))
        }
    }
}

/// The two vibrator modes a PILine drive excites (`modes = { oblique = {…}, tangential = {…} }`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Modes {
    /// The oblique main mode near f1 (every tone with a normal component, `cy ≠ 0`).
    #[serde(default)]
    pub oblique: ModeResonance,
    /// The tangential mode near f2 (every purely tangential tone, `cy = 0`; DSDF's second tone).
    #[serde(default)]
    pub tangential: ModeResonance,
}

impl Modes {
    /// Checks both modes; keys relative to the `modes` table.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.oblique.validate().map_err(|e| e.within("oblique"))?;
        self.tangential
            .validate()
            .map_err(|e| e.within("tangential"))
    }

    /// The mode a tone drives.
    #[inline]
    pub fn for_tone(&self, tone: &Tone) -> &ModeResonance {
        if tone.mode.cy == 0.0 {
            &self.tangential
        } else {
            &self.oblique
        }
    }
}

/// Exact per-substep factors of one slot for one (h, offset, frequency, mode).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Factors {
    h: Real,
    offset: Real,
    period: Real,
    frequency_hz: Real,
    mode: ModeResonance,
    /// e^{iω_d h}.
    rot: Cx,
    /// e^{λh} e^{iω_d h}, λ = −σ + iΔ.
    env_rot: Cx,
    /// λ.
    lambda: Cx,
    /// e^{λ·offset}.
    env_offset: Cx,
    /// e^{λ·T_servo}.
    env_cycle: Cx,
    /// σ/(σ − iΔ): steady-state envelope per unit command.
    gain: Cx,
    ideal: bool,
    valid: bool,
}

impl Factors {
    fn new(h: Real, offset: Real, period: Real, frequency_hz: Real, mode: ModeResonance) -> Self {
        let omega_d = TAU * frequency_hz;
        let rot = Cx::expi(omega_d * h);
        let mut f = Factors {
            h,
            offset,
            period,
            frequency_hz,
            mode,
            rot,
            env_rot: rot,
            lambda: Cx::ZERO,
            env_offset: Cx::ONE,
            env_cycle: Cx::ZERO,
            gain: Cx::ONE,
            ideal: true,
            valid: true,
        };
        if mode.q > 0.0 {
            let omega_r = mode.resonance_hz.map_or(omega_d, |fr| TAU * fr);
            let sigma = omega_r / (2.0 * mode.q);
            let delta = omega_r - omega_d;
            let lambda = Cx::new(-sigma, delta);
            f.lambda = lambda;
            f.env_rot = lambda.scale(h).exp().mul(rot);
            f.env_offset = lambda.scale(offset).exp();
            f.env_cycle = lambda.scale(period).exp();
            f.gain = Cx::new(sigma, 0.0).div(Cx::new(sigma, -delta));
            f.ideal = false;
        }
        f
    }

    #[inline]
    fn matches(
        &self,
        h: Real,
        offset: Real,
        period: Real,
        frequency_hz: Real,
        mode: &ModeResonance,
    ) -> bool {
        self.valid
            && self.h == h
            && self.offset == offset
            && self.period == period
            && self.frequency_hz == frequency_hz
            && self.mode == *mode
    }
}

/// Envelope state of one (electrode, tone index) slot.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    /// The tone that drives (or last drove) this slot.
    tone: Tone,
    /// Complex envelope A at the start of the next cycle [N], in the frame of `tone`.
    envelope: Cx,
    /// Whether the mode is excited (driven or ringing down).
    live: bool,
    factors: Factors,
}

impl Default for Slot {
    fn default() -> Self {
        Self {
            tone: Tone {
                amplitude_n: 0.0,
                frequency_hz: 0.0,
                phase_rad: 0.0,
                mode: ModeDirection { cx: 0.0, cy: 0.0 },
            },
            envelope: Cx::ZERO,
            live: false,
            factors: Factors::default(),
        }
    }
}

/// One live tone during a cycle, on the substep grid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Oscillator {
    u: Cx,
    v: Cx,
    rot: Cx,
    env_rot: Cx,
    lambda: Cx,
    omega: Real,
    cx: Real,
    cy: Real,
    /// +1 for electrode A (forward), −1 for electrode B.
    sign: Real,
    decaying: bool,
    /// The slot it belongs to (its rows of the substep tables).
    slot: usize,
}

/// Tip displacement-like sums of the live tones for the tip-contact model [N, N/s]
/// (multiply by the tip compliance for metres).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TipSums {
    /// Signed tangential `Σ s cx w` (electrode A forward, B reverse).
    pub x: Real,
    /// Its time derivative.
    pub x_dot: Real,
    /// Normal `Σ cy w` shifted by the ellipse phase.
    pub y: Real,
    /// Its time derivative.
    pub y_dot: Real,
}

/// Number of envelope slots: two electrodes × [`MAX_TONES`].
pub(crate) const SLOTS: usize = 2 * MAX_TONES;

/// The mode resonators of one motor (fixed capacity; the substep tables are sized once
/// for the clock's substep count, so a servo cycle allocates nothing).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ModeBank {
    slots: [Slot; SLOTS],
    osc: [Oscillator; SLOTS],
    live: usize,
    grid: Grid,
}

impl Default for ModeBank {
    fn default() -> Self {
        Self {
            slots: [Slot::default(); SLOTS],
            osc: [Oscillator::default(); SLOTS],
            live: 0,
            grid: Grid::default(),
        }
    }
}

/// Substeps between exact re-anchorings of a rotation table (the recurrence in between
/// adds at most this many roundings).
const TABLE_ANCHOR: usize = 16;

/// The substep grid of one cycle, for the lumped contact ([`ModeBank::grid_sums`]).
///
/// Slot `s`'s tables are the powers `r^j = e^{iω_d h j}` and `s^j = e^{(λ + iω_d) h j}`,
/// `j = 0..n`, of its per-substep factors, kept while the factors are (the tone's
/// frequency, the mode and the clock do not change), so a cycle evaluates every
/// oscillator as `p_j = U_0 r^j + V_0 s^j`: independent across `j`, no recurrence,
/// vectorizable. Layout: structure of arrays.
#[derive(Clone, Debug, Default, PartialEq)]
struct Grid {
    /// Substeps per cycle the buffers are sized for.
    n: usize,
    /// Per slot: `[Re r^j; Im r^j; Re s^j; Im s^j]`, each `n` long.
    tables: Vec<Real>,
    /// Whether slot `s`'s rows hold the powers of its current factors.
    table_ok: [bool; SLOTS],
    /// Per group (electrode A's tangential sum, electrode B's, the normal sum): Re and Im.
    sums: [Vec<Real>; 6],
}

impl Grid {
    fn resize(&mut self, n: usize) {
        if self.n != n {
            self.n = n;
            self.tables = vec![0.0; 4 * n * SLOTS];
            self.table_ok = [false; SLOTS];
            for v in &mut self.sums {
                *v = vec![0.0; n];
            }
        }
    }

    /// Fills `re[j] + i im[j] = e^{μ j}`, exact (libm) every [`TABLE_ANCHOR`] entries and by
    /// the recurrence `× e^{μ}` in between.
    fn powers(mu: Cx, re: &mut [Real], im: &mut [Real]) {
        let step = mu.exp();
        let mut z = Cx::ONE;
        for (j, (r, i)) in re.iter_mut().zip(im.iter_mut()).enumerate() {
            if j % TABLE_ANCHOR == 0 {
                z = mu.scale(j as Real).exp();
            }
            *r = z.re;
            *i = z.im;
            z = z.mul(step);
        }
    }

    /// Makes slot `slot`'s rows hold the powers of `f`.
    fn ensure_table(&mut self, slot: usize, f: &Factors, omega: Real) {
        if self.table_ok[slot] {
            return;
        }
        let n = self.n;
        let rows = &mut self.tables[4 * n * slot..4 * n * (slot + 1)];
        let (r, rest) = rows.split_at_mut(2 * n);
        let (rr, ri) = r.split_at_mut(n);
        let (sr, si) = rest.split_at_mut(n);
        Self::powers(Cx::new(0.0, omega * f.h), rr, ri);
        Self::powers(f.lambda.add(Cx::new(0.0, omega)).scale(f.h), sr, si);
        self.table_ok[slot] = true;
    }
}

/// What [`ModeBank::grid_sums`] writes at each substep `j` into its three buffers, with `p`
/// each live mode's rotating phasor (`w = Im p`), `A = Σ c_x p` over electrode A's tones,
/// `B` the same over electrode B's and `Y = Σ c_y p` over all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GridReading {
    /// The instantaneous sums `Im A`, `Im B`, `Im Y` [N] (as [`ModeBank::lumped`]).
    Instant,
    /// The carrier envelopes `|A|`, `|B|`, `|Y|` [N] (as [`ModeBank::lumped_envelopes`]).
    Envelopes,
    /// The tangential phasor projected on the normal one, `Re(X Ȳ)` [N²] with `X = A − B`,
    /// then 0, then `|Y|` [N] (as [`ModeBank::lumped_window`]): `Re(X Ȳ)/|Y|` is the
    /// component of the tangential motion in phase with the normal one.
    Window,
}

/// The three buffers [`ModeBank::grid_sums`] writes, one value per substep of the grid (what
/// each holds: [`GridReading`]).
pub(crate) struct GridOut<'a> {
    /// Electrode A's sum (or `Re(X Ȳ)` for the window reading).
    pub wa: &'a mut [Real],
    /// Electrode B's sum (0 for the window reading).
    pub wb: &'a mut [Real],
    /// The normal sum.
    pub wy: &'a mut [Real],
}

/// Envelopes below this magnitude [N] with no command are dropped (the mode is at rest).
const ENVELOPE_FLOOR_N: Real = 1e-12;

impl ModeBank {
    /// All modes at rest; factor caches invalidated.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Envelope magnitude |A| [N] of slot (`electrode`, `index`) at the end of the last cycle.
    pub fn envelope_n(&self, electrode: Electrode, index: usize) -> Real {
        let bank = match electrode {
            Electrode::Forward => 0,
            Electrode::Reverse => 1,
        };
        if index >= MAX_TONES {
            return 0.0;
        }
        self.slots[bank * MAX_TONES + index].envelope.abs()
    }

    /// Prepares the oscillators of one servo cycle starting at `t0_s` and advances every
    /// envelope to the cycle end. Evaluation times are `t0 + offset + j h`.
    pub fn begin_cycle(
        &mut self,
        waveform: &Waveform,
        modes: &Modes,
        t0_s: Real,
        h: Real,
        period: Real,
        offset: Real,
    ) {
        self.live = 0;
        let tones = waveform.tones();
        for bank in 0..2 {
            let sign = if bank == 0 { 1.0 } else { -1.0 };
            for index in 0..MAX_TONES {
                // Each tone drives its own electrode's slot (the waveform's electrode unless
                // the tone names one); the other electrode's slot of that index rings down.
                let command = tones.get(index).filter(|_| {
                    let driven = match waveform.tone_electrode(index) {
                        Electrode::Forward => 0,
                        Electrode::Reverse => 1,
                    };
                    driven == bank
                });
                let slot = &mut self.slots[bank * MAX_TONES + index];
                let amplitude = match command {
                    Some(tone) => {
                        if !slot.live {
                            slot.tone = *tone;
                            slot.envelope = Cx::ZERO;
                        } else if tone.frequency_hz != slot.tone.frequency_hz
                            || tone.phase_rad != slot.tone.phase_rad
                        {
                            // Keep the mode's displacement continuous: re-express the envelope
                            // in the frame of the new tone at t0.
                            let rotate = slot.tone.phase_at(t0_s) - tone.phase_at(t0_s);
                            slot.envelope = slot.envelope.mul(Cx::expi(rotate));
                            slot.tone = *tone;
                        } else {
                            slot.tone.mode = tone.mode;
                        }
                        if tone.amplitude_n == 0.0 && slot.envelope == Cx::ZERO {
                            slot.live = false;
                            continue;
                        }
                        slot.live = true;
                        tone.amplitude_n
                    }
                    None => {
                        if !slot.live {
                            continue;
                        }
                        0.0
                    }
                };
                let mode = modes.for_tone(&slot.tone);
                if !slot
                    .factors
                    .matches(h, offset, period, slot.tone.frequency_hz, mode)
                {
                    slot.factors = Factors::new(h, offset, period, slot.tone.frequency_hz, *mode);
                    self.grid.table_ok[bank * MAX_TONES + index] = false;
                }
                let f = &slot.factors;
                let omega = TAU * slot.tone.frequency_hz;
                let z0 = Cx::expi(slot.tone.phase_at(t0_s) + omega * offset);
                let steady = f.gain.scale(amplitude);
                let (u, v, decaying) = if f.ideal {
                    slot.envelope = steady;
                    (steady.mul(z0), Cx::ZERO, false)
                } else {
                    let deviation = slot.envelope.sub(steady);
                    let v = deviation.mul(f.env_offset).mul(z0);
                    slot.envelope = steady.add(deviation.mul(f.env_cycle));
                    (steady.mul(z0), v, true)
                };
                if amplitude == 0.0 && slot.envelope.abs() < ENVELOPE_FLOOR_N {
                    slot.envelope = Cx::ZERO;
                    slot.live = false;
                }
                if u == Cx::ZERO && v == Cx::ZERO {
                    continue;
                }
                self.osc[self.live] = Oscillator {
                    u,
                    v,
                    rot: f.rot,
                    env_rot: f.env_rot,
                    lambda: f.lambda,
                    omega,
                    cx: slot.tone.mode.cx,
                    cy: slot.tone.mode.cy,
                    sign,
                    decaying,
                    slot: bank * MAX_TONES + index,
                };
                self.live += 1;
            }
        }
    }

    /// The fastest rate at which a carrier envelope of the coming cycle can change [rad/s]:
    /// `2π|f_i − f_j|` over every pair of the waveform's tones and the modes still ringing
    /// (two tones beat at their difference: DSDF's at the servo rate), and per excited
    /// resonator its decay `σ = ω_r/2Q` and, when its resonance is given, its detuning
    /// `2π|f_r − f|` (the transient beats against the drive at the detuning). 0 for one
    /// tone on ideal modes: its envelope is constant over the cycle (ZOH).
    pub fn envelope_rate_rad_s(&self, waveform: &Waveform, modes: &Modes) -> Real {
        let ringing = self.slots.iter().filter(|s| s.live).map(|s| &s.tone);
        let (mut low, mut high) = (Real::INFINITY, Real::NEG_INFINITY);
        let mut rate: Real = 0.0;
        for tone in waveform.tones().iter().chain(ringing) {
            // The widest pair is the highest frequency against the lowest.
            (low, high) = (low.min(tone.frequency_hz), high.max(tone.frequency_hz));
            let mode = modes.for_tone(tone);
            if mode.q > 0.0 {
                let resonance = mode.resonance_hz.unwrap_or(tone.frequency_hz);
                rate = rate
                    .max(TAU * resonance / (2.0 * mode.q))
                    .max(TAU * (resonance - tone.frequency_hz).abs());
            }
        }
        if high > low {
            rate = rate.max(TAU * (high - low));
        }
        rate
    }

    /// Sizes the substep tables for `n` substeps a cycle (allocates only when `n` changes).
    pub fn size_grid(&mut self, n: usize) {
        self.grid.resize(n);
    }

    /// The lumped-model readings at every substep of the cycle begun by
    /// [`ModeBank::begin_cycle`] (the grid of [`ModeBank::size_grid`]), as `reading` says
    /// ([`GridReading`]; the per-substep reference of each is named there). Equal to the
    /// per-substep recurrence within its rounding (`grid_matches_the_recurrence` test), but
    /// every substep independent of the others: the loops vectorize.
    // The one `unsafe` of the crate: calling the AVX2 build after checking the CPU has AVX2.
    #[allow(unsafe_code)]
    pub fn grid_sums(&mut self, reading: GridReading, out: GridOut<'_>) {
        let n = self.grid.n;
        let GridOut { wa, wb, wy } = &out;
        assert!(
            wa.len() == n && wb.len() == n && wy.len() == n,
            "grid not sized for the cycle"
        );
        for k in 0..self.live {
            let o = self.osc[k];
            let f = self.slots[o.slot].factors;
            self.grid.ensure_table(o.slot, &f, o.omega);
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.grid_sums_avx2(reading, out) };
            return;
        }
        self.grid_sums_portable(reading, out);
    }

    /// [`ModeBank::grid_sums`] compiled for AVX2 (four lanes instead of SSE2's two). No FMA:
    /// every operation is the same IEEE operation as in the portable build, so the results
    /// are bit-identical on machines with and without AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn grid_sums_avx2(&mut self, reading: GridReading, out: GridOut<'_>) {
        self.grid_sums_portable(reading, out);
    }

    #[inline(always)]
    fn grid_sums_portable(&mut self, reading: GridReading, out: GridOut<'_>) {
        let GridOut { wa, wb, wy } = out;
        let n = self.grid.n;
        let live = &self.osc[..self.live];
        // A lone oscillator (single-source drive, steady): its normal sum is a multiple of its
        // tangential one, c_y/c_x, so one evaluation serves both (not for the window
        // reading, which needs the normal phasor itself).
        let envelopes = reading == GridReading::Envelopes;
        let lone = live.len() == 1 && live[0].cx != 0.0 && reading != GridReading::Window;
        let mut used = [false; 3];
        let Grid { tables, sums, .. } = &mut self.grid;
        let [ar, ai, br, bi, yr, yi] = sums;
        for o in live {
            let rows = &tables[4 * n * o.slot..4 * n * (o.slot + 1)];
            let (rr, rest) = rows.split_at(n);
            let (ri, rest) = rest.split_at(n);
            let (sr, si) = rest.split_at(n);
            let (gr, gi, g) = if o.sign > 0.0 {
                (&mut *ar, &mut *ai, 0)
            } else {
                (&mut *br, &mut *bi, 1)
            };
            // The group sums take c·p; a group's first oscillator writes, the rest add.
            let powers = PowerRows { rr, ri, sr, si };
            let term = |c: Real| Term {
                u: o.u.scale(c),
                v: o.v.scale(c),
                decaying: o.decaying,
            };
            accumulate((gr, gi), powers, term(o.cx), used[g]);
            used[g] = true;
            if o.cy != 0.0 && !lone {
                accumulate((&mut *yr, &mut *yi), powers, term(o.cy), used[2]);
                used[2] = true;
            }
        }
        if reading == GridReading::Window {
            // A group no oscillator wrote holds a stale sum: zero it.
            for (g, (re, im)) in [
                (&mut *ar, &mut *ai),
                (&mut *br, &mut *bi),
                (&mut *yr, &mut *yi),
            ]
            .into_iter()
            .enumerate()
            {
                if !used[g] {
                    re.fill(0.0);
                    im.fill(0.0);
                }
            }
            // X = A − B (the signed tangential phasor), Y the normal one: Re(X Ȳ) and |Y|.
            for j in 0..n {
                let (xr, xi) = (ar[j] - br[j], ai[j] - bi[j]);
                wa[j] = xr * yr[j] + xi * yi[j];
                wy[j] = (yr[j] * yr[j] + yi[j] * yi[j]).sqrt();
            }
            wb.fill(0.0);
            return;
        }
        for (out, (re, im), u) in [
            (&mut *wa, (&ar[..], &ai[..]), used[0]),
            (&mut *wb, (&br[..], &bi[..]), used[1]),
            (&mut *wy, (&yr[..], &yi[..]), used[2]),
        ] {
            if !u {
                out.fill(0.0);
            } else if envelopes {
                for ((w, r), i) in out.iter_mut().zip(re).zip(im) {
                    *w = (r * r + i * i).sqrt();
                }
            } else {
                out.copy_from_slice(im);
            }
        }
        if lone && live[0].cy != 0.0 {
            let o = live[0];
            let ratio = if envelopes {
                (o.cy / o.cx).abs()
            } else {
                o.cy / o.cx
            };
            let from: &[Real] = if o.sign > 0.0 { wa } else { wb };
            for (y, x) in wy.iter_mut().zip(from) {
                *y = x * ratio;
            }
        }
    }

    /// Moves every live oscillator one substep on.
    #[inline]
    pub fn advance(&mut self) {
        for o in &mut self.osc[..self.live] {
            o.u = o.u.mul(o.rot);
            if o.decaying {
                o.v = o.v.mul(o.env_rot);
            }
        }
    }

    /// Lumped-model sums at the current grid point (the per-substep reference of
    /// [`ModeBank::grid_sums`]): `(w_x of electrode A, w_x of electrode B,
    /// w_y)` [N] (MODEL.md §2; the tangential parts unsigned, per electrode).
    pub fn lumped(&self) -> (Real, Real, Real) {
        let (mut wx_a, mut wx_b, mut wy) = (0.0, 0.0, 0.0);
        for o in &self.osc[..self.live] {
            let w = o.u.im + o.v.im;
            if o.sign > 0.0 {
                wx_a += o.cx * w;
            } else {
                wx_b += o.cx * w;
            }
            wy += o.cy * w;
        }
        (wx_a, wx_b, wy)
    }

    /// Carrier envelopes at the current grid point (the per-substep reference of
    /// [`ModeBank::grid_sums`]): `|Σ c_x p|` of the tones on electrode A,
    /// the same on electrode B, and `|Σ c_y p|`, where `p` is each mode's rotating phasor.
    /// The modulus of the sum is the instantaneous envelope of the superposed tones (it beats
    /// at f2 − f1 for DSDF); the mean of a half-wave-rectified carrier of envelope E is E/π.
    pub fn lumped_envelopes(&self) -> (Real, Real, Real) {
        let (mut za, mut zb, mut zy) = (Cx::new(0.0, 0.0), Cx::new(0.0, 0.0), Cx::new(0.0, 0.0));
        for o in &self.osc[..self.live] {
            let p = o.u.add(o.v);
            if o.sign > 0.0 {
                za = za.add(p.scale(o.cx));
            } else {
                zb = zb.add(p.scale(o.cx));
            }
            zy = zy.add(p.scale(o.cy));
        }
        (za.modulus(), zb.modulus(), zy.modulus())
    }

    /// The window reading at the current grid point (the per-substep reference of
    /// [`ModeBank::grid_sums`] with [`GridReading::Window`]): `(Re(X Ȳ), |Y|)` [N², N], with
    /// `X = Σ s c_x p` the signed tangential phasor (electrode A's tones +, B's −) and
    /// `Y = Σ c_y p` the normal one.
    pub fn lumped_window(&self) -> (Real, Real) {
        let (mut x, mut y) = (Cx::new(0.0, 0.0), Cx::new(0.0, 0.0));
        for o in &self.osc[..self.live] {
            let p = o.u.add(o.v);
            x = x.add(p.scale(o.sign * o.cx));
            y = y.add(p.scale(o.cy));
        }
        (x.re * y.re + x.im * y.im, y.modulus())
    }

    /// Tip-contact sums at the current grid point; `shift = e^{iψ}` is the ellipse phase
    /// applied to the normal component.
    #[inline]
    pub fn tip(&self, shift: Cx) -> TipSums {
        let mut s = TipSums::default();
        for o in &self.osc[..self.live] {
            let p = o.u.add(o.v);
            // d/dt (U + V) = iω U + (λ + iω) V.
            let dp = Cx::new(-o.omega * p.im, o.omega * p.re).add(o.lambda.mul(o.v));
            let q = p.mul(shift);
            let dq = dp.mul(shift);
            s.x += o.sign * o.cx * p.im;
            s.x_dot += o.sign * o.cx * dp.im;
            s.y += o.cy * q.im;
            s.y_dot += o.cy * dq.im;
        }
        s
    }
}

/// One oscillator's power rows on the grid, structure of arrays: `r^j` (`rr`, `ri`: real and
/// imaginary parts) and `s^j` (`sr`, `si`), j = 0…n−1.
#[derive(Clone, Copy)]
struct PowerRows<'a> {
    rr: &'a [Real],
    ri: &'a [Real],
    sr: &'a [Real],
    si: &'a [Real],
}

/// What one oscillator adds to a group sum: `u·r^j + v·s^j`, the `v` part only for a
/// `decaying` mode.
#[derive(Clone, Copy)]
struct Term {
    u: Cx,
    v: Cx,
    decaying: bool,
}

/// `g += u·r^j + v·s^j` over the grid (`g = …` when `!add`), complex, as structure of arrays
/// (`g` is its real and imaginary rows).
#[inline(always)]
fn accumulate(g: (&mut [Real], &mut [Real]), powers: PowerRows<'_>, term: Term, add: bool) {
    let (gr, gi) = g;
    let PowerRows { rr, ri, sr, si } = powers;
    let Term { u, v, decaying } = term;
    let n = gr.len();
    let (gi, rr, ri, sr, si) = (&mut gi[..n], &rr[..n], &ri[..n], &sr[..n], &si[..n]);
    match (decaying, add) {
        (true, true) => {
            for j in 0..n {
                gr[j] += (u.re * rr[j] - u.im * ri[j]) + (v.re * sr[j] - v.im * si[j]);
                gi[j] += (u.re * ri[j] + u.im * rr[j]) + (v.re * si[j] + v.im * sr[j]);
            }
        }
        (true, false) => {
            for j in 0..n {
                gr[j] = (u.re * rr[j] - u.im * ri[j]) + (v.re * sr[j] - v.im * si[j]);
                gi[j] = (u.re * ri[j] + u.im * rr[j]) + (v.re * si[j] + v.im * sr[j]);
            }
        }
        (false, true) => {
            for j in 0..n {
                gr[j] += u.re * rr[j] - u.im * ri[j];
                gi[j] += u.re * ri[j] + u.im * rr[j];
            }
        }
        (false, false) => {
            for j in 0..n {
                gr[j] = u.re * rr[j] - u.im * ri[j];
                gi[j] = u.re * ri[j] + u.im * rr[j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-substep envelope modulus against `hypot`, over forces from 1e-12 to 1e3 N
    /// at every phase (a fixed pseudo-random sample): within 3 ulp.
    #[test]
    fn modulus_within_three_ulp_of_hypot() {
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as Real / (1u64 << 53) as Real
        };
        let mut worst: Real = 0.0;
        for _ in 0..200_000 {
            let magnitude = 10.0_f64.powf(-12.0 + 15.0 * next());
            let z = Cx::expi(TAU * next()).scale(magnitude);
            let (m, h) = (z.modulus(), z.abs());
            worst = worst.max((m - h).abs() / (Real::EPSILON * h));
        }
        assert!(worst <= 3.0, "worst difference {worst} ulp");
    }

    /// The grid evaluation against the per-substep recurrence it replaced, over cycles of a
    /// single-source and a DSDF-like waveform (one or two tones, one detuned mode, Q = 200
    /// building up, then an electrode switch so both electrodes ring), in each of the three
    /// readings: within 1e-12 of the amplitude.
    #[test]
    fn grid_matches_the_recurrence() {
        use resodrive_core::{Electrode, ModeDirection, Tone, Waveform};
        let n = 256;
        let period = 1.0 / 20e3;
        let h = period / n as Real;
        let modes = Modes {
            oblique: ModeResonance {
                resonance_hz: Some(156.5e3),
                q: 200.0,
            },
            tangential: ModeResonance {
                resonance_hz: None,
                q: 120.0,
            },
        };
        let mut bank = ModeBank::default();
        let (mut wa, mut wb, mut wy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut worst: Real = 0.0;
        // One tone (single source: a lone oscillator until the electrode switch, whose normal
        // sum the grid takes as a multiple of its tangential one), then two (DSDF).
        for (cycle, two) in (0..40)
            .map(|c| (c, false))
            .chain((0..40).map(|c| (c, true)))
        {
            if cycle == 0 {
                bank = ModeBank::default();
                bank.size_grid(n);
            }
            let mut w = Waveform::silent();
            w.electrode = if cycle < 25 {
                Electrode::Forward
            } else {
                Electrode::Reverse
            };
            w.push(Tone {
                amplitude_n: 10.0 + (cycle as Real * 0.3).sin(),
                frequency_hz: 156e3,
                phase_rad: 0.2,
                mode: ModeDirection { cx: 0.6, cy: 0.8 },
            });
            if two {
                w.push(Tone {
                    amplitude_n: 4.0,
                    frequency_hz: 156e3 + 20e3,
                    phase_rad: -1.0,
                    mode: ModeDirection { cx: 1.0, cy: 0.0 },
                });
            }
            let t0 = cycle as Real * period;
            for reading in [
                GridReading::Envelopes,
                GridReading::Instant,
                GridReading::Window,
            ] {
                bank.begin_cycle(&w, &modes, t0, h, period, 0.5 * h);
                let mut reference = bank.clone();
                bank.grid_sums(
                    reading,
                    GridOut {
                        wa: &mut wa,
                        wb: &mut wb,
                        wy: &mut wy,
                    },
                );
                for j in 0..n {
                    let (a, b, y) = match reading {
                        GridReading::Envelopes => reference.lumped_envelopes(),
                        GridReading::Instant => reference.lumped(),
                        GridReading::Window => {
                            let (projection, y) = reference.lumped_window();
                            // The projection is a product of two forces: N² to N by |Y|.
                            (projection / y.max(1.0), 0.0, y)
                        }
                    };
                    reference.advance();
                    let a_got = if reading == GridReading::Window {
                        wa[j] / wy[j].max(1.0)
                    } else {
                        wa[j]
                    };
                    for (got, want) in [(a_got, a), (wb[j], b), (wy[j], y)] {
                        worst = worst.max((got - want).abs());
                    }
                }
            }
        }
        assert!(worst < 1e-12 * 15.0, "worst difference {worst} N");
        assert!(worst > 0.0, "the two evaluations are not independent");
    }
}
