//! The live session: scans in, projected by the offline path, inserted into the
//! proximity graph and meshed strip by strip; the passes (`passes.rs`) and the plane and
//! objects (`objects.rs`) kept up to date from it.
//!
//! Must not: filter or move points, read files, or sleep (the module header).

use super::passes::{drop_repeats, Passes};
use super::{LiveParams, ScanUpdate};
use crate::error::{Error, Result};
use crate::frames::HandEye;
use crate::geom::{Cloud, UnionFind};
use crate::mesh::{GridMesh, GridStrips, NO_POINT};
use crate::neighbors::{Neighbor, ProximityGraph};
use crate::scan::{base_from_laser, Scanner};
use crate::segment::Plane;

/// The live state.
pub struct LiveSession {
    scanner: Scanner,
    sin_cos: Vec<(f64, f64)>,
    hand_eye: HandEye,
    pub(super) p: LiveParams,
    /// The cloud so far: points with viewpoints, scan and ray indices.
    pub(super) cloud: Cloud,
    scans: u32,
    pub(super) graph: ProximityGraph,
    strips: Option<GridStrips>,
    /// Rows waiting for `max_edge` (the first scans, when it is estimated).
    pending: Vec<(u32, Vec<u32>)>,
    pub(super) plane: Option<Plane>,
    next_fit: usize,
    pub(super) above: Vec<bool>,
    pub(super) parent: UnionFind,
    pub(super) buf: Vec<Neighbor>,
    passes: Passes,
}

impl LiveSession {
    pub fn new(scanner: Scanner, hand_eye: HandEye, p: LiveParams) -> Result<LiveSession> {
        scanner.validate()?;
        if !(p.tolerance > 0.0
            && p.height.0 < p.height.1
            && p.refit_factor > 1.0
            && p.plane_sample >= 3
            && p.jump > 1.0
            && p.dedup.is_none_or(|r| r > 0.0 && r.is_finite()))
        {
            return Err(Error::invalid(
                "live: tolerance must be > 0, height a rising interval, refit_factor > 1, plane_sample ≥ 3, \
                 jump > 1 and dedup > 0",
            ));
        }
        let strips = match p.max_edge {
            Some(m) => Some(GridStrips::new(m, p.min_view_cos)?),
            None => None,
        };
        Ok(LiveSession {
            sin_cos: scanner.sin_cos_table(),
            scanner,
            hand_eye,
            graph: ProximityGraph::new(p.graph)?,
            p,
            cloud: Cloud::scan_grid(),
            scans: 0,
            strips,
            pending: vec![],
            plane: None,
            next_fit: p.first_fit,
            above: vec![],
            parent: UnionFind::default(),
            buf: vec![],
            passes: Passes::new(),
        })
    }

    pub fn scans(&self) -> u32 {
        self.scans
    }

    /// Passes so far (a pass ends where the sweep turns back or jumps).
    pub fn passes(&self) -> u32 {
        self.passes.count
    }

    pub fn plane(&self) -> Option<Plane> {
        self.plane
    }

    pub fn graph(&self) -> &ProximityGraph {
        &self.graph
    }

    /// The cloud so far: points with viewpoints, scan and ray indices (the offline
    /// `transform_log` cloud of the same scans, bit for bit).
    pub fn cloud(&self) -> &Cloud {
        &self.cloud
    }

    /// Consumes one scan: `ranges` in ray order, `pose` the tool pose x y z α β γ (m, rad ZYZ).
    pub fn push(&mut self, ranges: &[f64], pose: &[f64; 6]) -> Result<ScanUpdate> {
        self.push_moving(ranges, pose, None)
    }

    /// Like [`Self::push`], with the tool moving during the scan from `pose` (at ray 0)
    /// to `last` (at ray N − 1): each ray projected from its own pose, as
    /// `scan::transform_rays` does (a real rig's scans, `lamina acquire`).
    pub fn push_moving(&mut self, ranges: &[f64], pose: &[f64; 6], last: Option<&[f64; 6]>) -> Result<ScanUpdate> {
        let n = self.scanner.rays();
        if ranges.len() != n {
            return Err(Error::invalid(format!(
                "scan {} has {} readings, the scanner {n} rays",
                self.scans,
                ranges.len()
            )));
        }
        if pose.iter().chain(last.into_iter().flatten()).any(|v| !v.is_finite()) {
            return Err(Error::invalid(format!("scan {} has a non-finite pose", self.scans)));
        }
        let s = self.scans;
        self.scans += 1;
        let first = self.cloud.len();
        let m = base_from_laser(pose, &self.hand_eye);
        self.cloud.resize(first + n);
        let (pts, vps, sc, ry) = self.cloud.grid_from(first);
        let k = match last {
            None => crate::scan::project::fill_scan(
                ranges,
                &self.scanner,
                &self.sin_cos,
                &m,
                s,
                self.hand_eye.range_offset(),
                pts,
                vps,
                sc,
                ry,
            ),
            Some(l) => crate::scan::project::fill_scan_moving(
                ranges,
                &self.scanner,
                &self.sin_cos,
                &crate::scan::RaySweep::new(pose, l, n),
                &self.hand_eye,
                s,
                pts,
                vps,
                sc,
                ry,
            ),
        };
        let vp = [m[(0, 3)], m[(1, 3)], m[(2, 3)]];
        let jumped = self.passes.observe(vp, first, self.p.jump);
        let mut total = first + k;
        // duplicates of earlier passes' points are dropped (compacting in place)
        let mut duplicates = 0;
        if let Some(r) = self.p.dedup {
            (total, duplicates) = drop_repeats(
                &mut self.cloud,
                first,
                total,
                r,
                self.passes.start,
                &self.graph,
                &mut self.buf,
            );
        }
        self.cloud.truncate(total);
        let grid_s = s + self.passes.gap;
        self.graph.insert_scan(&self.cloud.points[first..], Some(vp))?;
        // mesh: the strip to the previous scan
        let mut row = vec![NO_POINT; n];
        if let Some(ray) = &self.cloud.ray {
            for i in first..total {
                row[ray[i] as usize] = i as u32;
            }
        }
        let mut triangles = 0;
        let (points, viewpoints) = (&self.cloud.points, self.cloud.viewpoints_or_empty());
        match &mut self.strips {
            Some(st) => triangles = st.push_scan(grid_s, &row, points, viewpoints),
            None => {
                self.pending.push((grid_s, row));
                if self.pending.len() >= self.p.warmup_scans.max(2) {
                    let me = self.estimate_max_edge();
                    let mut st = GridStrips::new(me, self.p.min_view_cos)?;
                    for (ps, r) in self.pending.drain(..) {
                        triangles += st.push_scan(ps, &r, &self.cloud.points, self.cloud.viewpoints_or_empty());
                    }
                    self.strips = Some(st);
                }
            }
        }
        // plane and objects
        self.above.resize(total, false);
        self.parent.grow(total);
        let refit = total >= self.next_fit;
        if refit {
            self.fit_plane()?;
            while self.next_fit <= total {
                self.next_fit = ((self.next_fit as f64) * self.p.refit_factor).ceil() as usize;
            }
        } else if self.plane.is_some() {
            for i in first..total {
                self.classify(i);
            }
        }
        Ok(ScanUpdate {
            points: total - first,
            triangles,
            refit,
            duplicates,
            jumped,
        })
    }

    /// 3 × the larger median step (along the rays, between scans) of the pending rows.
    fn estimate_max_edge(&self) -> f64 {
        let d = |a: u32, b: u32| {
            let (p, q) = (self.cloud.points[a as usize], self.cloud.points[b as usize]);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        let (mut along, mut across) = (vec![], vec![]);
        for (w, (s, r)) in self.pending.iter().enumerate() {
            for k in 0..r.len() {
                if r[k] == NO_POINT {
                    continue;
                }
                if k + 1 < r.len() && r[k + 1] != NO_POINT {
                    along.push(d(r[k], r[k + 1]));
                }
                if let Some((s2, r2)) = self.pending.get(w + 1) {
                    if *s2 == s + 1 && r2[k] != NO_POINT {
                        across.push(d(r[k], r2[k]));
                    }
                }
            }
        }
        let m = 3.0 * crate::geom::median(along).max(crate::geom::median(across));
        if m > 0.0 {
            m
        } else {
            0.01
        }
    }

    /// The mesh so far (cloud indices), in the winding the candidates vote for.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        self.strips.as_ref().map_or_else(Vec::new, |s| s.triangles())
    }

    /// Ends the session: the plane refitted on the whole cloud's sample, the objects
    /// redone, the mesh finished — the offline results (module header).
    pub fn finish(&mut self) -> Result<GridMesh> {
        if self.strips.is_none() {
            let me = match self.p.max_edge {
                Some(m) => m,
                None => self.estimate_max_edge(),
            };
            let mut st = GridStrips::new(me, self.p.min_view_cos)?;
            for (ps, r) in self.pending.drain(..) {
                st.push_scan(ps, &r, &self.cloud.points, self.cloud.viewpoints_or_empty());
            }
            self.strips = Some(st);
        }
        self.fit_plane()?;
        Ok(self.strips.as_ref().expect("set above").finish(&self.cloud.points))
    }
}
