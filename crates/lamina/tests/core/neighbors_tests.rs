//! The kd-tree against brute force (seeded fuzzing, ties within 1e-12 m² counted equal).

use crate::common::Rng;
use lamina::neighbors::{dist_squared, knn_all, KdTree, NeighborSearch};

fn brute(points: &[[f64; 3]], q: &[f64; 3]) -> Vec<f64> {
    let mut d: Vec<f64> = points
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .map(|p| dist_squared(p, q))
        .collect();
    d.sort_by(f64::total_cmp);
    d
}

fn clouds() -> Vec<Vec<[f64; 3]>> {
    let mut g = Rng(99);
    let uniform: Vec<[f64; 3]> = (0..3000)
        .map(|_| [g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0)])
        .collect();
    // a scanned plane: a grid with duplicates and one coordinate constant
    let mut plane = vec![];
    for i in 0..60 {
        for j in 0..40 {
            plane.push([i as f64 * 0.01, j as f64 * 0.01, 0.0]);
            if (i + j) % 7 == 0 {
                plane.push([i as f64 * 0.01, j as f64 * 0.01, 0.0]);
            }
        }
    }
    let mut with_nan = uniform[..500].to_vec();
    with_nan[3] = [f64::NAN, 0.0, 0.0];
    with_nan[77] = [0.0, f64::INFINITY, 0.0];
    let same = vec![[0.5, 0.5, 0.5]; 100];
    vec![uniform, plane, with_nan, same, vec![[1.0, 2.0, 3.0]]]
}

#[test]
fn kdtree_knn_and_radius_equal_brute_force() {
    let mut g = Rng(5);
    for pts in clouds() {
        let kd = KdTree::build(&pts);
        let mut out = vec![];
        for t in 0..300 {
            let q = if t % 2 == 0 {
                pts[(g.next_u64() as usize) % pts.len()]
            } else {
                [g.uniform(-1.2, 1.2), g.uniform(-1.2, 1.2), g.uniform(-1.2, 1.2)]
            };
            if !q.iter().all(|v| v.is_finite()) {
                continue;
            }
            let want = brute(&pts, &q);
            for k in [1, 5, 10, 33, 5000] {
                kd.knn(&q, k, &mut out);
                assert_eq!(out.len(), k.min(want.len()));
                for (j, nb) in out.iter().enumerate() {
                    assert!((nb.dist_squared - want[j]).abs() <= 1e-12, "k {k} rank {j}");
                    assert!((dist_squared(&pts[nb.index as usize], &q) - nb.dist_squared).abs() <= 1e-15);
                }
            }
            for r in [0.0, 0.01, 0.1, 0.5] {
                kd.within_unsorted(&q, r, &mut out);
                assert_eq!(out.len(), want.iter().filter(|&&d| d <= r * r).count(), "r {r}");
                let mut ids: Vec<u32> = out.iter().map(|n| n.index).collect();
                ids.sort_unstable();
                ids.dedup();
                assert_eq!(ids.len(), out.len(), "no point twice");
            }
        }
        // the batched query equals the single one
        let (idx, d2) = knn_all(&kd, &pts, 4);
        let (idx9, d9) = knn_all(&kd, &pts, 9);
        for (i, p) in pts.iter().enumerate() {
            if p.iter().all(|v| v.is_finite()) {
                let want = brute(&pts, p);
                for j in 0..9.min(want.len()) {
                    assert!(
                        (d9[i * 9 + j] - want[j]).abs() <= 1e-12,
                        "batched rank {j} of point {i}"
                    );
                    assert_eq!(dist_squared(&pts[idx9[i * 9 + j] as usize], p), d9[i * 9 + j]);
                }
            }
        }
        for (i, p) in pts.iter().enumerate().step_by(37) {
            if !p.iter().all(|v| v.is_finite()) {
                assert!(idx[i * 4..i * 4 + 4].iter().all(|&x| x == u32::MAX));
                continue;
            }
            kd.knn(p, 4, &mut out);
            // same distances; tied neighbours may come in another order, each at its distance
            for j in 0..out.len() {
                assert_eq!(d2[i * 4 + j], out[j].dist_squared);
                assert_eq!(dist_squared(&pts[idx[i * 4 + j] as usize], p), d2[i * 4 + j]);
            }
        }
    }
    let empty = KdTree::build(&[]);
    let mut out = vec![];
    empty.knn(&[0.0; 3], 3, &mut out);
    assert!(out.is_empty());
    empty.within_unsorted(&[0.0; 3], 1.0, &mut out);
    assert!(out.is_empty());
}
