//! The line-scanner model. Default: the thesis's SICK LMS400 setting.

use crate::error::{Error, Result};

/// A 2D line scanner. Ray k has angle θ_k = start + k·step and its reading ρ_k maps to
/// the scan plane as x = ρ·sin θ, y = ρ·cos θ, z = 0 (the thesis convention: θ = 90°
/// is the scanner's optical axis, +x of the laser frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scanner {
    /// First ray angle (radians).
    pub start_angle: f64,
    /// Last ray angle (radians), inclusive.
    pub end_angle: f64,
    /// Angular step (radians, > 0).
    pub step: f64,
    /// Shortest valid range (metres).
    pub range_min: f64,
    /// Longest valid range (metres).
    pub range_max: f64,
    /// Scan rate (Hz).
    pub rate_hz: f64,
}

impl Default for Scanner {
    /// SICK LMS400 as used in the thesis: 55°…125° at 0.5° (141 rays), 0.7–3 m, 190 Hz.
    fn default() -> Self {
        Scanner {
            start_angle: 55f64.to_radians(),
            end_angle: 125f64.to_radians(),
            step: 0.5f64.to_radians(),
            range_min: 0.7,
            range_max: 3.0,
            rate_hz: 190.0,
        }
    }
}

impl Scanner {
    /// Checks the parameters (finite, step > 0, end ≥ start, 0 ≤ min < max, rate > 0,
    /// at most 100 000 rays).
    pub fn validate(&self) -> Result<()> {
        let all = [
            self.start_angle,
            self.end_angle,
            self.step,
            self.range_min,
            self.range_max,
            self.rate_hz,
        ];
        if !crate::geom::all_finite(&all) {
            return Err(Error::invalid("scanner parameters must be finite"));
        }
        if self.step <= 0.0 {
            return Err(Error::invalid(format!(
                "scanner angular step must be > 0, got {}",
                self.step
            )));
        }
        if self.end_angle < self.start_angle {
            return Err(Error::invalid("scanner end angle is before its start angle"));
        }
        if !(self.range_min >= 0.0 && self.range_max > self.range_min) {
            return Err(Error::invalid(format!(
                "scanner range limits must satisfy 0 ≤ min < max, got {}…{}",
                self.range_min, self.range_max
            )));
        }
        if self.rate_hz <= 0.0 {
            return Err(Error::invalid("scanner rate must be > 0 Hz"));
        }
        if self.rays() > 100_000 {
            return Err(Error::invalid(format!(
                "scanner would have {} rays (more than 100000)",
                self.rays()
            )));
        }
        Ok(())
    }

    /// Number of rays, N = round((end − start)/step) + 1 (141 for the LMS400 default).
    pub fn rays(&self) -> usize {
        ((self.end_angle - self.start_angle) / self.step).round() as usize + 1
    }

    /// Angle of ray `k` (radians).
    pub fn angle(&self, k: usize) -> f64 {
        self.start_angle + k as f64 * self.step
    }

    /// `(sin θ_k, cos θ_k)` for every ray.
    pub fn sin_cos_table(&self) -> Vec<(f64, f64)> {
        (0..self.rays()).map(|k| self.angle(k).sin_cos()).collect()
    }

    /// Is reading `r` a valid range (finite and within the limits, inclusive)?
    #[inline]
    pub fn is_valid(&self, r: f64) -> bool {
        r.is_finite() && r >= self.range_min && r <= self.range_max
    }

    /// Point of reading `rho` on ray `k` in the scan plane (laser frame, z = 0).
    #[inline]
    pub fn polar_to_plane(&self, rho: f64, k: usize) -> [f64; 3] {
        let (s, c) = self.angle(k).sin_cos();
        [rho * s, rho * c, 0.0]
    }
}
