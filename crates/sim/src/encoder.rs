//! The position encoder (MODEL.md §5): quantized to its interpolated resolution, optional
//! seeded noise, sampled at the start of every servo cycle.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use resodrive_core::Real;

pub use resodrive_stage::EncoderConfig;

/// A running encoder with its own seeded noise stream.
#[derive(Clone, Debug)]
pub struct Encoder {
    resolution_m: Real,
    noise: Option<(Normal<Real>, ChaCha8Rng)>,
}

impl Encoder {
    /// An encoder from its configuration; `seed` selects the noise stream.
    pub fn new(config: &EncoderConfig, seed: u64) -> Self {
        let noise = (config.noise_m > 0.0).then(|| {
            (
                Normal::new(0.0, config.noise_m).expect("validated noise_m"),
                ChaCha8Rng::seed_from_u64(seed),
            )
        });
        Self {
            resolution_m: config.resolution_m,
            noise,
        }
    }

    /// The reading for a true position `position_m` [m].
    #[inline]
    pub fn sample(&mut self, position_m: Real) -> Real {
        let noisy = match &mut self.noise {
            Some((dist, rng)) => position_m + dist.sample(rng),
            None => position_m,
        };
        if self.resolution_m > 0.0 {
            (noisy / self.resolution_m).round() * self.resolution_m
        } else {
            noisy
        }
    }
}
