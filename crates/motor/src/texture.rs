//! Friction variability along the travel: a periodic surface texture and a seeded, smooth
//! random scatter, both tabulated in `reset` and read by linear interpolation per substep
//! (one table look-up each, no `sin`, no allocation).

use rand::{Rng, SeedableRng};
use resodrive_core::Real;
use std::f64::consts::TAU;

/// Samples per texture wavelength (linear interpolation error ≤ (2π/256)²/8 ≈ 7.5e-5 of the
/// texture amplitude).
const TEXTURE_SAMPLES: usize = 256;
/// Scatter table length; the scatter profile repeats every `SCATTER_SAMPLES` samples.
const SCATTER_SAMPLES: usize = 8192;
/// Scatter samples per correlation length: the profile repeats every 1024 correlation
/// lengths (≥ 20 mm for lengths ≥ 20 µm).
const SCATTER_SAMPLES_PER_LENGTH: Real = 8.0;

/// A periodic function of position tabulated on a uniform grid of a power-of-two length
/// (the index wraps with a mask, no division).
#[derive(Clone, Default, PartialEq)]
pub(crate) struct PeriodicTable {
    /// `n + 1` samples, the last equal to the first.
    values: Vec<Real>,
    inv_dx: Real,
    /// `n − 1`.
    mask: usize,
}

impl std::fmt::Debug for PeriodicTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PeriodicTable")
            .field("samples", &self.values.len().saturating_sub(1))
            .field("spacing_m", &(1.0 / self.inv_dx))
            .finish()
    }
}

impl PeriodicTable {
    fn new(mut samples: Vec<Real>, dx: Real) -> Self {
        let n = samples.len();
        assert!(n.is_power_of_two(), "table length must be a power of two");
        samples.push(samples[0]);
        Self {
            values: samples,
            inv_dx: 1.0 / dx,
            mask: n - 1,
        }
    }

    /// Value at `x` [m] (0 for an empty table or a non-finite position).
    #[inline]
    pub fn eval(&self, x: Real) -> Real {
        let mut cell = Cell::default();
        self.eval_cached(&mut cell, x)
    }

    /// As [`PeriodicTable::eval`], reusing `cell` while `x` stays inside it (same value, no
    /// table access: the slider moves ≪ one cell per substep).
    #[inline]
    pub fn eval_cached(&self, cell: &mut Cell, x: Real) -> Real {
        let u = x * self.inv_dx;
        if !(u >= cell.lo && u < cell.lo + 1.0) {
            if self.values.len() < 2 || !u.is_finite() {
                return 0.0;
            }
            // floor without a libm call (x86-64 without SSE4.1 has no rounding instruction).
            let mut lo = u as i64;
            if (lo as Real) > u {
                lo -= 1;
            }
            // Two's complement: masking the (possibly negative) index wraps it into [0, n).
            let i = (lo as usize) & self.mask;
            let (a, b) = (self.values[i], self.values[i + 1]);
            *cell = Cell {
                lo: lo as Real,
                base: a,
                slope: b - a,
            };
        }
        cell.base + (u - cell.lo) * cell.slope
    }
}

/// The table cell a position was last found in: `value = base + (u − lo)·slope` for
/// `u = x/dx ∈ [lo, lo + 1)`. The default matches nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cell {
    lo: Real,
    base: Real,
    slope: Real,
}

impl Default for Cell {
    fn default() -> Self {
        Self {
            lo: Real::NAN,
            base: 0.0,
            slope: 0.0,
        }
    }
}

/// Cached cells of the two tables of a [`Texture`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TextureCursor {
    texture: Cell,
    scatter: Cell,
}

/// Relative friction-level variation along the travel: `T(x) + S(x)` (MODEL.md §2).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Texture {
    /// `texture_amplitude · sin(2π x/λ + φ)`, φ seeded.
    texture: PeriodicTable,
    /// `scatter · s(x)`, s a smooth zero-mean profile of unit standard deviation.
    scatter: PeriodicTable,
}

impl Texture {
    /// Builds the tables (allocates: call from `reset`). Zero amplitudes build nothing.
    pub fn build(
        amplitude: Real,
        wavelength_m: Real,
        scatter: Real,
        scatter_length_m: Real,
        seed: u64,
    ) -> Self {
        // A fixed stream tag so the motor's variability does not correlate with other seeded
        // parts (encoder noise) that start from the same run seed.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7e47_a5e0_6d0f_1a3b);
        let mut out = Texture::default();
        let phase = TAU * rng.random::<Real>();
        if amplitude != 0.0 && wavelength_m > 0.0 {
            let dx = wavelength_m / TEXTURE_SAMPLES as Real;
            let samples = (0..TEXTURE_SAMPLES)
                .map(|j| amplitude * (TAU * j as Real / TEXTURE_SAMPLES as Real + phase).sin())
                .collect();
            out.texture = PeriodicTable::new(samples, dx);
        }
        if scatter != 0.0 && scatter_length_m > 0.0 {
            out.scatter = PeriodicTable::new(
                smooth_profile(&mut rng, scatter),
                scatter_length_m / SCATTER_SAMPLES_PER_LENGTH,
            );
        }
        out
    }

    /// Relative variation `T(x) + S(x)` at position `x` [m].
    #[inline]
    pub fn variation(&self, x: Real) -> Real {
        self.texture.eval(x) + self.scatter.eval(x)
    }

    /// As [`Texture::variation`], through `cursor` (identical values, fewer table reads).
    #[inline]
    pub fn variation_cached(&self, cursor: &mut TextureCursor, x: Real) -> Real {
        self.texture.eval_cached(&mut cursor.texture, x)
            + self.scatter.eval_cached(&mut cursor.scatter, x)
    }

    /// The friction level `max(0, 1 + T(x) + S(x))` at `x` [m] through `cursor` (1 where
    /// there is neither texture nor scatter).
    #[inline]
    pub fn level_cached(&self, cursor: &mut TextureCursor, x: Real) -> Real {
        (1.0 + self.variation_cached(cursor, x)).max(0.0)
    }
}

/// White noise smoothed by a circular Gaussian kernel of standard deviation L/2 (so the
/// autocorrelation is `exp(−Δx²/L²)`), then shifted to zero mean and scaled to RMS `rms`.
fn smooth_profile(rng: &mut impl Rng, rms: Real) -> Vec<Real> {
    let n = SCATTER_SAMPLES;
    let noise: Vec<Real> = (0..n).map(|_| 2.0 * rng.random::<Real>() - 1.0).collect();
    let sigma = 0.5 * SCATTER_SAMPLES_PER_LENGTH;
    let reach = (4.0 * sigma).ceil() as i64;
    let kernel: Vec<Real> = (-reach..=reach)
        .map(|k| (-(k as Real).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let mut smooth: Vec<Real> = (0..n as i64)
        .map(|i| {
            (-reach..=reach)
                .zip(&kernel)
                .map(|(k, w)| w * noise[(i + k).rem_euclid(n as i64) as usize])
                .sum()
        })
        .collect();
    let mean = smooth.iter().sum::<Real>() / n as Real;
    let var = smooth.iter().map(|v| (v - mean).powi(2)).sum::<Real>() / n as Real;
    let k = if var > 0.0 { rms / var.sqrt() } else { 0.0 };
    for v in &mut smooth {
        *v = (*v - mean) * k;
    }
    smooth
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_wraps() {
        let t = PeriodicTable::new(vec![0.0, 1.0, 2.0, 3.0], 0.5);
        assert_eq!(t.eval(0.25), 0.5);
        assert_eq!(t.eval(1.75), 1.5); // between 3 and the wrapped 0
        assert_eq!(t.eval(-0.25), 1.5);
        assert_eq!(t.eval(2.25), 0.5);
    }

    #[test]
    fn scatter_has_the_requested_rms() {
        let tex = Texture::build(0.0, 1e-4, 0.1, 1e-4, 7);
        let n = SCATTER_SAMPLES;
        let dx = 1e-4 / SCATTER_SAMPLES_PER_LENGTH;
        let rms = ((0..n)
            .map(|i| tex.variation(i as Real * dx).powi(2))
            .sum::<Real>()
            / n as Real)
            .sqrt();
        assert!((rms - 0.1).abs() < 1e-12, "{rms}");
    }
}
