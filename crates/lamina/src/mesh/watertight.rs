//! Watertight closing: a signed distance field from the rays, with free-space carving,
//! and its zero set by marching tetrahedra.
//!
//! Every reading is a ray from its viewpoint o to its point p. Along it, a grid vertex v
//! within one voxel of the ray learns its signed distance to the surface, sd = |p − o| −
//! (v − o)·u: positive in front of the surface (outside). Within the truncation τ the
//! rays' distances are averaged (a TSDF, Curless & Levoy 1996); farther in front, v is
//! *carved* (seen empty); farther behind, up to `shadow_depth`, it is in the surface's
//! *shadow*. A vertex in
//! some shadow and carved by no ray is taken as inside — what the scanner could not see
//! behind a seen surface is closed — and every other vertex, the grid's border, and
//! everything below `floor` (the table), as outside. The surface is the zero
//! set, extracted by marching tetrahedra on the Freudenthal split of each cube (six
//! tetrahedra around its main diagonal, the same in every cube).
//!
//! Guarantees: the field is non-zero at every vertex (zeros become +0) and outside on
//! the border, so the zero set is a closed 2-manifold (each edge in two triangles, the
//! boundary of the inside region of a piecewise-linear field on a simplicial complex),
//! consistently oriented with normals pointing outside. Work is bounded by the grid
//! (`max_vertices`) and by one traversal per ray. It does not guarantee the closing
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
    /// are dropped (bubbles from stray readings; 0, the default, keeps all: on the
    /// benchmark, real parts of thin objects are among the small components).
    pub min_component: f64,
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
        }
    }
}

/// The closed mesh of the readings of one object.
///
/// # Errors
/// `Error::Invalid` without viewpoints, without finite points, for a grid larger than
/// `max_vertices`, or for non-positive voxel or truncation.
pub fn watertight_mesh(cloud: &Cloud, p: &WatertightParams) -> Result<TriMesh> {
    let Some(vp) = &cloud.viewpoints else {
        return Err(Error::invalid(
            "watertight closing needs each point's viewpoint (the ray it came along)",
        ));
    };
    cloud.validate()?;
    if !(p.voxel > 0.0 && p.truncation > 0.0 && p.voxel.is_finite() && p.truncation.is_finite() && p.shadow_depth > 0.0)
    {
        return Err(Error::invalid("watertight: voxel and truncation must be > 0"));
    }
    // the rays: every reading, plus — when the cloud knows its scan grid — rays
    // interpolated between neighbouring readings more than a voxel apart (the LMS400's
    // rays are ≈ 9 mm apart at 1 m: without them the field would be a comb of per-ray
    // ridges, broken between rays)
    let mut points: Vec<[f64; 3]> = vec![];
    let mut views: Vec<[f64; 3]> = vec![];
    for i in 0..cloud.len() {
        if cloud.points[i].iter().chain(&vp[i]).all(|c| c.is_finite()) {
            points.push(cloud.points[i]);
            views.push(vp[i]);
        }
    }
    if points.is_empty() {
        return Err(Error::invalid("watertight: no finite reading"));
    }
    // the grid first, from the readings: interpolated rays lie between two of them, so
    // they add nothing to the bounds, and their count is bounded by the grid's size
    // (each adds fewer than its edge's length in voxels, ≤ the grid's diagonal)
    let h = p.voxel;
    let tau = p.truncation;
    let pad = tau + 2.0 * h;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in &points {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k] - pad);
            hi[k] = hi[k].max(q[k] + pad);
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
    // interpolated rays only fill in the surface and the shadow: they are marched from
    // τ + a voxel in front of their point (the readings' own rays do the carving)
    let real = points.len();
    if let (Some(scan), Some(ray)) = (&cloud.scan, &cloud.ray) {
        let grid = super::ScanGrid::new(&cloud.points, scan, ray);
        let (rs, ss) = (grid.ray_step, grid.scan_step);
        for &(i, j, len, along) in &grid.edges {
            let limit = 3.0 * if along { rs } else { ss };
            let finite = |q: u32| {
                let q = q as usize;
                cloud.points[q].iter().chain(&vp[q]).all(|c| c.is_finite())
            };
            // both ends among the readings the grid was sized for (what bounds k below)
            if !(len > p.voxel && len <= limit && finite(i) && finite(j)) {
                continue;
            }
            let (a, b) = (
                Vector3::from(cloud.points[i as usize]),
                Vector3::from(cloud.points[j as usize]),
            );
            let (va, vb) = (Vector3::from(vp[i as usize]), Vector3::from(vp[j as usize]));
            let k = (len / p.voxel).ceil() as usize;
            for m in 1..k {
                let t = m as f64 / k as f64;
                points.push((a + (b - a) * t).into());
                views.push((va + (vb - va) * t).into());
            }
        }
    }
    let pts: Vec<usize> = (0..points.len()).collect();
    let idx = |x: usize, y: usize, z: usize| (z * dims[1] + y) * dims[0] + x;
    let pos =
        |x: usize, y: usize, z: usize| Vector3::new(lo[0] + x as f64 * h, lo[1] + y as f64 * h, lo[2] + z as f64 * h);
    // rays in two-or-more chunks in parallel, each into its own accumulators (the
    // vertices a ray touches are few; the sums are merged after)
    use rayon::prelude::*;
    let chunk = pts.len().div_ceil(rayon::current_num_threads().max(1)).max(1);
    let accs: Vec<(Vec<f32>, Vec<u16>, Vec<bool>, Vec<bool>)> = pts
        .par_chunks(chunk)
        .map(|part| {
            let mut sum = vec![0f32; nv];
            let mut w = vec![0u16; nv];
            let mut carved = vec![false; nv];
            let mut shadow = vec![false; nv];
            let mut stamp = vec![u32::MAX; nv];
            for (ray, &i) in part.iter().enumerate() {
                let o = Vector3::from(views[i]);
                let q = Vector3::from(points[i]);
                let len = (q - o).norm();
                if !(len > 0.0) {
                    continue;
                }
                let u = (q - o) / len;
                // the part of the ray inside the grid, on through the shadow behind the point
                let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                for k in 0..3 {
                    if u[k].abs() < 1e-300 {
                        if o[k] < lo[k] || o[k] > hi[k] {
                            t1 = -1.0;
                        }
                    } else {
                        let (a, b) = ((lo[k] - o[k]) / u[k], (hi[k] - o[k]) / u[k]);
                        t0 = t0.max(a.min(b));
                        t1 = t1.min(a.max(b));
                    }
                }
                if i >= real {
                    t0 = t0.max(len - tau - h);
                }
                if t0 > t1 {
                    continue;
                }
                // march in half-voxel steps; visit the vertices of the cell around each step
                let steps = ((t1 - t0) / (0.5 * h)).ceil() as usize + 1;
                for s in 0..=steps {
                    let t = (t0 + s as f64 * 0.5 * h).min(t1);
                    let c = o + u * t;
                    let base: [usize; 3] =
                        std::array::from_fn(|k| (((c[k] - lo[k]) / h).floor().max(0.0) as usize).min(dims[k] - 2));
                    for dz in 0..2 {
                        for dy in 0..2 {
                            for dx in 0..2 {
                                let (x, y, z) = (base[0] + dx, base[1] + dy, base[2] + dz);
                                let j = idx(x, y, z);
                                if stamp[j] == ray as u32 {
                                    continue;
                                }
                                stamp[j] = ray as u32;
                                let v = pos(x, y, z) - o;
                                let along = v.dot(&u);
                                if (v - u * along).norm() > h {
                                    continue;
                                }
                                let sd = len - along;
                                if sd > tau {
                                    carved[j] = true;
                                } else if sd >= -tau {
                                    if w[j] < u16::MAX {
                                        sum[j] += sd as f32;
                                        w[j] += 1;
                                    }
                                } else if -sd <= p.shadow_depth {
                                    shadow[j] = true;
                                }
                            }
                        }
                    }
                }
            }
            (sum, w, carved, shadow)
        })
        .collect();
    let mut sum = vec![0f32; nv];
    let mut w = vec![0u16; nv];
    let mut carved = vec![false; nv];
    let mut shadow = vec![false; nv];
    for (s2, w2, c2, sh2) in accs {
        for j in 0..nv {
            sum[j] += s2[j];
            w[j] = w[j].saturating_add(w2[j]);
            carved[j] |= c2[j];
            shadow[j] |= sh2[j];
        }
    }
    // the field: averaged distance where observed, outside where carved, inside where
    // never seen; outside on the border and below the floor; never exactly zero
    let tauf = tau as f32;
    let mut f = vec![0f32; nv];
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let j = idx(x, y, z);
                let border = x == 0 || y == 0 || z == 0 || x + 1 == dims[0] || y + 1 == dims[1] || z + 1 == dims[2];
                let below = p.floor.is_some_and(|fl| lo[2] + z as f64 * h < fl);
                let v = if border || below {
                    tauf
                } else if w[j] > 0 {
                    sum[j] / w[j] as f32
                } else if carved[j] || !shadow[j] {
                    tauf
                } else {
                    -tauf
                };
                f[j] = if v == 0.0 { f32::MIN_POSITIVE } else { v };
            }
        }
    }
    let m = marching_tetrahedra(&f, dims, lo, h, &idx);
    Ok(if p.min_component > 0.0 {
        m.without_small_components(p.min_component, true)
    } else {
        m
    })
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
