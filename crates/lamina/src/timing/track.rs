//! Arm samples on the host clock and their interpolation.

use crate::error::{Error, Result};
use crate::frames::{matrix_to_zyz, pose_from_zyz};
use nalgebra::{UnitQuaternion, Vector3};

/// Tool poses at increasing host times. `at(t)` interpolates position linearly and
/// orientation by slerp between the samples around `t`; it answers `None` beyond one
/// sample period (the median spacing) outside the samples and across gaps longer than
/// three periods — never a guess.
#[derive(Debug, Clone)]
pub struct PoseTrack {
    t: Vec<f64>,
    p: Vec<Vector3<f64>>,
    q: Vec<UnitQuaternion<f64>>,
    period: f64,
}

impl PoseTrack {
    /// `stamps` (s, strictly increasing after dropping repeats) and ZYZ poses (m, rad).
    ///
    /// # Errors
    /// `Error::Invalid` for fewer than 2 samples, mismatched lengths, non-finite values
    /// or time going back.
    pub fn new(stamps: &[f64], poses: &[[f64; 6]]) -> Result<Self> {
        if stamps.len() != poses.len() {
            return Err(Error::invalid(format!(
                "{} stamps for {} poses",
                stamps.len(),
                poses.len()
            )));
        }
        let mut t = Vec::with_capacity(stamps.len());
        let mut p = Vec::with_capacity(stamps.len());
        let mut q = Vec::with_capacity(stamps.len());
        for (i, (&s, pose)) in stamps.iter().zip(poses).enumerate() {
            if !s.is_finite() || !crate::geom::all_finite(pose) {
                return Err(Error::invalid(format!("arm sample {i} is not finite")));
            }
            if let Some(&last) = t.last() {
                if s < last {
                    return Err(Error::invalid(format!(
                        "arm sample {i}: time goes back ({s} after {last})"
                    )));
                }
                if s == last {
                    continue;
                }
            }
            let iso = pose_from_zyz([pose[0], pose[1], pose[2]], [pose[3], pose[4], pose[5]]);
            t.push(s);
            p.push(iso.translation.vector);
            q.push(iso.rotation);
        }
        if t.len() < 2 {
            return Err(Error::invalid(
                "an arm track needs at least 2 samples at different times",
            ));
        }
        let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let k = dt.len() / 2;
        let (_, &mut period, _) = dt.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        Ok(PoseTrack { t, p, q, period })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Median sample spacing (s).
    pub fn period(&self) -> f64 {
        self.period
    }
    /// First and last sample time.
    pub fn span(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    /// The pose at host time `t` as ZYZ (m, rad), or `None` (see the type's docs).
    pub fn at(&self, t: f64) -> Option<[f64; 6]> {
        let n = self.t.len();
        let j = self.t.partition_point(|&s| s <= t); // first sample after t
        let (a, b) = if j == 0 {
            (0, 1)
        } else if j >= n {
            (n - 2, n - 1)
        } else {
            (j - 1, j)
        };
        let (ta, tb) = (self.t[a], self.t[b]);
        if t < ta - self.period || t > tb + self.period || tb - ta > 3.0 * self.period {
            return None;
        }
        let f = (t - ta) / (tb - ta);
        let pos = self.p[a] + (self.p[b] - self.p[a]) * f;
        let rot = if (0.0..=1.0).contains(&f) {
            self.q[a]
                .try_slerp(&self.q[b], f, 1e-12)
                .unwrap_or(if f < 0.5 { self.q[a] } else { self.q[b] })
        } else {
            // within one period outside: continue the rotation at the same rate
            let d = self.q[b] * self.q[a].inverse();
            UnitQuaternion::from_scaled_axis(d.scaled_axis() * f) * self.q[a]
        };
        let [al, be, ga] = matrix_to_zyz(rot.to_rotation_matrix().matrix());
        Some([pos.x, pos.y, pos.z, al, be, ga])
    }
}
