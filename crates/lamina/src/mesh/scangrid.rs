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
use crate::geom::Cloud;
use crate::mesh::grid::{candidate, compact, orient_passes, Candidate, GridMesh, GridMeshParams};
use crate::mesh::passes::{merge_passes, passes_of};
use crate::mesh::ScanGrid;
use nalgebra::Vector3;

/// The triangles of grid quad (s, r) a, (s, r+1) b, (s+1, r) c, (s+1, r+1) d — `a` the
/// reading the quad hangs on, the others where present — in the grid's winding: a full
/// quad split along its shorter diagonal, three corners one triangle. Shared by the
/// offline mesher and the live one (`mesh::strips`), so that both cut the same triangles.
pub(crate) fn quad_triangles(
    pts: &[[f64; 3]],
    a: u32,
    b: Option<u32>,
    c: Option<u32>,
    d: Option<u32>,
    mut emit: impl FnMut([u32; 3]),
) {
    let v3 = |i: u32| Vector3::from(pts[i as usize]);
    match (b, c, d) {
        (Some(b), Some(c), Some(d)) => {
            if (v3(a) - v3(d)).norm_squared() <= (v3(b) - v3(c)).norm_squared() {
                emit([a, b, d]);
                emit([a, d, c]);
            } else {
                emit([a, b, c]);
                emit([b, d, c]);
            }
        }
        (Some(b), Some(c), None) => emit([a, b, c]),
        (Some(b), None, Some(d)) => emit([a, b, d]),
        (None, Some(c), Some(d)) => emit([a, d, c]),
        _ => {}
    }
}

/// Meshes a cloud that knows its scans, rays and viewpoints (a `.carmen` log's cloud).
///
/// # Errors
/// `Error::Invalid` if the cloud lacks scan, ray or viewpoint attributes, or the
/// parameters are out of range.
pub fn scan_grid_mesh(cloud: &Cloud, p: &GridMeshParams) -> Result<GridMesh> {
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
    let mut keys: Vec<(u32, u32)> = at.keys().copied().collect();
    keys.sort_unstable();
    let mut try_tri =
        |t: [u32; 3], pass: u32, cand: &mut Vec<([u32; 3], u32, f64)>| match candidate(pts, vp, t, max_edge) {
            Candidate::Long => rej_edge += 1,
            Candidate::Degenerate => rej_view += 1,
            Candidate::Facing(cos) => cand.push((t, pass, cos)),
        };
    for &(s, r) in &keys {
        let pa = pass_of[&s];
        if pass_of.get(&(s + 1)) != Some(&pa) {
            continue;
        }
        let a = at[&(s, r)];
        let b = at.get(&(s, r + 1)).copied();
        let c = at.get(&(s + 1, r)).copied();
        let d = at.get(&(s + 1, r + 1)).copied();
        quad_triangles(pts, a, b, c, d, |t| try_tri(t, pa, &mut cand));
    }
    // per pass, the winding that faces the sensor (the sweep direction fixes it)
    let (tris, dropped) = orient_passes(&cand, passes, p.min_view_cos);
    // later passes give way to earlier ones where they overlap; seams are zippered
    let (tris, merge) = merge_passes(pts, tris, passes, overlap, p.zip.then_some(2.0 * max_edge));
    let (mesh, source, pass) = compact(pts, &tris);
    Ok(GridMesh {
        mesh,
        source,
        pass,
        max_edge,
        passes,
        rejected_edge: rej_edge,
        rejected_view: rej_view + dropped,
        merge,
    })
}
