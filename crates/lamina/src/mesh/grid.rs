//! What the grid meshers (the scan-grid mesher and the viewpoint triangulation) share:
//! the readings on their (scan, ray) grid, the parameters and result type, the per-triangle
//! edge-length and view tests, the per-pass orientation, and the final compaction of the
//! vertices to the readings used.
//! Must not: move points.

use super::passes::MergeStats;
use crate::geom::median;
use crate::geom::TriMesh;
use nalgebra::Vector3;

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

/// Parameters of the grid meshers ([`super::scan_grid_mesh`], [`super::viewpoint_mesh`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridMeshParams {
    /// Longest edge kept, metres; `None`: 3 × the median grid edge (ray and scan
    /// directions taken separately, the larger).
    pub max_edge: Option<f64>,
    /// Smallest cosine between a triangle's normal and the direction to its sensor
    /// (0.1 ≈ triangles seen at up to 84° from head-on are kept).
    pub min_view_cos: f64,
    /// A later pass's triangle is dropped when a vertex lies within this distance of
    /// the surface meshed before (all three without `zip`), metres; `None`: `max_edge` / 8
    /// (about the noise after MLS).
    pub overlap: Option<f64>,
    /// A new pass starts where the sensor moves more than this many times its median
    /// step between scans.
    pub pass_jump: f64,
    /// Zipper the seams between passes (strips up to 2 × `max_edge` wide).
    pub zip: bool,
}

impl Default for GridMeshParams {
    fn default() -> Self {
        GridMeshParams {
            max_edge: None,
            min_view_cos: 0.1,
            overlap: None,
            pass_jump: 20.0,
            zip: true,
        }
    }
}

/// What a grid mesher made.
#[derive(Debug, Clone)]
pub struct GridMesh {
    /// Vertices are the cloud points used (`source` gives their cloud index).
    pub mesh: TriMesh,
    pub source: Vec<u32>,
    /// The pass of each triangle.
    pub pass: Vec<u32>,
    pub max_edge: f64,
    pub passes: usize,
    /// Triangles dropped by the edge-length test (with those spanning two passes) and
    /// by the view test.
    pub rejected_edge: usize,
    pub rejected_view: usize,
    /// What merging the passes did (overlaps, zippered seams).
    pub merge: MergeStats,
}

/// A candidate triangle's tests.
pub(crate) enum Candidate {
    /// An edge is longer than `max_edge`.
    Long,
    /// No normal or no direction to the sensor.
    Degenerate,
    /// The cosine between its normal (in its winding) and the direction to the mean of
    /// its vertices' viewpoints.
    Facing(f64),
}

pub(crate) fn candidate(pts: &[[f64; 3]], vp: &[[f64; 3]], t: [u32; 3], max_edge: f64) -> Candidate {
    let q = t.map(|i| Vector3::from(pts[i as usize]));
    let max2 = max_edge * max_edge;
    if (q[0] - q[1]).norm_squared() > max2 || (q[1] - q[2]).norm_squared() > max2 || (q[2] - q[0]).norm_squared() > max2
    {
        return Candidate::Long;
    }
    let n = (q[1] - q[0]).cross(&(q[2] - q[0]));
    let eye = t.iter().map(|&i| Vector3::from(vp[i as usize])).sum::<Vector3<f64>>() / 3.0;
    let view = eye - (q[0] + q[1] + q[2]) / 3.0;
    let (ln, lv) = (n.norm(), view.norm());
    if !(ln > 0.0 && lv > 0.0) {
        return Candidate::Degenerate;
    }
    Candidate::Facing(n.dot(&view) / (ln * lv))
}

/// Per pass, the winding that faces the sensor for the majority of its candidates
/// (triangle, pass, cosine), kept for every triangle of the pass so it is consistently
/// oriented; those that then face it less than `min_view_cos` (grazing, or folds in the
/// noise) are dropped. Returns the triangles and how many were dropped.
pub(crate) fn orient_passes(
    cand: &[([u32; 3], u32, f64)],
    passes: usize,
    min_view_cos: f64,
) -> (Vec<([u32; 3], u32)>, usize) {
    let mut votes = vec![0i64; passes];
    for &(_, pa, cos) in cand {
        votes[pa as usize] += if cos > 0.0 { 1 } else { -1 };
    }
    let mut tris = Vec::with_capacity(cand.len());
    let mut dropped = 0;
    for &(t, pa, cos) in cand {
        let flip = votes[pa as usize] < 0;
        if (if flip { -cos } else { cos }) < min_view_cos {
            dropped += 1;
        } else {
            tris.push((if flip { [t[0], t[2], t[1]] } else { t }, pa));
        }
    }
    (tris, dropped)
}

/// The mesh over the points the triangles use (in order of first use), with each
/// vertex's cloud index and each triangle's pass.
pub(crate) fn compact(pts: &[[f64; 3]], tris: &[([u32; 3], u32)]) -> (TriMesh, Vec<u32>, Vec<u32>) {
    let mut remap = vec![u32::MAX; pts.len()];
    let mut mesh = TriMesh::default();
    let mut source = vec![];
    let mut pass = Vec::with_capacity(tris.len());
    for &(t, pa) in tris {
        let o = t.map(|i| {
            if remap[i as usize] == u32::MAX {
                remap[i as usize] = mesh.vertices.len() as u32;
                mesh.vertices.push(pts[i as usize]);
                source.push(i);
            }
            remap[i as usize]
        });
        mesh.triangles.push(o);
        pass.push(pa);
    }
    (mesh, source, pass)
}
