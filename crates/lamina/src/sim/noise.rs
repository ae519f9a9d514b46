//! The SICK LMS400 noise model (datasheet values restated in SPEC §1):
//! - systematic error: one bias per scan, uniform in ±`bias_max` (±4 mm);
//! - statistical error: Gaussian with σ growing linearly from `sigma_near` (3 mm) at
//!   `range_near` (0.7 m) to `sigma_far` (10 mm) at `range_far` (3 m), clamped outside;
//! - angular error: each ray's true direction deviates from its nominal angle by a
//!   uniform jitter in ±`angular_max` (0.1°) within the scan plane.
//!
//! Draws come from a ChaCha8 stream per scan (seed, scan index), so results do not
//! depend on threads or on how a run is split into chunks.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Parameters of the range-noise model (metres, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    pub bias_max: f64,
    pub sigma_near: f64,
    pub sigma_far: f64,
    pub range_near: f64,
    pub range_far: f64,
    pub angular_max: f64,
}

impl Default for NoiseModel {
    fn default() -> Self {
        NoiseModel::lms400()
    }
}

impl NoiseModel {
    /// The LMS400 model.
    pub fn lms400() -> Self {
        NoiseModel {
            bias_max: 0.004,
            sigma_near: 0.003,
            sigma_far: 0.010,
            range_near: 0.7,
            range_far: 3.0,
            angular_max: 0.1f64.to_radians(),
        }
    }

    /// Every error (bias, σ, angular jitter) multiplied by `s` (benchmarks of how results
    /// degrade with noise).
    pub fn scaled(&self, s: f64) -> Self {
        NoiseModel {
            bias_max: self.bias_max * s,
            sigma_near: self.sigma_near * s,
            sigma_far: self.sigma_far * s,
            angular_max: self.angular_max * s,
            ..*self
        }
    }

    /// Statistical σ at range `r`.
    pub fn sigma(&self, r: f64) -> f64 {
        let f = ((r - self.range_near) / (self.range_far - self.range_near)).clamp(0.0, 1.0);
        self.sigma_near + f * (self.sigma_far - self.sigma_near)
    }
}

/// The random stream of one scan.
pub(crate) fn scan_rng(seed: u64, scan: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(scan);
    r
}

pub(crate) fn uniform_sym(rng: &mut ChaCha8Rng, half: f64) -> f64 {
    if half > 0.0 {
        rng.random_range(-half..=half)
    } else {
        0.0
    }
}

pub(crate) fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    z * sigma
}
