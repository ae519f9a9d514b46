//! lamina's kd-tree for 3D point clouds (the structure the thesis compares against).
//!
//! Median splits on the axis of largest spread down to leaves of ≤ 12 points; the
//! points are copied into leaf order, so a leaf is one contiguous run of memory and
//! queries made in that order (see [`KdTree::order`]) stay in cache. Each inner node
//! keeps the extent of its children along the split axis (as nanoflann does), and the
//! search tracks the squared distance from the query to the current cell incrementally
//! (Arya & Mount), descending the near child first and visiting the far one only when
//! the cell can still hold a nearer point. kNN keeps a sorted array of the best k
//! (insertion, fine for the k ≤ ~100 of point processing). Exact: results equal brute
//! force, ties broken by the order in which points are met. Non-finite points are not
//! indexed. Depth ≤ 64 by construction (balanced median splits).

use super::{Neighbor, NeighborSearch};

const LEAF: usize = 12;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// Inner: split axis 0–2; leaf: 3.
    axis: u8,
    /// Inner: index of the left child (right = `child + 1`... not contiguous; see `right`).
    left: u32,
    right: u32,
    /// Leaf: range of points `[start, end)` in leaf order.
    start: u32,
    end: u32,
    /// Inner: largest coordinate of the left child and smallest of the right child along `axis`.
    lo_max: f64,
    hi_min: f64,
}

/// kd-tree over the finite points of a cloud; indices refer to the original cloud.
pub struct KdTree {
    nodes: Vec<Node>,
    /// Points in leaf order.
    pts: Vec<[f64; 3]>,
    /// Original index of each point in leaf order.
    ids: Vec<u32>,
    root: u32,
    /// Bounding box of all indexed points.
    lo: [f64; 3],
    hi: [f64; 3],
    n: usize,
}

impl KdTree {
    /// Builds the tree in O(n log n); non-finite points are left out.
    pub fn build(points: &[[f64; 3]]) -> KdTree {
        let mut ids: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| points[i as usize].iter().all(|v| v.is_finite()))
            .collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &i in &ids {
            for k in 0..3 {
                lo[k] = lo[k].min(points[i as usize][k]);
                hi[k] = hi[k].max(points[i as usize][k]);
            }
        }
        let mut nodes = Vec::with_capacity(2 * ids.len() / LEAF + 2);
        let root = if ids.is_empty() {
            nodes.push(Node {
                axis: 3,
                left: 0,
                right: 0,
                start: 0,
                end: 0,
                lo_max: 0.0,
                hi_min: 0.0,
            });
            0
        } else {
            let m = ids.len();
            build_rec(points, &mut ids, 0, m, lo, hi, &mut nodes)
        };
        let pts = ids.iter().map(|&i| points[i as usize]).collect();
        KdTree {
            nodes,
            pts,
            ids,
            root,
            lo,
            hi,
            n: points.len(),
        }
    }

    /// Indices of the indexed points in leaf order: querying in this order keeps the
    /// tree in cache.
    pub fn order(&self) -> &[u32] {
        &self.ids
    }

    fn knn_rec(&self, ni: u32, q: &[f64; 3], off: &mut [f64; 3], dist: f64, best: &mut Best) {
        let n = &self.nodes[ni as usize];
        if n.axis == 3 {
            for j in n.start..n.end {
                let p = &self.pts[j as usize];
                let d = sq(p, q);
                if d < best.worst() {
                    best.insert(d, j);
                }
            }
            return;
        }
        let a = n.axis as usize;
        let d1 = q[a] - n.lo_max; // > 0: the query is right of the left child
        let d2 = n.hi_min - q[a]; // > 0: the query is left of the right child
        let (near, far, cut) = if d1 + d2 < 0.0 || q[a] - n.lo_max < n.hi_min - q[a] {
            (n.left, n.right, d2.max(0.0))
        } else {
            (n.right, n.left, d1.max(0.0))
        };
        self.knn_rec(near, q, off, dist, best);
        let old = off[a];
        let nd = dist - old * old + cut * cut;
        if nd < best.worst() {
            off[a] = cut;
            self.knn_rec(far, q, off, nd, best);
            off[a] = old;
        }
    }

    fn radius_rec(&self, ni: u32, q: &[f64; 3], off: &mut [f64; 3], dist: f64, r2: f64, out: &mut Vec<Neighbor>) {
        let n = &self.nodes[ni as usize];
        if n.axis == 3 {
            for j in n.start..n.end {
                let d = sq(&self.pts[j as usize], q);
                if d <= r2 {
                    out.push(Neighbor {
                        index: self.ids[j as usize],
                        dist_squared: d,
                    });
                }
            }
            return;
        }
        let a = n.axis as usize;
        let d1 = q[a] - n.lo_max;
        let d2 = n.hi_min - q[a];
        for (child, cut) in [(n.left, d1.max(0.0)), (n.right, d2.max(0.0))] {
            let old = off[a];
            let nd = dist - old * old + cut * cut;
            // the incremental cell distance carries rounding: prune with a relative slack so
            // that points at exactly distance r are never lost (the final test is exact)
            if nd <= r2 * (1.0 + 1e-9) {
                off[a] = cut;
                self.radius_rec(child, q, off, nd, r2, out);
                off[a] = old;
            }
        }
    }

    /// The k nearest (in no order) into `out`, with original indices; `bound_sq` must be
    /// ≥ the k-th squared distance (∞ when unknown).
    fn search_k(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        let k = k.min(self.pts.len());
        if k == 0 || !crate::geom::all_finite(query) {
            return;
        }
        out.reserve(SLACK * k);
        let mut best = Best {
            k,
            buf: out,
            bound: bound_sq,
        };
        let (mut off, d) = self.root_offsets(query);
        self.knn_rec(self.root, query, &mut off, d, &mut best);
        if best.buf.len() < k && bound_sq.is_finite() {
            // the bound was wrong (cannot happen for a valid one): search again without it
            return self.search_k(query, k, f64::INFINITY, out);
        }
        best.finish(&self.ids);
    }

    fn root_offsets(&self, q: &[f64; 3]) -> ([f64; 3], f64) {
        let mut off = [0.0; 3];
        let mut d = 0.0;
        for k in 0..3 {
            off[k] = (self.lo[k] - q[k]).max(q[k] - self.hi[k]).max(0.0);
            d += off[k] * off[k];
        }
        (off, d)
    }
}

#[inline]
fn sq(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

#[allow(clippy::too_many_arguments)]
fn build_rec(
    points: &[[f64; 3]],
    ids: &mut [u32],
    start: usize,
    end: usize,
    lo: [f64; 3],
    hi: [f64; 3],
    nodes: &mut Vec<Node>,
) -> u32 {
    let me = nodes.len() as u32;
    nodes.push(Node {
        axis: 3,
        left: 0,
        right: 0,
        start: start as u32,
        end: end as u32,
        lo_max: 0.0,
        hi_min: 0.0,
    });
    let slice = &mut ids[start..end];
    if slice.len() <= LEAF {
        return me;
    }
    let a = (0..3)
        .max_by(|&x, &y| (hi[x] - lo[x]).total_cmp(&(hi[y] - lo[y])))
        .unwrap_or(0);
    if hi[a] - lo[a] <= 0.0 {
        return me; // all points coincide: one (long) leaf
    }
    let mid = slice.len() / 2;
    slice.select_nth_unstable_by(mid, |&x, &y| points[x as usize][a].total_cmp(&points[y as usize][a]));
    let (l, r) = slice.split_at(mid);
    let mut llo = [f64::INFINITY; 3];
    let mut lhi = [f64::NEG_INFINITY; 3];
    for &i in l {
        for k in 0..3 {
            llo[k] = llo[k].min(points[i as usize][k]);
            lhi[k] = lhi[k].max(points[i as usize][k]);
        }
    }
    let mut rlo = [f64::INFINITY; 3];
    let mut rhi = [f64::NEG_INFINITY; 3];
    for &i in r {
        for k in 0..3 {
            rlo[k] = rlo[k].min(points[i as usize][k]);
            rhi[k] = rhi[k].max(points[i as usize][k]);
        }
    }
    let left = build_rec(points, ids, start, start + mid, llo, lhi, nodes);
    let right = build_rec(points, ids, start + mid, end, rlo, rhi, nodes);
    nodes[me as usize] = Node {
        axis: a as u8,
        left,
        right,
        start: 0,
        end: 0,
        lo_max: lhi[a],
        hi_min: rlo[a],
    };
    me
}

/// Candidates for the k best, kept in the caller's buffer (no allocation per query):
/// unsorted, compacted to the k nearest — and the bound tightened to the k-th distance —
/// whenever it reaches `SLACK`·k; O(1) amortised per candidate (measured faster than a
/// heap or a sorted array on scan data). `index` holds the leaf-order position until
/// [`Best::finish`] maps it back.
struct Best<'a> {
    k: usize,
    buf: &'a mut Vec<Neighbor>,
    bound: f64,
}

const SLACK: usize = 2;

impl Best<'_> {
    #[inline]
    fn worst(&self) -> f64 {
        self.bound
    }
    #[inline]
    fn insert(&mut self, d: f64, j: u32) {
        self.buf.push(Neighbor {
            index: j,
            dist_squared: d,
        });
        if self.buf.len() >= SLACK * self.k {
            self.compact();
        }
    }
    fn compact(&mut self) {
        let k = self.k;
        if self.buf.len() > k {
            self.buf
                .select_nth_unstable_by(k - 1, |a, b| a.dist_squared.total_cmp(&b.dist_squared));
            self.buf.truncate(k);
        }
        if self.buf.len() == k {
            self.bound = self.buf.iter().fold(0.0f64, |m, x| m.max(x.dist_squared));
        }
    }
    /// The k best (in no order), with original indices.
    fn finish(mut self, ids: &[u32]) {
        self.compact();
        for nb in self.buf.iter_mut() {
            nb.index = ids[nb.index as usize];
        }
    }
}

#[inline]
fn cmp(a: &Neighbor, b: &Neighbor) -> std::cmp::Ordering {
    a.dist_squared.total_cmp(&b.dist_squared).then(a.index.cmp(&b.index))
}

impl NeighborSearch for KdTree {
    fn len(&self) -> usize {
        self.n
    }

    fn knn(&self, query: &[f64; 3], k: usize, out: &mut Vec<Neighbor>) {
        self.knn_bounded(query, k, f64::INFINITY, out)
    }

    fn knn_bounded(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        self.search_k(query, k, bound_sq, out);
        out.sort_unstable_by(cmp);
    }

    fn knn_bounded_unsorted(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        self.search_k(query, k, bound_sq, out);
    }

    fn within_unsorted(&self, query: &[f64; 3], r: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        if self.pts.is_empty() || !(r >= 0.0) || !crate::geom::all_finite(query) {
            return;
        }
        let (mut off, d) = self.root_offsets(query);
        if d <= r * r * (1.0 + 1e-9) {
            self.radius_rec(self.root, query, &mut off, d, r * r, out);
        }
    }

    fn query_order(&self) -> Option<&[u32]> {
        Some(&self.ids)
    }
}
