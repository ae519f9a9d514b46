//! Parts of an object's mesh: the geodesic integral μ (Hilaga et al. 2001), its Reeb
//! graph over level bands, and the segmentation of the faces into one part per arc.
//!
//! This module labels faces; it must not change the mesh, classify, or read files.
//!
//! 1. **μ(v) = Σ_b g(v, b) · area(b)**: geodesic distances g across the faces (fast
//!    marching, `geodesic.rs`, without its refinement: the errors average over the
//!    bases) from `bases` base vertices spread by farthest-point sampling, each weighted
//!    by the area of the faces nearest to it; normalised per connected component as
//!    Hilaga et al. do, (μ − min) / max, in [0, 1). μ is small in the middle of a shape
//!    and large at the ends of its protrusions, nearly constant on a sphere, and depends
//!    neither on the pose nor on the scale.
//! 2. **The Reeb graph simplified by persistence** (`persistence.rs`): a sweep of μ's
//!    superlevel sets cancels (maximum, saddle) pairs below a threshold taken from the
//!    data; the arcs left are the first pieces.
//! 3. **Necks** (`necks.rs`): each arc is cut at its deepest narrowing of μ's level sets.
//! 4. **Parts** (`merge.rs`): pieces that are one primitive cut by the graph are joined
//!    (an elongated piece continuing another, or a border that is no narrowing); parts
//!    under `min_area` of their component's area are merged into the neighbour they
//!    share the longest border with.
//! 5. **The banded Reeb graph** (`reeb.rs`, Hilaga's multiresolution level, `levels`
//!    bands): nodes are connected sets of faces of one band of μ, arcs join nodes that
//!    share an edge; reported with each node's part.
//!
//! Bounded: per base vertex one Dijkstra (the farthest-point sampling) and one fast
//! march (summing μ), O(bases · (E + F) log V); one sort and two union-find sweeps for
//! the persistence; one pass per arc for the necks; each join removes a piece; merging
//! stops when no part is below the threshold or one part is left.
//!
//! Files: `mu.rs` (the surface's graph, μ), `geodesic.rs` (fast marching),
//! `persistence.rs`, `necks.rs`, `merge.rs` (parts), `reeb.rs` (the banded graph).

mod geodesic;
mod merge;
mod mu;
mod necks;
mod persistence;
mod reeb;

use crate::error::{Error, Result};
use crate::geom::{TriMesh, UnionFind};
use rustc_hash::FxHashMap;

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
    /// μ per vertex, (μ − min) / max per component: in [0, 1).
    pub mu: Vec<f64>,
    /// Part of each face, 0..parts.
    pub face_part: Vec<u32>,
    pub parts: usize,
    /// The persistence below which (maximum, saddle) pairs of μ were cancelled.
    pub persistence_threshold: f64,
    pub nodes: Vec<ReebNode>,
    /// Reeb-graph arcs (node pairs, lower band first).
    pub arcs: Vec<(u32, u32)>,
}

/// Geodesic distances over `m`'s surface from vertex `src` by fast marching across the
/// faces, `refine`d or not (see `geodesic.rs` for the guarantees; the refinement takes
/// about as long again as the march); `f64::INFINITY` off its component.
///
/// # Errors
/// `Error::Invalid` for an invalid mesh or `src` out of range.
pub fn geodesic_distances(m: &TriMesh, src: u32, refine: bool) -> Result<Vec<f64>> {
    m.validate()?;
    if src as usize >= m.vertices.len() {
        return Err(Error::invalid(format!(
            "geodesics: source vertex {src} out of range ({} vertices)",
            m.vertices.len()
        )));
    }
    let passes = if refine { geodesic::PASSES } else { 0 };
    Ok(geodesic::fast_marching(&mu::Surface::new(m), src, passes))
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
    let surface = mu::Surface::new(m);
    let mu = mu::geodesic_integral(m, &surface, opts.bases);
    let mut g = reeb::ReebGraph::new(m, &surface, &mu, opts.levels);
    let (face_part, parts, threshold) = merge::assign_parts(m, &surface, &mu, &mut g, opts.min_area);
    Ok(Parts {
        mu,
        face_part,
        parts,
        persistence_threshold: threshold,
        nodes: g.nodes,
        arcs: g.arcs,
    })
}
