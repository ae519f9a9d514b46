//! Mesh evaluation against analytic cases: a plane patch shifted along its normal (every
//! distance is the shift), concentric spheres, and meshes whose topology is known by
//! construction (sphere, torus, open patch, flipped face, non-manifold edge and vertex,
//! crossing triangles).

use crate::common::sphere;
use lamina::eval::{accuracy, topology, Truth};
use lamina::geom::TriMesh;

/// An n × n grid of squares (two triangles each) on z = z0, side `len`, normals +z.
fn patch(n: u32, len: f64, z0: f64) -> TriMesh {
    let mut v = vec![];
    for i in 0..=n {
        for j in 0..=n {
            v.push([len * i as f64 / n as f64, len * j as f64 / n as f64, z0]);
        }
    }
    let id = |i: u32, j: u32| i * (n + 1) + j;
    let mut t = vec![];
    for i in 0..n {
        for j in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(v, t).expect("patch")
}

fn torus(n: u32, m: u32) -> TriMesh {
    let mut v = vec![];
    for i in 0..n {
        for j in 0..m {
            let (a, b) = (
                std::f64::consts::TAU * i as f64 / n as f64,
                std::f64::consts::TAU * j as f64 / m as f64,
            );
            let r = 0.1 + 0.03 * b.cos();
            v.push([r * a.cos(), r * a.sin(), 0.03 * b.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut t = vec![];
    for i in 0..n {
        for j in 0..m {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(v, t).expect("torus")
}

#[test]
fn a_shifted_plane_is_the_shift_away_everywhere() {
    let a = patch(20, 0.2, 0.0);
    let s = 0.003;
    let b = patch(20, 0.2, s);
    let r = accuracy(&a, &Truth::Mesh(b.clone()), 20_000, 1, &[0.001, 0.002, 0.005]).expect("eval");
    for d in [r.accuracy, r.completeness, r.chamfer_l1, r.hausdorff] {
        assert!((d - s).abs() < 1e-12, "{d}");
    }
    let f: Vec<f64> = r.fscores.iter().map(|f| f.f).collect();
    assert_eq!(f, vec![0.0, 0.0, 1.0]);
    assert!((r.normal_consistency.expect("normals") - 1.0).abs() < 1e-12);
    assert!((r.diagonal - (0.2f64 * 0.2 * 2.0).sqrt()).abs() < 1e-12);
    // against itself: zero, F = 1
    let z = accuracy(&a, &Truth::Mesh(a.clone()), 5_000, 2, &[0.001]).expect("self");
    assert!(z.chamfer_l1 < 1e-12 && z.fscores[0].f == 1.0);
    // a point truth: the shifted grid's vertices (5 mm apart)
    let pts = Truth::Points {
        points: b.vertices.clone(),
        normals: None,
    };
    let p = accuracy(&a, &pts, 20_000, 3, &[0.005]).expect("points");
    assert!((p.completeness - s).abs() < 1e-12, "truth points project at the shift");
    let h = 0.01;
    assert!(p.accuracy >= s && p.accuracy <= (s * s + h * h / 2.0).sqrt());
    assert!(p.normal_consistency.is_none());
    assert_eq!(p.truth_samples, b.vertices.len());
}

#[test]
fn concentric_spheres_are_the_radius_difference_apart() {
    let a = sphere(0.1, 5);
    let b = sphere(0.105, 5);
    let r = accuracy(&a, &Truth::Mesh(b), 50_000, 4, &[0.002, 0.006]).expect("eval");
    // the tessellation's chord error at this level is < 0.2 mm
    assert!((r.chamfer_l1 - 0.005).abs() < 2e-4, "{}", r.chamfer_l1);
    assert!(r.hausdorff < 0.0055 && r.fscores[0].f == 0.0 && r.fscores[1].f == 1.0);
    assert!(r.normal_consistency.expect("n") > 0.99);
    // bad input
    assert!(accuracy(&a, &Truth::Mesh(a.clone()), 0, 0, &[0.001]).is_err());
    assert!(accuracy(&a, &Truth::Mesh(a.clone()), 10, 0, &[-1.0]).is_err());
    let empty = TriMesh::default();
    assert!(accuracy(&empty, &Truth::Mesh(a.clone()), 10, 0, &[0.001]).is_err());
    assert!(accuracy(
        &a,
        &Truth::Points {
            points: vec![[f64::NAN; 3]],
            normals: None
        },
        10,
        0,
        &[0.001]
    )
    .is_err());
}

#[test]
fn samples_follow_area() {
    // two triangles with areas 3 : 1
    let m = TriMesh::new(
        vec![
            [0., 0., 0.],
            [3., 0., 0.],
            [0., 1., 0.],
            [10., 0., 0.],
            [11., 0., 0.],
            [10., 1., 0.],
        ],
        vec![[0, 1, 2], [3, 4, 5]],
    )
    .expect("mesh");
    let (p, n) = m.sample_surface(100_000, 9).expect("sample");
    let big = p.iter().filter(|q| q[0] < 5.0).count() as f64 / p.len() as f64;
    assert!((big - 0.75).abs() < 0.01, "{big}");
    assert!(p.iter().all(|q| q[2] == 0.0 && q[0] >= 0.0 && q[1] >= 0.0));
    assert!(p
        .iter()
        .filter(|q| q[0] < 5.0)
        .all(|q| q[0] / 3.0 + q[1] <= 1.0 + 1e-12));
    assert!(n.iter().all(|v| *v == [0.0, 0.0, 1.0]));
}

#[test]
fn topology_of_known_meshes() {
    let s = topology(&sphere(0.1, 3));
    assert!(s.watertight && s.oriented && s.edge_manifold && s.vertex_manifold);
    assert_eq!(
        (s.components, s.boundary_loops, s.genus, s.euler_characteristic),
        (1, 0, Some(0), 2)
    );
    assert_eq!(s.self_intersections, 0);
    let t = topology(&torus(24, 12));
    assert!(t.watertight && t.oriented);
    assert_eq!((t.genus, t.euler_characteristic, t.self_intersections), (Some(1), 0, 0));
    let p = topology(&patch(4, 1.0, 0.0));
    assert!(!p.watertight && p.oriented && p.edge_manifold);
    assert_eq!((p.boundary_loops, p.boundary_edges, p.genus), (1, 16, Some(0)));
    // one flipped triangle
    let mut f = patch(4, 1.0, 0.0);
    f.triangles[5].swap(1, 2);
    let ft = topology(&f);
    assert!(!ft.oriented && ft.genus.is_none());
    // an edge of three triangles
    let fin = TriMesh::new(
        vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., -1., 0.], [0., 0., 1.]],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .expect("fin");
    let fi = topology(&fin);
    assert_eq!(fi.non_manifold_edges, 1);
    assert!(!fi.edge_manifold && !fi.watertight);
    // two tetrahedra touching at one vertex (a bow tie), and a degenerate face
    let tet = |o: [f64; 3], s: f64| -> Vec<[f64; 3]> {
        vec![
            o,
            [o[0] + s, o[1], o[2]],
            [o[0], o[1] + s, o[2]],
            [o[0], o[1], o[2] + s],
        ]
    };
    let mut v = tet([0.0; 3], 1.0);
    v.extend(tet([0.0; 3], -1.0)[1..].to_vec());
    let faces = vec![
        [0, 2, 1],
        [0, 1, 3],
        [0, 3, 2],
        [1, 2, 3],
        [0, 5, 4],
        [0, 4, 6],
        [0, 6, 5],
        [4, 5, 6],
        [1, 1, 2],
    ];
    let bt = topology(&TriMesh::new(v, faces).expect("bowtie"));
    assert_eq!(
        (bt.non_manifold_vertices, bt.components, bt.degenerate_faces),
        (1, 1, 1)
    );
    assert!(bt.edge_manifold && !bt.vertex_manifold && !bt.watertight);
    // two triangles crossing, two parallel, two touching coplanar
    let x = TriMesh::new(
        vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [0.2, 0.2, -0.5],
            [0.3, 0.2, 0.5],
            [0.2, 0.3, 0.5],
            [0., 0., 1.],
            [1., 0., 1.],
            [0., 1., 1.],
            [2., 0., 0.],
            [3., 0., 0.],
            [2., 1., 0.],
            [1.5, 0.5, 0.],
            [2.5, 0.2, 0.],
            [2.2, 0.8, 0.],
        ],
        vec![[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11], [12, 13, 14]],
    )
    .expect("crossing");
    assert_eq!(topology(&x).self_intersections, 2, "one crossing, one coplanar overlap");
}
