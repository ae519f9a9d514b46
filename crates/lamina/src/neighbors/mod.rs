//! Neighbour search: the interface every point-processing step uses, and its
//! implementations: a kd-tree, the thesis's proximity graph (Alg. 4.8–4.11, faithful)
//! and lamina's exact proximity graph.
//!
//! Distances are Euclidean in metres; results that carry squared distances say so.
//! Non-finite points are never indexed (they have no neighbours and are nobody's
//! neighbour). This module must not filter or modify clouds.

mod graph;
mod kdtree;
mod thesis_graph;

pub use graph::{GraphParams, ProximityGraph, MAX_V};
pub use kdtree::KdTree;
pub use thesis_graph::{ThesisGraph, ThesisParams};

use crate::error::Result;
use rayon::prelude::*;

/// One neighbour: its index in the cloud and its squared distance to the query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    pub index: u32,
    pub dist_squared: f64,
}

/// A neighbour-search structure over a fixed set of points.
pub trait NeighborSearch: Sync {
    /// Number of points the structure was built over (finite or not).
    fn len(&self) -> usize;

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `k` nearest indexed points to `query`, nearest first (fewer if the structure
    /// holds fewer). A query at an indexed point finds that point first (distance 0).
    fn knn(&self, query: &[f64; 3], k: usize, out: &mut Vec<Neighbor>);

    /// Every indexed point within distance `r` of `query` (inclusive), in no order.
    fn within_unsorted(&self, query: &[f64; 3], r: f64, out: &mut Vec<Neighbor>);

    /// A cache-friendly order in which to query the indexed points (each once), if the
    /// structure has one.
    fn query_order(&self) -> Option<&[u32]> {
        None
    }

    /// As [`knn`](Self::knn), given that the k-th nearest neighbour is known to lie within
    /// squared distance `bound_sq` (structures may use it to prune; the result is the same).
    fn knn_bounded(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        let _ = bound_sq;
        self.knn(query, k, out)
    }

    /// The same k nearest as [`knn_bounded`](Self::knn_bounded), in no order (cheaper for
    /// callers that only sum or average over them).
    fn knn_bounded_unsorted(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        self.knn_bounded(query, k, bound_sq, out)
    }

    /// As [`knn_bounded`](Self::knn_bounded) (`sorted`) or its unsorted form, for a query
    /// at indexed point `index` itself (`query` is that point): structures that store
    /// neighbourhoods (the proximity graph) answer from them.
    fn knn_at(&self, index: usize, query: &[f64; 3], k: usize, bound_sq: f64, sorted: bool, out: &mut Vec<Neighbor>) {
        let _ = index;
        if sorted {
            self.knn_bounded(query, k, bound_sq, out)
        } else {
            self.knn_bounded_unsorted(query, k, bound_sq, out)
        }
    }
}

/// A neighbour structure grown scan by scan and edited in place, whose nodes are the
/// points in insertion order: the thesis's graph (`ThesisGraph`, approximate, Alg.
/// 4.8–4.11) and lamina's (`ProximityGraph`, exact) both implement it, so a caller — a
/// benchmark, the binding, a live loop — drives either through one interface.
pub trait IncrementalNeighbors {
    /// Appends one scan (its points in ray order; `viewpoint` the sensor centre when
    /// known, which structures may ignore); returns the scan's first node id.
    fn insert_scan(&mut self, points: &[[f64; 3]], viewpoint: Option<[f64; 3]>) -> Result<u32>;

    /// Removes a node and repairs the structure around it; `false` if it was gone already.
    fn remove_node(&mut self, node: u32) -> Result<bool>;

    /// The k nearest other live nodes of `node`, nearest first.
    fn knn_node(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) -> Result<()>;

    /// [`knn_node`](Self::knn_node) for every node, in parallel: n × k ids and distances
    /// (metres), rows ascending, padded with `u32::MAX` / infinity.
    fn knn_every(&self, k: usize) -> (Vec<u32>, Vec<f64>);

    /// Nodes ever inserted (removed ones included: ids are not reused).
    fn nodes(&self) -> usize;

    /// Bytes the structure holds.
    fn memory_bytes(&self) -> usize;
}

impl IncrementalNeighbors for ProximityGraph {
    fn insert_scan(&mut self, points: &[[f64; 3]], viewpoint: Option<[f64; 3]>) -> Result<u32> {
        ProximityGraph::insert_scan(self, points, viewpoint)
    }
    fn remove_node(&mut self, node: u32) -> Result<bool> {
        self.remove(node)
    }
    fn knn_node(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) -> Result<()> {
        ProximityGraph::knn(self, node, k, out)
    }
    fn knn_every(&self, k: usize) -> (Vec<u32>, Vec<f64>) {
        self.knn_all(k)
    }
    fn nodes(&self) -> usize {
        self.len()
    }
    fn memory_bytes(&self) -> usize {
        ProximityGraph::memory_bytes(self)
    }
}

impl IncrementalNeighbors for ThesisGraph {
    fn insert_scan(&mut self, points: &[[f64; 3]], _viewpoint: Option<[f64; 3]>) -> Result<u32> {
        ThesisGraph::insert_scan(self, points)
    }
    fn remove_node(&mut self, node: u32) -> Result<bool> {
        Ok(self.remove(node))
    }
    fn knn_node(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) -> Result<()> {
        self.knn(node, k, out);
        Ok(())
    }
    fn knn_every(&self, k: usize) -> (Vec<u32>, Vec<f64>) {
        self.knn_all(k)
    }
    fn nodes(&self) -> usize {
        self.len()
    }
    fn memory_bytes(&self) -> usize {
        ThesisGraph::memory_bytes(self)
    }
}

/// `f(i, point_i, its k nearest)` for every point, in parallel, in the structure's cache
/// order. Consecutive queries chain a bound: if point a's k-th neighbour is at distance
/// r, point b's is within r + |a − b| (those k points are), which lets the search prune
/// from the start; results are exactly those of `knn`.
pub fn par_map_knn<T: Send + Clone>(
    search: &dyn NeighborSearch,
    points: &[[f64; 3]],
    k: usize,
    sorted: bool,
    default: T,
    f: impl Fn(usize, &[f64; 3], &[Neighbor]) -> T + Sync,
) -> Vec<T> {
    let order = query_order(search, points);
    let same = search.len() == points.len();
    let vals: Vec<Vec<T>> = order
        .par_chunks(512)
        .map(|chunk| {
            let mut buf = Vec::new();
            let mut prev: Option<([f64; 3], f64)> = None;
            chunk
                .iter()
                .map(|&i| {
                    let q = &points[i as usize];
                    let bound = match prev {
                        Some((p, r)) => {
                            let b = r + dist_squared(&p, q).sqrt();
                            b * b * (1.0 + 1e-9) + 1e-300
                        }
                        None => f64::INFINITY,
                    };
                    if same {
                        search.knn_at(i as usize, q, k, bound, sorted, &mut buf);
                    } else if sorted {
                        search.knn_bounded(q, k, bound, &mut buf);
                    } else {
                        search.knn_bounded_unsorted(q, k, bound, &mut buf);
                    }
                    prev = (k > 0 && buf.len() == k)
                        .then(|| (*q, buf.iter().fold(0.0f64, |m, nb| m.max(nb.dist_squared)).sqrt()));
                    f(i as usize, q, &buf)
                })
                .collect()
        })
        .collect();
    let mut out = vec![default; points.len()];
    for (&i, v) in order.iter().zip(vals.into_iter().flatten()) {
        out[i as usize] = v;
    }
    out
}

/// The finite points' indices in the structure's cache order (or in index order).
fn query_order(search: &dyn NeighborSearch, points: &[[f64; 3]]) -> Vec<u32> {
    match search.query_order() {
        Some(o) if search.len() == points.len() => o.to_vec(),
        _ => (0..points.len() as u32)
            .filter(|&i| points[i as usize].iter().all(|v| v.is_finite()))
            .collect(),
    }
}

/// `f(i, point_i, buffer)` for every point, in parallel, visiting points in the search
/// structure's cache-friendly order; results in the points' order. Non-finite points get
/// `default`.
pub fn par_map_points<T: Send + Clone>(
    search: &dyn NeighborSearch,
    points: &[[f64; 3]],
    default: T,
    f: impl Fn(usize, &[f64; 3], &mut Vec<Neighbor>) -> T + Sync,
) -> Vec<T> {
    let order = query_order(search, points);
    let vals: Vec<T> = order
        .par_iter()
        .with_min_len(256)
        .map_init(Vec::new, |buf, &i| f(i as usize, &points[i as usize], buf))
        .collect();
    let mut out = vec![default; points.len()];
    for (&i, v) in order.iter().zip(vals) {
        out[i as usize] = v;
    }
    out
}

/// kNN of every point of `points` (queried at the points themselves, so each point's
/// own index usually comes first), in parallel: `n × k` indices and squared distances,
/// row-major, ascending per row; rows of non-finite points, and rows short of `k`
/// neighbours, are padded with `u32::MAX` / infinity.
pub fn knn_all(search: &dyn NeighborSearch, points: &[[f64; 3]], k: usize) -> (Vec<u32>, Vec<f64>) {
    let mut idx = vec![u32::MAX; points.len() * k];
    let mut d2 = vec![f64::INFINITY; points.len() * k];
    if k == 0 {
        return (idx, d2);
    }
    idx.par_chunks_mut(k)
        .zip(d2.par_chunks_mut(k))
        .zip(points.par_iter())
        .for_each_init(Vec::new, |buf, ((ri, rd), p)| {
            if crate::geom::all_finite(p) {
                search.knn(p, k, buf);
                for (j, nb) in buf.iter().enumerate() {
                    ri[j] = nb.index;
                    rd[j] = nb.dist_squared;
                }
            }
        });
    (idx, d2)
}

/// n × k rows filled in parallel by `f(i, buf)` (which leaves row i's neighbours, nearest
/// first, in `buf`): ids and distances in metres, padded with `u32::MAX` / infinity.
pub(crate) fn knn_rows(n: usize, k: usize, f: impl Fn(u32, &mut Vec<Neighbor>) + Sync) -> (Vec<u32>, Vec<f64>) {
    let mut idx = vec![u32::MAX; n * k];
    let mut dist = vec![f64::INFINITY; n * k];
    if k == 0 {
        return (idx, dist);
    }
    idx.par_chunks_mut(k)
        .zip(dist.par_chunks_mut(k))
        .enumerate()
        .with_min_len(256)
        .for_each_init(Vec::new, |buf, (i, (ri, rd))| {
            buf.clear();
            f(i as u32, buf);
            for (j, nb) in buf.iter().take(k).enumerate() {
                ri[j] = nb.index;
                rd[j] = nb.dist_squared.sqrt();
            }
        });
    (idx, dist)
}

/// Radius neighbours of every point (unsorted), in parallel.
pub fn within_all(search: &dyn NeighborSearch, points: &[[f64; 3]], r: f64) -> Vec<Vec<Neighbor>> {
    points
        .par_iter()
        .map(|p| {
            let mut v = Vec::new();
            if crate::geom::all_finite(p) {
                search.within_unsorted(p, r, &mut v);
            }
            v
        })
        .collect()
}

/// Squared Euclidean distance.
#[inline]
pub fn dist_squared(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}
