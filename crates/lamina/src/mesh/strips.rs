//! The scan-grid mesher fed one scan at a time (live mode): each new scan closes the strip
//! of grid quads between it and the scan before, with the same quad split, edge-length
//! and view tests as [`super::scan_grid_mesh`] (shared code), so that after the last scan
//! [`GridStrips::finish`] returns exactly the offline mesh of the same readings — for one
//! pass and the same `max_edge` (the offline default estimates it from the whole grid; live
//! mode fixes it from its first scans). While scanning, [`GridStrips::triangles`] gives the
//! mesh so far, in the winding the candidates so far vote for.
//!
//! Bounded work: a scan costs one pass over its rays. Must not: move points or index them
//! (the caller owns the cloud).

use super::grid::{candidate, compact, orient_passes, Candidate, GridMesh};
use super::scangrid::quad_triangles;
use crate::error::{Error, Result};

/// No reading at this ray.
pub const NO_POINT: u32 = u32::MAX;

/// The incremental scan-grid mesher (one pass).
#[derive(Debug, Clone)]
pub struct GridStrips {
    max_edge: f64,
    min_view_cos: f64,
    prev: Option<(u32, Vec<u32>)>,
    cand: Vec<([u32; 3], u32, f64)>,
    votes: i64,
    rejected_edge: usize,
    rejected_view: usize,
}

impl GridStrips {
    pub fn new(max_edge: f64, min_view_cos: f64) -> Result<GridStrips> {
        if !(max_edge > 0.0 && max_edge.is_finite() && (0.0..1.0).contains(&min_view_cos)) {
            return Err(Error::invalid(
                "strips: max_edge must be > 0 and min_view_cos in [0, 1)",
            ));
        }
        Ok(GridStrips {
            max_edge,
            min_view_cos,
            prev: None,
            cand: vec![],
            votes: 0,
            rejected_edge: 0,
            rejected_view: 0,
        })
    }

    pub fn max_edge(&self) -> f64 {
        self.max_edge
    }

    /// Adds scan `s` (`row[k]`: the cloud index of ray k's reading, or [`NO_POINT`]);
    /// `pts` and `vp` are the cloud so far. Returns how many candidate triangles it added.
    pub fn push_scan(&mut self, s: u32, row: &[u32], pts: &[[f64; 3]], vp: &[[f64; 3]]) -> usize {
        let before = self.cand.len();
        if let Some((ps, prev)) = &self.prev {
            // an empty scan breaks the grid, as offline (no reading: not in the pass)
            if *ps + 1 == s && row.iter().any(|&i| i != NO_POINT) && prev.iter().any(|&i| i != NO_POINT) {
                let at = |r: &[u32], k: usize| r.get(k).copied().filter(|&i| i != NO_POINT);
                for k in 0..prev.len() {
                    let Some(a) = at(prev, k) else { continue };
                    let (b, c, d) = (at(prev, k + 1), at(row, k), at(row, k + 1));
                    quad_triangles(pts, a, b, c, d, |t| match candidate(pts, vp, t, self.max_edge) {
                        Candidate::Long => self.rejected_edge += 1,
                        Candidate::Degenerate => self.rejected_view += 1,
                        Candidate::Facing(cos) => {
                            self.votes += if cos > 0.0 { 1 } else { -1 };
                            self.cand.push((t, 0, cos));
                        }
                    });
                }
            }
        }
        self.prev = Some((s, row.to_vec()));
        self.cand.len() - before
    }

    /// The triangles so far, in the winding the candidates so far vote for.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let flip = self.votes < 0;
        self.cand
            .iter()
            .filter(|c| (if flip { -c.2 } else { c.2 }) >= self.min_view_cos)
            .map(|&(t, _, _)| if flip { [t[0], t[2], t[1]] } else { t })
            .collect()
    }

    pub fn candidates(&self) -> usize {
        self.cand.len()
    }

    /// The mesh over cloud `pts`: what the offline mesher makes of the same readings.
    pub fn finish(&self, pts: &[[f64; 3]]) -> GridMesh {
        let (tris, dropped) = orient_passes(&self.cand, 1, self.min_view_cos);
        let (mesh, source, pass) = compact(pts, &tris);
        GridMesh {
            mesh,
            source,
            pass,
            max_edge: self.max_edge,
            passes: 1,
            rejected_edge: self.rejected_edge,
            rejected_view: self.rejected_view + dropped,
            merge: Default::default(),
        }
    }
}
