//! PCL `RadiusOutlierRemoval`: keep points with at least `min_neighbors` other points
//! within `radius`.
//!
//! Counted without collecting the neighbourhood: a point has at least m others within r
//! exactly when its (m + 1)-th nearest indexed point (itself the first) lies within r —
//! one k-nearest query with k = m + 1, bounded by r (the structures prune with it),
//! instead of a radius query that, on a dense cloud, gathers hundreds of points to count
//! them. Exact either way: when the (m + 1)-th nearest is within r the bounded query is
//! the plain one; when it is not, fewer than m + 1 points lie within r, and no answer of
//! real points can hold m + 1 of them.

use super::finite;
use crate::error::{Error, Result};
use crate::neighbors::{par_map_points, NeighborSearch};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusOutlierParams {
    /// Search radius (PCL `setRadiusSearch`), metres.
    pub radius: f64,
    /// Neighbours needed besides the point itself (PCL `setMinNeighborsInRadius`).
    pub min_neighbors: usize,
    pub negative: bool,
}

impl Default for RadiusOutlierParams {
    fn default() -> Self {
        RadiusOutlierParams {
            radius: 0.01,
            min_neighbors: 5,
            negative: false,
        }
    }
}

pub fn radius_outlier(points: &[[f64; 3]], search: &dyn NeighborSearch, p: &RadiusOutlierParams) -> Result<Vec<usize>> {
    if !(p.radius > 0.0 && p.radius.is_finite()) {
        return Err(Error::invalid(format!(
            "radius outlier removal: radius {} must be > 0",
            p.radius
        )));
    }
    let k = p.min_neighbors.saturating_add(1);
    let r2 = p.radius * p.radius;
    let keep: Vec<bool> = par_map_points(search, points, false, |_, q, buf| {
        if !finite(q) {
            return false;
        }
        // the count includes the point itself, as PCL's does: m others = m + 1 within r
        search.knn_bounded_unsorted(q, k, r2, buf);
        let enough = buf.len() == k && buf.iter().all(|n| n.dist_squared <= r2);
        enough != p.negative
    });
    Ok((0..points.len()).filter(|&i| keep[i]).collect())
}
