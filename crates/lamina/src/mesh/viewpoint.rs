//! The incremental viewpoint triangulation (thesis §4.1), made robust: the readings are
//! triangulated in the scanner's own 2D domain — u, the distance swept between scans
//! (the median distance between the same rays of consecutive scans, accumulated), and v,
//! the ray index times the median spacing of neighbouring rays — by the exact quad-edge
//! Delaunay triangulation of `quadedge`, scan by scan as they arrive, then lifted back to
//! the points. Unlike the scan-grid mesher it needs no exact grid neighbours: missing
//! readings and uneven scans are triangulated across.
//!
//! A lifted triangle is kept if every edge is at most `max_edge` and it faces its
//! sensor at least `min_view_cos` head-on (as the scan-grid mesher's tests). Guarantees:
//! edge-manifold and consistently oriented (a subset of a planar triangulation, lifted
//! by a map that keeps its orientation; the sign that faces the sensor is chosen by
//! majority, per pass); it terminates (the triangulation's guarantees). Each pass is its own band
//! of the domain; the passes are merged as the scan-grid mesher's are (a later pass gives
//! way where it overlaps, seams zippered: `mesh::passes`).
//! Must not: move points.

use super::quadedge::Delaunay;
use crate::error::{Error, Result};
use crate::geom::median;
use crate::geom::Cloud;
use crate::geom::TriMesh;
use crate::mesh::grid::{candidate, compact, orient_passes, Candidate, GridMesh, GridMeshParams};
use crate::mesh::passes::{merge_passes, passes_of, MergeStats};
use crate::mesh::ScanGrid;
use nalgebra::Vector3;
use rustc_hash::FxHashMap;

/// Triangulates a cloud that knows its scans, rays and viewpoints.
///
/// # Errors
/// `Error::Invalid` without those attributes or with parameters out of range.
pub fn viewpoint_mesh(cloud: &Cloud, p: &GridMeshParams) -> Result<GridMesh> {
    let (Some(scan), Some(ray), Some(vp)) = (&cloud.scan, &cloud.ray, &cloud.viewpoints) else {
        return Err(Error::invalid(
            "the viewpoint triangulation needs each point's scan, ray and viewpoint (a .carmen log's cloud)",
        ));
    };
    cloud.validate()?;
    if !(p.min_view_cos >= 0.0 && p.min_view_cos < 1.0) {
        return Err(Error::invalid("viewpoint: min_view_cos must be in [0, 1)"));
    }
    let pts = &cloud.points;
    let v3 = |i: usize| Vector3::from(pts[i]);
    let live: Vec<usize> = (0..pts.len())
        .filter(|&i| pts[i].iter().all(|c| c.is_finite()))
        .collect();
    let grid = ScanGrid::new(pts, scan, ray);
    let at = &grid.at;
    let mut scans: Vec<u32> = live.iter().map(|&i| scan[i]).collect();
    scans.sort_unstable();
    scans.dedup();
    // spacing along the rays of a scan, and between consecutive scans
    let ray_step = grid.ray_step.max(1e-9);
    let mut by_scan: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for &i in &live {
        by_scan.entry(scan[i]).or_default().push(i);
    }
    let mut u_of: FxHashMap<u32, f64> = FxHashMap::default();
    let mut u = 0.0;
    let mut steps = vec![];
    for (k, &s) in scans.iter().enumerate() {
        if k > 0 {
            let prev = scans[k - 1];
            let d: Vec<f64> = by_scan[&s]
                .iter()
                .filter_map(|&i| at.get(&(prev, ray[i])).map(|&j| (v3(i) - v3(j as usize)).norm()))
                .collect();
            let step = if d.is_empty() {
                (Vector3::from(vp[by_scan[&s][0]]) - Vector3::from(vp[by_scan[&prev][0]])).norm()
            } else {
                median(d)
            };
            steps.push(step);
            u += step.max(1e-12);
        }
        u_of.insert(s, u);
    }
    let max_edge = match p.max_edge {
        Some(m) if m > 0.0 && m.is_finite() => m,
        Some(m) => return Err(Error::invalid(format!("viewpoint: max_edge {m} must be > 0"))),
        None => 3.0 * ray_step.max(median(steps)),
    };
    // the domain, and the triangulation scan by scan
    let uv: Vec<[f64; 2]> = live
        .iter()
        .map(|&i| [u_of[&scan[i]], ray[i] as f64 * ray_step])
        .collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for q in &uv {
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let mut out = GridMesh {
        mesh: TriMesh::default(),
        source: vec![],
        max_edge,
        rejected_edge: 0,
        rejected_view: 0,
        pass: vec![],
        passes: 0,
        merge: MergeStats::default(),
    };
    if live.is_empty() {
        return Ok(out);
    }
    let mut d = Delaunay::new(lo, hi)?;
    let mut point_of: Vec<usize> = vec![usize::MAX; 3];
    for (k, q) in uv.iter().enumerate() {
        let v = d.insert(*q)? as usize;
        if v == point_of.len() {
            point_of.push(live[k]);
        }
    }
    // lift and test; a triangle belongs to its vertices' pass (one joining two passes
    // spans the jump and is dropped with the long edges); each pass takes the winding
    // that faces the sensor for its majority (a pass swept the other way maps the
    // domain mirrored)
    let (pass_of, passes) = passes_of(scan, vp, p.pass_jump);
    let mut cand: Vec<([u32; 3], u32, f64)> = vec![];
    for t in d.triangles() {
        let ids = t.map(|v| point_of[v as usize] as u32);
        match candidate(pts, vp, ids, max_edge) {
            Candidate::Long => out.rejected_edge += 1,
            Candidate::Degenerate => out.rejected_view += 1,
            Candidate::Facing(cos) => {
                let pa = ids.map(|i| pass_of[&scan[i as usize]]);
                if pa[0] != pa[1] || pa[1] != pa[2] {
                    out.rejected_edge += 1;
                } else {
                    cand.push((ids, pa[0], cos));
                }
            }
        }
    }
    let (tris, dropped) = orient_passes(&cand, passes, p.min_view_cos);
    out.rejected_view += dropped;
    let overlap = p.overlap.unwrap_or(max_edge / 8.0);
    let (tris, merge) = merge_passes(pts, tris, passes, overlap, p.zip.then_some(2.0 * max_edge));
    (out.mesh, out.source, out.pass) = compact(pts, &tris);
    out.passes = passes;
    out.merge = merge;
    Ok(out)
}
