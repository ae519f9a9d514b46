//! The proximity graph (thesis §4.2.1) as lamina builds it: every node keeps its v nearest
//! neighbours as out-edges, and they are kept *exact* while scans are inserted and points
//! removed, so that a k-NN query (k ≤ v) is a read of the node's list.
//!
//! Design (docs/neighbors.md states the invariant and proves it):
//! - A ball radius `c` (chosen once from the first points, ~1.5× their median v-th
//!   neighbour distance) is also the side of a hashed uniform grid (blocks of 4 × 4 × 4
//!   cells per hash entry, a linked chain of nodes per cell). Each node's list is **the v
//!   nearest points within distance c** (all of them if fewer), nearest first.
//! - Inserting p examines the points within c of p (the ≤ 27 cells around p): p's list
//!   is the v nearest of those, and p enters q's list when q's list is short or p is nearer
//!   than q's farthest — every q that could take p is within c, so no list goes stale.
//!   Per-cell bounds of the nodes' v-th distances skip cells no node of which can take p.
//! - A full list is then the exact v-NN; a short one holds everything within c, and a
//!   query that needs more walks the grid ring by ring until the k-th distance is proved
//!   (a cell is skipped only when its box is farther than the current k-th).
//! - Removal clears a node and rebuilds the lists that held it (all within c of it).
//!
//! Nodes are numbered in insertion order (the scans' order), which keeps consecutive
//! insertions and queries in cache. Non-finite points become nodes that are never indexed.
//! Before `c` is chosen (the first `warmup_points`), queries are answered by brute force.
//! Every walk is bounded: rings stop at the indexed bounding box, and a ring larger than
//! the number of cells is replaced by one pass over the occupied cells.
//!
//! Files: `mod.rs` (the type, parameters, accessors, the `NeighborSearch` impl),
//! `grid.rs` (cells and blocks), `insert.rs`, `remove.rs`, `query.rs`.
//!
//! Must not: reorder or filter points, or return a neighbour it has not proved.

use super::{dist_squared, Neighbor, NeighborSearch};
use crate::error::{Error, Result};
use crate::geom::Cloud;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

mod grid;
mod insert;
mod query;
mod remove;

use grid::{block_cell, cube_d2, BB, BS};
use insert::up;

const NONE: u32 = u32::MAX;
/// Largest out-degree.
pub const MAX_V: usize = 64;
/// Cells are skipped only when farther than the bound by this relative slack (rounding of
/// the cell boxes); inclusion tests are exact.
const SLACK: f64 = 1.0 + 1e-7;

/// Parameters of [`ProximityGraph`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphParams {
    /// Out-edges per node (1–64).
    pub v: usize,
    /// Ball radius = grid cell side, metres; `None`: max(`cell_factor` × the median, the
    /// 90th percentile) of the v-th
    /// neighbour distance of the first `warmup_points` points.
    pub cell: Option<f64>,
    pub cell_factor: f64,
    pub warmup_points: usize,
}

impl Default for GraphParams {
    fn default() -> Self {
        GraphParams {
            v: 10,
            cell: None,
            cell_factor: 1.5,
            warmup_points: 2048,
        }
    }
}

impl GraphParams {
    fn check(&self) -> Result<()> {
        if self.v == 0 || self.v > MAX_V {
            return Err(Error::invalid(format!(
                "proximity graph: v = {} must be in 1..={MAX_V}",
                self.v
            )));
        }
        if let Some(c) = self.cell {
            if !(c > 0.0 && c.is_finite()) {
                return Err(Error::invalid(format!("proximity graph: cell = {c} must be > 0")));
            }
        }
        if !(self.cell_factor > 0.0 && self.cell_factor.is_finite()) {
            return Err(Error::invalid(format!(
                "proximity graph: cell_factor = {} must be > 0",
                self.cell_factor
            )));
        }
        Ok(())
    }
}

/// The k best (squared distance, id) seen so far, nearest first.
#[derive(Debug, Default, Clone)]
pub(crate) struct TopK {
    k: usize,
    items: Vec<(f64, u32)>,
}

impl TopK {
    pub(crate) fn reset(&mut self, k: usize) {
        self.k = k;
        self.items.clear();
    }
    /// The current pruning bound: the k-th squared distance, or `cap` while short.
    #[inline]
    fn bound(&self, cap: f64) -> f64 {
        if self.items.len() < self.k {
            cap
        } else {
            self.items[self.k - 1].0
        }
    }
    #[inline]
    pub(crate) fn offer(&mut self, d2: f64, id: u32) {
        if self.k == 0 {
            return;
        }
        let n = self.items.len();
        if n == self.k {
            if !(d2 < self.items[n - 1].0) {
                return;
            }
            self.items.pop();
        }
        let mut j = self.items.len();
        self.items.push((d2, id));
        while j > 0 && self.items[j - 1].0 > d2 {
            self.items[j] = self.items[j - 1];
            j -= 1;
        }
        self.items[j] = (d2, id);
    }
    pub(crate) fn items(&self) -> &[(f64, u32)] {
        &self.items
    }
}

/// The v (≤ 64) nearest seen so far, in fixed arrays (the insertion's hot loop).
struct Best {
    n: usize,
    k: usize,
    d: [f64; MAX_V],
    id: [u32; MAX_V],
}

impl Best {
    fn new(k: usize, cap: f64) -> Best {
        let mut b = Best {
            n: 0,
            k,
            d: [cap; MAX_V],
            id: [NONE; MAX_V],
        };
        b.d[k - 1] = cap;
        b
    }
    /// The k-th squared distance (the cap while short).
    #[inline]
    fn bound(&self) -> f64 {
        self.d[self.k - 1]
    }
    /// Offers a candidate nearer than the bound (the caller checks).
    #[inline]
    fn push(&mut self, d2: f64, q: u32) {
        let mut j = if self.n < self.k {
            self.n += 1;
            self.n - 1
        } else {
            self.k - 1
        };
        while j > 0 && self.d[j - 1] > d2 {
            self.d[j] = self.d[j - 1];
            self.id[j] = self.id[j - 1];
            j -= 1;
        }
        self.d[j] = d2;
        self.id[j] = q;
    }
}

/// lamina's proximity graph. See the module documentation for the invariant.
#[derive(Debug, Clone)]
pub struct ProximityGraph {
    p: GraphParams,
    /// Ball radius and cell side; 0 until chosen.
    c: f64,
    inv_c: f64,
    pts: Vec<[f64; 3]>,
    /// n × v out-edges, nearest first, padded with NONE.
    nbr: Vec<u32>,
    /// Per node, its list's v-th squared distance rounded up to f32 (c² while short): a
    /// cheap test of whether a new point can enter the list.
    kth: Vec<f32>,
    /// Next node in the same grid cell.
    next: Vec<u32>,
    /// Bitset: removed, or never indexed (non-finite).
    dead: Vec<u64>,
    /// Cells come in blocks of 4 × 4 × 4 (one hash lookup serves up to 64 cells): block
    /// key → block number; cell id = 64 × block + local index.
    blocks: FxHashMap<[i64; 3], u32>,
    bkeys: Vec<[i64; 3]>,
    /// First node of each cell's chain (NONE: empty).
    heads: Vec<u32>,
    /// Per cell, an upper bound of its nodes' v-th squared distances (c² for short lists).
    cell_max: Vec<f32>,
    /// First node of each scan, and its viewpoint.
    scan_start: Vec<u32>,
    viewpoints: Vec<[f64; 3]>,
    /// Bounding box of every node ever indexed (never shrinks).
    lo: [f64; 3],
    hi: [f64; 3],
    live: usize,
    /// Cells around the last inserted point's cell (cell indices or NONE), and that cell.
    cache_key: Option<[i64; 3]>,
    cache: [u32; 27],
}

#[inline]
fn finite(p: &[f64; 3]) -> bool {
    crate::geom::all_finite(p)
}

impl ProximityGraph {
    /// An empty graph.
    ///
    /// # Errors
    /// `Error::Invalid` for parameters out of range.
    pub fn new(p: GraphParams) -> Result<ProximityGraph> {
        p.check()?;
        let mut g = ProximityGraph {
            p,
            c: 0.0,
            inv_c: 0.0,
            pts: vec![],
            nbr: vec![],
            kth: vec![],
            next: vec![],
            dead: vec![],
            blocks: FxHashMap::default(),
            bkeys: vec![],
            heads: vec![],
            cell_max: vec![],
            scan_start: vec![],
            viewpoints: vec![],
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            live: 0,
            cache_key: None,
            cache: [NONE; 27],
        };
        if let Some(c) = p.cell {
            g.set_cell(c);
        }
        Ok(g)
    }

    /// Graph over `points` taken as one unordered batch (any cloud; scan order only makes
    /// it faster).
    ///
    /// # Errors
    /// As [`new`](Self::new) and [`insert_scan`](Self::insert_scan).
    pub fn from_points(points: &[[f64; 3]], p: GraphParams) -> Result<ProximityGraph> {
        let mut g = ProximityGraph::new(p)?;
        g.reserve(points.len());
        g.insert_scan(points, None)?;
        g.flush();
        Ok(g)
    }

    /// Graph over a cloud, scan by scan when it knows its scans (runs of equal `scan`),
    /// else as one batch. Node i is cloud point i.
    ///
    /// # Errors
    /// As [`insert_scan`](Self::insert_scan).
    pub fn from_cloud(cloud: &Cloud, p: GraphParams) -> Result<ProximityGraph> {
        let mut g = ProximityGraph::new(p)?;
        g.reserve(cloud.len());
        for (a, b) in cloud.scan_runs() {
            let vp = cloud.viewpoints.as_ref().map(|v| v[a]);
            g.insert_scan(&cloud.points[a..b], vp)?;
        }
        g.flush();
        Ok(g)
    }

    /// Room for `n` more nodes (so that a known-size build allocates once).
    pub fn reserve(&mut self, n: usize) {
        self.pts.reserve_exact(n);
        self.nbr.reserve_exact(n * self.p.v);
        self.kth.reserve_exact(n);
        self.next.reserve_exact(n);
        self.dead.reserve_exact(n.div_ceil(64) + 1);
    }

    fn set_cell(&mut self, c: f64) {
        self.c = c;
        self.inv_c = 1.0 / c;
    }

    /// Number of nodes (removed and non-finite ones included: ids are never reused).
    pub fn len(&self) -> usize {
        self.pts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// Nodes that are indexed (finite, not removed).
    pub fn live(&self) -> usize {
        self.live
    }

    pub fn v(&self) -> usize {
        self.p.v
    }

    /// The ball radius / cell side, once chosen.
    pub fn cell(&self) -> Option<f64> {
        (self.c > 0.0).then_some(self.c)
    }

    pub fn scans(&self) -> usize {
        self.scan_start.len()
    }

    pub fn point(&self, node: u32) -> Option<[f64; 3]> {
        self.pts.get(node as usize).copied()
    }

    pub fn is_live(&self, node: u32) -> bool {
        (node as usize) < self.pts.len() && !self.is_dead(node)
    }

    /// The node's out-edges (nearest first): its v nearest within the ball radius.
    pub fn neighbors(&self, node: u32) -> &[u32] {
        if node as usize >= self.pts.len() {
            return &[];
        }
        let v = self.p.v;
        let l = &self.nbr[node as usize * v..node as usize * v + v];
        let n = l.iter().position(|&q| q == NONE).unwrap_or(v);
        &l[..n]
    }

    fn check_node(&self, node: u32) -> Result<()> {
        if node as usize >= self.pts.len() {
            return Err(Error::invalid(format!(
                "node {node} is not in the graph ({} nodes)",
                self.pts.len()
            )));
        }
        Ok(())
    }

    /// Bytes held: coordinates, lists, grid links and cells, scan records.
    pub fn memory_bytes(&self) -> usize {
        let n = self.pts.capacity();
        let blocks = self.blocks.capacity() * (std::mem::size_of::<[i64; 3]>() + 4 + 1);
        n * 24
            + self.nbr.capacity() * 4
            + self.kth.capacity() * 4
            + self.next.capacity() * 4
            + self.dead.capacity() * 8
            + self.heads.capacity() * 4
            + self.cell_max.capacity() * 4
            + self.bkeys.capacity() * 24
            + blocks
            + self.scan_start.capacity() * 4
            + self.viewpoints.capacity() * 24
    }
}

impl NeighborSearch for ProximityGraph {
    fn len(&self) -> usize {
        self.pts.len()
    }

    fn knn(&self, query: &[f64; 3], k: usize, out: &mut Vec<Neighbor>) {
        self.knn_point(query, k, out)
    }

    fn within_unsorted(&self, query: &[f64; 3], r: f64, out: &mut Vec<Neighbor>) {
        self.radius_point(query, r, out)
    }

    fn knn_bounded(&self, query: &[f64; 3], k: usize, bound_sq: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        if !finite(query) {
            return;
        }
        let mut top = TopK::default();
        self.search_knn(query, k, NONE, bound_sq, &mut top);
        out.extend(top.items().iter().map(|&(d, q)| Neighbor {
            index: q,
            dist_squared: d,
        }));
    }

    fn knn_at(&self, index: usize, query: &[f64; 3], k: usize, bound_sq: f64, sorted: bool, out: &mut Vec<Neighbor>) {
        let node = index as u32;
        if index < self.pts.len() && self.pts[index] == *query && !self.is_dead(node) && k >= 1 {
            let list = self.neighbors(node);
            if self.c > 0.0 && k - 1 <= list.len() {
                out.clear();
                out.push(Neighbor {
                    index: node,
                    dist_squared: 0.0,
                });
                out.extend(list[..k - 1].iter().map(|&q| Neighbor {
                    index: q,
                    dist_squared: dist_squared(query, &self.pts[q as usize]),
                }));
                return;
            }
        }
        let _ = sorted;
        self.knn_bounded(query, k, bound_sq, out)
    }
}
