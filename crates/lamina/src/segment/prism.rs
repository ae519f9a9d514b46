//! Objects on the table (PCL `ProjectInliers` + `ConvexHull` + `ExtractPolygonalPrismData`):
//! the points whose height above the plane lies in [h_min, h_max] and whose projection
//! on the plane falls inside the hull polygon.

use super::ransac_plane::Plane;
use crate::error::{Error, Result};
use nalgebra::Vector3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrismParams {
    /// Lowest height above the plane (metres, along its normal).
    pub height_min: f64,
    pub height_max: f64,
}

impl Default for PrismParams {
    fn default() -> Self {
        PrismParams {
            height_min: 0.005,
            height_max: 0.5,
        }
    }
}

/// An orthonormal basis (u, v) of the plane, with u × v = n.
pub fn plane_basis(pl: &Plane) -> ([f64; 3], [f64; 3]) {
    let n = Vector3::from(pl.normal);
    let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = helper.cross(&n).normalize();
    let v = n.cross(&u);
    (u.into(), v.into())
}

/// Orthogonal projections of points on the plane.
pub fn project_on_plane(points: &[[f64; 3]], pl: &Plane) -> Vec<[f64; 3]> {
    points
        .iter()
        .map(|p| {
            let d = pl.distance(p);
            [
                p[0] - d * pl.normal[0],
                p[1] - d * pl.normal[1],
                p[2] - d * pl.normal[2],
            ]
        })
        .collect()
}

/// Coordinates of `p` in the basis (u, v).
pub(crate) fn uv(p: &[f64; 3], u: &[f64; 3], v: &[f64; 3]) -> [f64; 2] {
    [
        p[0] * u[0] + p[1] * u[1] + p[2] * u[2],
        p[0] * v[0] + p[1] * v[1] + p[2] * v[2],
    ]
}

/// Crossing-number point-in-polygon test (boundary counts as inside on lower/left edges).
fn inside(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            c = !c;
        }
    }
    c
}

/// Indices (of `cand`) of the points in the prism above `hull` (points on the plane, in
/// order around it) between the two heights. The plane's normal sets "above".
///
/// # Errors
/// `Error::Invalid` for a hull of fewer than 3 points or `height_min > height_max`.
pub fn polygonal_prism(
    points: &[[f64; 3]],
    cand: &[usize],
    pl: &Plane,
    hull: &[[f64; 3]],
    p: &PrismParams,
) -> Result<Vec<usize>> {
    if hull.len() < 3 {
        return Err(Error::invalid(format!(
            "the prism needs a hull of ≥ 3 points, got {}",
            hull.len()
        )));
    }
    if !(p.height_min <= p.height_max) {
        return Err(Error::invalid(format!(
            "prism heights [{}, {}] are not an interval",
            p.height_min, p.height_max
        )));
    }
    let (u, v) = plane_basis(pl);
    let poly: Vec<[f64; 2]> = hull.iter().map(|h| uv(h, &u, &v)).collect();
    let (lo, hi) = poly.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), q| {
        ([lo[0].min(q[0]), lo[1].min(q[1])], [hi[0].max(q[0]), hi[1].max(q[1])])
    });
    Ok(cand
        .iter()
        .copied()
        .filter(|&i| {
            let q = &points[i];
            if !crate::filter::finite(q) {
                return false;
            }
            let h = pl.distance(q);
            if h < p.height_min || h > p.height_max {
                return false;
            }
            let w = uv(q, &u, &v); // the projection has the same (u, v)
            w[0] >= lo[0] && w[0] <= hi[0] && w[1] >= lo[1] && w[1] <= hi[1] && inside(&poly, w)
        })
        .collect())
}
