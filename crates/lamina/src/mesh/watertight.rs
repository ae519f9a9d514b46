//! Watertight closing: a signed distance field from the rays, with free-space carving,
//! cleaned topologically, and its zero set by marching tetrahedra.
//!
//! Every reading is a ray from its viewpoint o to its point q, with the surface's normal n
//! at q (PCA over its neighbours; unknown where they form a line). A grid vertex v within
//! one voxel of the ray gets two signed distances: along the ray, sd = |q − o| − (v − o)·u,
//! and to the reading's tangent plane, sp = (v − q)·n (both positive in front). Where
//! |sp| ≤ τ and v is within τ/cos θ behind q (at most 3τ; θ the incidence) or τ/2 in
//! front, sp is averaged (a point-to-plane TSDF, after Curless & Levoy 1996: a grazing
//! ray's distance along itself overstates how far v is from the surface). Farther in
//! front (sd > τ and sp > τ) v is *carved* (seen empty); behind (sp < −τ) up to
//! `shadow_depth` along the ray, it is in the reading's *shadow*. Rays interpolated
//! between neighbouring readings average and shadow, but do not carve; readings on the
//! floor and the `free` readings (a table's, a neighbour's) only carve. The readings'
//! normals come from the object's readings alone (floor readings would tilt a wall's
//! tangent planes at its foot).
//!
//! The field: the average where some ray averaged and no more rays carved the vertex
//! than averaged it; else outside if carved, inside if in a shadow, outside otherwise; and
//! outside on the grid's border and below `floor`. Then topological clean-ups, each a
//! rule about what a scanner can see, not a size threshold:
//! 1. **voids** — outside regions with no path to the border above the floor — are
//!    filled: no ray can reach a sealed void, and the table an object stands on is no
//!    way out of its unseen inside;
//! 2. **unbacked pieces** — connected pieces of the inside with no vertex deeper than τ/2
//!    (a shadow, a void, a deep average) and none on the floor, or thinner than two
//!    voxels everywhere and seen by fewer than three readings — are emptied: a surface
//!    without a body behind it, or one or two readings displaced by their noise, is
//!    noise in front of the real surface;
//! 3. **unseen gaps** between pieces are bridged: the closing of the inside by a ball of
//!    radius `close_gaps / 2`, at unseen vertices (no average, no carving, no shadow),
//!    kept where a connected run of them joins two pieces (not a piece's own concavities);
//!    the voids the bridges seal are filled again.
//!
//! The surface is the zero set, by marching tetrahedra on the Freudenthal split of each
//! cube (six tetrahedra around its main diagonal, the same in every cube).
//!
//! Guarantees: the field is non-zero at every vertex (within a twentieth of a voxel of
//! zero becomes outside) and outside on the border, so the zero set is a closed 2-manifold
//! (each edge in two triangles, the boundary of the inside region of a piecewise-linear
//! field on a simplicial complex), consistently oriented with normals pointing outside.
//! Work is bounded by the grid (`max_vertices`): one traversal per ray, distance
//! transforms and labellings linear in the grid. It does not guarantee the closing
//! matches the unseen surface: the unseen part follows the carved free space.
//! Must not: read files or move the cloud's points.

use crate::error::{Error, Result};
use crate::geom::Cloud;
use crate::geom::TriMesh;
use nalgebra::Vector3;
use rustc_hash::FxHashMap;

/// Parameters of [`watertight_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatertightParams {
    /// Grid spacing, metres.
    pub voxel: f64,
    /// Truncation of the signed distance, metres (≥ the sensor's noise).
    pub truncation: f64,
    /// Nothing below this height is inside (the table top), if given.
    pub floor: Option<f64>,
    /// Refuse grids with more vertices than this.
    pub max_vertices: usize,
    /// How far behind a reading its shadow reaches (metres): at most the thickness the
    /// closing gives what the scanner could not see (3 cm: on bench_mesh it halves the
    /// Chamfer distance of unbounded shadows).
    pub shadow_depth: f64,
    /// The smallest closed components, together under this fraction of the total volume,
    /// are dropped afterwards (0, the default, keeps all: the clean-ups of the field leave
    /// one component per object on the benchmarks).
    pub min_component: f64,
    /// Unseen gaps narrower than this (metres) between pieces of the inside are bridged
    /// (3 cm, the shadow's depth; 0: off). See the module header.
    pub close_gaps: f64,
}

impl Default for WatertightParams {
    fn default() -> Self {
        WatertightParams {
            voxel: 0.0025,
            truncation: 0.01,
            floor: None,
            max_vertices: 64_000_000,
            shadow_depth: 0.03,
            min_component: 0.0,
            close_gaps: 0.03,
        }
    }
}

/// One ray of the field: from its viewpoint `o` to the point `q` it ended at.
struct Ray {
    o: Vector3<f64>,
    q: Vector3<f64>,
    /// The surface's unit normal at `q`, toward the viewpoint (zero where unknown: then
    /// distances are taken along the ray).
    n: Vector3<f64>,
    kind: RayKind,
}

/// How far along a ray (in truncations τ) its tangent plane stands for the surface
/// behind the reading: the band of averaged distances reaches τ / cos θ behind it (θ the
/// incidence), at most `BAND · τ` (a grazing ray runs close to the surface for a long way;
/// a head-on one leaves the band after τ).
const BAND: f64 = 3.0;
/// ... and in front of the reading, `FRONT · τ` whatever the incidence: there the ray
/// itself passed, and beyond a convex edge the tangent plane leaves the surface (a longer
/// reach in front made slivers of "inside" in the air past the edges).
const FRONT: f64 = 0.5;

#[derive(Clone, Copy, PartialEq, Eq)]
enum RayKind {
    /// A reading: carves in front, averages near, shadows behind.
    Reading,
    /// Interpolated between two readings: averages near and shadows behind only (the
    /// readings' own rays do the carving).
    Between,
    /// Free space only (a reading of the floor, or of `free`): carves in front of its
    /// point, nothing else.
    Free,
}

/// The closed mesh of the readings of one object.
///
/// # Errors
/// `Error::Invalid` without viewpoints, without finite points, for a grid larger than
/// `max_vertices`, or for non-positive voxel or truncation.
pub fn watertight_mesh(cloud: &Cloud, p: &WatertightParams) -> Result<TriMesh> {
    watertight_mesh_with_free(cloud, None, p)
}

/// [`watertight_mesh`] with `free`: readings around the object (the table's, a
/// neighbour's) whose rays only carve free space — they show where the object is not,
/// and neither shape nor size the grid.
///
/// # Errors
/// As [`watertight_mesh`]; `free` needs its viewpoints too.
pub fn watertight_mesh_with_free(cloud: &Cloud, free: Option<&Cloud>, p: &WatertightParams) -> Result<TriMesh> {
    if cloud.viewpoints.is_none() || free.is_some_and(|f| f.viewpoints.is_none()) {
        return Err(Error::invalid(
            "watertight closing needs each point's viewpoint (the ray it came along)",
        ));
    }
    cloud.validate()?;
    if let Some(f) = free {
        f.validate()?;
    }
    if !(p.voxel > 0.0 && p.truncation > 0.0 && p.voxel.is_finite() && p.truncation.is_finite() && p.shadow_depth > 0.0)
    {
        return Err(Error::invalid("watertight: voxel and truncation must be > 0"));
    }
    let (mut rays, real) = readings(cloud, free, p)?;
    // the grid, from the surface readings: interpolated rays lie between two of them, so
    // they add nothing to the bounds, and their count is bounded by the grid's size
    // (each adds fewer than its edge's length in voxels, ≤ the grid's diagonal); free
    // rays are clipped to it
    let h = p.voxel;
    // (the border is outside: nothing reaches farther than this beyond the readings)
    let pad = p.truncation + 2.0 * h;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for r in rays.iter().filter(|r| r.kind == RayKind::Reading) {
        for k in 0..3 {
            lo[k] = lo[k].min(r.q[k] - pad);
            hi[k] = hi[k].max(r.q[k] + pad);
        }
    }
    let dims: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / h).ceil() as usize + 1);
    let nv = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
    if nv > p.max_vertices {
        return Err(Error::invalid(format!(
            "watertight: a {}×{}×{} grid exceeds {} vertices (use a larger voxel)",
            dims[0], dims[1], dims[2], p.max_vertices
        )));
    }
    interpolate(cloud, &real, p, &mut rays);
    let grid = Grid { lo, dims, h };
    let acc = accumulate(&rays, &grid, p);
    let mut f = field(&acc, &grid, p);
    fill_voids(&mut f, &grid, p);
    drop_unbacked(&mut f, &grid, &rays, p);
    close_unseen(&mut f, &acc, &grid, p);
    fill_voids(&mut f, &grid, p);
    let m = marching_tetrahedra(&f, dims, lo, h, &|x, y, z| grid.idx(x, y, z));
    Ok(if p.min_component > 0.0 {
        m.without_small_components(p.min_component, true)
    } else {
        m
    })
}

/// The readings' rays (those on the floor carve only), each with its surface normal
/// ([`surface_normals`]), then the free rays (incidence 1). Also
/// returns, per reading of `cloud`, its ray's index (`usize::MAX`: not a surface ray).
fn readings(cloud: &Cloud, free: Option<&Cloud>, p: &WatertightParams) -> Result<(Vec<Ray>, Vec<usize>)> {
    let vp = cloud.viewpoints.as_deref().unwrap_or_default();
    let finite = |c: &Cloud, v: &[[f64; 3]], i: usize| c.points[i].iter().chain(&v[i]).all(|x| x.is_finite());
    // readings of the floor (within a third of the truncation above it) only carve: the
    // floor itself closes the object's bottom
    let on_floor = |q: &[f64; 3]| p.floor.is_some_and(|fl| q[2] < fl + p.truncation / 3.0);
    let good: Vec<usize> = (0..cloud.len()).filter(|&i| finite(cloud, vp, i)).collect();
    // normals from the object's readings alone: where a wall meets the floor, floor
    // readings in the neighbourhood tilt the wall's tangent planes, and the space beside
    // its foot falls behind them
    let (floor, object): (Vec<usize>, Vec<usize>) = good.iter().partition(|&&i| on_floor(&cloud.points[i]));
    let pts: Vec<[f64; 3]> = object.iter().map(|&i| cloud.points[i]).collect();
    let normals = surface_normals(&pts);
    let mut rays = Vec::with_capacity(cloud.len());
    let mut real = vec![usize::MAX; cloud.len()];
    for (k, &i) in object.iter().enumerate() {
        let (o, q) = (Vector3::from(vp[i]), Vector3::from(cloud.points[i]));
        real[i] = rays.len();
        let n = normals[k];
        rays.push(Ray {
            o,
            q,
            // toward the viewpoint
            n: if n.dot(&(o - q)) < 0.0 { -n } else { n },
            kind: RayKind::Reading,
        });
    }
    for &i in &floor {
        rays.push(Ray {
            o: Vector3::from(vp[i]),
            q: Vector3::from(cloud.points[i]),
            n: Vector3::zeros(),
            kind: RayKind::Free,
        });
    }
    if object.is_empty() {
        return Err(Error::invalid("watertight: no finite reading above the floor"));
    }
    if let Some(fc) = free {
        let fv = fc.viewpoints.as_deref().unwrap_or_default();
        for i in (0..fc.len()).filter(|&i| finite(fc, fv, i)) {
            rays.push(Ray {
                o: Vector3::from(fv[i]),
                q: Vector3::from(fc.points[i]),
                n: Vector3::zeros(),
                kind: RayKind::Free,
            });
        }
    }
    Ok((rays, real))
}

/// The readings' normals by PCA over their [`NORMAL_K`] nearest readings; zero where the
/// neighbourhood is not a surface patch — fewer than three points, or the two larger
/// spreads differing by more than [`PATCH_RATIO`] (a line of readings: a swept scanner's
/// rays are sparser across a scan than along the sweep, and a line has no normal).
fn surface_normals(pts: &[[f64; 3]]) -> Vec<Vector3<f64>> {
    let tree = crate::neighbors::KdTree::build(pts);
    crate::neighbors::par_map_knn(&tree, pts, NORMAL_K, false, Vector3::zeros(), |_, _, nb| {
        let Some((_, n, _, cov)) = crate::filter::pca_normal(pts, nb.iter().map(|x| x.index as usize)) else {
            return Vector3::zeros();
        };
        let mut l: Vec<f64> = cov.symmetric_eigenvalues().iter().map(|x| x.max(0.0)).collect();
        l.sort_by(f64::total_cmp);
        let n = Vector3::from(n);
        if l[1] * PATCH_RATIO * PATCH_RATIO < l[2] || !n.iter().all(|c| c.is_finite()) {
            return Vector3::zeros();
        }
        n
    })
}

/// Neighbours of a reading's normal.
const NORMAL_K: usize = 24;
/// The largest ratio of a patch's two larger spreads (standard deviations) for its normal.
const PATCH_RATIO: f64 = 4.0;

/// Rays interpolated between neighbouring readings more than a voxel apart, when the
/// cloud knows its scan grid (the LMS400's rays are ≈ 9 mm apart at 1 m: without them
/// the field would be a comb of per-ray ridges, broken between rays).
fn interpolate(cloud: &Cloud, real: &[usize], p: &WatertightParams, rays: &mut Vec<Ray>) {
    let (Some(scan), Some(ray)) = (&cloud.scan, &cloud.ray) else {
        return;
    };
    let grid = super::ScanGrid::new(&cloud.points, scan, ray);
    let (rs, ss) = (grid.ray_step, grid.scan_step);
    for &(i, j, len, along) in &grid.edges {
        let limit = 3.0 * if along { rs } else { ss };
        // both ends surface readings, among those the grid was sized for (what bounds k)
        let (ri, rj) = (real[i as usize], real[j as usize]);
        if !(len > p.voxel && len <= limit && ri != usize::MAX && rj != usize::MAX) {
            continue;
        }
        let (a, b) = (&rays[ri], &rays[rj]);
        let (qa, qb, oa, ob) = (a.q, b.q, a.o, b.o);
        // the normal between: the ends' interpolated (unknown if either end's is, or
        // if they disagree by more than 90°)
        let (na, nb) = (a.n, b.n);
        let k = (len / p.voxel).ceil() as usize;
        for m in 1..k {
            let t = m as f64 / k as f64;
            rays.push(Ray {
                o: oa + (ob - oa) * t,
                q: qa + (qb - qa) * t,
                n: (na + (nb - na) * t)
                    .try_normalize(1e-6)
                    .filter(|_| na.dot(&nb) > 0.0)
                    .unwrap_or_else(Vector3::zeros),
                kind: RayKind::Between,
            });
        }
    }
}

/// The field's grid: its corner, vertices per axis, spacing.
struct Grid {
    lo: [f64; 3],
    dims: [usize; 3],
    h: f64,
}

impl Grid {
    fn idx(&self, x: usize, y: usize, z: usize) -> usize {
        (z * self.dims[1] + y) * self.dims[0] + x
    }
    /// The cell holding `q` (its lowest corner), if `q` is in the grid.
    fn cell(&self, q: &Vector3<f64>) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let t = ((q[k] - self.lo[k]) / self.h).floor();
            if !(t >= 0.0 && t < (self.dims[k] - 1) as f64) {
                return None;
            }
            c[k] = t as usize;
        }
        Some(c)
    }
    fn pos(&self, x: usize, y: usize, z: usize) -> Vector3<f64> {
        Vector3::new(
            self.lo[0] + x as f64 * self.h,
            self.lo[1] + y as f64 * self.h,
            self.lo[2] + z as f64 * self.h,
        )
    }
    fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
}

/// Quanta of a signed distance in the sums: τ / 2³⁰ (10 pm for τ = 1 cm). Integer sums
/// add up the same in any order, so the field — and the mesh — is the same bytes on any
/// number of threads (floating-point sums were not: their order followed the chunks).
const QUANTA_PER_TAU: f64 = (1u64 << 30) as f64;

/// What the rays left at each grid vertex: the sum (in quanta, [`QUANTA_PER_TAU`]) and
/// count of the signed distances within τ, and whether some ray carved it or shadowed it.
struct Accumulated {
    sum: Vec<i64>,
    w: Vec<u16>,
    /// Rays that passed the vertex more than τ in front of their reading.
    carved: Vec<u16>,
    shadow: Vec<bool>,
}

impl Accumulated {
    fn new(nv: usize) -> Accumulated {
        Accumulated {
            sum: vec![0; nv],
            w: vec![0; nv],
            carved: vec![0; nv],
            shadow: vec![false; nv],
        }
    }
    fn merge(&mut self, o: &Accumulated) {
        for j in 0..self.sum.len() {
            self.sum[j] = self.sum[j].saturating_add(o.sum[j]);
            self.w[j] = self.w[j].saturating_add(o.w[j]);
            self.carved[j] = self.carved[j].saturating_add(o.carved[j]);
            self.shadow[j] |= o.shadow[j];
        }
    }
}

/// Marches every ray through the grid (in parallel chunks, each into its own
/// accumulators: the vertices a ray touches are few; the sums are merged after).
fn accumulate(rays: &[Ray], g: &Grid, p: &WatertightParams) -> Accumulated {
    use rayon::prelude::*;
    let (h, tau, nv) = (g.h, p.truncation, g.len());
    let quantum = tau / QUANTA_PER_TAU;
    let hi: [f64; 3] = std::array::from_fn(|k| g.lo[k] + (g.dims[k] - 1) as f64 * h);
    let chunk = rays.len().div_ceil(rayon::current_num_threads().max(1)).max(1);
    let accs: Vec<Accumulated> = rays
        .par_chunks(chunk)
        .map(|part| {
            let mut a = Accumulated::new(nv);
            let mut stamp = vec![u32::MAX; nv];
            for (n, r) in part.iter().enumerate() {
                let len = (r.q - r.o).norm();
                if !(len > 0.0) {
                    continue;
                }
                let u = (r.q - r.o) / len;
                // the band's reach along the ray: τ head-on, up to BAND · τ grazing
                let cos = if r.n == Vector3::zeros() {
                    1.0
                } else {
                    r.n.dot(&u).abs()
                };
                let reach = tau / cos.max(1.0 / BAND);
                let front = FRONT * tau;
                // the part of the ray inside the grid: through its point and its shadow
                // (a free ray: up to where it stops carving)
                let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                for k in 0..3 {
                    if u[k].abs() < 1e-300 {
                        if r.o[k] < g.lo[k] || r.o[k] > hi[k] {
                            t1 = -1.0;
                        }
                    } else {
                        let (a0, b0) = ((g.lo[k] - r.o[k]) / u[k], (hi[k] - r.o[k]) / u[k]);
                        t0 = t0.max(a0.min(b0));
                        t1 = t1.min(a0.max(b0));
                    }
                }
                match r.kind {
                    RayKind::Reading => t1 = t1.min(len + p.shadow_depth + h),
                    RayKind::Between => {
                        t0 = t0.max(len - BAND * tau - h);
                        t1 = t1.min(len + p.shadow_depth + h);
                    }
                    RayKind::Free => t1 = t1.min(len - tau + h),
                }
                if t0 > t1 {
                    continue;
                }
                // half-voxel steps; visit the vertices of the cell around each step
                let steps = ((t1 - t0) / (0.5 * h)).ceil() as usize + 1;
                for s in 0..=steps {
                    let t = (t0 + s as f64 * 0.5 * h).min(t1);
                    let c = r.o + u * t;
                    let base: [usize; 3] =
                        std::array::from_fn(|k| (((c[k] - g.lo[k]) / h).floor().max(0.0) as usize).min(g.dims[k] - 2));
                    for d in 0..8 {
                        let (x, y, z) = (base[0] + (d & 1), base[1] + (d >> 1 & 1), base[2] + (d >> 2));
                        let j = g.idx(x, y, z);
                        if stamp[j] == n as u32 {
                            continue;
                        }
                        stamp[j] = n as u32;
                        let v = g.pos(x, y, z) - r.o;
                        let along = v.dot(&u);
                        if (v - u * along).norm() > h {
                            continue;
                        }
                        // signed distances to the surface: along the ray, and to the
                        // reading's tangent plane (positive in front)
                        let sd = len - along;
                        let sp = if r.n == Vector3::zeros() {
                            sd
                        } else {
                            (v + r.o - r.q).dot(&r.n)
                        };
                        if sd > tau && sp > tau {
                            if r.kind != RayKind::Between {
                                a.carved[j] = a.carved[j].saturating_add(1);
                            }
                        } else if r.kind == RayKind::Free {
                        } else if sp.abs() <= tau && sd <= front && -sd <= reach {
                            if a.w[j] < u16::MAX {
                                a.sum[j] += (sp / quantum).round() as i64;
                                a.w[j] += 1;
                            }
                        } else if sp < -tau && -sd <= p.shadow_depth {
                            a.shadow[j] = true;
                        }
                    }
                }
            }
            a
        })
        .collect();
    let mut it = accs.into_iter();
    let mut total = it.next().unwrap_or_else(|| Accumulated::new(nv));
    for a in it {
        total.merge(&a);
    }
    total
}

/// The field: averaged distance where observed, outside where carved, inside where in a
/// shadow and never carved; outside on the border and below the floor; never exactly zero.
fn field(a: &Accumulated, g: &Grid, p: &WatertightParams) -> Vec<f32> {
    let tauf = p.truncation as f32;
    let eps = (0.05 * g.h) as f32;
    let dims = g.dims;
    let mut f = vec![0f32; g.len()];
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let j = g.idx(x, y, z);
                let border = x == 0 || y == 0 || z == 0 || x + 1 == dims[0] || y + 1 == dims[1] || z + 1 == dims[2];
                let below = p.floor.is_some_and(|fl| g.lo[2] + z as f64 * g.h < fl);
                let v = if border || below {
                    tauf
                } else if a.w[j] > 0 && a.carved[j] <= a.w[j] {
                    (a.sum[j] as f64 * (p.truncation / QUANTA_PER_TAU) / a.w[j] as f64) as f32
                } else if a.carved[j] > 0 || !a.shadow[j] {
                    tauf
                } else {
                    -tauf
                };
                // never (nearly) zero: a zero puts the surface through a grid vertex, where
                // the triangles around it collapse to a point (plane faces of a noise-free
                // scan lie on grid planes); values within a twentieth of a voxel of zero
                // are pushed outside, moving the surface by at most that
                f[j] = if v.abs() < eps { eps } else { v };
            }
        }
    }
    f
}

/// Bridges the pieces of the inside that no ray saw between: the morphological closing of
/// the inside by a ball of radius `close_gaps / 2` (dilate, then erode) at vertices that
/// are unseen — no averaged distance, not carved, not in a shadow — and neither on the
/// border nor below the floor, kept only where a connected run of such vertices joins two
/// or more pieces. So what separates two pieces of an object by less than `close_gaps`
/// and was never seen empty becomes object, a seen gap (carved) stays open whatever its
/// width, and a piece's own concavities are not filled (a fillet touches one piece).
/// Exact Euclidean distances on the grid (two separable squared-distance transforms) and
/// two labellings, O(vertices).
fn close_unseen(f: &mut [f32], a: &Accumulated, g: &Grid, p: &WatertightParams) {
    let r = 0.5 * p.close_gaps / g.h;
    if !(r > 0.0) {
        return;
    }
    let r2 = (r * r) as f32;
    let inside: Vec<bool> = f.iter().map(|&v| v < 0.0).collect();
    let dilated: Vec<bool> = squared_distance(&inside, g.dims).into_iter().map(|d| d <= r2).collect();
    // the border stands for everything beyond the grid, which nothing dilates into
    let outside: Vec<bool> = dilated.iter().enumerate().map(|(j, &d)| !d || g.on_border(j)).collect();
    let closed = squared_distance(&outside, g.dims);
    let below = |j: usize| g.below(j, p.floor);
    let added: Vec<bool> = (0..f.len())
        .map(|j| {
            !inside[j]
                && closed[j] > r2
                && a.w[j] == 0
                && a.carved[j] == 0
                && !a.shadow[j]
                && !g.on_border(j)
                && !below(j)
        })
        .collect();
    let pieces = g.label(&inside);
    let runs = g.label(&added);
    // the pieces each run touches (a run is kept once it touches two)
    let mut first: Vec<u32> = vec![u32::MAX; runs.count];
    let mut joins = vec![false; runs.count];
    for j in (0..f.len()).filter(|&j| added[j]) {
        let run = runs.of[j] as usize;
        if joins[run] {
            continue;
        }
        for n in g.neighbours(j) {
            if inside[n] {
                let piece = pieces.of[n];
                if first[run] == u32::MAX {
                    first[run] = piece;
                } else if first[run] != piece {
                    joins[run] = true;
                }
            }
        }
    }
    let tauf = p.truncation as f32;
    for j in (0..f.len()).filter(|&j| added[j] && joins[runs.of[j] as usize]) {
        f[j] = -tauf;
    }
}

/// Connected sets of grid vertices: each vertex's label (`u32::MAX` outside the set) and
/// the number of labels.
struct Labels {
    of: Vec<u32>,
    count: usize,
}

impl Grid {
    /// The height of vertex `j`.
    fn height(&self, j: usize) -> f64 {
        self.lo[2] + (j / (self.dims[0] * self.dims[1])) as f64 * self.h
    }

    /// Whether vertex `j` is below `floor` (never, without one).
    fn below(&self, j: usize, floor: Option<f64>) -> bool {
        floor.is_some_and(|fl| self.height(j) < fl)
    }

    fn on_border(&self, j: usize) -> bool {
        let d = self.dims;
        let (x, y, z) = (j % d[0], j / d[0] % d[1], j / (d[0] * d[1]));
        x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2]
    }

    /// The vertices joined to `j` by an edge of the Freudenthal tetrahedra (the axis
    /// edges, the face diagonals along +(1, 1) and the cube diagonal, both ways): the
    /// edges the marching tetrahedra cross, so connectivity here is the mesh's.
    fn neighbours(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        const STEPS: [[i64; 3]; 7] = [
            [1, 0, 0],
            [0, 1, 0],
            [0, 0, 1],
            [1, 1, 0],
            [1, 0, 1],
            [0, 1, 1],
            [1, 1, 1],
        ];
        let d = self.dims;
        let c = [(j % d[0]) as i64, (j / d[0] % d[1]) as i64, (j / (d[0] * d[1])) as i64];
        STEPS.iter().flat_map(|s| [*s, s.map(|x| -x)]).filter_map(move |s| {
            let n: [i64; 3] = std::array::from_fn(|k| c[k] + s[k]);
            (0..3)
                .all(|k| n[k] >= 0 && n[k] < d[k] as i64)
                .then(|| self.idx(n[0] as usize, n[1] as usize, n[2] as usize))
        })
    }

    /// The connected components of `set` under [`Grid::neighbours`] (breadth first).
    fn label(&self, set: &[bool]) -> Labels {
        let mut of = vec![u32::MAX; set.len()];
        let mut count = 0usize;
        let mut queue = std::collections::VecDeque::new();
        for s in 0..set.len() {
            if !set[s] || of[s] != u32::MAX {
                continue;
            }
            of[s] = count as u32;
            queue.push_back(s);
            while let Some(j) = queue.pop_front() {
                for n in self.neighbours(j) {
                    if set[n] && of[n] == u32::MAX {
                        of[n] = count as u32;
                        queue.push_back(n);
                    }
                }
            }
            count += 1;
        }
        Labels { of, count }
    }
}

/// Turns outside every piece of the inside (connected, as the mesh will be) that nothing
/// backs. A piece is backed by a vertex deeper than τ/2 — in a shadow, filled as a void,
/// or averaged that far behind a surface — or by the floor (a vertex within a voxel of
/// it: a thin object lying on the floor); and it must be more than noise: either thick
/// (some vertex with all its neighbours inside or below the floor: two voxels across
/// somewhere) or seen by at least [`SEEN_BY`] readings (their points in its cells). A
/// seen surface has its body behind it; a piece without one is a surface without a body,
/// and a thin piece that at most two readings saw is their noise — a reading displaced
/// by its range error, with its band and shadow, cut off from the surface by the rays
/// that passed beside it (one to a dozen vertices at 2.5 mm).
fn drop_unbacked(f: &mut [f32], g: &Grid, rays: &[Ray], p: &WatertightParams) {
    let inside: Vec<bool> = f.iter().map(|&v| v < 0.0).collect();
    let pieces = g.label(&inside);
    let deep = -0.5 * p.truncation as f32;
    let on_floor = |j: usize| p.floor.is_some_and(|fl| (fl..fl + g.h).contains(&g.height(j)));
    let below = |j: usize| g.below(j, p.floor);
    let (mut backed, mut solid) = (vec![false; pieces.count], vec![false; pieces.count]);
    for j in (0..f.len()).filter(|&j| inside[j]) {
        let k = pieces.of[j] as usize;
        backed[k] |= f[j] <= deep || on_floor(j);
        if !solid[k] {
            solid[k] = !g.on_border(j) && g.neighbours(j).all(|n| inside[n] || below(n));
        }
    }
    // the readings in each thin piece's cells (counted up to SEEN_BY)
    let mut seen = vec![0u8; pieces.count];
    for r in rays.iter().filter(|r| r.kind == RayKind::Reading) {
        let Some(base) = g.cell(&r.q) else { continue };
        // the thin pieces among the cell's corners, each once
        let mut touched = [u32::MAX; 8];
        for d in 0..8 {
            let j = g.idx(base[0] + (d & 1), base[1] + (d >> 1 & 1), base[2] + (d >> 2));
            let k = pieces.of[j];
            if inside[j] && !solid[k as usize] && !touched.contains(&k) {
                touched[d] = k;
                seen[k as usize] = seen[k as usize].saturating_add(1).min(SEEN_BY);
            }
        }
    }
    let tauf = p.truncation as f32;
    let keep: Vec<bool> = (0..pieces.count)
        .map(|k| backed[k] && (solid[k] || seen[k] >= SEEN_BY))
        .collect();
    for j in (0..f.len()).filter(|&j| inside[j] && !keep[pieces.of[j] as usize]) {
        f[j] = tauf;
    }
}

/// A piece of the inside thinner than two voxels everywhere stays only if at least this
/// many readings lie in its cells (see [`drop_unbacked`]).
const SEEN_BY: u8 = 3;

/// Fills the voids: outside regions with no path (through outside vertices above the
/// floor, 6-connected) to the grid's border. No ray can reach a sealed void — it would
/// have to cross the object, or the floor it stands on — so a void is never seen: it
/// comes from noise or from what no ray reached, never from the scene. (Below the floor
/// stays outside: it closes the object's bottom, and is no way out of its inside.) One
/// breadth-first search from the border, O(vertices).
fn fill_voids(f: &mut [f32], g: &Grid, p: &WatertightParams) {
    let d = g.dims;
    let layer = d[0] * d[1];
    let below = |j: usize| g.below(j, p.floor);
    let mut reached = vec![false; f.len()];
    let mut queue: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    for j in (0..f.len()).filter(|&j| g.on_border(j) && !below(j)) {
        reached[j] = true; // the border is outside (see `field`)
        queue.push_back(j);
    }
    let stride = [1, d[0], layer];
    while let Some(j) = queue.pop_front() {
        let c = [j % d[0], j / d[0] % d[1], j / stride[2]];
        for k in 0..3 {
            for up in [false, true] {
                if (up && c[k] + 1 == d[k]) || (!up && c[k] == 0) {
                    continue;
                }
                let n = if up { j + stride[k] } else { j - stride[k] };
                if !reached[n] && f[n] > 0.0 && !below(n) {
                    reached[n] = true;
                    queue.push_back(n);
                }
            }
        }
    }
    let tau = p.truncation as f32;
    for (j, (v, r)) in f.iter_mut().zip(&reached).enumerate() {
        if *v > 0.0 && !r && !below(j) {
            *v = -tau;
        }
    }
}

/// Per grid vertex, the squared distance (in voxels²) to the nearest vertex of `set`
/// (∞ when `set` is empty): Felzenszwalb and Huttenlocher's lower envelope of parabolas,
/// one pass per axis.
fn squared_distance(set: &[bool], dims: [usize; 3]) -> Vec<f32> {
    let mut d: Vec<f32> = set.iter().map(|&s| if s { 0.0 } else { f32::INFINITY }).collect();
    let stride = [1, dims[0], dims[0] * dims[1]];
    let n = dims.iter().copied().max().unwrap_or(0);
    let (mut line, mut out) = (vec![0f32; n], vec![0f32; n]);
    let (mut v, mut zs) = (vec![0usize; n], vec![0f32; n + 1]);
    for axis in 0..3 {
        let len = dims[axis];
        let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
        for a in 0..dims[o1] {
            for b in 0..dims[o2] {
                let start = a * stride[o1] + b * stride[o2];
                for i in 0..len {
                    line[i] = d[start + i * stride[axis]];
                }
                envelope(&line[..len], &mut out[..len], &mut v, &mut zs);
                for i in 0..len {
                    d[start + i * stride[axis]] = out[i];
                }
            }
        }
    }
    d
}

/// The 1-D squared distance transform: out[q] = min_p (q − p)² + f[p].
fn envelope(f: &[f32], out: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    let Some(first) = (0..n).find(|&i| f[i].is_finite()) else {
        out.fill(f32::INFINITY);
        return;
    };
    let mut k = 0;
    v[0] = first;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    let cross = |q: usize, p: usize| {
        let (qf, pf) = (q as f32, p as f32);
        ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        let mut s = cross(q, v[k]);
        while s <= z[k] {
            // k ≥ 1 here: z[0] = −∞
            k -= 1;
            s = cross(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let dq = q as f32 - v[k] as f32;
        *o = dq * dq + f[v[k]];
    }
}

/// The zero set of `f` on the grid, by the Freudenthal split of each cube.
fn marching_tetrahedra(
    f: &[f32],
    dims: [usize; 3],
    lo: [f64; 3],
    h: f64,
    idx: &dyn Fn(usize, usize, usize) -> usize,
) -> TriMesh {
    // the six tetrahedra: 0 → e_a → e_a + e_b → 7 for each order (a, b) of the axes
    const TETS: [[u8; 4]; 6] = [
        [0, 1, 3, 7],
        [0, 1, 5, 7],
        [0, 2, 3, 7],
        [0, 2, 6, 7],
        [0, 4, 5, 7],
        [0, 4, 6, 7],
    ];
    let mut verts: Vec<[f64; 3]> = vec![];
    let mut tris: Vec<[u32; 3]> = vec![];
    let mut on_edge: FxHashMap<(usize, usize), u32> = FxHashMap::default();
    let corner = |x: usize, y: usize, z: usize, c: u8| {
        (
            x + (c & 1) as usize,
            y + (c >> 1 & 1) as usize,
            z + (c >> 2 & 1) as usize,
        )
    };
    let at = |g: (usize, usize, usize)| [lo[0] + g.0 as f64 * h, lo[1] + g.1 as f64 * h, lo[2] + g.2 as f64 * h];
    for z in 0..dims[2] - 1 {
        for y in 0..dims[1] - 1 {
            for x in 0..dims[0] - 1 {
                let cube: [usize; 8] = std::array::from_fn(|c| {
                    let g = corner(x, y, z, c as u8);
                    idx(g.0, g.1, g.2)
                });
                let inside = cube.iter().filter(|&&j| f[j] < 0.0).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                for tet in &TETS {
                    let ids: [usize; 4] = std::array::from_fn(|k| cube[tet[k] as usize]);
                    let (ins, outs): (Vec<usize>, Vec<usize>) = (0..4).partition(|&k| f[ids[k]] < 0.0);
                    if ins.is_empty() || outs.is_empty() {
                        continue;
                    }
                    let mut vertex = |a: usize, b: usize| -> u32 {
                        let (ja, jb) = (ids[a], ids[b]);
                        let key = (ja.min(jb), ja.max(jb));
                        *on_edge.entry(key).or_insert_with(|| {
                            let (pa, pb) = (at(corner(x, y, z, tet[a])), at(corner(x, y, z, tet[b])));
                            let (fa, fb) = (f[ja] as f64, f[jb] as f64);
                            let s = fa / (fa - fb);
                            verts.push([
                                pa[0] + s * (pb[0] - pa[0]),
                                pa[1] + s * (pb[1] - pa[1]),
                                pa[2] + s * (pb[2] - pa[2]),
                            ]);
                            verts.len() as u32 - 1
                        })
                    };
                    // the direction from inside to outside, to orient the triangles
                    let centre = |ks: &[usize]| {
                        let mut c = Vector3::zeros();
                        for &k in ks {
                            c += Vector3::from(at(corner(x, y, z, tet[k])));
                        }
                        c / ks.len() as f64
                    };
                    let out_dir = centre(&outs) - centre(&ins);
                    let mut emit = |t: [u32; 3], verts: &Vec<[f64; 3]>| {
                        let p: Vec<Vector3<f64>> = t.iter().map(|&i| Vector3::from(verts[i as usize])).collect();
                        let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
                        tris.push(if n.dot(&out_dir) >= 0.0 { t } else { [t[0], t[2], t[1]] });
                    };
                    match (ins.len(), outs.len()) {
                        (1, 3) | (3, 1) => {
                            let (one, three) = if ins.len() == 1 {
                                (ins[0], &outs)
                            } else {
                                (outs[0], &ins)
                            };
                            let t = [vertex(one, three[0]), vertex(one, three[1]), vertex(one, three[2])];
                            emit(t, &verts);
                        }
                        _ => {
                            // two and two: a quad a–c, a–d, b–d, b–c split in two
                            let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
                            let q = [vertex(a, c), vertex(a, d), vertex(b, d), vertex(b, c)];
                            emit([q[0], q[1], q[2]], &verts);
                            emit([q[0], q[2], q[3]], &verts);
                        }
                    }
                }
            }
        }
    }
    TriMesh {
        vertices: verts,
        triangles: tris,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12³ grid of 1 m voxels, everything outside, τ = 1.
    fn grid() -> (Grid, Vec<f32>, WatertightParams) {
        let g = Grid {
            lo: [0.0; 3],
            dims: [12; 3],
            h: 1.0,
        };
        let p = WatertightParams {
            voxel: 1.0,
            truncation: 1.0,
            ..Default::default()
        };
        let f = vec![1.0; g.len()];
        (g, f, p)
    }

    fn reading(q: [f64; 3]) -> Ray {
        Ray {
            o: Vector3::new(q[0], q[1], 30.0),
            q: Vector3::from(q),
            n: Vector3::z(),
            kind: RayKind::Reading,
        }
    }

    #[test]
    fn thin_pieces_seen_by_fewer_than_three_readings_are_emptied() {
        let (g, mut f, p) = grid();
        // a thick body: a 4³ block, deep inside
        for z in 2..6 {
            for y in 2..6 {
                for x in 2..6 {
                    f[g.idx(x, y, z)] = -1.0;
                }
            }
        }
        // single-vertex specks, each backed (deep) but thin: (9, 2, 2) seen by one
        // reading, (9, 9, 2) by three, (2, 9, 9) by none; and (9, 9, 9), shallow
        // (−0.2 τ), seen by three but unbacked
        for (c, v) in [
            ([9, 2, 2], -1.0),
            ([9, 9, 2], -1.0),
            ([2, 9, 9], -1.0),
            ([9, 9, 9], -0.2),
        ] {
            f[g.idx(c[0], c[1], c[2])] = v;
        }
        let mut rays = vec![reading([9.2, 2.2, 2.2])];
        for k in 0..3 {
            rays.push(reading([9.1 + 0.1 * k as f64, 9.3, 2.4]));
            rays.push(reading([9.1 + 0.1 * k as f64, 9.3, 9.4]));
        }
        drop_unbacked(&mut f, &g, &rays, &p);
        let inside = |x, y, z| f[g.idx(x, y, z)] < 0.0;
        assert!(inside(3, 3, 3) && inside(2, 2, 2), "the thick body stays");
        assert!(!inside(9, 2, 2), "one reading's speck is emptied");
        assert!(inside(9, 9, 2), "a speck three readings saw stays");
        assert!(!inside(2, 9, 9), "a speck no reading saw is emptied");
        assert!(!inside(9, 9, 9), "an unbacked piece is emptied whatever saw it");
    }

    #[test]
    fn the_floor_is_no_way_out_of_a_closed_shell() {
        // a box's walls and top (inside) from layer 2 up, its middle outside and open
        // only downward, to the layers below
        let (g, mut f, mut p) = grid();
        for z in 2..8 {
            for y in 3..9 {
                for x in 3..9 {
                    let wall = x == 3 || x == 8 || y == 3 || y == 8 || z == 7;
                    if wall {
                        f[g.idx(x, y, z)] = -1.0;
                    }
                }
            }
        }
        let middle = g.idx(5, 5, 4);
        // without a floor the middle reaches the border through the layers below
        let mut open = f.clone();
        fill_voids(&mut open, &g, &p);
        assert!(open[middle] > 0.0, "no floor: the middle is not a void");
        // on a floor at z = 1.5 (layers 0 and 1 below it) the middle is sealed, filled,
        // and below the floor stays outside
        p.floor = Some(1.5);
        fill_voids(&mut f, &g, &p);
        assert!(
            f[middle] < 0.0 && f[g.idx(5, 5, 2)] < 0.0,
            "the sealed middle is filled"
        );
        assert!(
            f[g.idx(5, 5, 1)] > 0.0 && f[g.idx(5, 5, 0)] > 0.0,
            "below the floor stays outside"
        );
        assert!(f[g.idx(1, 1, 4)] > 0.0, "outside the box stays outside");
    }
}
