//! The geodesic integral μ and the Reeb-graph parts on analytic shapes (the parts of the
//! built-in objects from noisy scans — issue 7's check — are not met yet; see
//! docs/parts.md).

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
