//! The thesis's proximity graph, as written (§4.2.1, Alg. 4.8–4.11): kept as the
//! reference that Table 5.1 is reproduced with. Each node keeps ≤ v out-edges; a new
//! point is linked by a best-first expansion of at most m nodes from seeds (the previous
//! point of its scan if nearer than d, a window of w_s previous scans × 2·w_p indices
//! around its own, and, when both give nothing, the nearest node of the whole cloud by
//! a linear scan). Queries expand best-first from the node until 2k candidates are met.
//!
//! Nothing here is exact: the results are what the thesis's algorithm finds. Where the
//! text is silent lamina chose: expansion never visits a node twice (a visited mark),
//! the window is indices [i − w_p, i + w_p) of each previous scan, and removal finds the
//! nodes pointing at the removed one by a pass over all lists.
//!
//! Must not: be used where exact neighbours are needed (use `ProximityGraph`).

use super::graph::TopK;
use super::{dist_squared, Neighbor};
use crate::error::{Error, Result};
use rustc_hash::FxHashSet;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const NONE: u32 = u32::MAX;

/// The thesis's parameters (its text gives w_s and w_p; v, m and d are lamina's choice).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisParams {
    /// Out-edges per node.
    pub v: usize,
    /// Nodes popped into the candidate queue per insertion.
    pub m: usize,
    /// Largest distance at which the previous point of the scan is a seed (metres).
    pub d: f64,
    /// Previous scans searched for seeds.
    pub w_s: usize,
    /// Indices below and above the point's own in each of those scans.
    pub w_p: usize,
}

impl Default for ThesisParams {
    fn default() -> Self {
        ThesisParams {
            v: 10,
            m: 30,
            d: 0.02,
            w_s: 5,
            w_p: 5,
        }
    }
}

/// Distance-ordered heap entry (min-heap through `Reverse`).
#[derive(Clone, Copy, PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0).then(self.1.cmp(&o.1))
    }
}

/// The thesis's proximity graph.
#[derive(Debug, Clone)]
pub struct ThesisGraph {
    p: ThesisParams,
    pts: Vec<[f64; 3]>,
    /// n × v out-edges (unordered), padded with NONE.
    adj: Vec<u32>,
    alive: Vec<bool>,
    scan_start: Vec<u32>,
    /// Insertions that needed the global seed search.
    pub global_searches: usize,
}

impl ThesisGraph {
    /// An empty graph.
    ///
    /// # Errors
    /// `Error::Invalid` for v or m of 0, or d not > 0.
    pub fn new(p: ThesisParams) -> Result<ThesisGraph> {
        if p.v == 0 || p.m == 0 || !(p.d > 0.0) {
            return Err(Error::invalid("thesis graph: v, m must be ≥ 1 and d > 0"));
        }
        Ok(ThesisGraph {
            p,
            pts: vec![],
            adj: vec![],
            alive: vec![],
            scan_start: vec![],
            global_searches: 0,
        })
    }

    pub fn len(&self) -> usize {
        self.pts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    pub fn neighbors(&self, n: u32) -> impl Iterator<Item = u32> + '_ {
        let v = self.p.v;
        self.adj[n as usize * v..n as usize * v + v]
            .iter()
            .copied()
            .filter(|&a| a != NONE)
    }

    /// Alg. 4.8: appends a scan and links each point. Non-finite points get a node with
    /// no edges. Returns the first node id.
    ///
    /// # Errors
    /// `Error::Invalid` past 2³² − 2 nodes.
    pub fn insert_scan(&mut self, points: &[[f64; 3]]) -> Result<u32> {
        let first = self.pts.len();
        if first + points.len() >= NONE as usize - 1 {
            return Err(Error::invalid("thesis graph: more than 2^32 - 2 points"));
        }
        let prev_scans: Vec<(usize, usize)> = (0..self.scan_start.len())
            .rev()
            .take(self.p.w_s)
            .map(|s| {
                let a = self.scan_start[s] as usize;
                let b = self.scan_start.get(s + 1).map_or(first, |&e| e as usize);
                (a, b)
            })
            .collect();
        self.scan_start.push(first as u32);
        let mut seen = FxHashSet::default();
        let mut seeds = vec![];
        for (i, x) in points.iter().enumerate() {
            let n = self.pts.len() as u32;
            self.pts.push(*x);
            self.adj.extend(std::iter::repeat_n(NONE, self.p.v));
            let ok = crate::geom::all_finite(x);
            self.alive.push(ok);
            if !ok {
                continue;
            }
            seeds.clear();
            if i > 0 && self.alive[n as usize - 1] && dist_squared(x, &self.pts[n as usize - 1]).sqrt() < self.p.d {
                seeds.push(n - 1);
            }
            for &(a, b) in &prev_scans {
                let lo = a + i.saturating_sub(self.p.w_p);
                let hi = (a + i + self.p.w_p).min(b);
                for t in lo..hi {
                    if self.alive[t] {
                        seeds.push(t as u32);
                    }
                }
            }
            if seeds.is_empty() {
                self.global_searches += 1;
                let mut best = (f64::INFINITY, NONE);
                for q in 0..n {
                    if self.alive[q as usize] {
                        let d = dist_squared(x, &self.pts[q as usize]);
                        if d < best.0 {
                            best = (d, q);
                        }
                    }
                }
                if best.1 != NONE {
                    seeds.push(best.1);
                }
            }
            self.connect(n, &seeds, &mut seen);
        }
        Ok(first as u32)
    }

    /// Alg. 4.9: best-first expansion of ≤ m nodes from the seeds; the nearest v become
    /// n's out-edges, and n enters a chosen node's list if it is short or n is nearer than
    /// its farthest.
    fn connect(&mut self, n: u32, seeds: &[u32], seen: &mut FxHashSet<u32>) {
        let x = self.pts[n as usize];
        let v = self.p.v;
        let mut q = BinaryHeap::new();
        seen.clear();
        for &s in seeds {
            if seen.insert(s) {
                q.push(Reverse(Item(dist_squared(&x, &self.pts[s as usize]), s)));
            }
        }
        let mut cand = TopK::default();
        cand.reset(v);
        for _ in 0..self.p.m {
            let Some(Reverse(Item(d, a))) = q.pop() else { break };
            for b in self.neighbors(a).collect::<Vec<_>>() {
                if seen.insert(b) {
                    q.push(Reverse(Item(dist_squared(&x, &self.pts[b as usize]), b)));
                }
            }
            cand.offer(d, a);
        }
        let chosen: Vec<(f64, u32)> = cand.items().to_vec();
        for (j, &(dn, c)) in chosen.iter().enumerate() {
            self.adj[n as usize * v + j] = c;
            let base = c as usize * v;
            let xc = self.pts[c as usize];
            let mut far = (f64::NEG_INFINITY, usize::MAX);
            let mut count = 0;
            for s in base..base + v {
                let u = self.adj[s];
                if u != NONE {
                    count += 1;
                    let du = dist_squared(&xc, &self.pts[u as usize]);
                    if du > far.0 {
                        far = (du, s);
                    }
                }
            }
            if count == v && far.0 > dn {
                self.adj[far.1] = NONE;
                count -= 1;
            }
            if count < v {
                if let Some(s) = (base..base + v).find(|&s| self.adj[s] == NONE) {
                    self.adj[s] = n;
                }
            }
        }
    }

    /// Alg. 4.10: best-first expansion from `node` until 2k other nodes are collected (or
    /// nothing is left to expand); the k nearest of them, nearest first.
    pub fn knn(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) {
        out.clear();
        if node as usize >= self.pts.len() || !self.alive[node as usize] || k == 0 {
            return;
        }
        let x = self.pts[node as usize];
        let mut q = BinaryHeap::new();
        let mut seen = FxHashSet::default();
        seen.insert(node);
        q.push(Reverse(Item(0.0, node)));
        let mut cand = TopK::default();
        cand.reset(k);
        let mut collected = 0;
        while collected < 2 * k {
            let Some(Reverse(Item(d, a))) = q.pop() else { break };
            for b in self.neighbors(a) {
                if seen.insert(b) {
                    q.push(Reverse(Item(dist_squared(&x, &self.pts[b as usize]), b)));
                }
            }
            if a != node {
                cand.offer(d, a);
                collected += 1;
            }
        }
        out.extend(cand.items().iter().map(|&(d, a)| Neighbor {
            index: a,
            dist_squared: d,
        }));
    }

    /// Alg. 4.10 for every node, in parallel: n × k ids and distances (metres), padded.
    pub fn knn_all(&self, k: usize) -> (Vec<u32>, Vec<f64>) {
        super::knn_rows(self.pts.len(), k, |i, buf| self.knn(i, k, buf))
    }

    /// Alg. 4.11: removes a node and its edges, then reconnects each node that pointed at
    /// it to its v nearest (by Alg. 4.10) where the edge is missing and a slot is free.
    pub fn remove(&mut self, node: u32) -> bool {
        if node as usize >= self.pts.len() || !self.alive[node as usize] {
            return false;
        }
        let v = self.p.v;
        let mut r = vec![];
        for s in 0..self.adj.len() {
            if self.adj[s] == node {
                self.adj[s] = NONE;
                r.push((s / v) as u32);
            }
        }
        self.adj[node as usize * v..node as usize * v + v].fill(NONE);
        self.alive[node as usize] = false;
        let mut buf = vec![];
        for a in r {
            self.knn(a, v, &mut buf);
            for nb in &buf {
                let base = a as usize * v;
                let l = &mut self.adj[base..base + v];
                if !l.contains(&nb.index) {
                    if let Some(s) = l.iter().position(|&e| e == NONE) {
                        l[s] = nb.index;
                    }
                }
            }
        }
        true
    }

    /// Bytes held by coordinates, edges and flags.
    pub fn memory_bytes(&self) -> usize {
        self.pts.capacity() * 24 + self.adj.capacity() * 4 + self.alive.capacity() + self.scan_start.capacity() * 4
    }
}
