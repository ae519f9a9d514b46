//! The meshers: the scan-grid mesher and its relatives, the proximity mesher, watertight
//! closing. The mesh type itself is `geom::TriMesh`.
//!
//! This module holds geometry only; it must not read files (see `io`).

mod grid;
mod passes;
mod planarity;
mod proximity;
mod quadedge;
mod scangrid;
mod strips;
mod viewpoint;
mod watertight;

pub(crate) use grid::ScanGrid;
pub use grid::{GridMesh, GridMeshParams};
pub use passes::MergeStats;
pub use planarity::{planar_embedding, Embedding};
pub use proximity::{proximity_mesh, ProximityMesh, ProximityParams};
pub use quadedge::Delaunay;
pub use scangrid::scan_grid_mesh;
pub use strips::{GridStrips, NO_POINT};
/// The scan-grid mesher's parameters and result (those of every grid mesher).
pub type ScanGridParams = GridMeshParams;
pub type ScanGridMesh = GridMesh;
pub use viewpoint::viewpoint_mesh;
/// The viewpoint triangulation's parameters and result (those of every grid mesher).
pub type ViewpointParams = GridMeshParams;
pub type ViewpointMesh = GridMesh;
pub use watertight::{watertight_mesh, watertight_mesh_with_free, WatertightParams};
