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

use crate::error::{Error, Result};
use crate::frames::HandEye;
use crate::geom::UnionFind;
use crate::mesh::{GridMesh, GridStrips, NO_POINT};
use crate::neighbors::{GraphParams, Neighbor, ProximityGraph};
use crate::scan::{base_from_laser, Scanner};
use crate::segment::{ransac_plane, Plane, PlaneParams};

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

/// The live state.
pub struct LiveSession {
    scanner: Scanner,
    sin_cos: Vec<(f64, f64)>,
    hand_eye: HandEye,
    p: LiveParams,
    pub points: Vec<[f64; 3]>,
    pub viewpoints: Vec<[f64; 3]>,
    pub scan: Vec<u32>,
    pub ray: Vec<u32>,
    scans: u32,
    graph: ProximityGraph,
    strips: Option<GridStrips>,
    /// Rows waiting for `max_edge` (the first scans, when it is estimated).
    pending: Vec<(u32, Vec<u32>)>,
    plane: Option<Plane>,
    next_fit: usize,
    above: Vec<bool>,
    parent: UnionFind,
    buf: Vec<Neighbor>,
    last_vp: Option<[f64; 3]>,
    last_move: Option<[f64; 3]>,
    moves: Vec<f64>,
    /// The first point of the current pass, and how many passes so far.
    pass_start: usize,
    passes: u32,
    /// Scan index offset: a pose jump skips one, so that no strip spans it.
    gap: u32,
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
            points: vec![],
            viewpoints: vec![],
            scan: vec![],
            ray: vec![],
            scans: 0,
            strips,
            pending: vec![],
            plane: None,
            next_fit: p.first_fit,
            above: vec![],
            parent: UnionFind::default(),
            buf: vec![],
            last_vp: None,
            last_move: None,
            moves: vec![],
            pass_start: 0,
            passes: 1,
            gap: 0,
        })
    }

    pub fn scans(&self) -> u32 {
        self.scans
    }

    /// Passes so far (a pass ends where the sweep turns back or jumps).
    pub fn passes(&self) -> u32 {
        self.passes
    }

    pub fn plane(&self) -> Option<Plane> {
        self.plane
    }

    pub fn graph(&self) -> &ProximityGraph {
        &self.graph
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
        let first = self.points.len();
        let m = base_from_laser(pose, &self.hand_eye);
        let grow = first + n;
        self.points.resize(grow, [0.0; 3]);
        self.viewpoints.resize(grow, [0.0; 3]);
        self.scan.resize(grow, 0);
        self.ray.resize(grow, 0);
        let k = match last {
            None => crate::scan::project::fill_scan(
                ranges,
                &self.scanner,
                &self.sin_cos,
                &m,
                s,
                self.hand_eye.range_offset(),
                &mut self.points[first..],
                &mut self.viewpoints[first..],
                &mut self.scan[first..],
                &mut self.ray[first..],
            ),
            Some(l) => crate::scan::project::fill_scan_moving(
                ranges,
                &self.scanner,
                &self.sin_cos,
                &crate::scan::RaySweep::new(pose, l, n),
                &self.hand_eye,
                s,
                &mut self.points[first..],
                &mut self.viewpoints[first..],
                &mut self.scan[first..],
                &mut self.ray[first..],
            ),
        };
        let vp = [m[(0, 3)], m[(1, 3)], m[(2, 3)]];
        // a pose jump (or dropped scans): the sensor moved far more than it has been
        // moving — the grid breaks there (the strip index skips one); a jump or a turn
        // of the sweep (the move reverses) starts a new pass
        let mut jumped = false;
        if let Some(l) = self.last_vp {
            let mv = [vp[0] - l[0], vp[1] - l[1], vp[2] - l[2]];
            let d = (mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]).sqrt();
            if self.moves.len() >= 8 {
                let med = crate::geom::median(self.moves.clone());
                if med > 0.0 && d > self.p.jump * med {
                    jumped = true;
                    self.gap += 1;
                }
            }
            let turned = self
                .last_move
                .is_some_and(|a| a[0] * mv[0] + a[1] * mv[1] + a[2] * mv[2] < 0.0);
            if jumped || turned {
                self.pass_start = first;
                self.passes += 1;
            }
            if !jumped {
                if self.moves.len() == 64 {
                    self.moves.remove(0);
                }
                self.moves.push(d);
            }
            if d > 0.0 {
                self.last_move = Some(mv);
            }
        }
        self.last_vp = Some(vp);
        let mut total = first + k;
        // duplicates of earlier passes' points are dropped (compacting in place)
        let mut duplicates = 0;
        if let Some(r) = self.p.dedup {
            let mut w = first;
            for i in first..total {
                self.buf.clear();
                self.graph.radius_point(&self.points[i], r, &mut self.buf);
                if self.buf.iter().all(|nb| nb.index as usize >= self.pass_start) {
                    self.points[w] = self.points[i];
                    self.viewpoints[w] = self.viewpoints[i];
                    self.scan[w] = self.scan[i];
                    self.ray[w] = self.ray[i];
                    w += 1;
                } else {
                    duplicates += 1;
                }
            }
            total = w;
        }
        self.points.truncate(total);
        self.viewpoints.truncate(total);
        self.scan.truncate(total);
        self.ray.truncate(total);
        let grid_s = s + self.gap;
        self.graph.insert_scan(&self.points[first..], Some(vp))?;
        // mesh: the strip to the previous scan
        let mut row = vec![NO_POINT; n];
        for i in first..total {
            row[self.ray[i] as usize] = i as u32;
        }
        let mut triangles = 0;
        match &mut self.strips {
            Some(st) => triangles = st.push_scan(grid_s, &row, &self.points, &self.viewpoints),
            None => {
                self.pending.push((grid_s, row));
                if self.pending.len() >= self.p.warmup_scans.max(2) {
                    let me = self.estimate_max_edge();
                    let mut st = GridStrips::new(me, self.p.min_view_cos)?;
                    for (ps, r) in self.pending.drain(..) {
                        triangles += st.push_scan(ps, &r, &self.points, &self.viewpoints);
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
            let (p, q) = (self.points[a as usize], self.points[b as usize]);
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

    /// The sample the RANSAC sees: `plane_sample` evenly spaced indices of the cloud (all
    /// when smaller): index ⌊j · n / m⌋ for j < m.
    pub fn plane_sample(n: usize, m: usize) -> Vec<usize> {
        if n <= m {
            return (0..n).collect();
        }
        (0..m).map(|j| j * n / m).collect()
    }

    fn fit_plane(&mut self) -> Result<()> {
        let n = self.points.len();
        let cand = Self::plane_sample(n, self.p.plane_sample);
        self.plane = ransac_plane(&self.points, &cand, &self.p.plane)?.map(|(pl, _)| {
            // the normal toward the sensor: objects are on its positive side
            let vp = self.viewpoints[cand[0]];
            if pl.distance(&vp) < 0.0 {
                pl.flipped()
            } else {
                pl
            }
        });
        self.above.iter_mut().for_each(|a| *a = false);
        self.parent = UnionFind::new(self.parent.len());
        if self.plane.is_some() {
            for i in 0..n {
                self.classify(i);
            }
        }
        Ok(())
    }

    /// Marks point i as an object point if it lies in the height band, and joins it to
    /// the object points within the tolerance.
    fn classify(&mut self, i: usize) {
        let Some(pl) = self.plane else { return };
        let h = pl.distance(&self.points[i]);
        if !(h > self.p.height.0 && h <= self.p.height.1) {
            return;
        }
        self.above[i] = true;
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        self.graph.radius_point(&self.points[i], self.p.tolerance, &mut buf);
        for nb in &buf {
            let j = nb.index as usize;
            if j != i && j < self.above.len() && self.above[j] {
                // the smaller index is the root: objects are named by their first point
                self.parent.union_min(i as u32, j as u32);
            }
        }
        self.buf = buf;
    }

    /// The objects so far: point indices, each sorted, ordered by their first point;
    /// those under `min_object` points left out.
    pub fn objects(&mut self) -> Vec<Vec<u32>> {
        let mut groups: rustc_hash::FxHashMap<u32, Vec<u32>> = Default::default();
        for i in 0..self.above.len() {
            if self.above[i] {
                let r = self.parent.find(i as u32);
                groups.entry(r).or_default().push(i as u32);
            }
        }
        let mut out: Vec<Vec<u32>> = groups.into_values().filter(|g| g.len() >= self.p.min_object).collect();
        out.sort_by_key(|g| g[0]);
        out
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
                st.push_scan(ps, &r, &self.points, &self.viewpoints);
            }
            self.strips = Some(st);
        }
        self.fit_plane()?;
        Ok(self.strips.as_ref().expect("set above").finish(&self.points))
    }
}
