//! Live mode: scans consumed one at a time while the arm moves, the cloud, the proximity
//! graph, the mesh, the table plane and the objects above it kept up to date without
//! starting over.
//!
//! Per scan: its readings → base-frame points (the same code as `transform_log`, so the
//! live cloud is the offline cloud bit for bit); the points inserted into the proximity
//! graph (its incremental insertion); the strip of grid quads to the previous scan
//! meshed (`mesh::GridStrips`, the offline scan-grid mesher's tests); each new point
//! classified against the current table plane and, when above it, joined to the objects
//! within the cluster tolerance (a radius query on the graph, union–find).
//! The plane is fitted by RANSAC on an evenly spaced sample of at most `plane_sample`
//! points when the cloud reaches `first_fit` points and again each time it has grown by
//! `refit_factor` (then the classification and the objects are redone from the graph:
//! amortised O(1) per point). [`LiveSession::finish`] refits once on the whole cloud's
//! sample and returns the offline results: the mesh equal to `scan_grid_mesh` with the
//! same `max_edge`, the plane equal to `ransac_plane` on the same sample, the objects
//! equal to `euclidean_clusters` on the points above it.
//!
//! Must not: filter or move points (smoothing is offline), read files, or sleep (pacing
//! is the caller's).

mod objects;
mod passes;
mod session;

pub use session::LiveSession;

use crate::neighbors::GraphParams;
use crate::segment::PlaneParams;

/// Options of a [`LiveSession`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveParams {
    pub graph: GraphParams,
    /// Longest mesh edge (m); `None`: 3 × the larger median grid step of the first
    /// `warmup_scans` scans (the offline default, estimated early).
    pub max_edge: Option<f64>,
    pub min_view_cos: f64,
    pub warmup_scans: usize,
    pub plane: PlaneParams,
    /// Most points the RANSAC sees (an evenly spaced sample of the cloud).
    pub plane_sample: usize,
    /// Cloud size of the first plane fit, and the growth factor between fits.
    pub first_fit: usize,
    pub refit_factor: f64,
    /// Heights above the plane (m) of the points that belong to objects.
    pub height: (f64, f64),
    /// Objects: points closer than this are one object (m); objects smaller than
    /// `min_object` points are not reported.
    pub tolerance: f64,
    pub min_object: usize,
    /// Duplicate suppression for long runs over the same objects: a reading within this
    /// distance (m) of a point of an earlier *pass* is dropped (a pass ends where the
    /// sweep turns back or jumps), so points of different passes stay pairwise farther
    /// apart than it while each pass keeps its whole grid; `None`: keep every reading.
    pub dedup: Option<f64>,
    /// A scan whose sensor moved more than this many times the median move of the scans
    /// before it (a pose jump, or scans dropped) starts a new grid: no triangles across.
    pub jump: f64,
}

impl Default for LiveParams {
    fn default() -> Self {
        LiveParams {
            graph: GraphParams::default(),
            max_edge: None,
            min_view_cos: 0.1,
            warmup_scans: 20,
            plane: PlaneParams::default(),
            plane_sample: 20_000,
            first_fit: 5_000,
            refit_factor: 2.0,
            height: (0.01, 0.5),
            tolerance: 0.02,
            min_object: 100,
            dedup: None,
            jump: 20.0,
        }
    }
}

/// What one scan did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanUpdate {
    pub points: usize,
    pub triangles: usize,
    /// The plane was (re)fitted on this scan.
    pub refit: bool,
    /// Readings dropped as duplicates of earlier scans.
    pub duplicates: usize,
    /// The scan started a new grid (a pose jump).
    pub jumped: bool,
}
