//! The scan-grid mesher on simulated sweeps of analytic shapes: manifold, facing the
//! sensor, and on the true surface (within the noise when the noise is on).

use crate::common::sphere;
use lamina::eval::{accuracy, topology, Truth};
use lamina::frames::HandEye;
use lamina::geom::Cloud;
use lamina::geom::TriMesh;
use lamina::mesh::{scan_grid_mesh, ScanGridParams};
use lamina::scan::transform_log;
use lamina::sim::{simulate, thesis_sweep, NoiseModel, Scene, SceneObject, SimConfig, SweepParams};

fn scan(mesh: &TriMesh, passes: usize, noise: bool) -> Cloud {
    let scene = Scene {
        table: None,
        objects: vec![SceneObject {
            name: "shape".into(),
            mesh: mesh.clone(),
        }],
    };
    let traj = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            passes,
            spacing: 0.001,
            ..Default::default()
        },
    )
    .expect("sweep");
    let cfg = SimConfig {
        noise: noise.then(NoiseModel::lms400),
        ..Default::default()
    };
    let (log, _) = simulate(&scene, &traj, &cfg).expect("sim");
    transform_log(&log.ranges, log.rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf")
}

/// Whether every triangle's normal points away from `centre`.
fn all_outward(m: &TriMesh, centre: [f64; 3]) -> bool {
    m.triangles.iter().all(|tri| {
        let p: Vec<[f64; 3]> = tri.iter().map(|&i| m.vertices[i as usize]).collect();
        let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        (0..3)
            .map(|k| n[k] * ((p[0][k] + p[1][k] + p[2][k]) / 3.0 - centre[k]))
            .sum::<f64>()
            > 0.0
    })
}

fn placed(m: TriMesh, at: [f64; 3]) -> TriMesh {
    TriMesh {
        vertices: m
            .vertices
            .iter()
            .map(|v| [v[0] + at[0], v[1] + at[1], v[2] + at[2]])
            .collect(),
        triangles: m.triangles,
    }
}

#[test]
fn a_swept_sphere_meshes_manifold_outward_and_on_the_surface() {
    let centre = [0.0, 0.9, 0.06];
    let truth = placed(sphere(0.06, 5), centre);
    let cloud = scan(&truth, 1, false);
    let out = scan_grid_mesh(&cloud, &ScanGridParams::default()).expect("mesh");
    assert_eq!(out.passes, 1);
    let m = &out.mesh;
    assert!(m.triangles.len() > 1000, "{} triangles", m.triangles.len());
    let t = topology(m);
    assert!(t.edge_manifold && t.oriented, "{t:?}");
    assert_eq!(t.self_intersections, 0);
    // every triangle faces away from the centre (the sensor sees the outside)
    assert!(all_outward(m, centre));
    // vertices are exact readings; facets cut the sphere by their chord error only
    let a = accuracy(m, &Truth::Mesh(truth), 20_000, 1, &[0.001]).expect("eval");
    assert!(a.accuracy < 2e-4, "accuracy {}", a.accuracy);
    assert!(out.source.iter().all(|&i| (i as usize) < cloud.len()));
}

#[test]
fn noisy_and_multi_pass_sweeps() {
    let truth = placed(sphere(0.06, 5), [0.0, 0.9, 0.06]);
    let cloud = scan(&truth, 1, true);
    let out = scan_grid_mesh(&cloud, &ScanGridParams::default()).expect("mesh");
    let a = accuracy(&out.mesh, &Truth::Mesh(truth.clone()), 20_000, 2, &[0.005]).expect("eval");
    // LMS400 noise at ~1 m: σ ≈ 3–4 mm plus a per-scan bias of up to ±4 mm
    assert!(a.accuracy < 0.006, "accuracy {}", a.accuracy);
    let tn = topology(&out.mesh);
    assert!(
        tn.edge_manifold && tn.oriented,
        "noise folds must not flip the winding: {tn:?}"
    );
    // two passes: the second keeps only what the first did not cover (without
    // zippering: with it, the second pass's rim within `overlap` of the first goes too)
    let two = scan(&truth, 2, false);
    let m2 = scan_grid_mesh(
        &two,
        &ScanGridParams {
            zip: false,
            ..Default::default()
        },
    )
    .expect("mesh");
    assert_eq!(m2.passes, 2);
    assert!(m2.merge.rejected_overlap > 0 && m2.pass.contains(&1));
    let t = topology(&m2.mesh);
    assert!(t.edge_manifold && t.oriented);
    let a2 = accuracy(&m2.mesh, &Truth::Mesh(truth.clone()), 20_000, 3, &[0.001]).expect("eval");
    let one = scan_grid_mesh(&scan(&truth, 1, false), &ScanGridParams::default()).expect("mesh");
    let a1 = accuracy(&one.mesh, &Truth::Mesh(truth), 20_000, 3, &[0.001]).expect("eval");
    assert!(a2.accuracy < 2e-4, "{a2:?}");
    assert!(
        a2.completeness < a1.completeness,
        "the second pass adds surface: {} vs {}",
        a2.completeness,
        a1.completeness
    );
    // a cloud without its grid is refused, with the reason
    let bare = Cloud::from_points(cloud.points.clone());
    let e = scan_grid_mesh(&bare, &ScanGridParams::default()).expect_err("no grid");
    assert!(e.to_string().contains("scan, ray and viewpoint"));
}

fn signed_volume(m: &TriMesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum()
}

#[test]
fn watertight_closing_is_closed_outward_and_through_the_readings() {
    use lamina::mesh::{watertight_mesh, WatertightParams};
    let truth = placed(sphere(0.06, 5), [0.0, 0.9, 0.06]);
    for noise in [false, true] {
        let cloud = scan(&truth, 1, noise);
        let p = WatertightParams::default();
        let m = watertight_mesh(&cloud, &p).expect("closed");
        let t = topology(&m);
        assert!(
            t.watertight && t.oriented && t.edge_manifold && t.vertex_manifold,
            "noise {noise}: {t:?}"
        );
        // one closed body, noise or not (no bubble: nothing removed afterwards)
        assert_eq!(t.components, 1, "noise {noise}: {t:?}");
        // rays interpolated between readings ≈ 8 mm apart: without them (and without the
        // bridging of unseen gaps) the closing is a comb of per-ray pieces
        let bare = Cloud {
            scan: None,
            ray: None,
            ..cloud.clone()
        };
        let unbridged = WatertightParams { close_gaps: 0.0, ..p };
        let comb = watertight_mesh(&bare, &unbridged).expect("closed");
        assert!(topology(&comb).components > 1, "the comb without interpolated rays");
        assert!(signed_volume(&m) > 0.0, "normals point outside");
        // the closed surface passes through the readings (within a voxel, or the noise)
        let readings = Truth::Points {
            points: cloud.points.clone(),
            normals: None,
        };
        let a = accuracy(&m, &readings, 20_000, 5, &[0.005]).expect("eval");
        let bound = if noise { 0.004 } else { p.voxel };
        assert!(
            a.completeness < bound,
            "noise {noise}: readings are {} from the mesh",
            a.completeness
        );
    }
    // a floor cuts the closing at the table top
    let cloud = scan(&truth, 1, false);
    let cut = watertight_mesh(
        &cloud,
        &WatertightParams {
            floor: Some(0.03),
            ..Default::default()
        },
    )
    .expect("floor");
    assert!(cut.vertices.iter().all(|v| v[2] >= 0.03 - 0.0025 - 1e-9));
    assert!(topology(&cut).watertight);
    // refusals
    let bare = Cloud::from_points(cloud.points.clone());
    assert!(watertight_mesh(&bare, &WatertightParams::default()).is_err());
    assert!(
        watertight_mesh(
            &cloud,
            &WatertightParams {
                voxel: 1e-5,
                ..Default::default()
            }
        )
        .is_err(),
        "grid too large"
    );
    // a scan grid spanning 10⁹ m (the property tests' "huge" cloud): refused by the grid
    // bound before any ray is interpolated between its readings (it once tried to make
    // 10¹⁰ of them and ran out of memory)
    let n = 40;
    let huge = Cloud {
        points: (0..n)
            .map(|i| [1e9 * (i % 7) as f64, -1e9 * (i % 5) as f64, 1e9 * (i % 3) as f64])
            .collect(),
        viewpoints: Some((0..n).map(|i| [0.0, 0.0, 5.0 + 0.001 * i as f64]).collect()),
        scan: Some((0..n as u32).map(|i| i % 3).collect()),
        ray: Some((0..n as u32).map(|i| i / 3).collect()),
        ..Default::default()
    };
    let p = WatertightParams {
        voxel: 0.05,
        max_vertices: 2_000_000,
        ..Default::default()
    };
    let e = watertight_mesh(&huge, &p).expect_err("10⁹ m at 5 cm voxels");
    assert!(e.to_string().contains("exceeds 2000000 vertices"), "{e}");
}

#[test]
fn the_viewpoint_triangulation_is_manifold_oriented_and_on_the_surface() {
    use lamina::mesh::{viewpoint_mesh, ViewpointParams};
    let centre = [0.0, 0.9, 0.06];
    let truth = placed(sphere(0.06, 5), centre);
    for noise in [false, true] {
        let cloud = scan(&truth, 1, noise);
        let out = viewpoint_mesh(&cloud, &ViewpointParams::default()).expect("mesh");
        let m = &out.mesh;
        let t = topology(m);
        assert!(
            m.triangles.len() > 1000 && t.edge_manifold && t.oriented,
            "noise {noise}: {t:?}"
        );
        let a = accuracy(m, &Truth::Mesh(truth.clone()), 20_000, 1, &[0.001]).expect("eval");
        let bound = if noise { 0.006 } else { 5e-4 }; // chord error of triangles up to max_edge long
        assert!(a.accuracy < bound, "noise {noise}: accuracy {}", a.accuracy);
        // outward, as the scan-grid mesh
        let outward = all_outward(m, centre);
        assert!(outward || noise, "every triangle faces out on a noise-free sweep");
    }
    assert!(viewpoint_mesh(&Cloud::from_points(vec![[0.0; 3]]), &ViewpointParams::default()).is_err());
}

#[test]
fn every_mesher_on_plane_cylinder_and_box() {
    use lamina::mesh::{viewpoint_mesh, watertight_mesh, ViewpointParams, WatertightParams};
    use lamina::sim::shapes::{cuboid, revolve};
    // a 30 cm square plate (seen from above: a plane), a 4 cm × 12 cm cylinder, a box
    let plate = cuboid([-0.15, 0.75, 0.0], [0.15, 1.05, 0.005]);
    let cylinder = placed(
        revolve(&[(0.0, 0.0), (0.04, 0.0), (0.04, 0.12), (0.0, 0.12)], 64),
        [0.0, 0.9, 0.0],
    );
    let boxy = cuboid([-0.05, 0.86, 0.0], [0.05, 0.94, 0.06]);
    for (name, truth) in [("plane", plate), ("cylinder", cylinder), ("box", boxy)] {
        for noise in [false, true] {
            let cloud = scan(&truth, 1, noise);
            let sg = scan_grid_mesh(&cloud, &ScanGridParams::default())
                .expect("scan-grid")
                .mesh;
            let vt = viewpoint_mesh(&cloud, &ViewpointParams::default())
                .expect("viewpoint")
                .mesh;
            let wt = watertight_mesh(
                &cloud,
                &WatertightParams {
                    floor: Some(0.0),
                    ..Default::default()
                },
            )
            .expect("closed");
            for (mesher, m) in [("scan-grid", &sg), ("viewpoint", &vt), ("watertight", &wt)] {
                let t = topology(m);
                assert!(
                    t.faces > 100 && t.edge_manifold && t.oriented,
                    "{name} {mesher} noise {noise}: {t:?}"
                );
                if mesher == "watertight" {
                    assert!(t.watertight, "{name}: closed");
                    // the closing passes through the readings
                    let r = Truth::Points {
                        points: cloud.points.clone(),
                        normals: None,
                    };
                    let a = accuracy(m, &r, 10_000, 1, &[0.005]).expect("eval");
                    assert!(
                        a.completeness < if noise { 0.004 } else { 0.0025 },
                        "{name}: {}",
                        a.completeness
                    );
                } else {
                    // on the true surface: chord error without noise, within the noise with it
                    let a = accuracy(m, &Truth::Mesh(truth.clone()), 10_000, 1, &[0.005]).expect("eval");
                    let bound = if noise { 0.006 } else { 5e-4 };
                    assert!(
                        a.accuracy < bound,
                        "{name} {mesher} noise {noise}: accuracy {}",
                        a.accuracy
                    );
                }
            }
        }
    }
}

#[test]
fn the_proximity_mesher_on_a_swept_sphere() {
    use lamina::mesh::{proximity_mesh, ProximityParams};
    let centre = [0.0, 0.9, 0.06];
    let truth = placed(sphere(0.06, 5), centre);
    let cloud = scan(&truth, 1, false);
    let out = proximity_mesh(&cloud, &ProximityParams::default()).expect("mesh");
    let m = &out.mesh;
    let t = topology(m);
    assert!(
        out.sites > 50 && m.triangles.len() > 50,
        "{} sites, {} triangles",
        out.sites,
        m.triangles.len()
    );
    // vertices are readings; polygons between sites lie near the surface
    let a = accuracy(m, &Truth::Mesh(truth), 10_000, 1, &[0.005]).expect("eval");
    assert!(a.accuracy < 0.003, "accuracy {}", a.accuracy);
    // one rotation system: an oriented, manifold disk without self-intersections here
    assert!(t.edge_manifold && t.vertex_manifold && t.oriented, "{t:?}");
    assert_eq!((t.components, t.self_intersections), (1, 0), "{t:?}");
    assert!(out.kept_edges <= out.l_edges && out.kept_edges > out.sites);
}

/// Two passes over a plane z = 0 that overlap by 8 mm, the second swept the other way
/// on a grid offset by 1.1 mm across the rays: scans, rays and viewpoints as a log has.
fn two_pass_plane() -> Cloud {
    let (mut pts, mut scan, mut ray, mut vp) = (vec![], vec![], vec![], vec![]);
    let mut s = 0u32;
    let mut pass = |xs: Vec<f64>, dy: f64| {
        for x in xs {
            for r in 0..60u32 {
                let y = r as f64 * 0.0025 + dy;
                pts.push([x, y, 0.0]);
                scan.push(s);
                ray.push(r);
                vp.push([x, 0.075, 1.0]);
            }
            s += 1;
        }
    };
    pass((0..50).map(|k| k as f64 * 0.002).collect(), 0.0);
    pass((0..56).map(|k| 0.2 - k as f64 * 0.002).collect(), 0.0011);
    Cloud {
        points: pts,
        scan: Some(scan),
        ray: Some(ray),
        viewpoints: Some(vp),
        ..Default::default()
    }
}

#[test]
fn passes_are_zippered_into_one_manifold_oriented_mesh() {
    use lamina::mesh::{viewpoint_mesh, ViewpointParams};
    let plane = two_pass_plane();
    let union_area = 0.2 * (0.0025 * 59.0 + 0.0011);
    for zip in [false, true] {
        let sg = scan_grid_mesh(
            &plane,
            &ScanGridParams {
                zip,
                ..Default::default()
            },
        )
        .expect("mesh");
        let vt = viewpoint_mesh(
            &plane,
            &ViewpointParams {
                zip,
                ..Default::default()
            },
        )
        .expect("mesh");
        assert_eq!((sg.passes, vt.passes), (2, 2));
        for (name, m, st) in [("scan-grid", &sg.mesh, sg.merge), ("viewpoint", &vt.mesh, vt.merge)] {
            let t = topology(m);
            assert!(t.edge_manifold && t.oriented, "{name} zip {zip}: {t:?}");
            // open seams overlap by up to `overlap`, coplanar here: they intersect
            assert_eq!(t.self_intersections == 0, zip, "{name} zip {zip}: {t:?}");
            // every triangle faces the sensor (up), both passes
            assert!(all_outward(m, [0.1, 0.075, -1.0]), "{name}");
            assert!(st.rejected_overlap > 0, "{name}: {st:?}");
            if zip {
                // one sheet: one component, one boundary loop (the outline), and its
                // area that of the union of the two strips
                assert!(st.zipped_seams >= 1 && st.zip_triangles >= 59, "{name}: {st:?}");
                assert_eq!((t.components, t.boundary_loops), (1, 1), "{name}: {t:?}");
                let a = m.area();
                assert!(
                    (a - union_area).abs() < 0.01 * union_area,
                    "{name}: area {a} vs {union_area}"
                );
            } else {
                assert_eq!(t.components, 2, "{name}: {t:?}");
                assert_eq!(st.zipped_seams, 0);
            }
        }
    }
    // zippering real sweeps (noise on) keeps every mesh edge-manifold and oriented
    use lamina::sim::shapes::revolve;
    let cylinder = placed(
        revolve(&[(0.0, 0.0), (0.04, 0.0), (0.04, 0.12), (0.0, 0.12)], 64),
        [0.0, 0.9, 0.0],
    );
    let two = scan(&cylinder, 2, true);
    let sg = scan_grid_mesh(&two, &ScanGridParams::default()).expect("mesh");
    let vt = viewpoint_mesh(&two, &ViewpointParams::default()).expect("mesh");
    for (m, st) in [(&sg.mesh, sg.merge), (&vt.mesh, vt.merge)] {
        let t = topology(m);
        assert!(t.edge_manifold && t.oriented, "{t:?} {st:?}");
    }
}

#[test]
fn convex_pieces_are_thin_shells_that_cover_the_surface() {
    // a 10 cm sphere: every piece's points lie on the surface or up to the thickness inside
    // (the mesh's vertices on the sphere, the samples on its flat facets), and every point
    // of a fresh sample of the surface is near some piece; the same seed gives the same pieces
    let s = lamina::sim::shapes::sphere([0.0, 0.0, 0.1], 0.1, 1.0);
    let (thick, n) = (0.006, 24);
    let pieces = s.convex_pieces(n, thick, 8000, 7).expect("pieces");
    assert_eq!(pieces.len(), n);
    let mut sag: f64 = 0.0; // how far inside the sphere the flat facets lie, at most: 0.1 − the
    for t in &s.triangles {
        // distance from the centre to the facet's plane
        let v = |k: usize| nalgebra::Vector3::from(s.vertices[t[k] as usize]);
        let n = (v(1) - v(0)).cross(&(v(2) - v(0))).normalize();
        sag = sag.max(0.1 - n.dot(&(v(0) - nalgebra::Vector3::new(0.0, 0.0, 0.1))).abs());
    }
    let r = |p: &[f64; 3]| (p[0].powi(2) + p[1].powi(2) + (p[2] - 0.1).powi(2)).sqrt();
    for p in &pieces {
        assert!(
            p.len() >= 8 && p.len() % 2 == 0 && p.len() <= 2 * (400 + 200),
            "{}",
            p.len()
        );
        for q in p {
            let d = 0.1 - r(q);
            assert!(d > -1e-9 && d < thick + sag + 1e-9, "{d}");
        }
        // the first half on the surface, the second the same points moved inward
        let h = p.len() / 2;
        for (a, b) in p[..h].iter().zip(&p[h..]) {
            let moved = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!((moved - thick).abs() < 1e-9 && r(b) < r(a), "{moved}");
        }
    }
    let all: Vec<[f64; 3]> = pieces.iter().flat_map(|p| p[..p.len() / 2].to_vec()).collect();
    let (fresh, _) = s.sample_surface(2000, 99).expect("samples");
    let far = fresh
        .iter()
        .map(|f| {
            all.iter()
                .map(|q| (0..3).map(|k| (f[k] - q[k]).powi(2)).sum::<f64>())
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .fold(0.0, f64::max);
    // 24 × 200 samples kept on a 0.126 m² sphere: one per 26 mm², spacing ≈ 5 mm
    assert!(far < 0.015, "{far}");
    assert_eq!(s.convex_pieces(n, thick, 8000, 7).expect("again"), pieces);
    assert_ne!(s.convex_pieces(n, thick, 8000, 8).expect("another seed"), pieces);
    assert!(s.convex_pieces(0, thick, 8000, 7).is_err() && s.convex_pieces(n, -1.0, 8000, 7).is_err());
    assert!(s.convex_pieces(n, f64::NAN, 8000, 7).is_err());
}

#[test]
fn a_box_on_the_table_closes_solid_in_one_piece() {
    // an 8 cm cube on the table (z = 0; the table's readings, segmented away, not in the
    // cloud), four noisy passes from four sides (40° from the vertical at the ends): its
    // middle is never seen (the shadows reach 3 cm in) and the table under it is no way
    // out, so the closing is one solid body of about its volume (the noise thickens it)
    use lamina::mesh::{watertight_mesh, WatertightParams};
    use lamina::sim::shapes::cuboid;
    let scene = Scene {
        table: None,
        objects: vec![SceneObject {
            name: "box".into(),
            mesh: cuboid([-0.04, 0.86, 0.0], [0.04, 0.94, 0.08]),
        }],
    };
    let traj = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            passes: 4,
            half_length: Some(0.9),
            aim_ratio: 0.15,
            ..Default::default()
        },
    )
    .expect("sweep");
    let cfg = SimConfig {
        noise: Some(NoiseModel::lms400()),
        ..Default::default()
    };
    let (log, _) = simulate(&scene, &traj, &cfg).expect("sim");
    let cloud = transform_log(&log.ranges, log.rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf");
    let floor = WatertightParams {
        floor: Some(0.0),
        ..Default::default()
    };
    let m = watertight_mesh(&cloud, &floor).expect("closed");
    let t = topology(&m);
    assert!(t.watertight && t.oriented, "{t:?}");
    assert_eq!(t.components, 1, "{t:?}");
    let v = signed_volume(&m) * 1e6;
    assert!((v - 512.0).abs() < 0.15 * 512.0, "{v:.0} cm³ for the cube's 512");
    // without the floor the unseen middle is open below and stays outside (the shadows
    // leave a column about 2 × 2 × 5 cm: 450 cm³ measured against 545)
    let open = watertight_mesh(&cloud, &WatertightParams::default()).expect("closed");
    let hollow = signed_volume(&open) * 1e6;
    assert!(hollow < v - 50.0, "{hollow:.0} cm³ without the floor, {v:.0} with");
}
