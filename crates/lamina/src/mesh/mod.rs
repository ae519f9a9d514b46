//! Triangle meshes: the indexed mesh type shared by the simulator (scene geometry) and
//! the readers/writers, and the meshers (the scan-grid mesher, watertight closing).
//!
//! This module holds geometry only; it must not read files (see `io`).

mod passes;
mod planarity;
mod proximity;
mod quadedge;
mod scangrid;
mod trimesh;
mod viewpoint;
mod watertight;

pub use passes::MergeStats;
pub use planarity::{planar_embedding, Embedding};
pub use proximity::{proximity_mesh, ProximityMesh, ProximityParams};
pub use quadedge::Delaunay;
pub use scangrid::{scan_grid_mesh, ScanGridMesh, ScanGridParams};
pub use trimesh::TriMesh;
pub use viewpoint::{viewpoint_mesh, ViewpointMesh, ViewpointParams};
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

/// A swept cloud's readings on their (scan, ray) grid: the finite point at each grid
/// position, the grid edges to the next ray and to the next scan with their lengths, and
/// the median length in each direction. Shared by the meshers that use the scan grid.
pub(crate) struct ScanGrid {
    pub at: rustc_hash::FxHashMap<(u32, u32), u32>,
    /// (i, j, length, along a scan: j is ray r + 1 of the same scan; else scan s + 1).
    pub edges: Vec<(u32, u32, f64, bool)>,
    pub ray_step: f64,
    pub scan_step: f64,
}

impl ScanGrid {
    pub fn new(points: &[[f64; 3]], scan: &[u32], ray: &[u32]) -> ScanGrid {
        let mut at = rustc_hash::FxHashMap::default();
        for i in 0..points.len() {
            if points[i].iter().all(|c| c.is_finite()) {
                at.insert((scan[i], ray[i]), i as u32);
            }
        }
        let mut edges = vec![];
        for (&(s, r), &i) in &at {
            for (along, key) in [(true, (s, r + 1)), (false, (s + 1, r))] {
                if let Some(&j) = at.get(&key) {
                    let (p, q) = (points[i as usize], points[j as usize]);
                    let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                    edges.push((i, j, d, along));
                }
            }
        }
        let med = |along: bool| median(edges.iter().filter(|e| e.3 == along).map(|e| e.2).collect());
        let (ray_step, scan_step) = (med(true), med(false));
        ScanGrid {
            at,
            edges,
            ray_step,
            scan_step,
        }
    }
}
