//! Convex hulls: 2D (Andrew's monotone chain, exact on the given coordinates) and 3D
//! (parry's quickhull, triangulated facets as qhull's `Qt` gives them to PCL).

use crate::error::{Error, Result};
use nalgebra::Point3;

/// Indices of the 2D convex hull of `pts`, counter-clockwise, without collinear points
/// on its edges. Fewer than 3 distinct points give what there is.
pub fn convex_hull_2d(pts: &[[f64; 2]]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pts.len())
        .filter(|&i| pts[i][0].is_finite() && pts[i][1].is_finite())
        .collect();
    idx.sort_by(|&a, &b| pts[a][0].total_cmp(&pts[b][0]).then(pts[a][1].total_cmp(&pts[b][1])));
    idx.dedup_by(|a, b| pts[*a] == pts[*b]);
    if idx.len() < 3 {
        return idx;
    }
    let cross = |o: usize, a: usize, b: usize| {
        (pts[a][0] - pts[o][0]) * (pts[b][1] - pts[o][1]) - (pts[a][1] - pts[o][1]) * (pts[b][0] - pts[o][0])
    };
    let mut hull: Vec<usize> = Vec::with_capacity(2 * idx.len());
    for &i in idx.iter().chain(idx.iter().rev().skip(1)) {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0 {
            hull.pop();
        }
        hull.push(i);
    }
    hull.pop();
    hull
}

/// 3D convex hull: (vertices, triangles). Non-finite points are ignored.
///
/// # Errors
/// `Error::Invalid` for fewer than 4 finite points or a flat (coplanar) set.
pub fn convex_hull_3d(points: &[[f64; 3]]) -> Result<(Vec<[f64; 3]>, Vec<[u32; 3]>)> {
    let pts: Vec<Point3<f64>> = points
        .iter()
        .filter(|p| crate::geom::all_finite(*p))
        .map(|p| Point3::new(p[0], p[1], p[2]))
        .collect();
    if pts.len() < 4 {
        return Err(Error::invalid(format!(
            "a 3D convex hull needs ≥ 4 points, got {}",
            pts.len()
        )));
    }
    let (v, f) = parry3d_f64::transformation::try_convex_hull(&pts)
        .map_err(|e| Error::invalid(format!("convex hull failed: {e:?}")))?;
    if f.len() < 4 {
        return Err(Error::invalid("the points are coplanar: no 3D hull"));
    }
    Ok((v.iter().map(|p| [p.x, p.y, p.z]).collect(), f))
}
