//! Scoring candidate sweeps: what each would reveal of the unknown, per second of arm time.
//!
//! The sweep's scan fan is cast into the map at every `scan_step` of its path, one ray in
//! `ray_stride`, each ray walked cell by cell from the scanner's minimum to its maximum
//! range (within the objects' boxes): it stops at the first occupied cell, or one a ray
//! ever ended in (what is seen hides what is behind it), at a hidden cell (one an earlier
//! sweep was to reveal and did not: it lies behind something), or after `unknown_cap`
//! unknown cells inside a box (an unseen
//! surface stops the real ray somewhere there; counting deeper would count the object's
//! inside), passing free cells. Each unknown cell counts once per sweep (the gain is the
//! number of distinct cells it would reveal), weighted by the range — (r_min / r)², as
//! the scanner's noise grows with it — and by the incidence, cos θ (the readings' spacing
//! on the surface grows as 1 / cos θ), nothing beyond `max_incidence_deg`. The surface's
//! normal at an unknown cell comes from the known cells around it (from the occupied
//! toward the free ones); where nothing is known around it, from a convex prior (facing
//! away from the box's centre). The cost is the arm's time: the
//! joint move from where it is to the sweep's start, the sweep itself, and `settle`.
//!
//! Must not: move the arm or change the map.

use super::map::{traverse, Cell, Key, VoxelMap};
use super::views::{travel_time, Rig, Roi, Sweep, ViewParams};
use crate::scan::Scanner;
use nalgebra::Vector3;
use rustc_hash::FxHashMap;

/// How sweeps are scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainParams {
    /// Distance between two scans cast along a sweep (m).
    pub scan_step: f64,
    /// One ray in this many is cast.
    pub ray_stride: usize,
    /// Unknown cells counted along one ray at most.
    pub unknown_cap: usize,
    /// Rays meeting the (prior) surface beyond this angle count nothing (degrees).
    pub max_incidence_deg: f64,
    /// Seconds added to every sweep (the arm settling, the scanner starting).
    pub settle: f64,
    /// A first pass scores every sweep coarsely (scans this far apart, one ray in
    /// `coarse_ray_stride`); only the `refine` best by that rate are scored as above, the
    /// others keep their coarse (lower: fewer rays reveal fewer cells) estimate.
    pub coarse_scan_step: f64,
    pub coarse_ray_stride: usize,
    pub refine: usize,
}

impl Default for GainParams {
    fn default() -> Self {
        GainParams {
            scan_step: 0.015,
            ray_stride: 2,
            unknown_cap: 4,
            max_incidence_deg: 80.0,
            settle: 1.0,
            coarse_scan_step: 0.03,
            coarse_ray_stride: 3,
            refine: 64,
        }
    }
}

/// A sweep's predicted gain and cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Weighted count of distinct unknown cells revealed.
    pub gain: f64,
    /// Distinct unknown cells revealed.
    pub cells: usize,
    /// Arm time (s): travel to the start, the sweep, the settling.
    pub seconds: f64,
}

impl Score {
    /// Gain per second.
    pub fn rate(&self) -> f64 {
        self.gain / self.seconds.max(1e-9)
    }
}

/// The part `[t0, t1]` of the ray `o + t·u` inside the box (slabs), if any.
fn clip(o: &Vector3<f64>, u: &Vector3<f64>, lo: &[f64; 3], hi: &[f64; 3], t0: f64, t1: f64) -> Option<(f64, f64)> {
    let (mut a, mut b) = (t0, t1);
    for k in 0..3 {
        if u[k].abs() < 1e-15 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
        } else {
            let (p, q) = ((lo[k] - o[k]) / u[k], (hi[k] - o[k]) / u[k]);
            a = a.max(p.min(q));
            b = b.min(p.max(q));
        }
    }
    (a <= b).then_some((a, b))
}

/// The predicted gain of `sweep` in `map` (module header), without its cost, and the
/// cells it would reveal (sorted).
pub fn sweep_gain(map: &VoxelMap, rois: &[Roi], sweep: &Sweep, scanner: &Scanner, p: &GainParams) -> (f64, Vec<Key>) {
    let mut revealed: FxHashMap<Key, f64> = FxHashMap::default();
    let Some(all) = Roi::around(rois) else {
        return (0.0, vec![]);
    };
    let cos_max = p.max_incidence_deg.to_radians().cos();
    let n_scans = ((sweep.length() / p.scan_step).ceil() as usize).max(1);
    let rot = sweep.start.rotation;
    let (x, y) = (rot * Vector3::x(), rot * Vector3::y());
    let h = map.voxel();
    let centres: Vec<Vector3<f64>> = rois.iter().map(Roi::centre).collect();
    for s in 0..=n_scans {
        let o = sweep.laser_at(s as f64 / n_scans as f64).translation.vector;
        for k in (0..scanner.rays()).step_by(p.ray_stride.max(1)) {
            let (sa, ca) = scanner.angle(k).sin_cos();
            let u = x * sa + y * ca;
            let Some((t0, t1)) = clip(&o, &u, &all.lo, &all.hi, scanner.range_min, scanner.range_max) else {
                continue;
            };
            let (a, b) = (o + u * t0, o + u * t1);
            let mut counted = 0usize;
            traverse(h, &a.into(), &b.into(), |key| match map.cell(key) {
                Cell::Occupied => false,
                Cell::Free => !map.ever_hit(key),
                Cell::Unknown if map.hidden(key) => false,
                Cell::Unknown => {
                    let c = map.centre(key);
                    let Some(i) = rois.iter().position(|r| r.contains(&c)) else {
                        return true;
                    };
                    let cv = Vector3::from(c);
                    let r = (cv - o).norm().max(scanner.range_min);
                    let n =
                        surface_normal(map, key).unwrap_or_else(|| (cv - centres[i]).try_normalize(1e-9).unwrap_or(-u));
                    let cos = -u.dot(&n);
                    let w = if cos >= cos_max {
                        cos * (scanner.range_min / r).powi(2)
                    } else {
                        0.0
                    };
                    let e = revealed.entry(key).or_insert(0.0);
                    *e = e.max(w);
                    counted += 1;
                    counted < p.unknown_cap
                }
            });
        }
    }
    let gain = revealed.values().sum();
    let mut keys: Vec<Key> = revealed.into_keys().collect();
    keys.sort_unstable();
    (gain, keys)
}

/// The surface's normal at an unknown cell from what is known around it: from the
/// occupied (or once hit) cells of its 3 × 3 × 3 neighbourhood toward the free ones;
/// `None` when nothing around it is known on both sides.
fn surface_normal(map: &VoxelMap, k: Key) -> Option<Vector3<f64>> {
    let mut n = Vector3::zeros();
    let (mut solid, mut free) = (false, false);
    for dx in -1i32..=1 {
        for dy in -1i32..=1 {
            for dz in -1i32..=1 {
                if dx == 0 && dy == 0 && dz == 0 {
                    continue;
                }
                let m = [k[0] + dx, k[1] + dy, k[2] + dz];
                let d = Vector3::new(dx as f64, dy as f64, dz as f64).normalize();
                match map.cell(m) {
                    Cell::Occupied => {
                        n -= d;
                        solid = true;
                    }
                    Cell::Free if map.ever_hit(m) => {
                        n -= d;
                        solid = true;
                    }
                    Cell::Free => {
                        n += d;
                        free = true;
                    }
                    Cell::Unknown => {}
                }
            }
        }
    }
    if solid && free {
        n.try_normalize(1e-9)
    } else {
        None
    }
}

/// Scores every sweep (in parallel): its gain and its arm time from the joints `from`,
/// with the cells each would reveal.
pub fn score_sweeps(
    map: &VoxelMap,
    rois: &[Roi],
    sweeps: &[Sweep],
    rig: &Rig,
    from: &[f64; 6],
    views: &ViewParams,
    p: &GainParams,
) -> Vec<(Score, Vec<Key>)> {
    use rayon::prelude::*;
    let score = |s: &Sweep, q: &GainParams| {
        let (gain, keys) = sweep_gain(map, rois, s, rig.scanner, q);
        let travel = s.joints.first().map_or(0.0, |j| travel_time(rig.arm, from, j));
        let score = Score {
            gain,
            cells: keys.len(),
            seconds: travel + s.duration(views.speed) + p.settle,
        };
        (score, keys)
    };
    let coarse = GainParams {
        scan_step: p.coarse_scan_step.max(p.scan_step),
        ray_stride: p.coarse_ray_stride.max(p.ray_stride),
        ..*p
    };
    let mut out: Vec<(Score, Vec<Key>)> = sweeps.par_iter().map(|s| score(s, &coarse)).collect();
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|&a, &b| out[b].0.rate().total_cmp(&out[a].0.rate()).then(a.cmp(&b)));
    order.truncate(p.refine);
    let fine: Vec<(usize, (Score, Vec<Key>))> = order.par_iter().map(|&i| (i, score(&sweeps[i], p))).collect();
    for (i, r) in fine {
        out[i] = r;
    }
    out
}

/// The objects' boxes from the map: occupied cells more than two cells above the table
/// top (all of them without a table), joined when within `join` cells of each other
/// (along each axis), groups of fewer than `min_cells` dropped as noise; each box is the
/// group's cells grown by `margin` metres and, with a table, reaching down to its top.
/// Sorted by position (x, then y) so their order does not depend on the map's.
pub fn object_boxes(map: &VoxelMap, table_z: Option<f64>, join: i32, min_cells: usize, margin: f64) -> Vec<Roi> {
    let h = map.voxel();
    let cells: Vec<Key> = map
        .occupied()
        .into_iter()
        .filter(|k| table_z.is_none_or(|z| map.centre(*k)[2] > z + 2.0 * h))
        .collect();
    let index: FxHashMap<Key, usize> = cells.iter().enumerate().map(|(i, k)| (*k, i)).collect();
    let mut uf = crate::geom::UnionFind::new(cells.len());
    let j = join.max(1);
    for (i, k) in cells.iter().enumerate() {
        for dx in -j..=j {
            for dy in -j..=j {
                for dz in -j..=j {
                    if let Some(&n) = index.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        uf.union(i as u32, n as u32);
                    }
                }
            }
        }
    }
    let mut groups: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for i in 0..cells.len() {
        groups.entry(uf.find(i as u32)).or_default().push(i);
    }
    let mut out: Vec<Roi> = groups
        .values()
        .filter(|g| g.len() >= min_cells.max(1))
        .map(|g| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &i in g {
                let c = map.centre(cells[i]);
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k] - 0.5 * h - margin);
                    hi[k] = hi[k].max(c[k] + 0.5 * h + margin);
                }
            }
            if let Some(z) = table_z {
                lo[2] = z;
            }
            Roi { lo, hi }
        })
        .collect();
    out.sort_by(|a, b| a.lo[0].total_cmp(&b.lo[0]).then(a.lo[1].total_cmp(&b.lo[1])));
    out
}
