//! PCL `RadiusOutlierRemoval`: keep points with at least `min_neighbors` other points
//! within `radius`.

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
    let keep: Vec<bool> = par_map_points(search, points, false, |_, q, buf| {
        search.within_unsorted(q, p.radius, buf);
        // the count includes the point itself, as PCL's does
        finite(q) && (buf.len() > p.min_neighbors) != p.negative
    });
    Ok((0..points.len()).filter(|&i| keep[i]).collect())
}
