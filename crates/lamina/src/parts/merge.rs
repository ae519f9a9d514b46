//! Parts from the Reeb graph: chains of regular nodes, critical nodes joined to their
//! best-connected chain, small parts and stray components merged.

use super::mu::Item;
use super::mu::Surface;
use super::reeb::ReebGraph;
use super::*;
use std::collections::BinaryHeap;

/// Labels every node of `g` with its part (numbered by the lowest node); the number of parts.
pub(super) fn assign_parts(m: &TriMesh, s: &Surface, g: &mut ReebGraph, min_area: f64) -> usize {
    let (comp, area) = (&s.comp, &s.area);
    let (shared, first_face, up, down) = (&g.shared, &g.first_face, &g.up, &g.down);
    let nodes = &mut g.nodes;
    let nn = nodes.len();
    let nf = m.triangles.len();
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
        if comp_area[&c] < min_area * biggest {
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
    for (&(x, y), &l) in shared {
        let (a, b) = (roots[x as usize], roots[y as usize]);
        if a != b {
            *part_border.entry((a.min(b), a.max(b))).or_default() += l;
        }
    }
    let merged = merge_small(&part_area, &part_border, |r| {
        min_area * comp_area[&node_comp[r as usize]]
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
    label.len()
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
