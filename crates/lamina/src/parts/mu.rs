//! μ, the geodesic integral of Hilaga et al. (2001): the surface's graph (edges, the
//! faces around each vertex and edge, areas, components, the borders between labelled
//! regions) and μ on its vertices.

use super::geodesic::fast_marching;
use super::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Per-vertex lists in one array (compressed rows): the marches walk them for every base,
/// and one allocation per vertex scattered their reads over the heap.
pub(super) struct Rows<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy> Rows<T> {
    fn from_lists(lists: Vec<Vec<T>>) -> Rows<T> {
        let mut start = Vec::with_capacity(lists.len() + 1);
        start.push(0u32);
        let mut items = Vec::with_capacity(lists.iter().map(Vec::len).sum());
        for l in lists {
            items.extend_from_slice(&l);
            start.push(items.len() as u32);
        }
        Rows { start, items }
    }

    /// The number of rows (vertices).
    pub(super) fn len(&self) -> usize {
        self.start.len() - 1
    }
}

impl<T> std::ops::Index<usize> for Rows<T> {
    type Output = [T];
    fn index(&self, v: usize) -> &[T] {
        &self.items[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// A mesh's edge graph and what every step needs of it.
pub(super) struct Surface {
    /// Per vertex c: the faces around it as their two other corners (a, b) in order,
    /// with the sides [ab, ac, bc] — all a march reads of a face.
    pub(super) fan: Rows<([u32; 2], [f64; 3])>,
    /// Per vertex: (neighbour, edge length).
    pub(super) adj: Rows<(u32, f64)>,
    /// Per edge (min, max vertex): the faces around it.
    pub(super) edge_faces: FxHashMap<(u32, u32), Vec<u32>>,
    pub(super) area: Vec<f64>,
    pub(super) used: Vec<bool>,
    /// Per vertex: its connected component's root.
    pub(super) comp: Vec<u32>,
}

impl Surface {
    pub(super) fn new(m: &TriMesh) -> Surface {
        let nv = m.vertices.len();
        let p = |i: u32| nalgebra::Vector3::from(m.vertices[i as usize]);
        // edge graph and face adjacency
        let mut adj: Vec<Vec<(u32, f64)>> = vec![vec![]; nv];
        let mut edge_faces: FxHashMap<(u32, u32), Vec<u32>> = FxHashMap::default();
        let mut fan: Vec<Vec<([u32; 2], [f64; 3])>> = vec![vec![]; nv];
        for (f, t) in m.triangles.iter().enumerate() {
            for e in 0..3 {
                let (c, a, b) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
                fan[c as usize].push((
                    [a, b],
                    [(p(a) - p(b)).norm(), (p(a) - p(c)).norm(), (p(b) - p(c)).norm()],
                ));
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
        Surface {
            fan: Rows::from_lists(fan),
            adj: Rows::from_lists(adj),
            edge_faces,
            area,
            used,
            comp,
        }
    }
}

impl Surface {
    /// The mesh edges between faces of two different labels (`label`: one per face):
    /// ((lower label, higher label), (edge's vertices)), once per pair of faces there.
    pub(super) fn borders<'a>(&'a self, label: &'a [u32]) -> impl Iterator<Item = ((u32, u32), (u32, u32))> + 'a {
        self.edge_faces.iter().flat_map(move |(&e, faces)| {
            (0..faces.len()).flat_map(move |i| {
                (i + 1..faces.len()).filter_map(move |j| {
                    let (x, y) = (label[faces[i] as usize], label[faces[j] as usize]);
                    (x != y).then_some(((x.min(y), x.max(y)), e))
                })
            })
        })
    }

    /// Per pair of labels, the length of the mesh edges between their faces.
    pub(super) fn border_lengths(&self, m: &TriMesh, label: &[u32]) -> FxHashMap<(u32, u32), f64> {
        let p = |i: u32| nalgebra::Vector3::from(m.vertices[i as usize]);
        let mut out: FxHashMap<(u32, u32), f64> = FxHashMap::default();
        for (key, (a, b)) in self.borders(label) {
            *out.entry(key).or_default() += (p(a) - p(b)).norm();
        }
        out
    }

    /// Per connected component (its root), its area.
    pub(super) fn component_areas(&self, m: &TriMesh) -> FxHashMap<u32, f64> {
        let mut out: FxHashMap<u32, f64> = FxHashMap::default();
        for (f, t) in m.triangles.iter().enumerate() {
            *out.entry(self.comp[t[0] as usize]).or_default() += self.area[f];
        }
        out
    }
}

#[derive(PartialEq)]
pub(super) struct Item(pub(super) f64, pub(super) u32);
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

/// Multi-source Dijkstra along the edges: for every vertex its distance to the nearest
/// of `sources` and that source's index into `sources` (`u32::MAX` where none reaches;
/// ties go to the lower index).
pub(super) fn edge_dijkstra(adj: &Rows<(u32, f64)>, sources: &[u32]) -> (Vec<f64>, Vec<u32>) {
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
    (d, label)
}

/// μ per vertex, (μ − min) / max per component, from `n_bases` base vertices.
pub(super) fn geodesic_integral(m: &TriMesh, s: &Surface, n_bases: usize) -> Vec<f64> {
    let (nv, adj, area, used, comp) = (s.adj.len(), &s.adj, &s.area, &s.used, &s.comp);
    // bases: farthest-point sampling per component, seeded at the lowest used index;
    // `bases` in all, shared among the components by area (at least one each), so that a
    // closing with hundreds of stray bubbles costs what one body does. Distances are not
    // kept per base (that was bases × vertices of memory): the sampling keeps the running
    // minimum, one multi-source pass assigns each vertex its nearest base, and μ is
    // summed base by base in a second round, of fast marches.
    let comp_area = s.component_areas(m);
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
        let budget = ((n_bases as f64 * share).round() as usize).clamp(1, n_bases);
        let verts = &members[&r];
        let mut next = verts[0];
        for _ in 0..budget {
            bases.push(next);
            // (along the edges: where the farthest point lies needs no better)
            let (d, _) = edge_dijkstra(adj, &[next]);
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
    let (_, nearest) = edge_dijkstra(adj, &bases);
    let mut weight = vec![0.0; bases.len()];
    for (f, t) in m.triangles.iter().enumerate() {
        let k = nearest[t[0] as usize];
        if k != u32::MAX {
            weight[k as usize] += area[f];
        }
    }
    let mut mu = vec![0.0; nv];
    for (k, &b) in bases.iter().enumerate() {
        // the march alone (mean error 0.5 %, a few % at worst on obtuse corners): the
        // refinement would double the cost, and μ sums 150 of them, so its errors average
        let d = fast_marching(s, b, 0);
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
    // normalise per component as Hilaga et al. do, (μ − min) / max: scale-free, and a
    // shape with no protrusion (a sphere) stays near 0 everywhere instead of having its
    // numerical ripples stretched over [0, 1]
    let mut range: FxHashMap<u32, (f64, f64)> = FxHashMap::default();
    for v in (0..nv).filter(|&v| used[v]) {
        let e = range.entry(comp[v]).or_insert((f64::INFINITY, f64::NEG_INFINITY));
        e.0 = e.0.min(mu[v]);
        e.1 = e.1.max(mu[v]);
    }
    for v in (0..nv).filter(|&v| used[v]) {
        let (lo, hi) = range[&comp[v]];
        mu[v] = if hi > 0.0 { (mu[v] - lo) / hi } else { 0.0 };
    }
    mu
}
