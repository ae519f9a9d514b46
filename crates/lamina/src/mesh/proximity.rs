//! The mesh from proximity alone (thesis §4.2.2, after Dumitriu, Funke, Kutz and
//! Milosavljević 2009): geometry is left as early as possible for a graph.
//! 1. G: every point joined to its k nearest (lamina's exact proximity graph), symmetric;
//! 2. an h-hop maximal independent set S of G (greedy in scan order: a site, then every
//!    node within h − 1 hops of it is taken; any two sites are ≥ h hops apart);
//! 3. the graph Voronoi diagram: a multi-source breadth-first search from S labels every
//!    node with its nearest site; L joins two sites whose cells touch (a G edge between
//!    them);
//! 4. a planar embedding of L (the left-right test); its faces, up to `max_face` sites,
//!    become the polygons of the surface, placed at the sites' points and fanned into
//!    triangles (from an apex whose diagonals are not already edges). If L is not planar (noise, thin parts), its edges are added shortest
//!    first while the graph stays planar, which keeps a planar spanning subgraph.
//!
//! Guarantees: edge-manifold and consistently oriented — every edge of L lies on exactly
//! two face walks of one rotation system, traversed once each way; only simple faces are
//! kept, and each is fanned with diagonals that are new edges, each in the two triangles
//! of its own fan. The sign is chosen to face the sensors (majority). Faces of more than
//! `max_face` sites (the outer face, holes) and walks that meet a site twice are dropped.
//! Not guaranteed: that the embedding matches the surface (the paper's sampling condition
//! is not checked: a fold of L gives a fold of the mesh), or watertightness. Bounded work: BFS passes, and at most one planarity
//! test per edge of L in the non-planar case.
//! Must not: move points.

use super::planarity::planar_embedding;
use crate::error::{Error, Result};
use crate::geom::Cloud;
use crate::geom::TriMesh;
use crate::neighbors::{GraphParams, ProximityGraph};
use nalgebra::Vector3;
use rustc_hash::FxHashSet;
use std::collections::VecDeque;

/// Parameters of [`proximity_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProximityParams {
    /// Neighbours per point in G.
    pub k: usize,
    /// Hops between sites.
    pub h: usize,
    /// Largest face (in sites) kept as a polygon.
    pub max_face: usize,
}

impl Default for ProximityParams {
    fn default() -> Self {
        ProximityParams {
            k: 8,
            h: 3,
            max_face: 6,
        }
    }
}

/// The proximity mesh and its counts.
#[derive(Debug, Clone)]
pub struct ProximityMesh {
    pub mesh: TriMesh,
    /// Cloud index of each vertex (a site).
    pub source: Vec<u32>,
    pub sites: usize,
    /// Edges of L, and how many of them the planar subgraph kept.
    pub l_edges: usize,
    pub kept_edges: usize,
}

/// Meshes a cloud by proximity.
///
/// # Errors
/// `Error::Invalid` for k or h of 0, a face limit below 3, or an empty cloud.
pub fn proximity_mesh(cloud: &Cloud, p: &ProximityParams) -> Result<ProximityMesh> {
    if p.k == 0 || p.h == 0 || p.max_face < 3 {
        return Err(Error::invalid("proximity mesher: k, h ≥ 1 and max_face ≥ 3"));
    }
    cloud.validate()?;
    let n = cloud.len();
    let g = ProximityGraph::from_cloud(
        cloud,
        GraphParams {
            v: p.k.min(crate::neighbors::MAX_V),
            ..Default::default()
        },
    )?;
    let mut adj: Vec<Vec<u32>> = vec![vec![]; n];
    let mut buf = vec![];
    for i in 0..n as u32 {
        g.knn(i, p.k, &mut buf)?;
        for nb in &buf {
            adj[i as usize].push(nb.index);
            adj[nb.index as usize].push(i);
        }
    }
    // a swept scanner samples far more densely along its scans than across its rays, so
    // k-NN alone links readings of one ray only: when the cloud knows its grid, join
    // grid neighbours too (up to 3 × the median grid edge, to stop at depth jumps)
    if let (Some(scan), Some(ray)) = (&cloud.scan, &cloud.ray) {
        let grid = super::ScanGrid::new(&cloud.points, scan, ray);
        let lim = 3.0 * grid.ray_step.max(grid.scan_step);
        for (i, j, d, _) in grid.edges {
            if d <= lim {
                adj[i as usize].push(j);
                adj[j as usize].push(i);
            }
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    // h-hop maximal independent set, greedy in index (scan) order
    let mut taken = vec![false; n];
    let mut sites: Vec<u32> = vec![];
    let mut depth = vec![u32::MAX; n];
    let mut q = VecDeque::new();
    for s in 0..n as u32 {
        if taken[s as usize] || !g.is_live(s) {
            continue;
        }
        sites.push(s);
        q.clear();
        q.push_back(s);
        depth[s as usize] = 0;
        let mut seen = vec![s];
        taken[s as usize] = true;
        while let Some(a) = q.pop_front() {
            if depth[a as usize] + 1 >= p.h as u32 {
                continue;
            }
            for &b in &adj[a as usize] {
                if depth[b as usize] == u32::MAX {
                    depth[b as usize] = depth[a as usize] + 1;
                    taken[b as usize] = true;
                    seen.push(b);
                    q.push_back(b);
                }
            }
        }
        for v in seen {
            depth[v as usize] = u32::MAX;
        }
    }
    // graph Voronoi diagram: multi-source BFS
    let mut label = vec![u32::MAX; n];
    q.clear();
    for (k, &s) in sites.iter().enumerate() {
        label[s as usize] = k as u32;
        q.push_back(s);
    }
    while let Some(a) = q.pop_front() {
        for &b in &adj[a as usize] {
            if label[b as usize] == u32::MAX {
                label[b as usize] = label[a as usize];
                q.push_back(b);
            }
        }
    }
    let mut l: FxHashSet<(u32, u32)> = FxHashSet::default();
    for a in 0..n {
        for &b in &adj[a] {
            let (x, y) = (label[a], label[b as usize]);
            if x != y && x != u32::MAX && y != u32::MAX {
                l.insert((x.min(y), x.max(y)));
            }
        }
    }
    let pt = |s: u32| Vector3::from(cloud.points[sites[s as usize] as usize]);
    let mut edges: Vec<(u32, u32)> = l.into_iter().collect();
    edges.sort_by(|a, b| {
        (pt(a.0) - pt(a.1))
            .norm_squared()
            .total_cmp(&(pt(b.0) - pt(b.1)).norm_squared())
            .then(a.cmp(b))
    });
    let ns = sites.len();
    let l_edges = edges.len();
    let emb = match planar_embedding(ns, &edges)? {
        Some(e) => {
            let kept = edges.len();
            (e, kept)
        }
        None => {
            // a planar spanning subgraph: shortest edges first, each kept if still planar
            let mut kept: Vec<(u32, u32)> = vec![];
            for &e in &edges {
                kept.push(e);
                if planar_embedding(ns, &kept)?.is_none() {
                    kept.pop();
                }
            }
            let k = kept.len();
            (
                planar_embedding(ns, &kept)?.ok_or_else(|| Error::invalid("proximity mesher: no planar subgraph"))?,
                k,
            )
        }
    };
    let (emb, kept_edges) = emb;
    // faces → triangles (fans), oriented toward the sensors by majority
    let vp = cloud.viewpoints.as_deref();
    let mut tris: Vec<[u32; 3]> = vec![];
    let mut vote = 0i64;
    // fan each polygon from an apex whose diagonals are not already edges (an edge of L,
    // or a diagonal of another polygon), so no edge gains a third triangle
    let mut used: FxHashSet<(u32, u32)> = FxHashSet::default();
    for (a, b) in emb
        .rotation
        .iter()
        .enumerate()
        .flat_map(|(a, r)| r.iter().map(move |&b| (a as u32, b)))
    {
        used.insert((a.min(b), a.max(b)));
    }
    for f in emb.faces() {
        if f.len() < 3 || f.len() > p.max_face {
            continue;
        }
        // a face walk that meets a vertex twice (around a bridge or a cut vertex) is not a
        // polygon
        let mut u = f.clone();
        u.sort_unstable();
        u.dedup();
        if u.len() != f.len() {
            continue;
        }
        let m = f.len();
        let Some(apex) = (0..m).find(|&a| {
            (2..m - 1).all(|k| {
                let (x, y) = (f[a], f[(a + k) % m]);
                !used.contains(&(x.min(y), x.max(y)))
            })
        }) else {
            continue;
        };
        for k in 2..m - 1 {
            let (x, y) = (f[apex], f[(apex + k) % m]);
            used.insert((x.min(y), x.max(y)));
        }
        for k in 1..m - 1 {
            let t = [f[apex], f[(apex + k) % m], f[(apex + k + 1) % m]];
            if let Some(vp) = vp {
                let (a, b, c) = (pt(t[0]), pt(t[1]), pt(t[2]));
                let nrm = (b - a).cross(&(c - a));
                let eye = Vector3::from(vp[sites[t[0] as usize] as usize]);
                vote += if nrm.dot(&(eye - a)) > 0.0 { 1 } else { -1 };
            }
            tris.push(t);
        }
    }
    if vote < 0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    Ok(ProximityMesh {
        mesh: TriMesh {
            vertices: sites.iter().map(|&s| cloud.points[s as usize]).collect(),
            triangles: tris,
        },
        source: sites,
        sites: ns,
        l_edges,
        kept_edges,
    })
}
