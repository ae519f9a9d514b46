//! Triangle meshes: the indexed mesh type shared by the simulator (scene geometry) and
//! the readers/writers, and the meshers (the scan-grid mesher, watertight closing).
//!
//! This module holds geometry only; it must not read files (see `io`).

mod grid;
mod passes;
mod planarity;
mod proximity;
mod quadedge;
mod scangrid;
mod strips;
mod trimesh;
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
pub use trimesh::TriMesh;
pub use viewpoint::viewpoint_mesh;
/// The viewpoint triangulation's parameters and result (those of every grid mesher).
pub type ViewpointParams = GridMeshParams;
pub type ViewpointMesh = GridMesh;
pub use watertight::{watertight_mesh, WatertightParams};

/// The median of `v` (0 when empty).
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let m = v.len() / 2;
    v.select_nth_unstable_by(m, f64::total_cmp);
    v[m]
}
