//! Point filters with PCL's semantics: PassThrough and CropBox, statistical and radius
//! outlier removal, VoxelGrid, normal estimation and moving least squares.
//!
//! Each filter is a free function over points (n × 3, metres) and a parameter struct
//! with PCL's defaults and meanings, returning the indices it keeps (or a new cloud
//! for the resampling ones). Non-finite points are always dropped, as PCL's filters do.
//! Neighbour queries go through [`crate::neighbors::NeighborSearch`]. This module
//! must not segment (see `segment`).

mod mls;
mod normals;
mod pass_through;
mod radius_outlier;
mod statistical_outlier;
mod voxel_grid;

pub use mls::{moving_least_squares, MlsParams, MlsResult, Upsampling};
pub use normals::{estimate_normals, pca_normal, NormalParams, Normals};
pub use pass_through::{crop_box, pass_through, Axis, CropBoxParams, PassThroughParams};
pub use radius_outlier::{radius_outlier, RadiusOutlierParams};
pub use statistical_outlier::{statistical_outlier, SorParams, SorResult};
pub use voxel_grid::{voxel_grid, VoxelGridParams, VoxelMode};

#[inline]
pub(crate) fn finite(p: &[f64; 3]) -> bool {
    p[0].is_finite() && p[1].is_finite() && p[2].is_finite()
}
