//! PCL `StatisticalOutlierRemoval`: for every point, the mean distance to its k nearest
//! neighbours (itself excluded); the threshold is mean + `stddev_mul` · (sample standard
//! deviation) of those means over the cloud; points at or below it are kept.

use super::finite;
use crate::error::{Error, Result};
use crate::neighbors::{par_map_knn, NeighborSearch};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SorParams {
    /// Neighbours per point (PCL `setMeanK`).
    pub mean_k: usize,
    /// Multiplier of the standard deviation (PCL `setStddevMulThresh`).
    pub stddev_mul: f64,
    /// Keep the outliers instead.
    pub negative: bool,
}

impl Default for SorParams {
    fn default() -> Self {
        SorParams {
            mean_k: 50,
            stddev_mul: 1.0,
            negative: false,
        }
    }
}

/// What the filter kept, and the statistics it used.
#[derive(Debug, Clone, PartialEq)]
pub struct SorResult {
    pub kept: Vec<usize>,
    /// Mean kNN distance of every point (NaN for non-finite points).
    pub mean_distances: Vec<f64>,
    pub threshold: f64,
}

/// Runs the filter; `search` must be built over `points`.
///
/// # Errors
/// `Error::Invalid` if `mean_k` is 0 or not smaller than the number of finite points,
/// or the multiplier is not finite.
pub fn statistical_outlier(points: &[[f64; 3]], search: &dyn NeighborSearch, p: &SorParams) -> Result<SorResult> {
    let n_finite = points.iter().filter(|q| finite(q)).count();
    if p.mean_k == 0 || p.mean_k >= n_finite {
        return Err(Error::invalid(format!(
            "statistical outlier removal: mean_k = {} needs 1 ≤ k < the {n_finite} finite points",
            p.mean_k
        )));
    }
    if !p.stddev_mul.is_finite() {
        return Err(Error::invalid("statistical outlier removal: stddev_mul must be finite"));
    }
    let means: Vec<f64> = par_map_knn(search, points, p.mean_k + 1, false, f64::NAN, |_, _, nb| {
        // the nearest is the point itself (or a duplicate at distance 0): leave it out
        let (sum, min) = nb.iter().fold((0.0, f64::INFINITY), |(s, m), nb| {
            let d = nb.dist_squared.sqrt();
            (s + d, f64::min(m, d))
        });
        (sum - min) / p.mean_k as f64
    });
    let (mut sum, mut sq, mut n) = (0.0, 0.0, 0.0);
    for &m in means.iter().filter(|m| m.is_finite()) {
        sum += m;
        sq += m * m;
        n += 1.0;
    }
    let mean = sum / n;
    let var = if n > 1.0 {
        ((sq - sum * sum / n) / (n - 1.0)).max(0.0)
    } else {
        0.0
    };
    let threshold = mean + p.stddev_mul * var.sqrt();
    let kept = (0..points.len())
        .filter(|&i| means[i].is_finite() && ((means[i] <= threshold) != p.negative))
        .collect();
    Ok(SorResult {
        kept,
        mean_distances: means,
        threshold,
    })
}
