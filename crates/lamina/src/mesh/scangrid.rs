//! The scan-grid mesher: a swept line scanner samples the surface on a grid — scan s,
//! ray r — so neighbouring readings are neighbours on the surface unless a depth jump
//! or a grazing view separates them (PCL's OrganizedFastMesh does this for range
//! images). Each grid quad (s, r), (s, r+1), (s+1, r), (s+1, r+1) becomes up to two
//! triangles, split along its shorter diagonal; a triangle is kept only if every edge
//! is at most `max_edge` and it faces its vertices' viewpoints at least `min_view_cos`
//! head-on. All triangles of a pass keep the grid's winding (the one that faces the
//! sensor), so a pass is consistently oriented.
//!
//! Multi-pass sweeps: scans are split into passes where the sensor jumps; each pass is
//! meshed alone, then later passes drop the triangles that lie within `overlap` of the
//! surface already meshed, and the seams are zippered (`mesh::passes`).
//!
//! Guarantees: the output is edge-manifold (a grid edge lies in at most two quads, each
//! giving it one triangle; diagonals lie in one quad), each pass is consistently oriented
//! (the grid winding is consistent: adjacent quads traverse their shared edge in opposite
//! directions) and every triangle's normal points toward the sensor. Vertices are cloud points, so
//! the mesh interpolates the (noisy) readings. Bounded work: one pass over the grid.
//! Must not: move points (smoothing belongs to the filters).

use crate::error::{Error, Result};
use crate::mesh::passes::{merge_passes, passes_of, MergeStats};
use crate::mesh::{ScanGrid, TriMesh};
use crate::scan::Cloud;
use nalgebra::Vector3;

/// Parameters of [`scan_grid_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanGridParams {
    /// Longest edge kept, metres; `None`: 3 × the median grid edge (ray and scan
    /// directions taken separately, the larger).
    pub max_edge: Option<f64>,
    /// Smallest |cos| between a triangle's normal and the direction to its sensor
    /// (0.1 ≈ triangles seen at up to 84° from head-on are kept).
    pub min_view_cos: f64,
    /// A later pass's triangle is dropped when its three vertices lie within this
    /// distance of the surface meshed before (metres); `None`: `max_edge` / 8 (about the noise after MLS).
    pub overlap: Option<f64>,
    /// A new pass starts where the sensor moves more than this many times its median
    /// step between scans.
    pub pass_jump: f64,
    /// Zipper the seams between passes (strips up to 2 × `max_edge` wide).
    pub zip: bool,
}

impl Default for ScanGridParams {
    fn default() -> Self {
        ScanGridParams {
            max_edge: None,
            min_view_cos: 0.1,
            overlap: None,
            pass_jump: 20.0,
            zip: true,
        }
    }
}

/// What the mesher made.
#[derive(Debug, Clone)]
pub struct ScanGridMesh {
    /// Vertices are the cloud points used (`source` gives their cloud index).
    pub mesh: TriMesh,
    pub source: Vec<u32>,
    /// The pass of each triangle.
    pub pass: Vec<u32>,
    pub max_edge: f64,
    pub passes: usize,
    /// Triangles dropped by each test.
    pub rejected_edge: usize,
    pub rejected_view: usize,
    pub rejected_overlap: usize,
    /// What merging the passes did (overlaps, zippered seams).
    pub merge: MergeStats,
}

fn v3(p: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// Meshes a cloud that knows its scans, rays and viewpoints (a `.carmen` log's cloud).
///
/// # Errors
/// `Error::Invalid` if the cloud lacks scan, ray or viewpoint attributes, or the
/// parameters are out of range.
pub fn scan_grid_mesh(cloud: &Cloud, p: &ScanGridParams) -> Result<ScanGridMesh> {
    let (Some(scan), Some(ray), Some(vp)) = (&cloud.scan, &cloud.ray, &cloud.viewpoints) else {
        return Err(Error::invalid(
            "the scan-grid mesher needs each point's scan, ray and viewpoint (a .carmen log, or a cloud \
             written by `lamina transform`/`simulate`; the voxel grid drops them)",
        ));
    };
    cloud.validate()?;
    if !(p.min_view_cos >= 0.0 && p.min_view_cos < 1.0 && p.pass_jump > 1.0) {
        return Err(Error::invalid(
            "scan-grid: min_view_cos must be in [0, 1) and pass_jump > 1",
        ));
    }
    let pts = &cloud.points;
    let n = pts.len();
    let grid = ScanGrid::new(pts, scan, ray);
    let at = &grid.at;
    let max_edge = match p.max_edge {
        Some(m) if m > 0.0 && m.is_finite() => m,
        Some(m) => return Err(Error::invalid(format!("scan-grid: max_edge {m} must be > 0"))),
        None => 3.0 * grid.ray_step.max(grid.scan_step),
    };
    let overlap = p.overlap.unwrap_or(max_edge / 8.0);
    let (pass_of, passes) = passes_of(scan, vp, p.pass_jump);
    // candidates in the grid's winding (consistent across the whole grid), with the
    // cosine between their normal and the direction to the sensor
    let mut cand: Vec<([u32; 3], u32, f64)> = vec![];
    let (mut rej_edge, mut rej_view) = (0, 0);
    let max2 = max_edge * max_edge;
    let mut keys: Vec<(u32, u32)> = at.keys().copied().collect();
    keys.sort_unstable();
    let mut try_tri = |t: [u32; 3], pass: u32, cand: &mut Vec<([u32; 3], u32, f64)>| {
        let q = [
            v3(&pts[t[0] as usize]),
            v3(&pts[t[1] as usize]),
            v3(&pts[t[2] as usize]),
        ];
        if (q[0] - q[1]).norm_squared() > max2
            || (q[1] - q[2]).norm_squared() > max2
            || (q[2] - q[0]).norm_squared() > max2
        {
            rej_edge += 1;
            return;
        }
        let nrm = (q[1] - q[0]).cross(&(q[2] - q[0]));
        let c = (q[0] + q[1] + q[2]) / 3.0;
        let eye = (v3(&vp[t[0] as usize]) + v3(&vp[t[1] as usize]) + v3(&vp[t[2] as usize])) / 3.0;
        let view = eye - c;
        let (ln, lv) = (nrm.norm(), view.norm());
        if !(ln > 0.0 && lv > 0.0) {
            rej_view += 1;
            return;
        }
        cand.push((t, pass, nrm.dot(&view) / (ln * lv)));
    };
    for &(s, r) in &keys {
        let pa = pass_of[&s];
        if pass_of.get(&(s + 1)) != Some(&pa) {
            continue;
        }
        let a = at.get(&(s, r)).copied();
        let b = at.get(&(s, r + 1)).copied();
        let c = at.get(&(s + 1, r)).copied();
        let d = at.get(&(s + 1, r + 1)).copied();
        match (a, b, c, d) {
            (Some(a), Some(b), Some(c), Some(d)) => {
                let ad = (v3(&pts[a as usize]) - v3(&pts[d as usize])).norm_squared();
                let bc = (v3(&pts[b as usize]) - v3(&pts[c as usize])).norm_squared();
                if ad <= bc {
                    try_tri([a, b, d], pa, &mut cand);
                    try_tri([a, d, c], pa, &mut cand);
                } else {
                    try_tri([a, b, c], pa, &mut cand);
                    try_tri([b, d, c], pa, &mut cand);
                }
            }
            (Some(a), Some(b), Some(c), None) => try_tri([a, b, c], pa, &mut cand),
            (Some(a), Some(b), None, Some(d)) => try_tri([a, b, d], pa, &mut cand),
            (Some(a), None, Some(c), Some(d)) => try_tri([a, d, c], pa, &mut cand),
            (None, Some(b), Some(c), Some(d)) => try_tri([b, d, c], pa, &mut cand),
            _ => {}
        }
    }
    // per pass, the winding that faces the sensor (the majority: the sweep direction
    // fixes it), kept for every triangle so the pass is consistently oriented; triangles
    // that then face away (folds in the noise) or are grazing are dropped
    let mut votes = vec![0i64; passes];
    for &(_, pa, cos) in &cand {
        votes[pa as usize] += if cos > 0.0 { 1 } else { -1 };
    }
    let mut tris: Vec<([u32; 3], u32)> = Vec::with_capacity(cand.len());
    for &(t, pa, cos) in &cand {
        let flip = votes[pa as usize] < 0;
        let facing = if flip { -cos } else { cos };
        if facing < p.min_view_cos {
            rej_view += 1;
        } else {
            tris.push((if flip { [t[0], t[2], t[1]] } else { t }, pa));
        }
    }
    // later passes give way to earlier ones where they overlap; seams are zippered
    let (tris, merge) = merge_passes(pts, tris, passes, overlap, p.zip.then_some(2.0 * max_edge));
    // compact the vertices to the used points
    let mut remap = vec![u32::MAX; n];
    let mut source = vec![];
    let mut vertices = vec![];
    let mut triangles = Vec::with_capacity(tris.len());
    let mut pass_out = Vec::with_capacity(tris.len());
    for (t, pa) in &tris {
        let mut o = [0u32; 3];
        for k in 0..3 {
            let i = t[k] as usize;
            if remap[i] == u32::MAX {
                remap[i] = vertices.len() as u32;
                vertices.push(pts[i]);
                source.push(i as u32);
            }
            o[k] = remap[i];
        }
        triangles.push(o);
        pass_out.push(*pa);
    }
    Ok(ScanGridMesh {
        mesh: TriMesh { vertices, triangles },
        source,
        pass: pass_out,
        max_edge,
        passes,
        rejected_edge: rej_edge,
        rejected_view: rej_view,
        rejected_overlap: merge.rejected_overlap,
        merge,
    })
}
