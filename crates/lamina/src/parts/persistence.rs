//! The Reeb graph of μ simplified by persistence, and its arcs as parts.
//!
//! Vertices are swept from high μ (the tips of the protrusions) to low (the middle) with
//! a union-find of the superlevel sets' components. A vertex with no processed neighbour
//! opens a component and an arc (a maximum); a vertex whose processed neighbours lie in
//! two or more components is a saddle: each younger component (lower peak) dies there
//! with persistence = its peak − μ(saddle). A death below the threshold cancels the
//! (maximum, saddle) pair: the younger arc is folded into the older one. A death above it
//! ends the arcs that meet there, and the merged component goes on in a new arc. So the
//! arcs are those of the Reeb graph after cancelling every pair below the threshold.
//!
//! **Stubs.** The arc that ends at a component's lowest vertex was born at the last
//! significant saddle (or at a maximum, when the component has no branches). When that
//! saddle stands less than the threshold above the lowest vertex, the arc is a *stub*:
//! mostly the seam where the branches meet — the corner of an L, the band of a snowman's
//! body around its lowest ring, whose level sets are two loops at once — but sometimes
//! the middle of a bar between two branches (a T's stem below its crossbar). `arcs`
//! lists the stubs; merge.rs tells seams from bars, and [`share_stubs`] gives a seam's
//! vertices to the nearest vertex of another arc (a multi-source Dijkstra along the
//! edges), which cuts it along the line halfway between the branches. Arcs born at
//! saddles are marked (`saddle_born`): pieces of the body between branches.
//!
//! The threshold comes from the data: the persistences of all deaths, sorted, split at
//! their largest drop among values ≥ [`MIN_BRANCH`] (noise makes many small pairs, real
//! branches a few large ones); [`MIN_BRANCH`] when no death reaches it.
//!
//! One sort and two sweeps over the vertices, and one Dijkstra for the stubs
//! (O(E log V)), so it cannot hang.

use super::mu::Surface;
use super::*;

/// The smallest persistence (in units of μ's range per component, [0, 1]) a branch can
/// have: a protrusion whose tip stands less than a tenth of μ's range above where it
/// joins is a bump.
pub(super) const MIN_BRANCH: f64 = 0.1;

/// The arcs of the simplified Reeb graph.
pub(super) struct Arcs {
    /// Per vertex: its arc, 0..count.
    pub(super) of: Vec<u32>,
    pub(super) count: usize,
    /// The persistence threshold used.
    pub(super) threshold: f64,
    /// Per arc: born at a significant saddle (a piece of the body between branches, with
    /// no maximum of its own), not at a maximum.
    pub(super) saddle_born: Vec<bool>,
    /// The stubs (see the module header), sorted; [`share_stubs`] gives them away.
    pub(super) stubs: Vec<u32>,
}

struct Comp {
    peak: f64,
    arc: u32,
}

/// The vertices from high μ to low (ties by index), and each one's processed neighbours.
fn order(mu: &[f64], used: &[bool]) -> Vec<u32> {
    let mut o: Vec<u32> = (0..mu.len() as u32).filter(|&v| used[v as usize]).collect();
    o.sort_by(|&a, &b| mu[b as usize].total_cmp(&mu[a as usize]).then(a.cmp(&b)));
    o
}

/// One sweep with `threshold`: what it found.
struct Swept {
    /// The persistences of all deaths.
    deaths: Vec<f64>,
    /// Per vertex its arc (`u32::MAX` for unused vertices), 0..count.
    label: Vec<u32>,
    count: usize,
    /// The stubs (see [`arcs`]), sorted.
    stubs: Vec<u32>,
    /// Per arc: born at a significant saddle.
    saddle_born: Vec<bool>,
}

fn sweep(s: &Surface, mu: &[f64], threshold: f64) -> Swept {
    let nv = mu.len();
    let mut uf = UnionFind::new(nv);
    let mut comp: FxHashMap<u32, Comp> = FxHashMap::default();
    let mut arc_uf = UnionFind::new(nv + 1);
    let mut arcs = 0u32;
    // per arc: the μ of the saddle it was born at (NaN: born at a maximum)
    let mut born: Vec<f64> = vec![];
    let mut label = vec![u32::MAX; nv];
    let mut done = vec![false; nv];
    let mut deaths = vec![];
    let mut roots: Vec<u32> = vec![];
    // each component's lowest vertex: the last the sweep meets
    let mut lowest: FxHashMap<u32, u32> = FxHashMap::default();
    for v in order(mu, &s.used) {
        lowest.insert(s.comp[v as usize], v);
        roots.clear();
        for &(w, _) in &s.adj[v as usize] {
            if done[w as usize] {
                let r = uf.find(w);
                if !roots.contains(&r) {
                    roots.push(r);
                }
            }
        }
        done[v as usize] = true;
        let a = match roots.len() {
            0 => {
                arcs += 1;
                born.push(f64::NAN);
                comp.insert(
                    v,
                    Comp {
                        peak: mu[v as usize],
                        arc: arcs - 1,
                    },
                );
                arcs - 1
            }
            1 => {
                let r = roots[0];
                uf.union(r, v);
                let c = comp.remove(&r).expect("a root's component");
                let a = c.arc;
                comp.insert(uf.find(v), c);
                a
            }
            _ => {
                let mut cs: Vec<Comp> = roots.iter().map(|r| comp.remove(r).expect("root")).collect();
                cs.sort_by(|x, y| y.peak.total_cmp(&x.peak).then(x.arc.cmp(&y.arc)));
                let old = &cs[0];
                let mut significant = false;
                for c in &cs[1..] {
                    let p = c.peak - mu[v as usize];
                    deaths.push(p);
                    if p < threshold {
                        arc_uf.union(old.arc, c.arc);
                    } else {
                        significant = true;
                    }
                }
                let (peak, mut a) = (old.peak, old.arc);
                if significant {
                    arcs += 1;
                    born.push(mu[v as usize]);
                    a = arcs - 1;
                }
                for &r in &roots {
                    uf.union(r, v);
                }
                comp.insert(uf.find(v), Comp { peak, arc: a });
                a
            }
        };
        label[v as usize] = a;
    }
    // the arc ending at each component's lowest vertex is a stub when it was born at a
    // saddle less than the threshold above that vertex
    let stub_at: Vec<u32> = lowest
        .values()
        .copied()
        .filter(|&v| {
            let b = born[label[v as usize] as usize];
            b - mu[v as usize] < threshold // false for NaN: an arc born at a maximum
        })
        .collect();
    // fold the cancelled arcs and number what is left densely
    let mut dense: FxHashMap<u32, u32> = FxHashMap::default();
    for l in label.iter_mut().filter(|l| **l != u32::MAX) {
        let r = arc_uf.find(*l);
        let next = dense.len() as u32;
        *l = *dense.entry(r).or_insert(next);
    }
    let count = dense.len();
    let mut stubs: Vec<u32> = stub_at.iter().map(|&v| label[v as usize]).collect();
    stubs.sort_unstable();
    stubs.dedup();
    let mut saddle_born = vec![false; count];
    for (r, b) in born.iter().enumerate() {
        if !b.is_nan() {
            if let Some(&d) = dense.get(&arc_uf.find(r as u32)) {
                saddle_born[d as usize] = true;
            }
        }
    }
    Swept {
        deaths,
        label,
        count,
        stubs,
        saddle_born,
    }
}

/// The threshold from the diagram (sorted, largest first; see the module header): the
/// middle of the largest drop d[i] − d[i+1] (d past the end = 0) among d[i] ≥
/// [`MIN_BRANCH`], never below [`MIN_BRANCH`].
pub(super) fn threshold_of(diagram: &[f64]) -> f64 {
    let at = |i: usize| diagram.get(i).copied().unwrap_or(0.0).max(0.0);
    (0..diagram.len())
        .filter(|&i| at(i) >= MIN_BRANCH)
        .max_by(|&i, &j| (at(i) - at(i + 1)).total_cmp(&(at(j) - at(j + 1))).then(j.cmp(&i)))
        .map_or(MIN_BRANCH, |i| (0.5 * (at(i) + at(i + 1))).max(MIN_BRANCH))
}

/// The arcs of μ's Reeb graph after cancelling the pairs below the data's threshold (or
/// `threshold` if given).
pub(super) fn arcs(s: &Surface, mu: &[f64], threshold: Option<f64>) -> Arcs {
    let mut diagram = sweep(s, mu, f64::INFINITY).deaths;
    diagram.sort_by(|a, b| b.total_cmp(a));
    let t = threshold.unwrap_or_else(|| threshold_of(&diagram));
    let w = sweep(s, mu, t);
    Arcs {
        of: w.label,
        count: w.count,
        threshold: t,
        saddle_born: w.saddle_born,
        stubs: w.stubs,
    }
}

/// Gives the vertices of the arcs `stubs` (sorted) to the nearest vertex of another arc
/// (multi-source Dijkstra along the edges from every vertex outside them; a stub alone in
/// its component stays) and numbers the arcs left densely; returns, per arc now, its
/// number before.
pub(super) fn share_stubs(s: &Surface, arcs: &mut Arcs, stubs: &[u32]) -> Vec<u32> {
    let of = &mut arcs.of;
    if !stubs.is_empty() {
        let stub = |l: u32| stubs.binary_search(&l).is_ok();
        let sources: Vec<u32> = (0..of.len() as u32)
            .filter(|&v| of[v as usize] != u32::MAX && !stub(of[v as usize]))
            .collect();
        let (_, near) = super::mu::edge_dijkstra(&s.adj, &sources);
        for v in 0..of.len() {
            if of[v] != u32::MAX && stub(of[v]) && near[v] != u32::MAX {
                of[v] = of[sources[near[v] as usize] as usize];
            }
        }
    }
    let mut dense: FxHashMap<u32, u32> = FxHashMap::default();
    let mut old = vec![];
    for l in of.iter_mut().filter(|l| **l != u32::MAX) {
        *l = *dense.entry(*l).or_insert_with(|| {
            old.push(*l);
            old.len() as u32 - 1
        });
    }
    arcs.count = old.len();
    arcs.saddle_born = old.iter().map(|&a| arcs.saddle_born[a as usize]).collect();
    arcs.stubs = arcs
        .stubs
        .iter()
        .filter_map(|a| old.iter().position(|o| o == a).map(|k| k as u32))
        .collect();
    old
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 41 × 41 grid over the unit square, μ = a sum of Gaussian bumps (height, x, y).
    fn bumps(b: &[(f64, f64, f64)]) -> (Surface, Vec<f64>) {
        let n = 41;
        let mut m = TriMesh::default();
        for j in 0..n {
            for i in 0..n {
                m.vertices
                    .push([i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64, 0.0]);
            }
        }
        let at = |i: usize, j: usize| (j * n + i) as u32;
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                m.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                m.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mu = m
            .vertices
            .iter()
            .map(|v| {
                b.iter()
                    .map(|&(h, x, y)| h * (-((v[0] - x).powi(2) + (v[1] - y).powi(2)) / 0.01).exp())
                    .sum()
            })
            .collect();
        (Surface::new(&m), mu)
    }

    #[test]
    fn a_bump_below_the_threshold_vanishes_one_above_stays() {
        // one tall bump and a small one (persistence ≈ 0.05 < MIN_BRANCH): one arc
        let (s, mu) = bumps(&[(1.0, 0.3, 0.5), (0.05, 0.75, 0.5)]);
        let a = arcs(&s, &mu, None);
        assert_eq!(a.count, 1, "the small bump is cancelled");
        // the same with the second bump tall (0.6): the sweep finds its arc, the first's,
        // and the rest below the saddle where they join (μ ≈ 0.01 there, ≈ 0 at the
        // corners): a stub, born at a saddle less than the threshold above the lowest
        // vertex, which `share_stubs` gives to the two bumps' arcs, each vertex to the
        // nearer
        let (s, mu) = bumps(&[(1.0, 0.3, 0.5), (0.6, 0.75, 0.5)]);
        let t = threshold_of(&{
            let mut d = sweep(&s, &mu, f64::INFINITY).deaths;
            d.sort_by(|a, b| b.total_cmp(a));
            d
        });
        let w = sweep(&s, &mu, t);
        assert_eq!(w.count, 3, "threshold {t}");
        assert_eq!(w.stubs.len(), 1);
        let rest = w.label[0]; // the corner (0, 0), far below both bumps
        assert_eq!(w.stubs[0], rest);
        assert!(w.saddle_born[rest as usize]);
        assert_eq!(
            w.saddle_born.iter().filter(|&&b| b).count(),
            1,
            "the bumps' arcs start at maxima"
        );
        let mut a = arcs(&s, &mu, None);
        assert_eq!((a.count, a.stubs.clone()), (3, vec![rest]), "threshold {}", a.threshold);
        let stubs = a.stubs.clone();
        share_stubs(&s, &mut a, &stubs);
        assert_eq!(a.count, 2);
        assert!(a.stubs.is_empty() && a.saddle_born == [false, false]);
        let at = |x: f64, y: f64| a.of[(y * 40.0).round() as usize * 41 + (x * 40.0).round() as usize];
        assert_ne!(at(0.3, 0.5), at(0.75, 0.5), "the bumps' tops in different arcs");
        // the rest went to the nearer bump: the left edge to the first, the right to the second
        assert_eq!(at(0.0, 0.5), at(0.3, 0.5));
        assert_eq!(at(0.05, 0.05), at(0.3, 0.5));
        assert_eq!(at(1.0, 0.5), at(0.75, 0.5));
        assert_eq!(at(0.95, 0.95), at(0.75, 0.5));
        // a threshold above both bumps' persistence folds everything into one arc
        assert_eq!(arcs(&s, &mu, Some(0.9)).count, 1);
    }

    #[test]
    fn a_body_standing_above_the_threshold_is_no_stub() {
        // the bumps near the high edge of a slope falling 0.3 towards y = 1 (so that no
        // ridge stands apart at y = 0): the two join at ≈ 0.3, and the rest reaches from
        // there down to ≈ 0 at y = 1, above a threshold of 0.15: it stays an arc
        let (s, mut mu) = bumps(&[(1.0, 0.3, 0.2), (0.6, 0.75, 0.2)]);
        for (k, m) in mu.iter_mut().enumerate() {
            *m += 0.3 * (1.0 - (k / 41) as f64 / 40.0);
        }
        let w = sweep(&s, &mu, 0.15);
        assert_eq!(w.count, 3);
        assert!(w.stubs.is_empty());
        assert_eq!(arcs(&s, &mu, Some(0.15)).count, 3);
    }

    #[test]
    fn threshold_splits_at_the_largest_drop() {
        // three branches (0.9, 0.7, 0.6) above noise (0.04, 0.02, 0.01)
        let t = threshold_of(&[0.9, 0.7, 0.6, 0.04, 0.02, 0.01]);
        assert!(t > 0.04 && t < 0.6, "{t}");
        // only noise: the floor
        assert_eq!(threshold_of(&[0.05, 0.02]), MIN_BRANCH);
        assert_eq!(threshold_of(&[]), MIN_BRANCH);
    }
}
