//! Segmentation with PCL's semantics: RANSAC planes (optionally constrained to a normal
//! direction), projection on a plane, convex hulls (2D on the plane, 3D of a cloud), the
//! polygonal prism above a hull, and Euclidean cluster extraction; plus the pipeline
//! that chains every filter and segmentation step as the thesis does (Table 3.1).
//!
//! Steps take points and parameter structs and return indices or models; the pipeline
//! owns the order and the bookkeeping. This module must not mesh.

mod config;
mod euclidean_cluster;
mod hull;
mod pipeline;
mod prism;
mod ransac_plane;

pub use crate::config::OneOrThree;
pub use config::{
    ClusterSection, CropBoxSection, DownsampleKind, MlsSection, NeighborKind, NeighborsSection, NormalsSection,
    PassThroughSection, PipelineFile, PlaneSection, PrismSection, RadiusOutlierSection, SorSection, UpsamplingKind,
    VoxelGridSection,
};
pub use euclidean_cluster::{euclidean_clusters, ClusterParams};
pub use hull::{convex_hull_2d, convex_hull_3d};
pub use pipeline::{run_pipeline, PipelineConfig, PipelineResult, PlaneReport, StageReport};
pub use prism::{plane_basis, polygonal_prism, project_on_plane, PrismParams};
pub use ransac_plane::{fit_plane_least_squares, ransac_plane, Plane, PlaneParams};
