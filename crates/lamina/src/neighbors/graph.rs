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
//! Must not: reorder or filter points, or return a neighbour it has not proved.

use super::{dist_squared, Neighbor, NeighborSearch};
use crate::error::{Error, Result};
use crate::geom::Cloud;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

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
    p.iter().all(|v| v.is_finite())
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

    /// Appends one scan (its points in ray order) and links every point; returns the
    /// first node id of the scan. Non-finite points get a node that has no neighbours.
    ///
    /// # Errors
    /// `Error::Invalid` if the graph would exceed 2³² − 2 nodes.
    pub fn insert_scan(&mut self, points: &[[f64; 3]], viewpoint: Option<[f64; 3]>) -> Result<u32> {
        let first = self.pts.len();
        if first + points.len() >= NONE as usize - 1 {
            return Err(Error::invalid("proximity graph: more than 2^32 - 2 points"));
        }
        let v = self.p.v;
        self.scan_start.push(first as u32);
        self.viewpoints.push(viewpoint.unwrap_or([f64::NAN; 3]));
        self.pts.extend_from_slice(points);
        self.nbr.resize(self.pts.len() * v, NONE);
        self.kth.resize(self.pts.len(), f32::INFINITY);
        self.next.resize(self.pts.len(), NONE);
        self.dead.resize(self.pts.len().div_ceil(64), 0);
        for i in first..self.pts.len() {
            if finite(&self.pts[i]) {
                self.live += 1;
            } else {
                self.dead[i / 64] |= 1 << (i % 64);
            }
        }
        if self.c > 0.0 {
            for i in first..self.pts.len() {
                if !self.is_dead(i as u32) {
                    self.index(i as u32);
                }
            }
        } else if self.pts.len() >= self.p.warmup_points {
            self.flush();
        }
        Ok(first as u32)
    }

    /// Chooses the cell (if still open) and links every pending point. Called by the
    /// builders; queries before it are answered by brute force.
    pub fn flush(&mut self) {
        if self.c > 0.0 {
            return;
        }
        let c = self.estimate_cell();
        self.set_cell(c);
        for i in 0..self.pts.len() {
            if !self.is_dead(i as u32) {
                self.index(i as u32);
            }
        }
    }

    /// max(`cell_factor` × the median, the 90th percentile) of the v-th neighbour
    /// distances of ≤ 64 points spread over the
    /// pending ones (brute force among all of them); falls back to a share of the extent
    /// when that is zero (duplicates) or there are too few points.
    fn estimate_cell(&self) -> f64 {
        let live: Vec<u32> = (0..self.pts.len() as u32).filter(|&i| !self.is_dead(i)).collect();
        let v = self.p.v;
        let mut r = Vec::new();
        if live.len() > v {
            let step = live.len().div_ceil(64);
            let mut top = TopK::default();
            for &s in live.iter().step_by(step) {
                top.reset(v);
                let x = self.pts[s as usize];
                for &q in &live {
                    if q != s {
                        top.offer(dist_squared(&x, &self.pts[q as usize]), q);
                    }
                }
                r.push(top.items()[v - 1].0.sqrt());
            }
            r.sort_by(f64::total_cmp);
        }
        let med = r.get(r.len() / 2).copied().unwrap_or(0.0);
        // sparse tails (outliers) would leave many short lists: cover 90 % of the sample
        let p90 = r.get(r.len() * 9 / 10).copied().unwrap_or(0.0);
        let mut ext = 0.0f64;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &live {
            for k in 0..3 {
                lo[k] = lo[k].min(self.pts[i as usize][k]);
                hi[k] = hi[k].max(self.pts[i as usize][k]);
            }
        }
        if !live.is_empty() {
            ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        }
        let c = (self.p.cell_factor * med).max(p90);
        if c > 1e-9 * ext.max(1.0) {
            c
        } else if ext > 0.0 {
            ext / (live.len() as f64).sqrt().max(1.0)
        } else {
            0.01
        }
    }

    #[inline]
    fn is_dead(&self, i: u32) -> bool {
        self.dead[i as usize / 64] >> (i % 64) & 1 == 1
    }

    #[inline]
    fn key(&self, x: &[f64; 3]) -> [i64; 3] {
        [
            (x[0] * self.inv_c).floor() as i64,
            (x[1] * self.inv_c).floor() as i64,
            (x[2] * self.inv_c).floor() as i64,
        ]
    }

    /// Per axis, the distances from `x` to the lower and upper faces of cell `key`.
    #[inline]
    fn faces(&self, x: &[f64; 3], key: &[i64; 3]) -> [[f64; 2]; 3] {
        let c = self.c;
        let mut f = [[0.0; 2]; 3];
        for k in 0..3 {
            let lo = key[k] as f64 * c;
            f[k] = [(x[k] - lo).max(0.0), (lo + c - x[k]).max(0.0)];
        }
        f
    }

    /// The id of cell `key` (NONE when its block does not exist).
    #[inline]
    fn cell_id(&self, key: &[i64; 3]) -> u32 {
        let b = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        match self.blocks.get(&b) {
            Some(&bi) => bi * BS + local(key),
            None => NONE,
        }
    }

    /// The id of cell `key`, creating its block (which invalidates the cache) if needed.
    fn cell_id_or_create(&mut self, key: &[i64; 3]) -> u32 {
        let b = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        let bi = match self.blocks.get(&b) {
            Some(&bi) => bi,
            None => {
                let bi = self.bkeys.len() as u32;
                self.blocks.insert(b, bi);
                self.bkeys.push(b);
                self.heads.extend_from_slice(&[NONE; BS as usize]);
                self.cell_max.extend_from_slice(&[0.0; BS as usize]);
                self.cache_key = None;
                bi
            }
        };
        bi * BS + local(key)
    }

    /// Ids of the 27 cells around `key` (row-major over dx, dy, dz), NONE where absent;
    /// the block of each is found once (≤ 2 blocks per axis, so ≤ 8 lookups).
    fn cells_around(&self, key: &[i64; 3]) -> [u32; 27] {
        let mut sel = [[0usize; 3]; 3];
        let mut loc = [[0u32; 3]; 3];
        let mut base = [0i64; 3];
        for a in 0..3 {
            base[a] = (key[a] - 1) >> BB;
            for d in 0..3 {
                let k = key[a] + d as i64 - 1;
                sel[a][d] = ((k >> BB) - base[a]) as usize;
                loc[a][d] = (k & BM) as u32;
            }
        }
        let mut bi = [[[NONE; 2]; 2]; 2];
        for x in 0..=sel[0][2] {
            for y in 0..=sel[1][2] {
                for z in 0..=sel[2][2] {
                    let b = [base[0] + x as i64, base[1] + y as i64, base[2] + z as i64];
                    bi[x][y][z] = self.blocks.get(&b).copied().unwrap_or(NONE);
                }
            }
        }
        let mut cells = [NONE; 27];
        let mut j = 0;
        for dx in 0..3 {
            for dy in 0..3 {
                for dz in 0..3 {
                    let b = bi[sel[0][dx]][sel[1][dy]][sel[2][dz]];
                    if b != NONE {
                        cells[j] = b * BS + (loc[0][dx] | loc[1][dy] << BB | loc[2][dz] << (2 * BB));
                    }
                    j += 1;
                }
            }
        }
        cells
    }

    /// Squared distances from `x` (in cell `key`) to the boxes of the 27 cells around it,
    /// in the order of `cells_around`.
    fn box_dists(&self, x: &[f64; 3], key: &[i64; 3]) -> [f64; 27] {
        let f = self.faces(x, key);
        let mut out = [0.0; 27];
        let mut j = 0;
        for dx in 0..3 {
            let ax = [f[0][0], 0.0, f[0][1]][dx];
            for dy in 0..3 {
                let ay = [f[1][0], 0.0, f[1][1]][dy];
                for dz in 0..3 {
                    let az = [f[2][0], 0.0, f[2][1]][dz];
                    out[j] = ax * ax + ay * ay + az * az;
                    j += 1;
                }
            }
        }
        out
    }

    /// Fills the 27-cell cache around `key`.
    fn fill_cache(&mut self, key: [i64; 3]) {
        self.cache = self.cells_around(&key);
        self.cache_key = Some(key);
    }

    /// Heads of the cells among the 27 around `key` whose box is within `r` (≤ c) of `x`.
    fn near_heads(&self, x: &[f64; 3], key: &[i64; 3], r: f64, cells: &[u32; 27], out: &mut [u32; 27]) -> usize {
        let md = self.box_dists(x, key);
        let r2 = r * r * SLACK;
        let mut n = 0;
        for j in 0..27 {
            let ci = cells[j];
            if ci != NONE && md[j] <= r2 {
                let h = self.heads[ci as usize];
                if h != NONE {
                    out[n] = h;
                    n += 1;
                }
            }
        }
        n
    }

    /// Links node `i` (finite, not yet indexed): its list, the lists it enters, its cell.
    /// Cells are visited nearest first; a cell is scanned when it can hold one of p's v
    /// nearest (box within p's current v-th distance) or a node that p would enter (box
    /// within the cell's largest v-th distance, `cell_max`, which the scan then makes
    /// exact again).
    fn index(&mut self, i: u32) {
        let x = self.pts[i as usize];
        let key = self.key(&x);
        if self.cache_key != Some(key) {
            self.fill_cache(key);
        }
        let v = self.p.v;
        let c2 = self.c * self.c;
        // own cell first (it holds the nearest points, which tighten the bound early)
        let dists = self.box_dists(&x, &key);
        let mut order = [(0.0f64, 0u32); 27];
        let mut n = 0;
        if self.cache[13] != NONE {
            order[0] = (0.0, self.cache[13]);
            n = 1;
        }
        for j in 0..27 {
            let ci = self.cache[j];
            if ci != NONE && j != 13 && dists[j] <= c2 * SLACK {
                order[n] = (dists[j], ci);
                n += 1;
            }
        }
        // d = c² marks "not yet found": points at exactly c² are offered with `<=` below
        let mut top = Best::new(v, f64::INFINITY);
        for &(md, ci) in &order[..n] {
            let rev = md <= self.cell_max[ci as usize] as f64 * SLACK;
            if !rev && md > top.bound().min(c2) * SLACK {
                continue;
            }
            let mut q = self.heads[ci as usize];
            let mut newmax = 0.0f64;
            while q != NONE {
                let xq = self.pts[q as usize];
                let d2 = dist_squared(&x, &xq);
                if d2 <= c2 && d2 < top.bound() {
                    top.push(d2, q);
                }
                if rev {
                    let kq = self.kth[q as usize];
                    if d2 <= kq as f64 {
                        let (a, b) = (q as usize * v, q as usize * v + v);
                        let k2 = enter(&self.pts, &mut self.nbr[a..b], &xq, d2, i, c2);
                        self.kth[q as usize] = up(k2);
                        newmax = newmax.max(k2);
                    } else {
                        newmax = newmax.max(kq as f64);
                    }
                }
                q = self.next[q as usize];
            }
            if rev {
                self.cell_max[ci as usize] = up(newmax);
            }
        }
        let base = i as usize * v;
        self.nbr[base..base + top.n].copy_from_slice(&top.id[..top.n]);
        let kp = if top.n == v { top.d[v - 1] } else { c2 };
        self.kth[i as usize] = up(kp);
        // link into the cell
        let ci = self.cell_id_or_create(&key);
        self.next[i as usize] = self.heads[ci as usize];
        self.heads[ci as usize] = i;
        self.cell_max[ci as usize] = self.cell_max[ci as usize].max(up(kp));
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(x[k]);
            self.hi[k] = self.hi[k].max(x[k]);
        }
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

    /// The k nearest other nodes of `node` (nearest first; fewer if the graph holds fewer;
    /// none for a removed or non-finite node). Exact.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range.
    pub fn knn(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) -> Result<()> {
        self.check_node(node)?;
        out.clear();
        if self.is_dead(node) || k == 0 {
            return Ok(());
        }
        let x = self.pts[node as usize];
        let list = self.neighbors(node);
        if self.c > 0.0 && k <= list.len() {
            out.extend(list[..k].iter().map(|&q| Neighbor {
                index: q,
                dist_squared: dist_squared(&x, &self.pts[q as usize]),
            }));
            return Ok(());
        }
        let mut top = TopK::default();
        self.search_knn(&x, k, node, f64::INFINITY, &mut top);
        out.extend(top.items().iter().map(|&(d, q)| Neighbor {
            index: q,
            dist_squared: d,
        }));
        Ok(())
    }

    /// The k nearest nodes to any point (a node at `x` itself included). Exact.
    pub fn knn_point(&self, x: &[f64; 3], k: usize, out: &mut Vec<Neighbor>) {
        out.clear();
        if !finite(x) {
            return;
        }
        let mut top = TopK::default();
        self.search_knn(x, k, NONE, f64::INFINITY, &mut top);
        out.extend(top.items().iter().map(|&(d, q)| Neighbor {
            index: q,
            dist_squared: d,
        }));
    }

    /// Every other node within distance `r` of `node` (inclusive), nearest first.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range or a negative or NaN radius.
    pub fn radius(&self, node: u32, r: f64, out: &mut Vec<Neighbor>) -> Result<()> {
        self.check_node(node)?;
        if r.is_nan() || r < 0.0 {
            return Err(Error::invalid(format!("radius {r} must be ≥ 0")));
        }
        out.clear();
        if self.is_dead(node) {
            return Ok(());
        }
        let x = self.pts[node as usize];
        let list = self.neighbors(node);
        let full = list.len() == self.p.v;
        let r2 = r * r;
        let last = list.last().map(|&q| dist_squared(&x, &self.pts[q as usize]));
        // the list holds every node nearer than its last (full) or within c (short)
        let from_list = self.c > 0.0
            && if full {
                last.is_some_and(|l| r2 < l)
            } else {
                r <= self.c
            };
        if from_list {
            for &q in list {
                let d2 = dist_squared(&x, &self.pts[q as usize]);
                if d2 <= r2 {
                    out.push(Neighbor {
                        index: q,
                        dist_squared: d2,
                    });
                }
            }
            return Ok(());
        }
        self.search_within(&x, r, node, out);
        out.sort_by(|a, b| a.dist_squared.total_cmp(&b.dist_squared).then(a.index.cmp(&b.index)));
        Ok(())
    }

    /// Every node within distance `r` of a point (inclusive), in no order.
    pub fn radius_point(&self, x: &[f64; 3], r: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        if finite(x) && r >= 0.0 {
            self.search_within(x, r, NONE, out);
        }
    }

    /// k nearest other nodes of every node, in parallel: n × k ids and distances (metres),
    /// rows ascending, padded with `u32::MAX` / infinity.
    pub fn knn_all(&self, k: usize) -> (Vec<u32>, Vec<f64>) {
        super::knn_rows(self.pts.len(), k, |i, buf| {
            let _ = self.knn(i, k, buf);
        })
    }

    /// Removes one node (Alg. 4.11): unlinks it and rebuilds every list that held it.
    /// Returns false if it was already removed or never indexed.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range.
    pub fn remove(&mut self, node: u32) -> Result<bool> {
        self.check_node(node)?;
        if self.is_dead(node) {
            return Ok(false);
        }
        self.mark_removed(node);
        if self.c == 0.0 {
            return Ok(true);
        }
        let x = self.pts[node as usize];
        let mut affected = vec![];
        let key = self.key(&x);
        let cells = self.cells_around(&key);
        let mut heads = [NONE; 27];
        let n = self.near_heads(&x, &key, self.c, &cells, &mut heads);
        for &h in &heads[..n] {
            let mut q = h;
            while q != NONE {
                if self.neighbors(q).contains(&node) {
                    affected.push(q);
                }
                q = self.next[q as usize];
            }
        }
        for q in affected {
            let l = self.ball_list(q);
            self.write_list(q, &l);
        }
        Ok(true)
    }

    /// Removes many nodes at once (what a filter drops); ids already removed or out of
    /// range are errors only when out of range. Returns how many were removed.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range (nothing is removed then).
    pub fn remove_many(&mut self, nodes: &[u32]) -> Result<usize> {
        if let Some(&bad) = nodes.iter().find(|&&q| q as usize >= self.pts.len()) {
            self.check_node(bad)?;
        }
        let mut n = 0;
        for &q in nodes {
            if !self.is_dead(q) {
                self.mark_removed(q);
                n += 1;
            }
        }
        if self.c == 0.0 || n == 0 {
            return Ok(n);
        }
        let v = self.p.v;
        let fix: Vec<(u32, Vec<u32>)> = (0..self.pts.len() as u32)
            .into_par_iter()
            .filter(|&q| {
                !self.is_dead(q)
                    && self.nbr[q as usize * v..q as usize * v + v]
                        .iter()
                        .any(|&a| a != NONE && self.is_dead(a))
            })
            .map(|q| (q, self.ball_list(q)))
            .collect();
        for (q, l) in fix {
            self.write_list(q, &l);
        }
        Ok(n)
    }

    fn mark_removed(&mut self, node: u32) {
        let i = node as usize;
        self.dead[i / 64] |= 1 << (i % 64);
        self.live -= 1;
        let v = self.p.v;
        self.nbr[i * v..i * v + v].fill(NONE);
        if self.c == 0.0 {
            return;
        }
        let key = self.key(&self.pts[i]);
        let ci = self.cell_id(&key);
        if ci != NONE {
            let mut prev = NONE;
            let mut q = self.heads[ci as usize];
            while q != NONE && q != node {
                prev = q;
                q = self.next[q as usize];
            }
            if q == node {
                let nx = self.next[i];
                if prev == NONE {
                    self.heads[ci as usize] = nx;
                } else {
                    self.next[prev as usize] = nx;
                }
                self.next[i] = NONE;
            }
        }
    }

    /// The v nearest live nodes within c of node q (q excluded), nearest first.
    fn ball_list(&self, q: u32) -> Vec<u32> {
        let x = self.pts[q as usize];
        let key = self.key(&x);
        let cells = self.cells_around(&key);
        let mut heads = [NONE; 27];
        let n = self.near_heads(&x, &key, self.c, &cells, &mut heads);
        let mut top = TopK::default();
        top.reset(self.p.v);
        let c2 = self.c * self.c;
        for &h in &heads[..n] {
            let mut a = h;
            while a != NONE {
                let d2 = dist_squared(&x, &self.pts[a as usize]);
                if a != q && d2 <= c2 {
                    top.offer(d2, a);
                }
                a = self.next[a as usize];
            }
        }
        top.items().iter().map(|&(_, a)| a).collect()
    }

    fn write_list(&mut self, q: u32, l: &[u32]) {
        let v = self.p.v;
        let s = &mut self.nbr[q as usize * v..q as usize * v + v];
        s.fill(NONE);
        s[..l.len()].copy_from_slice(l);
        let x = self.pts[q as usize];
        let kq = if l.len() == v {
            dist_squared(&x, &self.pts[l[v - 1] as usize])
        } else {
            self.c * self.c
        };
        self.kth[q as usize] = up(kq);
        let ci = self.cell_id(&self.key(&x));
        if ci != NONE {
            self.cell_max[ci as usize] = self.cell_max[ci as usize].max(up(kq));
        }
    }

    /// Exact k-NN of `x` among live nodes other than `exclude`, by rings of cells around
    /// x's cell; `cap` bounds the k-th squared distance if known. Before the cell is
    /// chosen: brute force.
    fn search_knn(&self, x: &[f64; 3], k: usize, exclude: u32, cap: f64, top: &mut TopK) {
        top.reset(k);
        if k == 0 {
            return;
        }
        if self.c == 0.0 {
            for q in 0..self.pts.len() as u32 {
                if q != exclude && !self.is_dead(q) {
                    top.offer(dist_squared(x, &self.pts[q as usize]), q);
                }
            }
            return;
        }
        self.rings(x, top, exclude, cap);
    }

    /// The ring walk of k-NN search: the cells of the first two Chebyshev rings around x's
    /// cell, then whole blocks (4 × 4 × 4 cells, one hash lookup each) in growing rings,
    /// reading a cell only when its box is nearer than the current k-th distance; it stops
    /// when the next ring is farther than that, or past every indexed node. A block ring
    /// larger than the number of blocks is replaced by one pass over the blocks, so a query
    /// far from the cloud costs at most one pass.
    fn rings(&self, x: &[f64; 3], top: &mut TopK, exclude: u32, cap: f64) {
        if self.bkeys.is_empty() {
            return;
        }
        let c = self.c;
        let key = self.key(x);
        let scan_cell = |ci: u32, top: &mut TopK| {
            let mut q = self.heads[ci as usize];
            while q != NONE {
                if q != exclude {
                    top.offer(dist_squared(x, &self.pts[q as usize]), q);
                }
                q = self.next[q as usize];
            }
        };
        // distance from x to the outside of the cube of cells (or blocks) [k − r, k + r]
        let ring_lb = |k: &[i64; 3], r: i64, side: f64| -> f64 {
            let mut lb = f64::INFINITY;
            for a in 0..3 {
                let lo = (k[a] - r) as f64 * side;
                let hi = (k[a] + r + 1) as f64 * side;
                lb = lb.min((x[a] - lo).max(0.0)).min((hi - x[a]).max(0.0));
            }
            lb
        };
        const CELL_RINGS: i64 = 1;
        for rho in 0..=CELL_RINGS {
            for dx in -rho..=rho {
                for dy in -rho..=rho {
                    let edge = dx.abs() == rho || dy.abs() == rho;
                    let mut dz = -rho;
                    while dz <= rho {
                        let k2 = [key[0] + dx, key[1] + dy, key[2] + dz];
                        if cube_d2(x, &k2, c) <= top.bound(cap) * SLACK {
                            let ci = self.cell_id(&k2);
                            if ci != NONE {
                                scan_cell(ci, top);
                            }
                        }
                        dz += if edge || rho == 0 { 1 } else { 2 * rho };
                    }
                }
            }
            let lb = ring_lb(&key, rho, c);
            if lb * lb > top.bound(cap) * SLACK {
                return;
            }
        }
        // whole blocks, skipping the cells already read
        let side = c * (1u32 << BB) as f64;
        let bk = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        let blo = self.key(&self.lo).map(|k| k >> BB);
        let bhi = self.key(&self.hi).map(|k| k >> BB);
        let rmax = (0..3)
            .map(|a| (bk[a] - blo[a]).max(bhi[a] - bk[a]).max(0))
            .max()
            .unwrap_or(0);
        let block = |bi: u32, b: &[i64; 3], top: &mut TopK| {
            for l in 0..BS {
                let ci = bi * BS + l;
                if self.heads[ci as usize] == NONE {
                    continue;
                }
                let k2 = block_cell(b, l);
                let cheb = (0..3).map(|a| (k2[a] - key[a]).abs()).max().unwrap_or(0);
                if cheb > CELL_RINGS && cube_d2(x, &k2, c) <= top.bound(cap) * SLACK {
                    scan_cell(ci, top);
                }
            }
        };
        for rb in 0..=rmax {
            if rb >= 1 {
                let lb = ring_lb(&bk, rb - 1, side);
                if lb * lb > top.bound(cap) * SLACK {
                    return;
                }
            }
            let n = 2 * rb + 1;
            let ring = if rb == 0 {
                1
            } else {
                n * n * n - (n - 2) * (n - 2) * (n - 2)
            };
            if ring as usize > self.bkeys.len() {
                for (bi, b) in self.bkeys.iter().enumerate() {
                    let cheb = (0..3).map(|a| (b[a] - bk[a]).abs()).max().unwrap_or(0);
                    if cheb >= rb && cube_d2(x, b, side) <= top.bound(cap) * SLACK {
                        block(bi as u32, b, top);
                    }
                }
                return;
            }
            for dx in -rb..=rb {
                for dy in -rb..=rb {
                    let edge = dx.abs() == rb || dy.abs() == rb;
                    let mut dz = -rb;
                    while dz <= rb {
                        let b = [bk[0] + dx, bk[1] + dy, bk[2] + dz];
                        if cube_d2(x, &b, side) <= top.bound(cap) * SLACK {
                            if let Some(&bi) = self.blocks.get(&b) {
                                block(bi, &b, top);
                            }
                        }
                        dz += if edge || rb == 0 { 1 } else { 2 * rb };
                    }
                }
            }
        }
    }

    /// Every live node (not `exclude`) within r of x, in no order: the cells of the box
    /// [x − r, x + r] when it spans few cells, else its blocks (one lookup per block), or
    /// one pass over all blocks when the box holds more block slots than exist.
    fn search_within(&self, x: &[f64; 3], r: f64, exclude: u32, out: &mut Vec<Neighbor>) {
        let r2 = r * r;
        let mut push = |q: u32, d2: f64| {
            if q != exclude && d2 <= r2 {
                out.push(Neighbor {
                    index: q,
                    dist_squared: d2,
                });
            }
        };
        if self.c == 0.0 || self.bkeys.is_empty() {
            for q in 0..self.pts.len() as u32 {
                if !self.is_dead(q) {
                    push(q, dist_squared(x, &self.pts[q as usize]));
                }
            }
            return;
        }
        let c = self.c;
        let mut scan = |ci: u32| {
            let mut q = self.heads[ci as usize];
            while q != NONE {
                push(q, dist_squared(x, &self.pts[q as usize]));
                q = self.next[q as usize];
            }
        };
        if r <= 2.0 * c {
            let lo_k: [i64; 3] = std::array::from_fn(|a| ((x[a] - r) * self.inv_c).floor() as i64);
            let hi_k: [i64; 3] = std::array::from_fn(|a| ((x[a] + r) * self.inv_c).floor() as i64);
            for ix in lo_k[0]..=hi_k[0] {
                for iy in lo_k[1]..=hi_k[1] {
                    for iz in lo_k[2]..=hi_k[2] {
                        let k2 = [ix, iy, iz];
                        if cube_d2(x, &k2, c) <= r2 * SLACK {
                            let ci = self.cell_id(&k2);
                            if ci != NONE {
                                scan(ci);
                            }
                        }
                    }
                }
            }
            return;
        }
        let side = c * (1u32 << BB) as f64;
        let inv = 1.0 / side;
        let lo_b: [i64; 3] = std::array::from_fn(|a| ((x[a] - r) * inv).floor() as i64);
        let hi_b: [i64; 3] = std::array::from_fn(|a| ((x[a] + r) * inv).floor() as i64);
        let span: i128 = (0..3).map(|a| (hi_b[a] - lo_b[a] + 1) as i128).product();
        let mut block = |bi: u32, b: &[i64; 3]| {
            for l in 0..BS {
                let ci = bi * BS + l;
                if self.heads[ci as usize] == NONE {
                    continue;
                }
                let k2 = block_cell(b, l);
                if cube_d2(x, &k2, c) <= r2 * SLACK {
                    scan(ci);
                }
            }
        };
        if span > self.bkeys.len() as i128 {
            for (bi, b) in self.bkeys.iter().enumerate() {
                if cube_d2(x, b, side) <= r2 * SLACK {
                    block(bi as u32, b);
                }
            }
            return;
        }
        for bx in lo_b[0]..=hi_b[0] {
            for by in lo_b[1]..=hi_b[1] {
                for bz in lo_b[2]..=hi_b[2] {
                    let b = [bx, by, bz];
                    if cube_d2(x, &b, side) <= r2 * SLACK {
                        if let Some(&bi) = self.blocks.get(&b) {
                            block(bi, &b);
                        }
                    }
                }
            }
        }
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

/// `x` (≥ 0) rounded up to an f32, so that the f32 is an upper bound.
#[inline]
fn up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f
    }
}

/// Squared distance from `x` to the cube of `side` whose lowest corner is `k`·side.
#[inline]
fn cube_d2(x: &[f64; 3], k: &[i64; 3], side: f64) -> f64 {
    let mut s = 0.0;
    for a in 0..3 {
        let lo = k[a] as f64 * side;
        let d = (lo - x[a]).max(x[a] - lo - side).max(0.0);
        s += d * d;
    }
    s
}

/// The key of cell `l` of block `b`.
#[inline]
fn block_cell(b: &[i64; 3], l: u32) -> [i64; 3] {
    let (bs, m) = (1i64 << BB, BM as u32);
    [
        b[0] * bs + (l & m) as i64,
        b[1] * bs + (l >> BB & m) as i64,
        b[2] * bs + (l >> (2 * BB)) as i64,
    ]
}

/// Index of a cell within its 4 × 4 × 4 block.
#[inline]
fn local(key: &[i64; 3]) -> u32 {
    ((key[0] & BM) | (key[1] & BM) << BB | (key[2] & BM) << (2 * BB)) as u32
}

/// Block side = 2^BB cells; BS cells per block.
const BB: u32 = 2;
const BM: i64 = (1 << BB) - 1;
const BS: u32 = 1 << (3 * BB);

/// Puts node `i` (at squared distance d2) into the sorted list `l` of a node at `xq`
/// if the list is short and i within the ball (d2 ≤ c2), or i is nearer than its
/// farthest; returns the list's v-th squared distance afterwards (c2 while short).
#[inline]
fn enter(pts: &[[f64; 3]], l: &mut [u32], xq: &[f64; 3], d2: f64, i: u32, c2: f64) -> f64 {
    let v = l.len();
    let full = l[v - 1] != NONE;
    let mut j = if full {
        let far = dist_squared(xq, &pts[l[v - 1] as usize]);
        if !(d2 < far) {
            return far;
        }
        v - 1
    } else {
        let n = l.iter().position(|&a| a == NONE).unwrap_or(v - 1);
        if !(d2 <= c2) {
            return c2;
        }
        n
    };
    while j > 0 {
        let a = l[j - 1];
        if dist_squared(xq, &pts[a as usize]) <= d2 {
            break;
        }
        l[j] = a;
        j -= 1;
    }
    l[j] = i;
    if l[v - 1] != NONE {
        dist_squared(xq, &pts[l[v - 1] as usize])
    } else {
        c2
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
