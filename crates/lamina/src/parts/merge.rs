//! Parts from the simplified Reeb graph: its arcs, arcs continuing each other joined,
//! small parts merged into their best-connected neighbour.

use super::mu::Item;
use super::mu::Surface;
use super::reeb::ReebGraph;
use super::*;
use std::collections::BinaryHeap;

/// Labels every face with its part — the arcs of the persistence-simplified Reeb graph,
/// arcs continuing each other joined, small parts merged — and every node of `g` with
/// the part of its first face; the number of parts and the persistence threshold used.
pub(super) fn assign_parts(
    m: &TriMesh,
    s: &Surface,
    mu: &[f64],
    g: &mut ReebGraph,
    min_area: f64,
) -> (Vec<u32>, usize, f64) {
    let (comp, area) = (&s.comp, &s.area);
    let nf = m.triangles.len();
    let mut arcs = super::persistence::arcs(s, mu, None);
    let mut face_arc = faces_of_arcs(m, mu, &arcs.of);
    let count = arcs.count.max(1);
    // the stubs' fates, from a trial cut at the necks with every stub kept: a stub between
    // arcs that each narrow to a neck above it is the middle of a bar between them (a T's
    // stem below the crossbar) and stays, joined to their pieces below the necks; any other
    // is a seam, a low patch where the arcs meet (a snowman's waist, an L's corner), and is
    // shared among its neighbours before the cut for real
    let mut trial = face_arc.clone();
    let (tn, tw) = super::necks::split_at_necks(m, mu, &mut trial, count);
    let around = stub_neighbours(s, &face_arc, &arcs.stubs);
    let cut = cut_arcs(&face_arc, &trial, count);
    let (bars, seams): (Vec<u32>, Vec<u32>) = arcs.stubs.iter().partition(|a| {
        around
            .get(a)
            .is_some_and(|l| l.len() >= 2 && l.iter().all(|&b| cut[b as usize]))
    });
    let (n, mut widest, bars) = if seams.is_empty() {
        face_arc = trial;
        (tn, tw, bars.iter().map(|a| (*a, around[a].clone())).collect::<Vec<_>>())
    } else {
        let old = super::persistence::share_stubs(s, &mut arcs, &seams);
        let new = |a: u32| old.iter().position(|&o| o == a).map(|k| k as u32);
        let bars: Vec<(u32, Vec<u32>)> = bars
            .iter()
            .filter_map(|a| Some((new(*a)?, around[a].iter().map(|&b| new(b)).collect::<Option<Vec<_>>>()?)))
            .collect();
        face_arc = faces_of_arcs(m, mu, &arcs.of);
        let before = face_arc.clone();
        let (n, w) = super::necks::split_at_necks(m, mu, &mut face_arc, arcs.count.max(1));
        let cut = cut_arcs(&before, &face_arc, arcs.count.max(1));
        let bars = bars
            .into_iter()
            .filter(|(_, l)| l.iter().all(|&b| cut[b as usize]))
            .collect();
        (n, w, bars)
    };
    // a bar: the stub and its neighbours' pieces below their necks (the bar's cut
    // confirmed on the arcs as they are after the sharing)
    let pairs: Vec<(u32, u32)> = bars.iter().flat_map(|(a, l)| l.iter().map(|&b| (*a, b))).collect();
    unite(&mut face_arc, &pairs, &mut widest);
    join_body(s, &mut face_arc, &arcs.saddle_born, &mut widest);
    let border = s.border_lengths(m, &face_arc);
    let p = |i: u32| nalgebra::Vector3::from(m.vertices[i as usize]);
    let widths = super::necks::border_widths(m, mu, s, &face_arc);
    let mut moments = vec![Moments::default(); n];
    for f in 0..nf {
        let t = m.triangles[f];
        moments[face_arc[f] as usize].add(area[f], (p(t[0]) + p(t[1]) + p(t[2])) / 3.0);
    }
    let joined = join_continuations(&moments, &widest, &border, &widths);
    let face_region: Vec<u32> = face_arc.iter().map(|&a| joined[a as usize]).collect();
    // small parts into the neighbour with the longest shared border
    let mut region_area = vec![0.0; n];
    let mut region_comp = vec![0u32; n];
    for f in 0..nf {
        region_area[face_region[f] as usize] += area[f];
        region_comp[face_region[f] as usize] = comp[m.triangles[f][0] as usize];
    }
    let comp_area = s.component_areas(m);
    let mut region_border: FxHashMap<(u32, u32), f64> = FxHashMap::default();
    for (&(x, y), &l) in &border {
        let (a, b) = (joined[x as usize], joined[y as usize]);
        if a != b {
            *region_border.entry((a.min(b), a.max(b))).or_default() += l;
        }
    }
    let merged = merge_small(&region_area, &region_border, |r| {
        min_area * comp_area.get(&region_comp[r as usize]).copied().unwrap_or(0.0)
    });
    // number the parts by their first face
    let mut label: FxHashMap<u32, u32> = FxHashMap::default();
    let face_part: Vec<u32> = face_region
        .iter()
        .map(|&r| {
            let next = label.len() as u32;
            *label.entry(merged[r as usize]).or_insert(next)
        })
        .collect();
    for (node, &f) in g.nodes.iter_mut().zip(&g.first_face) {
        node.part = face_part[f];
    }
    (face_part, label.len(), arcs.threshold)
}

/// A face's arc: the one most of its vertices are in (ties: the highest-μ vertex's).
fn faces_of_arcs(m: &TriMesh, mu: &[f64], of: &[u32]) -> Vec<u32> {
    m.triangles
        .iter()
        .map(|t| {
            let l = t.map(|v| of[v as usize]);
            if l[1] == l[2] {
                l[1]
            } else if l[0] == l[1] || l[0] == l[2] {
                l[0]
            } else {
                let top = (0..3)
                    .max_by(|&i, &j| mu[t[i] as usize].total_cmp(&mu[t[j] as usize]))
                    .unwrap_or(0);
                l[top]
            }
        })
        .collect()
}

/// Per stub, the arcs it borders.
fn stub_neighbours(s: &Surface, face_arc: &[u32], stubs: &[u32]) -> FxHashMap<u32, Vec<u32>> {
    let mut next: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
    for ((x, y), _) in s.borders(face_arc) {
        for (a, b) in [(x, y), (y, x)] {
            if stubs.binary_search(&a).is_ok() {
                let l = next.entry(a).or_default();
                if !l.contains(&b) {
                    l.push(b);
                }
            }
        }
    }
    next
}

/// Per arc (0..count), whether [`super::necks::split_at_necks`] cut it: some of its faces
/// in `before` are in a new region (count or above) in `after`.
fn cut_arcs(before: &[u32], after: &[u32], count: usize) -> Vec<bool> {
    let mut cut = vec![false; count];
    for (&b, &a) in before.iter().zip(after) {
        if a as usize >= count && (b as usize) < count {
            cut[b as usize] = true;
        }
    }
    cut
}

/// Joins adjacent arcs both born at saddles — pieces of the body between its branches,
/// none with a maximum of its own (a table top cut by the saddles where its legs join),
/// by [`unite`].
fn join_body(s: &Surface, face_arc: &mut [u32], saddle_born: &[bool], widest: &mut [f64]) {
    let body = |a: u32| saddle_born.get(a as usize).copied().unwrap_or(false);
    let pairs: Vec<(u32, u32)> = s
        .borders(face_arc)
        .map(|(k, _)| k)
        .filter(|&(x, y)| body(x) && body(y))
        .collect();
    unite(face_arc, &pairs, widest);
}

/// Unites the regions of each pair: their faces take the group's representative, whose
/// widest level set is the widest of its members'. One union per pair.
fn unite(face_arc: &mut [u32], pairs: &[(u32, u32)], widest: &mut [f64]) {
    if pairs.is_empty() {
        return;
    }
    let mut uf = UnionFind::new(widest.len());
    for &(x, y) in pairs {
        uf.union(x, y);
    }
    let root = uf.roots();
    for a in face_arc.iter_mut() {
        *a = root[*a as usize];
    }
    for r in 0..widest.len() {
        let q = root[r] as usize;
        if q != r {
            widest[q] = widest[q].max(widest[r]);
            widest[r] = 0.0;
        }
    }
}

/// Area moments of a region of the surface: its area, and the area-weighted sums of its
/// face centroids and their outer products (additive, so regions merge by adding).
#[derive(Clone, Default)]
struct Moments {
    a: f64,
    s: nalgebra::Vector3<f64>,
    ss: nalgebra::Matrix3<f64>,
}

impl Moments {
    fn add(&mut self, a: f64, c: nalgebra::Vector3<f64>) {
        self.a += a;
        self.s += a * c;
        self.ss += a * c * c.transpose();
    }
    fn join(&self, o: &Moments) -> Moments {
        Moments {
            a: self.a + o.a,
            s: self.s + o.s,
            ss: self.ss + o.ss,
        }
    }
    /// Principal axis, its spread (σ along it) and the region's radius (σ across it).
    fn shape(&self) -> Option<(nalgebra::Vector3<f64>, f64, f64)> {
        if !(self.a > 0.0) {
            return None;
        }
        let c = self.s / self.a;
        let cov = self.ss / self.a - c * c.transpose();
        let e = cov.symmetric_eigen();
        let mut k = [0, 1, 2];
        k.sort_by(|&i, &j| e.eigenvalues[j].total_cmp(&e.eigenvalues[i]));
        let l = k.map(|i| e.eigenvalues[i].max(0.0));
        Some((
            e.eigenvectors.column(k[0]).into(),
            l[0].sqrt(),
            (0.5 * (l[1] + l[2])).sqrt(),
        ))
    }
}

/// The largest angle between the axes of two regions that continue each other (25°).
const CONTINUE_COS: f64 = 0.906;
/// Regions continue each other only if both are elongated: σ along the axis at least this
/// many times σ across it (a sphere has no axis to continue).
const ELONGATED: f64 = 1.5;
/// ... of about the same thickness: radii within this ratio.
const SAME_RADIUS: f64 = 1.5;
/// A border shorter than this fraction of the wider region's widest level set is where a
/// thin part meets a thick one.
const THICK: f64 = 0.5;

/// Joins adjacent regions that are one primitive cut by the Reeb graph. Two elongated
/// regions join when one continues the other — the two halves of a bar or a capsule,
/// whose μ peaks at both ends: axes within 25° of each other and of the line between
/// them, radii within 1.5×, their union as elongated as either, the border between them
/// at least [`THICK`] of the narrower one's widest level set (two elongated regions at an
/// angle are a branching, two balls on a bar meet at a neck: never joined). Otherwise
/// they join when the border between them is no narrowing: the level set along it
/// ([`super::necks::border_widths`]) at least 0.7 × the widest level set of the narrower
/// region, and at least [`THICK`] of the wider one's (two halves of a sphere join; a head
/// on its neck, or a thin handle on a thick body, does not). Pairs are tried by shared
/// border, longest first, until none joins (each join removes a region: at most
/// regions − 1 joins). Returns each region's representative.
fn join_continuations(
    moments: &[Moments],
    widest: &[f64],
    border: &FxHashMap<(u32, u32), f64>,
    widths: &FxHashMap<(u32, u32), f64>,
) -> Vec<u32> {
    let n = moments.len();
    let mut uf = UnionFind::new(n);
    let mut mom = moments.to_vec();
    let mut wide = widest.to_vec();
    wide.resize(n, 0.0);
    // the width of the border between two current regions (summed over their members)
    let between = |uf: &mut UnionFind, a: u32, b: u32| -> f64 {
        widths
            .iter()
            .filter(|(&(x, y), _)| {
                let (rx, ry) = (uf.find(x), uf.find(y));
                (rx == a && ry == b) || (rx == b && ry == a)
            })
            .map(|(_, &l)| l)
            .sum()
    };
    let mut pairs: Vec<((u32, u32), f64)> = border.iter().map(|(&k, &l)| (k, l)).collect();
    pairs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    loop {
        let mut joined = false;
        for &((x, y), _) in &pairs {
            let (a, b) = (uf.find(x), uf.find(y));
            if a == b {
                continue;
            }
            let (ma, mb) = (&mom[a as usize], &mom[b as usize]);
            let (Some((ua, la, ra)), Some((ub, lb, rb))) = (ma.shape(), mb.shape()) else {
                continue;
            };
            let Some((_, lu, ru)) = ma.join(mb).shape() else {
                continue;
            };
            let line = (mb.s / mb.a - ma.s / ma.a).try_normalize(1e-12);
            let aligned = ua.dot(&ub).abs() >= CONTINUE_COS
                && line.is_some_and(|d| d.dot(&ua).abs() >= CONTINUE_COS && d.dot(&ub).abs() >= CONTINUE_COS);
            let (ea, eb) = (la >= ELONGATED * ra, lb >= ELONGATED * rb);
            let join = if ea && eb {
                let same = ra.max(rb) <= SAME_RADIUS * ra.min(rb).max(1e-12);
                aligned
                    && same
                    && lu / ru >= (la / ra).min(lb / rb)
                    && between(&mut uf, a, b) >= THICK * wide[a as usize].min(wide[b as usize])
            } else {
                let (l, wa, wb) = (between(&mut uf, a, b), wide[a as usize], wide[b as usize]);
                l >= 0.7 * wa.min(wb) && l >= THICK * wa.max(wb)
            };
            if join {
                let (j, w) = (ma.join(mb), wide[a as usize].max(wide[b as usize]));
                uf.union(a, b);
                let r = uf.find(a) as usize;
                mom[r] = j;
                wide[r] = w;
                joined = true;
            }
        }
        if !joined {
            break;
        }
    }
    uf.roots()
}

/// Merges every region smaller than its threshold into the neighbour it shares the
/// longest border with, smallest first (a binary heap; border maps merged smaller into
/// larger); regions without neighbours stay. Returns each region's final representative.
pub(super) fn merge_small(
    area: &[f64],
    border: &FxHashMap<(u32, u32), f64>,
    threshold: impl Fn(u32) -> f64,
) -> Vec<u32> {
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
