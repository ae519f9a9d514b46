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
//! The threshold comes from the data: the persistences of all deaths, sorted, split at
//! their largest drop among values ≥ [`MIN_BRANCH`] (noise makes many small pairs, real
//! branches a few large ones); [`MIN_BRANCH`] when no death reaches it.
//!
//! One sort and two sweeps over the vertices (near-linear), so it cannot hang.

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

/// One sweep: the persistences of the deaths, and with `threshold` the arcs.
fn sweep(s: &Surface, mu: &[f64], threshold: f64) -> (Vec<f64>, Vec<u32>, usize) {
    let nv = mu.len();
    let mut uf = UnionFind::new(nv);
    let mut comp: FxHashMap<u32, Comp> = FxHashMap::default();
    let mut arc_uf = UnionFind::new(nv + 1);
    let mut arcs = 0u32;
    let mut label = vec![u32::MAX; nv];
    let mut done = vec![false; nv];
    let mut deaths = vec![];
    let mut roots: Vec<u32> = vec![];
    for v in order(mu, &s.used) {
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
    // fold the cancelled arcs and number what is left densely
    let mut dense: FxHashMap<u32, u32> = FxHashMap::default();
    for l in label.iter_mut().filter(|l| **l != u32::MAX) {
        let r = arc_uf.find(*l);
        let next = dense.len() as u32;
        *l = *dense.entry(r).or_insert(next);
    }
    let n = dense.len();
    (deaths, label, n)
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
    let (mut diagram, _, _) = sweep(s, mu, f64::INFINITY);
    diagram.sort_by(|a, b| b.total_cmp(a));
    let t = threshold.unwrap_or_else(|| threshold_of(&diagram));
    let (_, of, count) = sweep(s, mu, t);
    Arcs {
        of,
        count,
        threshold: t,
    }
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
        // the same with the second bump tall (0.6): its own arc, the first's, and the
        // rest below the saddle where they join
        let (s, mu) = bumps(&[(1.0, 0.3, 0.5), (0.6, 0.75, 0.5)]);
        let a = arcs(&s, &mu, None);
        assert_eq!(a.count, 3, "threshold {}", a.threshold);
        // the second bump's top and the first's are in different arcs
        let top = |x: f64| a.of[20 * 41 + (x * 40.0).round() as usize];
        assert_ne!(top(0.3), top(0.75));
        // a threshold above both bumps' persistence folds everything into one arc
        assert_eq!(arcs(&s, &mu, Some(0.9)).count, 1);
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
