//! RANSAC plane fitting (PCL `SACSegmentation` with `SACMODEL_PLANE` / `SAC_RANSAC`, or
//! `SACMODEL_PERPENDICULAR_PLANE` when an axis is given).
//!
//! Hypotheses from 3 distinct random points (seeded ChaCha8, so results are
//! reproducible); inliers are points within `threshold`; the number of iterations adapts
//! as PCL's: k = log(1 − p) / log(1 − w³) with w the best inlier ratio so far, capped at
//! `iterations`. Hypotheses are drawn sequentially and scored in batches (4 first, then as
//! many as k still asks, ≤ 32) — in parallel over hypotheses, or over the points for large
//! clouds — the earliest best one winning, so the result does not depend on the thread count. With
//! `optimize` (PCL's default) the winner is refitted by least squares to its inliers and
//! the inliers are selected again.

use crate::error::{Error, Result};
use crate::filter::pca_normal;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// A plane in Hessian normal form: n·p + d = 0 with |n| = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: [f64; 3],
    pub d: f64,
}

impl Plane {
    /// Signed distance of `p` (positive on the side the normal points to).
    #[inline]
    pub fn distance(&self, p: &[f64; 3]) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] + self.d
    }
    /// `[a, b, c, d]`.
    pub fn coefficients(&self) -> [f64; 4] {
        [self.normal[0], self.normal[1], self.normal[2], self.d]
    }
    /// The same plane with the normal reversed.
    pub fn flipped(&self) -> Plane {
        Plane {
            normal: self.normal.map(|x| -x),
            d: -self.d,
        }
    }
    fn through(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> Option<Plane> {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let scale = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if !(l > 1e-12 * scale.sqrt()) || !l.is_finite() {
            return None; // collinear sample
        }
        let n = n.map(|x| x / l);
        Some(Plane {
            normal: n,
            d: -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]),
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneParams {
    /// Inlier distance (PCL `setDistanceThreshold`), metres.
    pub threshold: f64,
    /// Most hypotheses (PCL `setMaxIterations`).
    pub iterations: usize,
    /// Wanted probability of an outlier-free sample (PCL `setProbability`, 0.99).
    pub probability: f64,
    /// Least-squares refinement on the inliers (PCL `setOptimizeCoefficients`, default on).
    pub optimize: bool,
    /// Constrain the normal to within `eps_angle` (radians) of this axis
    /// (`SACMODEL_PERPENDICULAR_PLANE`: the plane is perpendicular to the axis).
    pub axis: Option<([f64; 3], f64)>,
    pub seed: u64,
}

impl Default for PlaneParams {
    fn default() -> Self {
        PlaneParams {
            threshold: 0.01,
            iterations: 1000,
            probability: 0.99,
            optimize: true,
            axis: None,
            seed: 0,
        }
    }
}

/// Least-squares plane through points (PCA): the normal is the direction of least variance.
pub fn fit_plane_least_squares(points: &[[f64; 3]], idx: &[usize]) -> Option<Plane> {
    let (c, n, _, _) = pca_normal(points, idx.iter().copied())?;
    Some(Plane {
        normal: n,
        d: -(n[0] * c[0] + n[1] * c[1] + n[2] * c[2]),
    })
}

fn inliers(points: &[[f64; 3]], cand: &[usize], pl: &Plane, t: f64) -> Vec<usize> {
    cand.iter()
        .copied()
        .filter(|&i| pl.distance(&points[i]).abs() <= t)
        .collect()
}

fn axis_ok(pl: &Plane, axis: &Option<([f64; 3], f64)>) -> bool {
    match axis {
        None => true,
        Some((a, eps)) => {
            let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let c = ((pl.normal[0] * a[0] + pl.normal[1] * a[1] + pl.normal[2] * a[2]) / l)
                .abs()
                .min(1.0);
            c.acos() <= *eps
        }
    }
}

/// Fits a plane to the finite points among `cand` (indices into `points`).
/// Returns the plane and its inliers (ascending), or `None` when no hypothesis
/// has 3 inliers (e.g. no plane is there, or fewer than 3 points).
///
/// # Errors
/// `Error::Invalid` for a threshold that is not > 0, a probability outside (0, 1), or
/// an axis of zero length.
pub fn ransac_plane(points: &[[f64; 3]], cand: &[usize], p: &PlaneParams) -> Result<Option<(Plane, Vec<usize>)>> {
    if !(p.threshold > 0.0 && p.threshold.is_finite()) {
        return Err(Error::invalid(format!("plane threshold {} must be > 0", p.threshold)));
    }
    if !(p.probability > 0.0 && p.probability < 1.0) {
        return Err(Error::invalid(format!(
            "plane probability {} must be in (0, 1)",
            p.probability
        )));
    }
    if let Some((a, eps)) = p.axis {
        if !(crate::geom::all_finite(&a) && a.iter().any(|v| *v != 0.0) && eps >= 0.0) {
            return Err(Error::invalid("plane axis must be a non-zero vector and eps_angle ≥ 0"));
        }
    }
    let cand: Vec<usize> = cand
        .iter()
        .copied()
        .filter(|&i| crate::filter::finite(&points[i]))
        .collect();
    let n = cand.len();
    if n < 3 || p.iterations == 0 {
        return Ok(None);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let mut best: Option<(usize, Plane)> = None;
    let mut needed = p.iterations as f64;
    let mut done = 0usize;
    let mut skipped = 0usize;
    while (done as f64) < needed && done < p.iterations && skipped < 10 * p.iterations + 1000 {
        // batches of hypotheses: 4 at first, then as many as the adaptive count still asks
        // (≤ 32), so that an easy plane stops after a few
        let batch = if best.is_none() {
            4
        } else {
            ((needed - done as f64).ceil() as usize).clamp(1, 32)
        };
        let mut hyps = Vec::with_capacity(batch);
        while hyps.len() < batch && done + hyps.len() < p.iterations && skipped < 10 * p.iterations + 1000 {
            let a = rng.random_range(0..n);
            let b = rng.random_range(0..n);
            let c = rng.random_range(0..n);
            if a == b || b == c || a == c {
                skipped += 1;
                continue;
            }
            match Plane::through(&points[cand[a]], &points[cand[b]], &points[cand[c]]) {
                Some(pl) if axis_ok(&pl, &p.axis) => hyps.push(pl),
                _ => skipped += 1,
            }
        }
        if hyps.is_empty() {
            break;
        }
        let count = |pl: &Plane, idx: &[usize]| {
            idx.iter()
                .filter(|&&i| pl.distance(&points[i]).abs() <= p.threshold)
                .count()
        };
        // exact integer counts, so the parallel split does not change the result
        let scores: Vec<usize> = if n >= 50_000 {
            hyps.iter()
                .map(|pl| cand.par_chunks(16_384).map(|c| count(pl, c)).sum())
                .collect()
        } else {
            hyps.par_iter().map(|pl| count(pl, &cand)).collect()
        };
        for (pl, s) in hyps.iter().zip(scores) {
            done += 1;
            if best.is_none_or(|(bs, _)| s > bs) {
                best = Some((s, *pl));
                let w = s as f64 / n as f64;
                let denom = (1.0 - w * w * w).max(f64::MIN_POSITIVE).ln();
                needed = if denom < 0.0 {
                    ((1.0 - p.probability).ln() / denom).ceil()
                } else {
                    1.0
                };
            }
        }
    }
    let Some((score, mut plane)) = best else {
        return Ok(None);
    };
    if score < 3 {
        return Ok(None);
    }
    let mut inl = inliers(points, &cand, &plane, p.threshold);
    if p.optimize {
        if let Some(refined) = fit_plane_least_squares(points, &inl) {
            // keep the hypothesis's orientation
            let same = refined
                .normal
                .iter()
                .zip(&plane.normal)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                >= 0.0;
            plane = if same { refined } else { refined.flipped() };
            inl = inliers(points, &cand, &plane, p.threshold);
        }
    }
    Ok(Some((plane, inl)))
}
