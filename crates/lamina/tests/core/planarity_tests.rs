//! The left-right planarity test: the classic non-planar graphs are refused; planar
//! graphs (grids, wheels, Delaunay triangulations, forests, disconnected unions) get a
//! rotation system whose faces satisfy Euler's formula V − E + F = 1 + C, with every
//! half-edge in exactly one face.

use crate::common::Rng;
use lamina::mesh::{planar_embedding, Delaunay};

fn complete(n: u32) -> Vec<(u32, u32)> {
    (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, b))).collect()
}

fn components(n: usize, edges: &[(u32, u32)]) -> usize {
    let mut p: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut a: usize) -> usize {
        while p[a] != a {
            p[a] = p[p[a]];
            a = p[a];
        }
        a
    }
    for &(a, b) in edges {
        let (x, y) = (find(&mut p, a as usize), find(&mut p, b as usize));
        p[x] = y;
    }
    (0..n).filter(|&v| find(&mut p, v) == v).count()
}

/// Euler's formula on the embedding's faces (isolated vertices carry no face walk: each
/// component with an edge contributes its faces; an isolated vertex adds one to C and
/// one face, the plane around it).
fn check_planar(n: usize, edges: &[(u32, u32)]) {
    let emb = planar_embedding(n, edges)
        .expect("no internal error")
        .unwrap_or_else(|| panic!("planar graph refused: {edges:?}"));
    let mut uniq: Vec<(u32, u32)> = edges
        .iter()
        .filter(|e| e.0 != e.1)
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    uniq.sort_unstable();
    uniq.dedup();
    let m = uniq.len();
    for (v, r) in emb.rotation.iter().enumerate() {
        let mut nb: Vec<u32> = uniq
            .iter()
            .filter_map(|&(a, b)| {
                if a as usize == v {
                    Some(b)
                } else if b as usize == v {
                    Some(a)
                } else {
                    None
                }
            })
            .collect();
        let mut got = r.clone();
        nb.sort_unstable();
        got.sort_unstable();
        assert_eq!(nb, got, "rotation of {v} lists its neighbours");
    }
    let faces = emb.faces();
    let half: usize = faces.iter().map(Vec::len).sum();
    assert_eq!(half, 2 * m, "every half-edge in one face");
    let isolated = emb.rotation.iter().filter(|r| r.is_empty()).count();
    let c = components(n, &uniq);
    // each component with edges: V_i − E_i + F_i = 2; all faces counted per component
    // (the outer face once per component), isolated vertices apart
    let with_edges = c - isolated;
    assert_eq!(
        (n - isolated) as i64 - m as i64 + faces.len() as i64,
        2 * with_edges as i64,
        "Euler's formula on {n} vertices, {m} edges, {} faces",
        faces.len()
    );
}

#[test]
fn non_planar_graphs_are_refused() {
    assert!(planar_embedding(5, &complete(5)).expect("ok").is_none(), "K5");
    let k33: Vec<(u32, u32)> = (0..3).flat_map(|a| (3..6).map(move |b| (a, b))).collect();
    assert!(planar_embedding(6, &k33).expect("ok").is_none(), "K3,3");
    // K3,3 with every edge subdivided (E ≤ 3V − 6, so the edge count cannot tell)
    let mut sub = vec![];
    let mut next = 6;
    for &(a, b) in &k33 {
        sub.push((a, next));
        sub.push((next, b));
        next += 1;
    }
    assert!(
        planar_embedding(next as usize, &sub).expect("ok").is_none(),
        "subdivided K3,3"
    );
    // the Petersen graph
    let mut pet = vec![];
    for i in 0..5u32 {
        pet.push((i, (i + 1) % 5));
        pet.push((5 + i, 5 + (i + 2) % 5));
        pet.push((i, 5 + i));
    }
    assert!(planar_embedding(10, &pet).expect("ok").is_none(), "Petersen");
    // a planar grid with one K3,3 hidden in it
    let mut g = grid(6, 6);
    g.extend(sub.iter().map(|&(a, b)| (a + 36, b + 36)));
    g.push((0, 36));
    assert!(
        planar_embedding(36 + next as usize, &g).expect("ok").is_none(),
        "grid + subdivided K3,3"
    );
}

fn grid(w: u32, h: u32) -> Vec<(u32, u32)> {
    let mut e = vec![];
    for y in 0..h {
        for x in 0..w {
            let v = y * w + x;
            if x + 1 < w {
                e.push((v, v + 1));
            }
            if y + 1 < h {
                e.push((v, v + w));
            }
        }
    }
    e
}

#[test]
fn planar_graphs_get_an_embedding_with_euler_faces() {
    check_planar(4, &complete(4));
    check_planar(25, &grid(5, 5));
    check_planar(1, &[]);
    check_planar(2, &[(0, 1)]);
    check_planar(7, &[(0, 1), (1, 2), (3, 4), (0, 0), (1, 0)]);
    // a wheel
    let mut wh: Vec<(u32, u32)> = (1..9).map(|i| (0, i)).collect();
    wh.extend((1..9).map(|i| (i, i % 8 + 1)));
    check_planar(9, &wh);
    // maximal planar: Delaunay triangulations of random points, with their hull
    let mut g = Rng(7);
    for round in 0..200 {
        let n = 4 + (g.next_u64() % 60) as usize;
        let pts: Vec<[f64; 2]> = (0..n).map(|_| [g.uniform(0.0, 1.0), g.uniform(0.0, 1.0)]).collect();
        let mut d = Delaunay::new([0.0, 0.0], [1.0, 1.0]).expect("bounds");
        for p in &pts {
            d.insert(*p).expect("insert");
        }
        let mut e = vec![];
        for t in d.triangles() {
            let t = t.map(|v| v - 3);
            e.extend([(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]);
        }
        // plus random chords of trees and a shuffled order
        if round % 3 == 0 {
            e.reverse();
        }
        check_planar(n, &e);
    }
    // a long path (deep recursion)
    let path: Vec<(u32, u32)> = (0..20_000u32).map(|i| (i, i + 1)).collect();
    check_planar(20_001, &path);
}
