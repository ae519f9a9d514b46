//! PCL `RadiusOutlierRemoval`: keep points with at least `min_neighbors` other points
//! within `radius`.

use super::finite;
use crate::error::{Error, Result};
use crate::neighbors::NeighborSearch;
use rayon::prelude::*;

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
    let keep: Vec<bool> = points
        .par_iter()
        .map_init(Vec::new, |buf, q| {
            if !finite(q) {
                return false;
            }
            search.within_unsorted(q, p.radius, buf);
            // the count includes the point itself, as PCL's does
            (buf.len() > p.min_neighbors) != p.negative
        })
        .collect();
    Ok((0..points.len()).filter(|&i| keep[i]).collect())
}
