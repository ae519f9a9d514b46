//! A bounding-volume hierarchy over triangles for ray casting.
//!
//! Build: binned surface-area heuristic (16 bins per axis, leaves of at most 4
//! triangles), O(n log n). Nodes are 32 bytes (f32 boxes, rounded outward and padded
//! so that no hit is ever lost to rounding); triangles are stored in f64 in node
//! order, and the hit test is Möller–Trumbore in f64, two-sided. Traversal is
//! front-to-back with a fixed-size stack (depth is bounded by the build: it stops
//! splitting at depth 60), so a cast always terminates.

use crate::geom::vec3::{cross, dot, sub};
use crate::geom::TriMesh;

const BINS: usize = 16;
const LEAF: usize = 4;
const MAX_DEPTH: usize = 60;
const PAD: f32 = 1e-5;

#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    lo: [f32; 3],
    /// Leaf: first triangle; inner: left child (right child = left + 1).
    first: u32,
    hi: [f32; 3],
    /// Triangles in a leaf; 0 for an inner node.
    count: u32,
}

#[derive(Clone, Copy, Debug)]
struct Tri {
    v0: [f64; 3],
    e1: [f64; 3],
    e2: [f64; 3],
}

/// A ray hit: distance along the (unit) direction and the triangle's index in the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub triangle: u32,
}

/// The hierarchy; immutable once built, shareable across threads.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    ids: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Aabb {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: [f64::INFINITY; 3],
        hi: [f64::NEG_INFINITY; 3],
    };
    fn grow(&mut self, p: &[f64; 3]) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(p[k]);
            self.hi[k] = self.hi[k].max(p[k]);
        }
    }
    fn merge(&mut self, o: &Aabb) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(o.lo[k]);
            self.hi[k] = self.hi[k].max(o.hi[k]);
        }
    }
    fn area(&self) -> f64 {
        let d = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        if d[0] < 0.0 {
            return 0.0;
        }
        2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
    }
}

impl Bvh {
    /// Builds the hierarchy over every triangle of `mesh` (degenerate ones included;
    /// they are never hit).
    pub fn build(mesh: &TriMesh) -> Bvh {
        let n = mesh.triangles.len();
        let mut boxes = Vec::with_capacity(n);
        let mut centroids = Vec::with_capacity(n);
        for t in &mesh.triangles {
            let mut b = Aabb::EMPTY;
            for &i in t {
                b.grow(&mesh.vertices[i as usize]);
            }
            centroids.push([
                (b.lo[0] + b.hi[0]) * 0.5,
                (b.lo[1] + b.hi[1]) * 0.5,
                (b.lo[2] + b.hi[2]) * 0.5,
            ]);
            boxes.push(b);
        }
        let mut ids: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n.max(1));
        nodes.push(Node {
            lo: [0.0; 3],
            first: 0,
            hi: [0.0; 3],
            count: 0,
        });
        if n > 0 {
            Self::split(&mut nodes, 0, &mut ids, 0, &boxes, &centroids, 0);
        }
        let tris = ids
            .iter()
            .map(|&i| {
                let t = mesh.triangles[i as usize];
                let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
                Tri {
                    v0: a,
                    e1: sub(&b, &a),
                    e2: sub(&c, &a),
                }
            })
            .collect();
        Bvh { nodes, tris, ids }
    }

    #[allow(clippy::too_many_arguments)]
    fn split(
        nodes: &mut Vec<Node>,
        ni: usize,
        ids: &mut [u32],
        first: usize,
        boxes: &[Aabb],
        cen: &[[f64; 3]],
        depth: usize,
    ) {
        let mut bb = Aabb::EMPTY;
        let mut cb = Aabb::EMPTY;
        for &i in ids.iter() {
            bb.merge(&boxes[i as usize]);
            cb.grow(&cen[i as usize]);
        }
        let lo = [0, 1, 2].map(|k| (bb.lo[k] as f32).next_down_() - PAD);
        let hi = [0, 1, 2].map(|k| (bb.hi[k] as f32).next_up_() + PAD);
        let make_leaf = |nodes: &mut Vec<Node>| {
            nodes[ni] = Node {
                lo,
                first: first as u32,
                hi,
                count: ids.len() as u32,
            };
        };
        if ids.len() <= LEAF || depth >= MAX_DEPTH {
            return make_leaf(nodes);
        }
        // binned SAH over the axis of largest centroid extent… and the others
        let mut best = (f64::INFINITY, 0usize, 0usize);
        for axis in 0..3 {
            let (a, b) = (cb.lo[axis], cb.hi[axis]);
            if b - a <= 1e-12 * (1.0 + a.abs()) {
                continue;
            }
            let scale = BINS as f64 / (b - a);
            let mut bins = [(Aabb::EMPTY, 0usize); BINS];
            for &i in ids.iter() {
                let k = (((cen[i as usize][axis] - a) * scale) as usize).min(BINS - 1);
                bins[k].0.merge(&boxes[i as usize]);
                bins[k].1 += 1;
            }
            let mut right_area = [0.0; BINS];
            let mut right_count = [0usize; BINS];
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for k in (1..BINS).rev() {
                acc.merge(&bins[k].0);
                cnt += bins[k].1;
                right_area[k] = acc.area();
                right_count[k] = cnt;
            }
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for k in 0..BINS - 1 {
                acc.merge(&bins[k].0);
                cnt += bins[k].1;
                if cnt == 0 || right_count[k + 1] == 0 {
                    continue;
                }
                let cost = acc.area() * cnt as f64 + right_area[k + 1] * right_count[k + 1] as f64;
                if cost < best.0 {
                    best = (cost, axis, k + 1);
                }
            }
        }
        if !best.0.is_finite() {
            // every centroid coincides: split by index
            return Self::children(nodes, ni, ids, first, ids.len() / 2, lo, hi, boxes, cen, depth);
        }
        if best.0 >= bb.area() * ids.len() as f64 && ids.len() <= 2 * LEAF {
            return make_leaf(nodes);
        }
        let (_, axis, split) = best;
        let (a, b) = (cb.lo[axis], cb.hi[axis]);
        let scale = BINS as f64 / (b - a);
        let mut l = 0;
        for j in 0..ids.len() {
            let k = (((cen[ids[j] as usize][axis] - a) * scale) as usize).min(BINS - 1);
            if k < split {
                ids.swap(l, j);
                l += 1;
            }
        }
        Self::children(nodes, ni, ids, first, l, lo, hi, boxes, cen, depth)
    }

    #[allow(clippy::too_many_arguments)]
    fn children(
        nodes: &mut Vec<Node>,
        ni: usize,
        ids: &mut [u32],
        first: usize,
        mid: usize,
        lo: [f32; 3],
        hi: [f32; 3],
        boxes: &[Aabb],
        cen: &[[f64; 3]],
        depth: usize,
    ) {
        let left = nodes.len();
        nodes.push(Node {
            lo: [0.0; 3],
            first: 0,
            hi: [0.0; 3],
            count: 0,
        });
        nodes.push(Node {
            lo: [0.0; 3],
            first: 0,
            hi: [0.0; 3],
            count: 0,
        });
        nodes[ni] = Node {
            lo,
            first: left as u32,
            hi,
            count: 0,
        };
        let (a, b) = ids.split_at_mut(mid);
        Self::split(nodes, left, a, first, boxes, cen, depth + 1);
        Self::split(nodes, left + 1, b, first + mid, boxes, cen, depth + 1);
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// Nearest hit of the ray `origin + t·dir`, `t ∈ (t_min, t_max)`; `dir` need not be
    /// unit, `t` is in units of `|dir|`.
    pub fn cast(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64, t_max: f64) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let o32 = origin.map(|v| v as f32);
        let inv = dir.map(|d| {
            if d != 0.0 {
                (1.0 / d) as f32
            } else {
                f32::INFINITY.copysign(d as f32)
            }
        });
        let mut best_t = t_max;
        let mut best_i = u32::MAX;
        let mut stack = [0u32; 2 * MAX_DEPTH + 4];
        let mut sp = 0usize;
        let mut ni = 0usize;
        let box_hit = |n: &Node, tmax: f64| -> Option<f32> {
            let mut t0 = (t_min as f32) - 1e-4;
            let mut t1 = tmax as f32 * 1.0001 + 1e-4;
            for k in 0..3 {
                let a = (n.lo[k] - o32[k]) * inv[k];
                let b = (n.hi[k] - o32[k]) * inv[k];
                // NaN (0·∞ on a slab boundary) falls through min/max in favour of the other operand
                let (near, far) = if a <= b { (a, b) } else { (b, a) };
                t0 = if near > t0 { near } else { t0 };
                t1 = if far < t1 { far } else { t1 };
            }
            (t0 <= t1).then_some(t0)
        };
        box_hit(&self.nodes[0], best_t)?;
        loop {
            let n = &self.nodes[ni];
            if n.count > 0 {
                let s = n.first as usize;
                for j in s..s + n.count as usize {
                    if let Some(t) = intersect(&self.tris[j], &origin, &dir, t_min, best_t) {
                        best_t = t;
                        best_i = j as u32;
                    }
                }
            } else {
                let l = n.first as usize;
                let hl = box_hit(&self.nodes[l], best_t);
                let hr = box_hit(&self.nodes[l + 1], best_t);
                match (hl, hr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { (l, l + 1) } else { (l + 1, l) };
                        stack[sp] = far as u32;
                        sp += 1;
                        ni = near;
                        continue;
                    }
                    (Some(_), None) => {
                        ni = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        ni = l + 1;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // pop, skipping nodes that can no longer hold a nearer hit
            loop {
                if sp == 0 {
                    return (best_i != u32::MAX).then(|| Hit {
                        t: best_t,
                        triangle: self.ids[best_i as usize],
                    });
                }
                sp -= 1;
                let cand = stack[sp] as usize;
                if box_hit(&self.nodes[cand], best_t).is_some() {
                    ni = cand;
                    break;
                }
            }
        }
    }
}

/// Möller–Trumbore, two-sided; `Some(t)` for `t_min < t < t_max`.
#[inline]
fn intersect(tri: &Tri, o: &[f64; 3], d: &[f64; 3], t_min: f64, t_max: f64) -> Option<f64> {
    let p = cross(d, &tri.e2);
    let det = dot(&tri.e1, &p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(o, &tri.v0);
    let u = dot(&s, &p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(&s, &tri.e1);
    let v = dot(d, &q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(&tri.e2, &q) * inv;
    (t > t_min && t < t_max).then_some(t)
}

trait NextF32 {
    fn next_up_(self) -> f32;
    fn next_down_(self) -> f32;
}

impl NextF32 for f32 {
    fn next_up_(self) -> f32 {
        self + self.abs() * 1e-6
    }
    fn next_down_(self) -> f32 {
        self - self.abs() * 1e-6
    }
}
