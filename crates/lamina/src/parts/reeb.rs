//! The Reeb graph of μ over level bands: a node per connected set of faces of one band,
//! arcs between nodes of adjacent bands that share an edge, with the shared length.

use super::mu::Surface;
use super::*;

/// The banded Reeb graph (Hilaga's multiresolution level: `levels` bands), reported with
/// the parts; the parts themselves come from the persistence-simplified graph.
pub(super) struct ReebGraph {
    pub(super) nodes: Vec<ReebNode>,
    /// Per node: its first face.
    pub(super) first_face: Vec<usize>,
    pub(super) arcs: Vec<(u32, u32)>,
}

impl ReebGraph {
    pub(super) fn new(m: &TriMesh, s: &Surface, mu: &[f64], levels: usize) -> ReebGraph {
        let (edge_faces, area) = (&s.edge_faces, &s.area);
        let p = |i: u32| nalgebra::Vector3::from(m.vertices[i as usize]);
        // Reeb nodes: faces of one band, connected through shared edges
        let nf = m.triangles.len();
        let fmu: Vec<f64> = m
            .triangles
            .iter()
            .map(|t| t.iter().map(|&v| mu[v as usize]).sum::<f64>() / 3.0)
            .collect();
        let band: Vec<usize> = fmu
            .iter()
            .map(|&x| ((x * levels as f64) as usize).min(levels - 1))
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
        // arcs: nodes sharing a border, the lower band first
        let mut arcs: Vec<(u32, u32)> = s
            .borders(&node_of)
            .map(|((a, b), _)| {
                let (ba, bb) = (nodes[a as usize].band, nodes[b as usize].band);
                if ba <= bb {
                    (a, b)
                } else {
                    (b, a)
                }
            })
            .collect();
        arcs.sort_unstable();
        arcs.dedup();
        ReebGraph {
            nodes,
            first_face,
            arcs,
        }
    }
}
