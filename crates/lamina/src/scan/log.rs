//! A log of scans: S line scans of N rays each, and the tool pose of each scan.
//!
//! Stored dense (S × N ranges, row-major) so that it crosses to numpy without copies
//! and transforms with one pass over memory. A scanner has one ray count, so every
//! scan of a log has the same N.

use crate::error::{Error, Result};
use crate::frames::{pose_from_zyz, Pose};

/// S scans of `rays` readings each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScanLog {
    /// Readings per scan (N).
    pub rays: usize,
    /// S × N ranges in metres, row-major; invalid readings (0, NaN, out of range) are kept.
    pub ranges: Vec<f64>,
    /// Tool pose of each scan in the base frame: x, y, z (m), α, β, γ (rad, ZYZ).
    pub poses: Vec<[f64; 6]>,
    /// Time stamp of each scan in seconds (NaN where the log has none).
    pub stamps: Vec<f64>,
}

impl ScanLog {
    pub fn new(rays: usize) -> Self {
        ScanLog {
            rays,
            ..Default::default()
        }
    }

    /// Number of scans S.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// Appends one scan.
    ///
    /// # Errors
    /// `Error::Invalid` if `ranges.len()` differs from the log's ray count.
    pub fn push(&mut self, ranges: &[f64], pose_zyz: [f64; 6], stamp: f64) -> Result<()> {
        if ranges.len() != self.rays {
            return Err(Error::invalid(format!(
                "scan {} has {} readings, the log has {} per scan",
                self.len(),
                ranges.len(),
                self.rays
            )));
        }
        self.ranges.extend_from_slice(ranges);
        self.poses.push(pose_zyz);
        self.stamps.push(stamp);
        Ok(())
    }

    /// Readings of scan `s`.
    pub fn scan(&self, s: usize) -> &[f64] {
        &self.ranges[s * self.rays..(s + 1) * self.rays]
    }

    /// `base_from_tool` of scan `s`.
    pub fn base_from_tool(&self, s: usize) -> Pose {
        pose_of(&self.poses[s])
    }

    /// Checks that the arrays agree in size and the poses are finite.
    pub fn validate(&self) -> Result<()> {
        let s = self.poses.len();
        if self.ranges.len() != s * self.rays || self.stamps.len() != s {
            return Err(Error::invalid(format!(
                "log arrays disagree: {} poses, {} stamps, {} ranges for {} rays per scan",
                s,
                self.stamps.len(),
                self.ranges.len(),
                self.rays
            )));
        }
        if let Some(i) = crate::geom::first_non_finite(&self.poses) {
            return Err(Error::invalid(format!("scan {i} has a non-finite pose")));
        }
        Ok(())
    }
}

/// `base_from_tool` of a ZYZ pose `x y z α β γ`.
pub fn pose_of(p: &[f64; 6]) -> Pose {
    pose_from_zyz([p[0], p[1], p[2]], [p[3], p[4], p[5]])
}
