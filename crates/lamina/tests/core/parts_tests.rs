//! The geodesic integral μ and the Reeb-graph parts on analytic shapes (the parts of the
//! built-in objects from noisy scans — issue 7's check — are not met yet; see
//! docs/parts.md).

use crate::common;
use lamina::parts::{segment_parts, PartOptions};
use lamina::sim::shapes::revolve;
use nalgebra::{Rotation3, Vector3};

#[test]
fn mu_is_pose_invariant_low_in_the_middle_high_at_the_ends() {
    // a capsule along z, one surface of revolution: 20 cm between the caps' centres, 2 cm radius
    let (r, h) = (0.02, 0.1);
    let mut profile = vec![];
    for i in 0..=12 {
        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_2 * i as f64 / 12.0;
        profile.push((r * a.cos(), -h + r * a.sin()));
    }
    for i in 1..40 {
        profile.push((r, -h + 2.0 * h * i as f64 / 40.0));
    }
    for i in 0..=12 {
        let a = std::f64::consts::FRAC_PI_2 * i as f64 / 12.0;
        profile.push((r * a.cos(), h + r * a.sin()));
    }
    let m = revolve(&profile, 48);
    let p = segment_parts(&m, &PartOptions::default()).expect("parts");
    assert_eq!(p.mu.len(), m.vertices.len());
    assert!(p.mu.iter().all(|&x| (0.0..=1.0).contains(&x)));
    // μ grows with |x|: correlation of μ with |x| above 0.95
    let xs: Vec<f64> = m.vertices.iter().map(|v| v[2].abs()).collect();
    let n = xs.len() as f64;
    let (mx, mm) = (xs.iter().sum::<f64>() / n, p.mu.iter().sum::<f64>() / n);
    let cov: f64 = xs.iter().zip(&p.mu).map(|(a, b)| (a - mx) * (b - mm)).sum();
    let (vx, vm): (f64, f64) = (
        xs.iter().map(|a| (a - mx).powi(2)).sum(),
        p.mu.iter().map(|b| (b - mm).powi(2)).sum(),
    );
    let r = cov / (vx * vm).sqrt();
    assert!(r > 0.95, "corr {r}");
    // the same under a rigid motion
    let rot = Rotation3::from_euler_angles(0.4, -1.0, 2.2);
    let moved = lamina::geom::TriMesh {
        vertices: m
            .vertices
            .iter()
            .map(|v| (rot * Vector3::from(*v) + Vector3::new(0.3, 0.9, 0.1)).into())
            .collect(),
        triangles: m.triangles.clone(),
    };
    let q = segment_parts(&moved, &PartOptions::default()).expect("parts");
    let dmax = p.mu.iter().zip(&q.mu).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // (rounding in the rotated edge lengths can pick other farthest points among ties:
    // μ agrees to a few thousandths, not to the bit)
    assert!(dmax < 0.02, "μ changed by {dmax}");
    assert_eq!(p.parts, q.parts);
    // a capsule has no branches: the Reeb graph is a path and μ's bands split it into
    // the middle and the two ends at most
    assert!((1..=3).contains(&p.parts), "{} parts", p.parts);
    // every face has a part; the arcs join adjacent bands or the same band
    assert!(p.face_part.iter().all(|&x| (x as usize) < p.parts));
    assert!(p
        .arcs
        .iter()
        .all(|&(a, b)| p.nodes[b as usize].band >= p.nodes[a as usize].band));
    assert!(segment_parts(&lamina::geom::TriMesh::default(), &PartOptions::default()).is_err());
}

#[test]
fn a_snowman_splits_at_its_neck() {
    // a surface of revolution: a 5 cm bulb (z 0–10 cm), a neck of 1 cm radius at
    // z = 10 cm, a 3 cm bulb above (z 10–16 cm); μ's minimum lies in the big bulb, so
    // the graph alone would cut there: the boundary must come from the neck
    let mut profile = vec![(0.0, 0.0)];
    let n = 120;
    for i in 1..n {
        let z = 0.16 * i as f64 / n as f64;
        let r = if z <= 0.1 {
            (0.05 * (std::f64::consts::PI * z / 0.1).sin()).max(0.01)
        } else {
            (0.03 * (std::f64::consts::PI * (z - 0.1) / 0.06).sin()).max(0.01)
        };
        profile.push((r, z));
    }
    profile.push((0.0, 0.16));
    let m = revolve(&profile, 64);
    let p = segment_parts(&m, &PartOptions::default()).expect("parts");
    assert_eq!(p.parts, 2, "bulbs: {} parts", p.parts);
    // the boundary: vertices of faces in both parts, within one band of μ (16 bands over
    // the height's 16 cm: 1 cm) of the neck
    let mut part_of: Vec<Vec<u32>> = vec![vec![]; m.vertices.len()];
    for (f, t) in m.triangles.iter().enumerate() {
        for &v in t {
            part_of[v as usize].push(p.face_part[f]);
        }
    }
    let zs: Vec<f64> = (0..m.vertices.len())
        .filter(|&v| part_of[v].iter().any(|&q| q != part_of[v][0]))
        .map(|v| m.vertices[v][2])
        .collect();
    assert!(!zs.is_empty());
    let mean = zs.iter().sum::<f64>() / zs.len() as f64;
    assert!((mean - 0.1).abs() < 0.01, "boundary at z = {mean}");
}

/// The edge graph's Dijkstra distances from `src` (what μ used before fast marching).
fn edge_dijkstra(m: &lamina::geom::TriMesh, src: u32) -> Vec<f64> {
    let n = m.vertices.len();
    let mut adj: Vec<Vec<(usize, f64)>> = vec![vec![]; n];
    for t in &m.triangles {
        for e in 0..3 {
            let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
            let l = (Vector3::from(m.vertices[a]) - Vector3::from(m.vertices[b])).norm();
            adj[a].push((b, l));
            adj[b].push((a, l));
        }
    }
    // O(V²) selection: no heap to get wrong
    let mut d = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    d[src as usize] = 0.0;
    for _ in 0..n {
        let v = (0..n)
            .filter(|&v| !done[v])
            .min_by(|&a, &b| d[a].total_cmp(&d[b]))
            .expect("a vertex left");
        done[v] = true;
        for &(w, l) in &adj[v] {
            d[w] = d[w].min(d[v] + l);
        }
    }
    d
}

/// A flat 1 m square, `k` × `k` cells, interior vertices jittered by up to 30 % of a
/// cell, diagonals alternating by a hash: the Euclidean distance is the geodesic.
fn jittered_plane(k: usize) -> lamina::geom::TriMesh {
    let h = 1.0 / k as f64;
    let mut v = vec![];
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for j in 0..=k {
        for i in 0..=k {
            let inner = i > 0 && j > 0 && i < k && j < k;
            let (dx, dy) = if inner {
                (0.6 * h * rnd(), 0.6 * h * rnd())
            } else {
                (0.0, 0.0)
            };
            v.push([i as f64 * h + dx, j as f64 * h + dy, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (k + 1) + i) as u32;
    let mut t = vec![];
    for j in 0..k {
        for i in 0..k {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i * 7 + j * 13) % 3 == 0 {
                t.extend([[a, b, c], [a, c, d]]);
            } else {
                t.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    lamina::geom::TriMesh::new(v, t).expect("plane")
}

/// Errors of distances `d` from vertex `src` of a flat mesh against the straight line,
/// beyond `near`: (worst, mean) relative.
fn plane_errors(m: &lamina::geom::TriMesh, src: u32, d: &[f64], near: f64) -> (f64, f64) {
    let s = Vector3::from(m.vertices[src as usize]);
    let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0.0);
    for (i, p) in m.vertices.iter().enumerate() {
        let truth = (Vector3::from(*p) - s).norm();
        if truth >= near {
            let e = (d[i] - truth).abs() / truth;
            worst = worst.max(e);
            sum += e;
            n += 1.0;
        }
    }
    (worst, sum / n)
}

#[test]
fn geodesics_cross_the_faces_on_a_plane_and_a_sphere() {
    use lamina::parts::geodesic_distances;
    // the plane from its centre vertex, beyond two cells: the edge graph's paths zig-zag
    // (over 10 % off somewhere, 7 % on average); the march alone is within 10 % at worst
    // and 1 % on average, refined within 1 % and 0.2 %; neither ever above the edges
    let k = 30;
    let m = jittered_plane(k);
    let src = ((k / 2) * (k + 1) + k / 2) as u32;
    let near = 2.0 / k as f64;
    let ed = edge_dijkstra(&m, src);
    let march = geodesic_distances(&m, src, false).expect("geodesics");
    let refined = geodesic_distances(&m, src, true).expect("geodesics");
    for i in 0..ed.len() {
        assert!(
            march[i] <= ed[i] + 1e-12 && refined[i] <= march[i] + 1e-12,
            "order broken at {i}"
        );
    }
    let (ew, em) = plane_errors(&m, src, &ed, near);
    let (mw, mm) = plane_errors(&m, src, &march, near);
    let (rw, rm) = plane_errors(&m, src, &refined, near);
    assert!(ew > 0.1 && em > 0.05, "edges: worst {ew}, mean {em}");
    assert!(mw < 0.1 && mm < 0.01, "march: worst {mw}, mean {mm}");
    assert!(rw < 0.01 && rm < 0.002, "refined: worst {rw}, mean {rm}");
    // a unit sphere from a vertex: great-circle distances, refined within 2 % beyond a
    // tenth of a radian (the chords of the mesh make every path a little short or long)
    let m = common::sphere(1.0, 5);
    let fm = geodesic_distances(&m, 0, true).expect("geodesics");
    let s = Vector3::from(m.vertices[0]);
    let mut worst = 0.0f64;
    for (i, p) in m.vertices.iter().enumerate() {
        let truth = Vector3::from(*p).dot(&s).clamp(-1.0, 1.0).acos();
        if truth > 0.1 {
            worst = worst.max((fm[i] - truth).abs() / truth);
        }
    }
    assert!(worst < 0.02, "sphere: {worst}");
    assert!(geodesic_distances(&m, m.vertices.len() as u32, true).is_err());
}

#[test]
fn mu_is_nearly_constant_on_a_sphere_and_one_part() {
    // Hilaga's normalisation (μ − min) / max: on a sphere every base sees the same
    // distances, μ's spread is the mesh's ripple, and the sphere is one part
    let m = common::sphere(0.05, 4);
    let p = segment_parts(&m, &PartOptions::default()).expect("parts");
    let spread = p.mu.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!(spread < 0.03, "μ spread {spread} on a sphere");
    assert_eq!(p.parts, 1);
}

/// A capsule along z: caps of radius r, centres at ±h; `ring` segments around, `rows`
/// along the cylinder.
fn capsule(r: f64, h: f64, ring: usize, rows: usize) -> lamina::geom::TriMesh {
    let caps = (rows / 3).max(4);
    let mut profile = vec![];
    for i in 0..=caps {
        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_2 * i as f64 / caps as f64;
        profile.push((r * a.cos(), -h + r * a.sin()));
    }
    for i in 1..rows {
        profile.push((r, -h + 2.0 * h * i as f64 / rows as f64));
    }
    for i in 0..=caps {
        let a = std::f64::consts::FRAC_PI_2 * i as f64 / caps as f64;
        profile.push((r * a.cos(), h + r * a.sin()));
    }
    revolve(&profile, ring)
}

/// μ's mean per slab of |z| (16 slabs over 12 cm) on a mesh along z.
fn mu_profile(m: &lamina::geom::TriMesh) -> Vec<f64> {
    let p = segment_parts(m, &PartOptions::default()).expect("parts");
    let (mut sum, mut n) = (vec![0.0; 16], vec![0.0; 16]);
    for (v, x) in m.vertices.iter().zip(&p.mu) {
        let k = ((v[2].abs() / 0.12 * 16.0) as usize).min(15);
        sum[k] += x;
        n[k] += 1.0;
    }
    sum.iter().zip(&n).map(|(s, c)| s / c).collect()
}

#[test]
fn mu_on_a_capsule_shrugs_off_noise() {
    // every vertex moved by up to ±1 mm along each axis (a twentieth of the radius, the
    // LMS400's noise at a metre several times over): μ(z) within 0.03 of the clean one
    let clean = capsule(0.02, 0.1, 48, 60);
    let mut rng = common::Rng(0x5eed);
    let mut noisy = clean.clone();
    for v in &mut noisy.vertices {
        for c in v.iter_mut() {
            *c += rng.uniform(-0.001, 0.001);
        }
    }
    let (a, b) = (mu_profile(&clean), mu_profile(&noisy));
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 0.03, "noise changed μ by {worst}: {a:?} / {b:?}");
}

#[test]
fn mu_on_a_capsule_grows_from_the_middle_and_ignores_the_resolution() {
    // along the capsule μ grows monotonically with |z| (ring means over 16 slabs per
    // half), and a mesh with about seven times the faces gives the same μ(z) within 0.02
    let coarse = mu_profile(&capsule(0.02, 0.1, 24, 30));
    let fine = mu_profile(&capsule(0.02, 0.1, 64, 80));
    for w in coarse.windows(2).chain(fine.windows(2)) {
        assert!(w[1] > w[0], "μ not growing along the capsule: {coarse:?} / {fine:?}");
    }
    let worst = coarse.iter().zip(&fine).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 0.02, "resolution changed μ by {worst}: {coarse:?} / {fine:?}");
}
