//! Normal estimation (PCL `NormalEstimation`): the normal of a point is the eigenvector of
//! the smallest eigenvalue of its neighbourhood's covariance, its curvature (surface
//! variation) λ0 / (λ0 + λ1 + λ2); normals are turned toward the point's viewpoint.

use crate::error::{Error, Result};
use crate::neighbors::{par_map_knn, par_map_points, NeighborSearch};
use nalgebra::{Matrix3, Vector3};

/// Neighbourhood of a normal: `k` nearest or all within `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalParams {
    K(usize),
    Radius(f64),
}

impl Default for NormalParams {
    fn default() -> Self {
        NormalParams::K(20)
    }
}

/// Normals (unit, toward the viewpoint; NaN where fewer than 3 neighbours) and curvature.
#[derive(Debug, Clone, PartialEq)]
pub struct Normals {
    pub normals: Vec<[f64; 3]>,
    pub curvature: Vec<f64>,
}

/// Centroid, normal, curvature and covariance of a set of points by PCA, or `None` for
/// fewer than 3 points. Two passes (centroid, then deviations) for precision.
pub fn pca_normal(
    points: &[[f64; 3]],
    idx: impl Iterator<Item = usize> + Clone,
) -> Option<([f64; 3], [f64; 3], f64, Matrix3<f64>)> {
    let (mut n, mut s) = (0.0, Vector3::zeros());
    for i in idx.clone() {
        n += 1.0;
        s += Vector3::from(points[i]);
    }
    if n < 3.0 {
        return None;
    }
    let c = s / n;
    let mut cov = Matrix3::zeros();
    for i in idx {
        let d = Vector3::from(points[i]) - c;
        cov += d * d.transpose();
    }
    cov /= n;
    let eig = cov.symmetric_eigen();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let l = order.map(|k| eig.eigenvalues[k].max(0.0));
    let normal = eig.eigenvectors.column(order[0]).normalize();
    let sum = l[0] + l[1] + l[2];
    let curvature = if sum > 0.0 { l[0] / sum } else { 0.0 };
    Some(([c.x, c.y, c.z], [normal.x, normal.y, normal.z], curvature, cov))
}

/// Estimates normals of `points` with neighbours from `search` (built over `points`).
/// `viewpoints`: per point (lamina clouds know theirs), or one for all (PCL's default is
/// the origin).
pub fn estimate_normals(
    points: &[[f64; 3]],
    search: &dyn NeighborSearch,
    p: &NormalParams,
    viewpoints: Option<&[[f64; 3]]>,
    fixed_viewpoint: [f64; 3],
) -> Result<Normals> {
    match *p {
        NormalParams::K(k) if k < 3 => return Err(Error::invalid(format!("normals need k ≥ 3 neighbours, got {k}"))),
        NormalParams::Radius(r) if !(r > 0.0 && r.is_finite()) => {
            return Err(Error::invalid(format!("normal radius {r} must be > 0")))
        }
        _ => {}
    }
    if viewpoints.is_some_and(|v| v.len() != points.len()) {
        return Err(Error::invalid("one viewpoint per point is needed"));
    }
    let nan = ([f64::NAN; 3], f64::NAN);
    let orient = |i: usize, q: &[f64; 3], nb: &[crate::neighbors::Neighbor]| match pca_normal(
        points,
        nb.iter().map(|x| x.index as usize),
    ) {
        None => nan,
        Some((_, n, c, _)) => {
            let vp = viewpoints.map_or(fixed_viewpoint, |v| v[i]);
            let toward = (vp[0] - q[0]) * n[0] + (vp[1] - q[1]) * n[1] + (vp[2] - q[2]) * n[2];
            (if toward < 0.0 { n.map(|x| -x) } else { n }, c)
        }
    };
    let res: Vec<([f64; 3], f64)> = match *p {
        NormalParams::K(k) => par_map_knn(search, points, k, false, nan, orient),
        NormalParams::Radius(r) => par_map_points(search, points, nan, |i, q, buf| {
            search.within_unsorted(q, r, buf);
            orient(i, q, buf)
        }),
    };
    let (normals, curvature) = res.into_iter().unzip();
    Ok(Normals { normals, curvature })
}
