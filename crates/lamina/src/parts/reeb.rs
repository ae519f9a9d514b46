//! Parts of a mesh from the Reeb graph of its geodesic integral (Hilaga et al. 2001).
//!
//! 1. **μ(v) = Σ_b g(v, b) · area(b)**: geodesic distances g (Dijkstra on the edge graph)
//!    from `bases` base vertices spread by farthest-point sampling, each weighted by the
//!    area of the faces nearest to it; normalised per connected component to [0, 1]
//!    ((μ − min) / (max − min)). μ is small in the middle of a shape and large at the
//!    ends of its protrusions, and does not depend on the pose.
//! 2. **Reeb graph** over `levels` equal bands of μ: a node is a connected set of faces
//!    (through shared edges) whose centroid μ falls in one band; two nodes of adjacent
//!    bands sharing an edge are joined. Nodes carry their band, μ range, area and centroid.
//! 3. **Parts**: a node is *regular* when it has exactly one neighbour in the band below
//!    and one in the band above; chains of regular nodes between critical nodes are the
//!    graph's arcs, one part each; a critical node joins the adjacent part it shares the
//!    longest boundary with (a lone node is its own part). Parts under `min_area` of the
//!    component's area are merged into the neighbour they share the longest boundary with;
//!    a whole component under `min_area` of the largest one (a stray bubble) is one part.
//!
//! Bounded: one Dijkstra per base vertex (O(bases · E log V); the farthest-point sampling's
//! own searches are the geodesics used), linear passes otherwise;
//! merging stops when no part is below the threshold or one part is left.
//! Must not: move vertices, or read files.

use crate::error::{Error, Result};
use crate::geom::{TriMesh, UnionFind};
use rustc_hash::FxHashMap;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Options of [`segment_parts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartOptions {
    /// Base vertices for μ (per mesh; fewer if the mesh has fewer vertices).
    pub bases: usize,
    /// Bands of μ in the Reeb graph.
    pub levels: usize,
    /// Parts smaller than this fraction of their component's area are merged.
    pub min_area: f64,
}

impl Default for PartOptions {
    fn default() -> Self {
        PartOptions {
            bases: 150,
            levels: 16,
            min_area: 0.03,
        }
    }
}

/// A Reeb-graph node.
#[derive(Debug, Clone, PartialEq)]
pub struct ReebNode {
    pub band: usize,
    pub mu: (f64, f64),
    pub area: f64,
    pub centroid: [f64; 3],
    /// The part its faces belong to.
    pub part: u32,
}

/// The segmentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Parts {
    /// μ per vertex, normalised to [0, 1] per component.
    pub mu: Vec<f64>,
    /// Part of each face, 0..parts.
    pub face_part: Vec<u32>,
    pub parts: usize,
    pub nodes: Vec<ReebNode>,
    /// Reeb-graph arcs (node pairs, lower band first).
    pub arcs: Vec<(u32, u32)>,
}

#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// For every vertex, the index (into `sources`) of its nearest source along the edges
/// (`u32::MAX` where none reaches): one multi-source Dijkstra; ties go to the lower index.
fn nearest_source(adj: &[Vec<(u32, f64)>], sources: &[u32]) -> Vec<u32> {
    let mut d = vec![f64::INFINITY; adj.len()];
    let mut label = vec![u32::MAX; adj.len()];
    let mut h = BinaryHeap::new();
    for (k, &s) in sources.iter().enumerate() {
        if d[s as usize] > 0.0 {
            d[s as usize] = 0.0;
            label[s as usize] = k as u32;
            h.push(Item(0.0, s));
        }
    }
    while let Some(Item(dv, v)) = h.pop() {
        if dv > d[v as usize] {
            continue;
        }
        for &(w, l) in &adj[v as usize] {
            let nd = dv + l;
            if nd < d[w as usize] || (nd == d[w as usize] && label[v as usize] < label[w as usize]) {
                d[w as usize] = nd;
                label[w as usize] = label[v as usize];
                h.push(Item(nd, w));
            }
        }
    }
    label
}

fn dijkstra(adj: &[Vec<(u32, f64)>], src: u32) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; adj.len()];
    d[src as usize] = 0.0;
    let mut h = BinaryHeap::new();
    h.push(Item(0.0, src));
    while let Some(Item(dv, v)) = h.pop() {
        if dv > d[v as usize] {
            continue;
        }
        for &(w, l) in &adj[v as usize] {
            let nd = dv + l;
            if nd < d[w as usize] {
                d[w as usize] = nd;
                h.push(Item(nd, w));
            }
        }
    }
    d
}

/// Merges every region smaller than its threshold into the neighbour it shares the
/// longest border with, smallest first (a binary heap; border maps merged smaller into
/// larger); regions without neighbours stay. Returns each region's final representative.
fn merge_small(area: &[f64], border: &FxHashMap<(u32, u32), f64>, threshold: impl Fn(u32) -> f64) -> Vec<u32> {
    let n = area.len();
    let mut rep: Vec<u32> = (0..n as u32).collect();
    let mut a = area.to_vec();
    let mut nb: Vec<FxHashMap<u32, f64>> = vec![FxHashMap::default(); n];
    for (&(x, y), &l) in border {
        if x != y {
            *nb[x as usize].entry(y).or_default() += l;
            *nb[y as usize].entry(x).or_default() += l;
        }
    }
    let mut heap = BinaryHeap::new();
    for r in 0..n as u32 {
        if a[r as usize] < threshold(r) {
            heap.push(Item(a[r as usize], r));
        }
    }
    while let Some(Item(ar, r)) = heap.pop() {
        if rep[r as usize] != r || ar != a[r as usize] || a[r as usize] >= threshold(r) {
            continue; // merged away, stale, or grown past the threshold
        }
        let Some((&o, _)) = nb[r as usize]
            .iter()
            .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
        else {
            continue;
        };
        // r joins o
        rep[r as usize] = o;
        a[o as usize] += a[r as usize];
        let moved = std::mem::take(&mut nb[r as usize]);
        for (k, l) in moved {
            if k == o {
                continue;
            }
            *nb[o as usize].entry(k).or_default() += l;
            let e = nb[k as usize].remove(&r).unwrap_or(0.0);
            *nb[k as usize].entry(o).or_default() += e;
        }
        nb[o as usize].remove(&r);
        if a[o as usize] < threshold(o) {
            heap.push(Item(a[o as usize], o));
        }
    }
    // resolve chains
    (0..n as u32)
        .map(|mut r| {
            while rep[r as usize] != r {
                r = rep[r as usize];
            }
            r
        })
        .collect()
}

/// Segments `m` into parts (see the module header).
///
/// # Errors
/// `Error::Invalid` for an empty mesh or options out of range.
pub fn segment_parts(m: &TriMesh, opts: &PartOptions) -> Result<Parts> {
    m.validate()?;
    if m.triangles.is_empty() {
        return Err(Error::invalid("parts: the mesh has no triangles"));
    }
    if opts.bases == 0 || !(2..=1000).contains(&opts.levels) || !(0.0..1.0).contains(&opts.min_area) {
        return Err(Error::invalid("parts: bases ≥ 1, levels in 2–1000, min_area in [0, 1)"));
    }
    let nv = m.vertices.len();
    let p = |i: u32| nalgebra::Vector3::from(m.vertices[i as usize]);
    // edge graph and face adjacency
    let mut adj: Vec<Vec<(u32, f64)>> = vec![vec![]; nv];
    let mut edge_faces: FxHashMap<(u32, u32), Vec<u32>> = FxHashMap::default();
    for (f, t) in m.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let list = edge_faces.entry(key).or_default();
            if list.is_empty() {
                let l = (p(a) - p(b)).norm();
                adj[a as usize].push((b, l));
                adj[b as usize].push((a, l));
            }
            list.push(f as u32);
        }
    }
    let area: Vec<f64> = m
        .triangles
        .iter()
        .map(|t| 0.5 * (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0]))).norm())
        .collect();
    let used: Vec<bool> = {
        let mut u = vec![false; nv];
        for t in &m.triangles {
            for &v in t {
                u[v as usize] = true;
            }
        }
        u
    };
    // vertex components
    let mut par = UnionFind::new(nv);
    for t in &m.triangles {
        for &v in &t[1..] {
            par.union(t[0], v);
        }
    }
    let comp: Vec<u32> = par.roots();
    // bases: farthest-point sampling per component, seeded at the lowest used index;
    // `bases` in all, shared among the components by area (at least one each), so that a
    // closing with hundreds of stray bubbles costs what one body does. Distances are not
    // kept per base (that was bases × vertices of memory): the sampling keeps the running
    // minimum, one multi-source pass assigns each vertex its nearest base, and μ is
    // summed base by base in a second round of Dijkstra.
    let mut comp_area: FxHashMap<u32, f64> = FxHashMap::default();
    for (f, t) in m.triangles.iter().enumerate() {
        *comp_area.entry(comp[t[0] as usize]).or_default() += area[f];
    }
    let total_area: f64 = comp_area.values().sum();
    let mut bases: Vec<u32> = vec![];
    let mut dist = vec![f64::INFINITY; nv];
    let mut roots: Vec<u32> = (0..nv).filter(|&v| used[v]).map(|v| comp[v]).collect();
    roots.sort_unstable();
    roots.dedup();
    let mut members: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
    for v in 0..nv as u32 {
        if used[v as usize] {
            members.entry(comp[v as usize]).or_default().push(v);
        }
    }
    for &r in &roots {
        let share = comp_area.get(&r).copied().unwrap_or(0.0) / total_area.max(f64::MIN_POSITIVE);
        let budget = ((opts.bases as f64 * share).round() as usize).clamp(1, opts.bases);
        let verts = &members[&r];
        let mut next = verts[0];
        for _ in 0..budget {
            bases.push(next);
            let d = dijkstra(&adj, next);
            for &v in verts {
                dist[v as usize] = dist[v as usize].min(d[v as usize]);
            }
            let far = verts
                .iter()
                .copied()
                .filter(|&v| dist[v as usize].is_finite())
                .max_by(|&a, &b| dist[a as usize].total_cmp(&dist[b as usize]));
            match far {
                Some(v) if dist[v as usize] > 0.0 => next = v,
                _ => break,
            }
        }
    }
    // each base's weight: the area of the faces whose first vertex is nearest to it
    let nearest = nearest_source(&adj, &bases);
    let mut weight = vec![0.0; bases.len()];
    for (f, t) in m.triangles.iter().enumerate() {
        let k = nearest[t[0] as usize];
        if k != u32::MAX {
            weight[k as usize] += area[f];
        }
    }
    let mut mu = vec![0.0; nv];
    for (k, &b) in bases.iter().enumerate() {
        let d = dijkstra(&adj, b);
        for v in 0..nv {
            if d[v].is_finite() {
                mu[v] += d[v] * weight[k];
            }
        }
    }
    // smooth μ a little (10 passes of μ ← (μ + mean of the neighbours) / 2): the
    // reconstruction's noise otherwise makes islands in the level bands
    for _ in 0..10 {
        let prev = mu.clone();
        for v in 0..nv {
            if adj[v].is_empty() {
                continue;
            }
            let m: f64 = adj[v].iter().map(|&(w, _)| prev[w as usize]).sum::<f64>() / adj[v].len() as f64;
            mu[v] = 0.5 * (prev[v] + m);
        }
    }
    // normalise per component
    let mut range: FxHashMap<u32, (f64, f64)> = FxHashMap::default();
    for v in (0..nv).filter(|&v| used[v]) {
        let e = range.entry(comp[v]).or_insert((f64::INFINITY, f64::NEG_INFINITY));
        e.0 = e.0.min(mu[v]);
        e.1 = e.1.max(mu[v]);
    }
    for v in (0..nv).filter(|&v| used[v]) {
        let (lo, hi) = range[&comp[v]];
        mu[v] = if hi > lo { (mu[v] - lo) / (hi - lo) } else { 0.0 };
    }
    // Reeb nodes: faces of one band, connected through shared edges
    let nf = m.triangles.len();
    let fmu: Vec<f64> = m
        .triangles
        .iter()
        .map(|t| t.iter().map(|&v| mu[v as usize]).sum::<f64>() / 3.0)
        .collect();
    let band: Vec<usize> = fmu
        .iter()
        .map(|&x| ((x * opts.levels as f64) as usize).min(opts.levels - 1))
        .collect();
    let mut fp = UnionFind::new(nf);
    for faces in edge_faces.values() {
        for w in faces.windows(2) {
            if band[w[0] as usize] == band[w[1] as usize] {
                fp.union(w[0], w[1]);
            }
        }
    }
    let mut node_of_root: FxHashMap<u32, u32> = FxHashMap::default();
    let mut node_of = vec![0u32; nf];
    let mut first_face: Vec<usize> = vec![];
    let mut nodes: Vec<ReebNode> = vec![];
    let mut csum: Vec<nalgebra::Vector3<f64>> = vec![];
    for f in 0..nf {
        let r = fp.find(f as u32);
        let n = *node_of_root.entry(r).or_insert_with(|| {
            nodes.push(ReebNode {
                band: band[f],
                mu: (f64::INFINITY, f64::NEG_INFINITY),
                area: 0.0,
                centroid: [0.0; 3],
                part: 0,
            });
            csum.push(nalgebra::Vector3::zeros());
            first_face.push(f);
            nodes.len() as u32 - 1
        });
        node_of[f] = n;
        let nd = &mut nodes[n as usize];
        nd.mu = (nd.mu.0.min(fmu[f]), nd.mu.1.max(fmu[f]));
        nd.area += area[f];
        let t = m.triangles[f];
        csum[n as usize] += area[f] * (p(t[0]) + p(t[1]) + p(t[2])) / 3.0;
    }
    for (n, c) in nodes.iter_mut().zip(&csum) {
        if n.area > 0.0 {
            n.centroid = (c / n.area).into();
        }
    }
    // arcs, with the shared boundary length
    let mut shared: FxHashMap<(u32, u32), f64> = FxHashMap::default();
    for (&(a, b), faces) in &edge_faces {
        let l = (p(a) - p(b)).norm();
        for i in 0..faces.len() {
            for j in i + 1..faces.len() {
                let (x, y) = (node_of[faces[i] as usize], node_of[faces[j] as usize]);
                if x != y {
                    *shared.entry((x.min(y), x.max(y))).or_default() += l;
                }
            }
        }
    }
    let nn = nodes.len();
    let mut up: Vec<Vec<u32>> = vec![vec![]; nn];
    let mut down: Vec<Vec<u32>> = vec![vec![]; nn];
    let mut arcs = vec![];
    for &(a, b) in shared.keys() {
        let (ba, bb) = (nodes[a as usize].band, nodes[b as usize].band);
        let (lo, hi) = if ba <= bb { (a, b) } else { (b, a) };
        if ba != bb {
            up[lo as usize].push(hi);
            down[hi as usize].push(lo);
        }
        arcs.push((lo, hi));
    }
    arcs.sort_unstable();
    // parts: chains of regular nodes; critical nodes join their best-connected chain
    let regular: Vec<bool> = (0..nn).map(|n| up[n].len() == 1 && down[n].len() == 1).collect();
    let mut pp = UnionFind::new(nn);
    let mut keys: Vec<(u32, u32)> = shared.keys().copied().collect();
    keys.sort_unstable();
    for &(a, b) in &keys {
        if regular[a as usize] && regular[b as usize] {
            pp.union(a, b);
        }
    }
    for n in 0..nn as u32 {
        if regular[n as usize] {
            continue;
        }
        let best = keys
            .iter()
            .filter(|&&(a, b)| (a == n || b == n) && regular[(if a == n { b } else { a }) as usize])
            .max_by(|x, y| shared[x].total_cmp(&shared[y]).then(y.cmp(x)));
        if let Some(&(a, b)) = best {
            let o = if a == n { b } else { a };
            pp.union(o, n);
        }
    }
    // merge small parts into the neighbour with the longest shared boundary
    let comp_area: FxHashMap<u32, f64> = {
        let mut ca: FxHashMap<u32, f64> = FxHashMap::default();
        for f in 0..nf {
            *ca.entry(comp[m.triangles[f][0] as usize]).or_default() += area[f];
        }
        ca
    };
    let node_comp: Vec<u32> = first_face.iter().map(|&f| comp[m.triangles[f][0] as usize]).collect();
    // a component smaller than `min_area` of the largest one (a stray bubble) is one part
    let biggest = comp_area.values().copied().fold(0.0, f64::max);
    let mut first_of_comp: FxHashMap<u32, u32> = FxHashMap::default();
    for n in 0..nn as u32 {
        let c = node_comp[n as usize];
        if comp_area[&c] < opts.min_area * biggest {
            let f = *first_of_comp.entry(c).or_insert(n);
            pp.union(f, n);
        }
    }
    let roots: Vec<u32> = pp.roots();
    let mut part_area = vec![0.0; nn];
    for n in 0..nn {
        part_area[roots[n] as usize] += nodes[n].area;
    }
    let mut part_border: FxHashMap<(u32, u32), f64> = FxHashMap::default();
    for (&(x, y), &l) in &shared {
        let (a, b) = (roots[x as usize], roots[y as usize]);
        if a != b {
            *part_border.entry((a.min(b), a.max(b))).or_default() += l;
        }
    }
    let merged = merge_small(&part_area, &part_border, |r| {
        opts.min_area * comp_area[&node_comp[r as usize]]
    });
    // number the parts by their lowest node (`merged` maps a root to its final
    // representative, which maps to itself)
    let mut label: FxHashMap<u32, u32> = FxHashMap::default();
    for n in 0..nn as u32 {
        let r = merged[roots[n as usize] as usize];
        let next = label.len() as u32;
        let l = *label.entry(r).or_insert(next);
        nodes[n as usize].part = l;
    }
    let face_part: Vec<u32> = node_of.iter().map(|&n| nodes[n as usize].part).collect();
    Ok(Parts {
        mu,
        face_part,
        parts: label.len(),
        nodes,
        arcs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_small_merges_a_chain() {
        // a chain of 10 regions of area 1 and one of 100: all small ones end in the big one
        let mut area = vec![1.0; 11];
        area[10] = 100.0;
        let mut border = FxHashMap::default();
        for i in 0..10u32 {
            border.insert((i, i + 1), 1.0);
        }
        let m = merge_small(&area, &border, |_| 20.0);
        assert!(m.iter().all(|&r| r == m[10]), "{m:?}");
    }
}
