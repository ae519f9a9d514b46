//! Merging the passes of a multi-sweep scan into one mesh: passes are found where the
//! sensor jumps between consecutive scans; a later pass gives way to the surface meshed
//! before (its triangles whose three vertices lie within `overlap` of it are dropped),
//! then the seams are zippered: each run of a later pass's boundary that runs alongside
//! an earlier pass's boundary is joined to it by a strip of triangles (the "ladder"
//! between two boundary polylines, shorter diagonal first, as in Turk & Levoy's
//! zippering without the clipping step).
//!
//! Guarantee: the merged mesh never holds a directed edge twice — a strip is committed
//! only if none of its directed edges is already present — so, given pass meshes that
//! are edge-manifold and consistently oriented, the merged mesh is too (every edge has at
//! most one face per direction). Strips that would fold (a triangle facing against the
//! boundary triangle it continues), leave the gap width, or reuse an edge are not added;
//! that seam stays open. Bounded work: every boundary walk is capped.
//! Must not: move or add vertices.

use crate::geom::median;
use nalgebra::Vector3;
use rustc_hash::{FxHashMap, FxHashSet};

/// The pass of each scan (keyed by scan id): a new pass starts where the viewpoint moves
/// more than `jump` × its median step between consecutive scans.
pub(crate) fn passes_of(scan: &[u32], vp: &[[f64; 3]], jump: f64) -> (FxHashMap<u32, u32>, usize) {
    let mut first: FxHashMap<u32, [f64; 3]> = FxHashMap::default();
    for i in 0..scan.len() {
        first.entry(scan[i]).or_insert(vp[i]);
    }
    let mut scan_vp: Vec<(u32, [f64; 3])> = first.into_iter().collect();
    scan_vp.sort_by_key(|x| x.0);
    let steps: Vec<f64> = scan_vp
        .windows(2)
        .map(|w| (Vector3::from(w[1].1) - Vector3::from(w[0].1)).norm())
        .collect();
    let step = median(steps.clone()).max(1e-12);
    let mut pass_of = FxHashMap::default();
    let mut pass = 0u32;
    for (k, &(s, _)) in scan_vp.iter().enumerate() {
        if k > 0 && steps[k - 1] > jump * step {
            pass += 1;
        }
        pass_of.insert(s, pass);
    }
    (pass_of, pass as usize + 1)
}

/// What merging did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeStats {
    /// Later-pass triangles dropped as overlapping an earlier pass.
    pub rejected_overlap: usize,
    /// Seams (boundary runs) joined, and the triangles that joined them.
    pub zipped_seams: usize,
    pub zip_triangles: usize,
    /// Seams found but left open (a strip would fold, leave the gap or reuse an edge).
    pub open_seams: usize,
}

/// For each point `ids[k]`, whether it lies within `r` of the triangles `tris` (over
/// the vertices `pts`): exact point–triangle distances through parry's BVH.
fn within(pts: &[[f64; 3]], tris: &[[u32; 3]], ids: &[u32], r: f64) -> Vec<bool> {
    use parry3d_f64::query::PointQuery;
    use rayon::prelude::*;
    let v = pts.iter().map(|p| nalgebra::Point3::new(p[0], p[1], p[2])).collect();
    let m = parry3d_f64::shape::TriMesh::new(v, tris.to_vec());
    ids.par_iter()
        .map(|&i| m.distance_to_local_point(&nalgebra::Point3::from(pts[i as usize]), false) <= r)
        .collect()
}

/// Merges pass meshes (`tris`: triangles over `pts` with their pass; passes must not share
/// vertices): overlap removal in pass order, then zippering of the seams when `zip_gap`
/// is given (the widest gap a strip may bridge, metres). Without zippering a later
/// triangle is dropped when all three vertices lie within `overlap` of the earlier
/// surface (the passes overlap by up to a triangle); with it, when any does, so that the
/// seam is a gap between two boundaries rather than an overlap.
pub(crate) fn merge_passes(
    pts: &[[f64; 3]],
    tris: Vec<([u32; 3], u32)>,
    passes: usize,
    overlap: f64,
    zip_gap: Option<f64>,
) -> (Vec<([u32; 3], u32)>, MergeStats) {
    let mut st = MergeStats::default();
    if passes < 2 {
        return (tris, st);
    }
    let mut kept: Vec<([u32; 3], u32)> = vec![];
    for pass in 0..passes as u32 {
        let these: Vec<([u32; 3], u32)> = tris.iter().copied().filter(|t| t.1 == pass).collect();
        if kept.is_empty() || these.is_empty() {
            kept.extend(these);
            continue;
        }
        let before: Vec<[u32; 3]> = kept.iter().map(|t| t.0).collect();
        let ids: Vec<u32> = these.iter().flat_map(|t| t.0).collect();
        let near = within(pts, &before, &ids, overlap);
        for (k, t) in these.iter().enumerate() {
            let drop = if zip_gap.is_some() {
                near[3 * k] || near[3 * k + 1] || near[3 * k + 2]
            } else {
                near[3 * k] && near[3 * k + 1] && near[3 * k + 2]
            };
            if drop {
                st.rejected_overlap += 1;
            } else {
                kept.push(*t);
            }
        }
    }
    if let Some(gap) = zip_gap {
        zip(pts, &mut kept, gap, &mut st);
    }
    (kept, st)
}

const PINCH: u32 = u32::MAX;

fn normal(pts: &[[f64; 3]], t: [u32; 3]) -> Vector3<f64> {
    let [a, b, c] = t.map(|i| Vector3::from(pts[i as usize]));
    (b - a).cross(&(c - a))
}

/// Zippers the seams between passes in place (see the module header).
fn zip(pts: &[[f64; 3]], tris: &mut Vec<([u32; 3], u32)>, gap: f64, st: &mut MergeStats) {
    // directed edges → their triangle
    let mut dir: FxHashMap<(u32, u32), u32> = FxHashMap::default();
    for (k, (t, _)) in tris.iter().enumerate() {
        for e in 0..3 {
            dir.insert((t[e], t[(e + 1) % 3]), k as u32);
        }
    }
    // boundary: directed edges without their reverse; `next` and `prev` along it
    // (PINCH where a vertex has two boundary edges out, or in), and each boundary
    // vertex's pass
    let mut next: FxHashMap<u32, u32> = FxHashMap::default();
    let mut prev: FxHashMap<u32, u32> = FxHashMap::default();
    let mut pass_v: FxHashMap<u32, u32> = FxHashMap::default();
    for (&(a, b), &k) in &dir {
        if !dir.contains_key(&(b, a)) {
            next.entry(a).and_modify(|x| *x = PINCH).or_insert(b);
            prev.entry(b).and_modify(|x| *x = PINCH).or_insert(a);
            pass_v.insert(a, tris[k as usize].1);
            pass_v.insert(b, tris[k as usize].1);
        }
    }
    if next.is_empty() {
        return;
    }
    // each boundary vertex's nearest boundary vertex of an earlier pass within `gap`
    let cell = gap;
    let key = |p: &[f64; 3]| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let mut grid: FxHashMap<[i64; 3], Vec<u32>> = FxHashMap::default();
    for &v in pass_v.keys() {
        grid.entry(key(&pts[v as usize])).or_default().push(v);
    }
    let mut mate: FxHashMap<u32, u32> = FxHashMap::default();
    for (&v, &pv) in &pass_v {
        let p = Vector3::from(pts[v as usize]);
        let c = key(&pts[v as usize]);
        let mut best = (gap * gap, PINCH);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &w in grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).into_iter().flatten() {
                        if pass_v[&w] < pv {
                            let d = (Vector3::from(pts[w as usize]) - p).norm_squared();
                            if d <= best.0 && (d < best.0 || w < best.1) {
                                best = (d, w);
                            }
                        }
                    }
                }
            }
        }
        if best.1 != PINCH {
            mate.insert(v, best.1);
        }
    }
    // walk each later-pass boundary chain (capped), cut it into runs mated to one pass
    let nb = next.len();
    let mut seen: FxHashSet<u32> = FxHashSet::default();
    let mut starts: Vec<u32> = next.keys().copied().filter(|v| mate.contains_key(v)).collect();
    starts.sort_unstable();
    for s in starts {
        if seen.contains(&s) || next[&s] == PINCH {
            continue;
        }
        let q = pass_v[&mate[&s]];
        let mated = |v: u32, seen: &FxHashSet<u32>| {
            !seen.contains(&v)
                && next.get(&v).is_some_and(|&w| w != PINCH)
                && mate.get(&v).is_some_and(|m| pass_v[m] == q)
        };
        // back up to the start of this mated stretch (at most once around a loop)
        let mut b0 = s;
        for _ in 0..nb {
            match prev.get(&b0) {
                Some(&p) if p != PINCH && p != s && mated(p, &seen) => b0 = p,
                _ => break,
            }
        }
        let mut run = vec![b0];
        seen.insert(b0);
        for _ in 0..nb {
            let w = next[run.last().expect("non-empty")];
            if !mated(w, &seen) {
                // the run's last edge may end on an unmated or pinched vertex
                if w != PINCH && !seen.contains(&w) && mate.get(&w).is_some_and(|m| pass_v[m] == q) {
                    run.push(w);
                }
                break;
            }
            run.push(w);
            seen.insert(w);
        }
        if run.len() < 2 {
            continue;
        }
        let pass = tris[dir[&(run[0], run[1])] as usize].1;
        match ladder(pts, &run, &mate, &next, &dir, tris, gap) {
            Some(strip) => {
                st.zipped_seams += 1;
                st.zip_triangles += strip.len();
                for t in strip {
                    for e in 0..3 {
                        dir.insert((t[e], t[(e + 1) % 3]), tris.len() as u32);
                    }
                    tris.push((t, pass));
                }
            }
            None => st.open_seams += 1,
        }
    }
}

/// The strip between the later pass's boundary run `b` (in boundary order) and the
/// earlier pass's boundary walked from mate(b_last) toward mate(b_first), as far as the
/// last vertex that is some b's mate. Triangles that would fold, exceed the gap or reuse
/// a directed edge are left out (any subset of the strip keeps every directed edge
/// unique); `None` when the walk finds no chain.
fn ladder(
    pts: &[[f64; 3]],
    b: &[u32],
    mate: &FxHashMap<u32, u32>,
    next: &FxHashMap<u32, u32>,
    dir: &FxHashMap<(u32, u32), u32>,
    tris: &[([u32; 3], u32)],
    gap: f64,
) -> Option<Vec<[u32; 3]>> {
    let mates: FxHashSet<u32> = b.iter().map(|v| mate[v]).collect();
    let (a_s, a_e) = (mate[b.last()?], mate[&b[0]]);
    let mut a = vec![a_s];
    let mut last = 0;
    for _ in 0..2 * b.len() + 8 {
        let v = *a.last()?;
        if v == a_e {
            break;
        }
        match next.get(&v) {
            Some(&w) if w != PINCH && !a.contains(&w) => {
                a.push(w);
                if mates.contains(&w) {
                    last = a.len() - 1;
                }
            }
            _ => break,
        }
    }
    a.truncate(last + 1);
    let bp: Vec<u32> = b.iter().rev().copied().collect();
    let p = |i: u32| Vector3::from(pts[i as usize]);
    let (n, m) = (a.len() - 1, bp.len() - 1);
    let (mut i, mut j) = (0, 0);
    let mut strip = vec![];
    let gap2 = gap * gap;
    while i < n || j < m {
        let adv_a = if i == n {
            false
        } else if j == m {
            true
        } else {
            (p(a[i + 1]) - p(bp[j])).norm_squared() <= (p(a[i]) - p(bp[j + 1])).norm_squared()
        };
        // the new triangle, and the boundary triangle it continues
        let (t, owner) = if adv_a {
            i += 1;
            ([a[i], a[i - 1], bp[j]], dir.get(&(a[i - 1], a[i])))
        } else {
            j += 1;
            ([bp[j - 1], bp[j], a[i]], dir.get(&(bp[j], bp[j - 1])))
        };
        let Some(&owner) = owner else { continue };
        let nt = normal(pts, t);
        let no = normal(pts, tris[owner as usize].0);
        let fits = (0..3).all(|e| {
            let (x, y) = (t[e], t[(e + 1) % 3]);
            (p(x) - p(y)).norm_squared() <= gap2 && !dir.contains_key(&(x, y))
        });
        if fits && nt.norm() > 1e-12 * gap2 && nt.dot(&no) > 0.0 {
            strip.push(t);
        }
    }
    (!strip.is_empty()).then_some(strip)
}
