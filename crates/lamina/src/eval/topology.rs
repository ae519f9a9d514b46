//! The combinatorial health of a triangle mesh: what a robot's collision checker and a
//! grasp planner need (closed, manifold, consistently oriented, not self-intersecting).
//!
//! Self-intersections: pairs of triangles that share no vertex and intersect, found with
//! a uniform grid over their boxes (each pair tested once) and decided by Shewchuk's
//! exact orient3d/orient2d signs (`robust`); the position of the two intersection
//! intervals along the planes' common line is compared in floating point. Pairs that
//! share a vertex or an edge are not tested.

use crate::geom::vec3::{cross, dot, sub};
use crate::geom::{TriMesh, UnionFind};
use rustc_hash::{FxHashMap, FxHashSet};

/// Counts and flags; `genus` is given when the mesh is edge-manifold and oriented.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Vertices used by a triangle.
    pub vertices: usize,
    pub faces: usize,
    pub edges: usize,
    /// Triangles with a repeated vertex index (left out of everything else).
    pub degenerate_faces: usize,
    /// Connected components (through shared edges or vertices).
    pub components: usize,
    pub boundary_edges: usize,
    pub boundary_loops: usize,
    /// Edges of more than two triangles.
    pub non_manifold_edges: usize,
    /// Vertices whose triangles do not form one fan.
    pub non_manifold_vertices: usize,
    pub edge_manifold: bool,
    pub vertex_manifold: bool,
    /// Every edge shared by exactly two triangles, every vertex manifold.
    pub watertight: bool,
    /// Every edge of two triangles is traversed once each way.
    pub oriented: bool,
    pub self_intersections: usize,
    pub genus: Option<i64>,
    pub euler_characteristic: i64,
}

/// The mesh's topology (indices are assumed valid: `TriMesh::validate`).
pub fn topology(m: &TriMesh) -> Topology {
    let nv = m.vertices.len();
    let faces: Vec<[u32; 3]> = m
        .triangles
        .iter()
        .copied()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    let degenerate = m.triangles.len() - faces.len();
    // edges: (min, max) → (triangles, +1 per a→b with a < b, −1 otherwise)
    let mut edges: FxHashMap<(u32, u32), (u32, i32)> = FxHashMap::default();
    for t in &faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            e.0 += 1;
            e.1 += if a < b { 1 } else { -1 };
        }
    }
    let mut used = vec![false; nv];
    let mut dsu = UnionFind::new(nv);
    for t in &faces {
        for &v in t {
            used[v as usize] = true;
        }
        dsu.union_min(t[0], t[1]);
        dsu.union_min(t[1], t[2]);
    }
    let n_used = used.iter().filter(|&&u| u).count();
    let components = (0..nv as u32).filter(|&v| used[v as usize] && dsu.find(v) == v).count();
    let boundary: Vec<(u32, u32)> = edges.iter().filter(|(_, e)| e.0 == 1).map(|(k, _)| *k).collect();
    let non_manifold_edges = edges.values().filter(|e| e.0 > 2).count();
    let oriented = edges.values().all(|e| e.0 <= 2 && (e.0 != 2 || e.1 == 0));
    let mut bdsu = UnionFind::new(nv);
    let mut on_boundary = FxHashSet::default();
    for &(a, b) in &boundary {
        bdsu.union_min(a, b);
        on_boundary.insert(a);
        on_boundary.insert(b);
    }
    let boundary_loops = on_boundary.iter().filter(|&&v| bdsu.find(v) == v).count();
    // vertex fans: the triangles around v, joined through the edges (v, x) they share
    let mut around: Vec<Vec<(u32, u32)>> = vec![vec![]; nv];
    for t in &faces {
        for k in 0..3 {
            around[t[k] as usize].push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    let mut non_manifold_vertices = 0;
    for list in &around {
        if list.len() <= 1 {
            continue;
        }
        let mut d = UnionFind::new(list.len());
        let mut first: FxHashMap<u32, u32> = FxHashMap::default();
        for (i, &(a, b)) in list.iter().enumerate() {
            for x in [a, b] {
                match first.get(&x) {
                    Some(&j) => {
                        d.union_min(i as u32, j);
                    }
                    None => {
                        first.insert(x, i as u32);
                    }
                }
            }
        }
        if (0..list.len() as u32).filter(|&i| d.find(i) == i).count() > 1 {
            non_manifold_vertices += 1;
        }
    }
    let chi = n_used as i64 - edges.len() as i64 + faces.len() as i64;
    let edge_manifold = non_manifold_edges == 0;
    let genus = (edge_manifold && oriented && non_manifold_vertices == 0).then(|| {
        // χ = Σ (2 − 2g_i − b_i) over components
        (2 * components as i64 - boundary_loops as i64 - chi) / 2
    });
    Topology {
        vertices: n_used,
        faces: faces.len(),
        edges: edges.len(),
        degenerate_faces: degenerate,
        components,
        boundary_edges: boundary.len(),
        boundary_loops,
        non_manifold_edges,
        non_manifold_vertices,
        edge_manifold,
        vertex_manifold: non_manifold_vertices == 0,
        watertight: boundary.is_empty() && edge_manifold && non_manifold_vertices == 0 && !faces.is_empty(),
        oriented,
        self_intersections: self_intersections(&m.vertices, &faces),
        genus,
        euler_characteristic: chi,
    }
}

fn cp(p: &[f64; 3]) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Pairs of vertex-disjoint triangles that intersect.
fn self_intersections(v: &[[f64; 3]], faces: &[[u32; 3]]) -> usize {
    if faces.len() < 2 {
        return 0;
    }
    let boxes: Vec<([f64; 3], [f64; 3])> = faces
        .iter()
        .map(|t| {
            let mut lo = v[t[0] as usize];
            let mut hi = lo;
            for &i in &t[1..] {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[i as usize][k]);
                    hi[k] = hi[k].max(v[i as usize][k]);
                }
            }
            (lo, hi)
        })
        .collect();
    // cell: twice the mean box extent
    let mean: f64 = boxes
        .iter()
        .map(|(l, h)| (0..3).map(|k| h[k] - l[k]).fold(0.0, f64::max))
        .sum::<f64>()
        / faces.len() as f64;
    let cell = (2.0 * mean).max(1e-12);
    let key = |x: f64| (x / cell).floor() as i64;
    let mut grid: FxHashMap<[i64; 3], Vec<u32>> = FxHashMap::default();
    for (i, (lo, hi)) in boxes.iter().enumerate() {
        for x in key(lo[0])..=key(hi[0]) {
            for y in key(lo[1])..=key(hi[1]) {
                for z in key(lo[2])..=key(hi[2]) {
                    grid.entry([x, y, z]).or_default().push(i as u32);
                }
            }
        }
    }
    let mut count = 0;
    for (ck, list) in &grid {
        for (ia, &a) in list.iter().enumerate() {
            for &b in &list[ia + 1..] {
                let (ta, tb) = (&faces[a as usize], &faces[b as usize]);
                if ta.iter().any(|x| tb.contains(x)) {
                    continue;
                }
                let (la, ha) = boxes[a as usize];
                let (lb, hb) = boxes[b as usize];
                if (0..3).any(|k| la[k] > hb[k] || lb[k] > ha[k]) {
                    continue;
                }
                // count the pair only in the cell holding the low corner of the overlap
                let low = [la[0].max(lb[0]), la[1].max(lb[1]), la[2].max(lb[2])];
                if [key(low[0]), key(low[1]), key(low[2])] != *ck {
                    continue;
                }
                let pa = [v[ta[0] as usize], v[ta[1] as usize], v[ta[2] as usize]];
                let pb = [v[tb[0] as usize], v[tb[1] as usize], v[tb[2] as usize]];
                if tri_tri(&pa, &pb) {
                    count += 1;
                }
            }
        }
    }
    count
}

/// Whether two triangles intersect (touching counts).
pub(crate) fn tri_tri(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> bool {
    let o = |p: &[[f64; 3]; 3], q: &[f64; 3]| sign(robust::orient3d(cp(&p[0]), cp(&p[1]), cp(&p[2]), cp(q)));
    let sb = [o(a, &b[0]), o(a, &b[1]), o(a, &b[2])];
    if sb.iter().all(|&s| s > 0) || sb.iter().all(|&s| s < 0) {
        return false;
    }
    let sa = [o(b, &a[0]), o(b, &a[1]), o(b, &a[2])];
    if sa.iter().all(|&s| s > 0) || sa.iter().all(|&s| s < 0) {
        return false;
    }
    if sb.iter().all(|&s| s == 0) {
        return coplanar(a, b);
    }
    // both triangles cross the other's plane: compare their intervals on the common line
    let na = normal(a);
    let nb = normal(b);
    let dir = cross(&na, &nb);
    let ia = interval(a, &sa, &b[0], &nb, &dir);
    let ib = interval(b, &sb, &a[0], &na, &dir);
    ia.0 <= ib.1 && ib.0 <= ia.1
}

fn normal(t: &[[f64; 3]; 3]) -> [f64; 3] {
    cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]))
}

/// The interval along `dir` where triangle `t` (its vertices' signs `s` w.r.t. the other
/// plane through `o` with normal `n`) meets that plane.
fn interval(t: &[[f64; 3]; 3], s: &[i8; 3], o: &[f64; 3], n: &[f64; 3], dir: &[f64; 3]) -> (f64, f64) {
    let dist = |p: &[f64; 3]| dot(n, &sub(p, o));
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut add = |p: [f64; 3]| {
        let x = dot(dir, &p);
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for k in 0..3 {
        if s[k] == 0 {
            add(t[k]);
        }
        let (i, j) = (k, (k + 1) % 3);
        if s[i] * s[j] < 0 {
            let (di, dj) = (dist(&t[i]), dist(&t[j]));
            let u = di / (di - dj);
            add([
                t[i][0] + u * (t[j][0] - t[i][0]),
                t[i][1] + u * (t[j][1] - t[i][1]),
                t[i][2] + u * (t[j][2] - t[i][2]),
            ]);
        }
    }
    (lo, hi)
}

/// Coplanar triangles: projected on the plane of the normal's largest axis, they meet if
/// an edge of one crosses an edge of the other or a vertex of one is inside the other.
fn coplanar(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> bool {
    let n = normal(a);
    let ax = (0..3).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap_or(2);
    let (u, w) = ((ax + 1) % 3, (ax + 2) % 3);
    let p = |q: &[f64; 3]| robust::Coord { x: q[u], y: q[w] };
    let o2 = |a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]| sign(robust::orient2d(p(a), p(b), p(c)));
    let seg = |a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]| {
        let (d1, d2, d3, d4) = (o2(a, b, c), o2(a, b, d), o2(c, d, a), o2(c, d, b));
        d1 * d2 <= 0 && d3 * d4 <= 0 && !(d1 == 0 && d2 == 0 && d3 == 0 && d4 == 0)
            || (d1 == 0 && d2 == 0 && {
                // collinear: overlapping extents
                let (k, l) = if (a[u] - b[u]).abs() > (a[w] - b[w]).abs() {
                    (u, u)
                } else {
                    (w, w)
                };
                a[k].min(b[k]) <= c[l].max(d[l]) && c[l].min(d[l]) <= a[k].max(b[k])
            })
    };
    for i in 0..3 {
        for j in 0..3 {
            if seg(&a[i], &a[(i + 1) % 3], &b[j], &b[(j + 1) % 3]) {
                return true;
            }
        }
    }
    let inside = |t: &[[f64; 3]; 3], q: &[f64; 3]| {
        let s = [o2(&t[0], &t[1], q), o2(&t[1], &t[2], q), o2(&t[2], &t[0], q)];
        s.iter().all(|&x| x >= 0) || s.iter().all(|&x| x <= 0)
    };
    inside(a, &b[0]) || inside(b, &a[0])
}
