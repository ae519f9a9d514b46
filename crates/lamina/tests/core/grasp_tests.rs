//! Grasps on a box and a cylinder standing on the table, checked independently of the
//! planner: contacts on the surface, forces inside the friction cones (from the analytic
//! normals), fingers and palm free of the object (dense analytic surface samples) and of
//! the table; and the best grasps are the expected ones.

use lamina::geom::TriMesh;
use lamina::grasp::{plan_grasps, Grasp, GraspOptions, Gripper};
use lamina::sim::shapes::{cuboid, revolve};
use nalgebra::{Point3, Vector3};

const MU: f64 = 0.4;

/// Whether the point lies inside one of the gripper's boxes for this grasp.
fn in_gripper(g: &Grasp, gr: &Gripper, p: Vector3<f64>, behind: f64) -> bool {
    let local = g.pose.inverse() * Point3::from(p);
    gr.boxes(g.opening, behind)
        .iter()
        .any(|(c, h)| (0..3).all(|k| (local[k] - c[k]).abs() < h[k] - 1e-9))
}

fn check_common(g: &Grasp, gr: &Gripper, normal_at: &dyn Fn(Vector3<f64>) -> Vector3<f64>, samples: &[Vector3<f64>]) {
    let (p1, p2) = (Vector3::from(g.contacts[0]), Vector3::from(g.contacts[1]));
    let a = (p2 - p1).normalize();
    let cone = MU.atan();
    // forces within the cones of the true (analytic) normals
    let a1 = a.dot(&-normal_at(p1)).clamp(-1.0, 1.0).acos();
    let a2 = (-a).dot(&-normal_at(p2)).clamp(-1.0, 1.0).acos();
    assert!(a1 <= cone + 1e-6 && a2 <= cone + 1e-6, "friction {a1} {a2}");
    // the gripper closes along the contact line, centred on it
    let x = g.pose.rotation * Vector3::x();
    assert!(x.dot(&a) > 1.0 - 1e-9);
    assert!((g.pose.translation.vector - (p1 + p2) / 2.0).norm() < 1e-9);
    assert!(g.width <= gr.max_opening && g.opening <= gr.max_opening + 1e-12);
    // nothing of the object inside the fingers or the palm (at the grasp and while approaching)
    for s in samples {
        assert!(!in_gripper(g, gr, *s, 0.05), "object point {s:?} inside the gripper");
    }
    // above the table
    let local = |c: [f64; 3], h: [f64; 3], s: usize| {
        Point3::new(
            c[0] + if s & 1 == 0 { -h[0] } else { h[0] },
            c[1] + if s & 2 == 0 { -h[1] } else { h[1] },
            c[2] + if s & 4 == 0 { -h[2] } else { h[2] },
        )
    };
    for (c, h) in gr.boxes(g.opening, 0.05) {
        for s in 0..8 {
            assert!((g.pose * local(c, h, s)).z >= 0.0, "below the table");
        }
    }
}

fn opts() -> GraspOptions {
    GraspOptions {
        friction: MU,
        table_z: Some(0.0),
        samples: 1500,
        ..Default::default()
    }
}

#[test]
fn a_box_is_held_across_its_narrow_faces() {
    // 40 (x) × 60 (y) × 100 (z) mm, standing on the table
    let (hx, hy, h) = (0.02, 0.03, 0.1);
    let m = cuboid([-hx, -hy, 0.0], [hx, hy, h]);
    let gr = Gripper::default();
    let plan = plan_grasps(&m, None, &[], &gr, &opts()).expect("plan");
    assert!(
        plan.antipodal > 100 && plan.collision_free > 10 && !plan.grasps.is_empty(),
        "{plan:?}"
    );
    assert!((plan.mass - 0.04 * 0.06 * 0.1 * 500.0).abs() < 1e-9);
    let normal_at = |p: Vector3<f64>| {
        let d = [
            (p.x.abs() - hx).abs(),
            (p.y.abs() - hy).abs(),
            p.z.abs(),
            (p.z - h).abs(),
        ];
        let k = (0..4).min_by(|&a, &b| d[a].total_cmp(&d[b])).expect("4");
        match k {
            0 => Vector3::new(p.x.signum(), 0.0, 0.0),
            1 => Vector3::new(0.0, p.y.signum(), 0.0),
            2 => -Vector3::z(),
            _ => Vector3::z(),
        }
    };
    // dense samples of the box surface, 2 mm apart
    let mut samples = vec![];
    let n = |a: f64, b: f64| ((b - a) / 0.002).ceil() as usize;
    for i in 0..=n(-hx, hx) {
        for j in 0..=n(-hy, hy) {
            let (x, y) = (
                -hx + 2.0 * hx * i as f64 / n(-hx, hx) as f64,
                -hy + 2.0 * hy * j as f64 / n(-hy, hy) as f64,
            );
            samples.push(Vector3::new(x, y, 0.0));
            samples.push(Vector3::new(x, y, h));
        }
        for k in 0..=n(0.0, h) {
            let (x, z) = (
                -hx + 2.0 * hx * i as f64 / n(-hx, hx) as f64,
                h * k as f64 / n(0.0, h) as f64,
            );
            samples.push(Vector3::new(x, -hy, z));
            samples.push(Vector3::new(x, hy, z));
        }
    }
    for j in 0..=n(-hy, hy) {
        for k in 0..=n(0.0, h) {
            let (y, z) = (
                -hy + 2.0 * hy * j as f64 / n(-hy, hy) as f64,
                h * k as f64 / n(0.0, h) as f64,
            );
            samples.push(Vector3::new(-hx, y, z));
            samples.push(Vector3::new(hx, y, z));
        }
    }
    for g in &plan.grasps {
        check_common(g, &gr, &normal_at, &samples);
    }
    // the best: closing across the 40 mm faces, from above, near the centre of mass
    let best = &plan.grasps[0];
    let x = best.pose.rotation * Vector3::x();
    let z = best.pose.rotation * Vector3::z();
    assert!(x.x.abs() > 0.98, "axis {x:?}");
    assert!((best.width - 0.04).abs() < 0.002, "width {}", best.width);
    assert!(z.z < -0.7, "approach {z:?}");
    let c = best.pose.translation.vector;
    assert!(c.y.abs() < 0.01 && (c.z - 0.05).abs() < 0.02, "centre {c:?}");
    // scores are ranked
    assert!(plan
        .grasps
        .windows(2)
        .all(|w| w[0].part != w[1].part || w[0].score >= w[1].score));
}

#[test]
fn a_cylinder_is_held_across_its_diameter() {
    let (r, h) = (0.025, 0.1);
    let m = revolve(&[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], 96);
    let gr = Gripper::default();
    let plan = plan_grasps(&m, None, &[], &gr, &opts()).expect("plan");
    assert!(!plan.grasps.is_empty(), "{plan:?}");
    // the facets are a 96-gon: normals of the mesh, not of the ideal cylinder
    let normal_at = |p: Vector3<f64>| {
        if p.z.abs() < 1e-9 {
            -Vector3::z()
        } else if (p.z - h).abs() < 1e-9 {
            Vector3::z()
        } else {
            let a = p.y.atan2(p.x);
            let step = std::f64::consts::TAU / 96.0;
            let mid = ((a / step).floor() + 0.5) * step;
            Vector3::new(mid.cos(), mid.sin(), 0.0)
        }
    };
    let mut samples = vec![];
    for i in 0..200 {
        let a = std::f64::consts::TAU * i as f64 / 200.0;
        for k in 0..=50 {
            samples.push(Vector3::new(r * a.cos(), r * a.sin(), h * k as f64 / 50.0));
        }
        for k in 0..=12 {
            let rr = r * k as f64 / 12.0;
            samples.push(Vector3::new(rr * a.cos(), rr * a.sin(), 0.0));
            samples.push(Vector3::new(rr * a.cos(), rr * a.sin(), h));
        }
    }
    for g in &plan.grasps {
        check_common(g, &gr, &normal_at, &samples);
    }
    let best = &plan.grasps[0];
    let x = best.pose.rotation * Vector3::x();
    assert!(x.z.abs() < 0.1, "axis {x:?}");
    // through the axis: the contact line passes within 2 mm of the cylinder's axis
    let c = best.pose.translation.vector;
    assert!((c.x * c.x + c.y * c.y).sqrt() < 0.002, "centre {c:?}");
    assert!((best.width - 2.0 * r).abs() < 0.002, "width {}", best.width);
}

#[test]
fn obstacles_too_heavy_and_bad_input() {
    let m = cuboid([-0.02, -0.03, 0.0], [0.02, 0.03, 0.1]);
    let gr = Gripper::default();
    // walls 15 mm away on both x sides: no room for a finger (12 mm + 5 mm clearance)
    // beside the 40 mm faces, room for the palm (60 mm deep) between them
    let walls = [
        cuboid([-0.055, -0.2, 0.0], [-0.035, 0.2, 0.3]),
        cuboid([0.035, -0.2, 0.0], [0.055, 0.2, 0.3]),
    ];
    let plan = plan_grasps(&m, None, &walls, &gr, &opts()).expect("plan");
    assert!(!plan.grasps.is_empty(), "grasps across the 60 mm faces remain");
    for g in &plan.grasps {
        let x = g.pose.rotation * Vector3::x();
        assert!(x.x.abs() < 0.5, "a grasp across x would hit a wall: {x:?}");
    }
    // 10 kg: beyond the PG 70's payload
    let heavy = plan_grasps(
        &m,
        None,
        &[],
        &gr,
        &GraspOptions {
            mass: Some(10.0),
            ..opts()
        },
    )
    .expect("plan");
    assert!(heavy.grasps.is_empty());
    // parts: labels per face; grasps come per part
    let labels: Vec<u32> = (0..m.triangles.len() as u32).map(|f| f % 2).collect();
    let p = plan_grasps(&m, Some(&labels), &[], &gr, &opts()).expect("plan");
    assert!(p.grasps.iter().any(|g| g.part == 0) && p.grasps.iter().any(|g| g.part == 1));
    assert!(plan_grasps(&m, Some(&labels[1..]), &[], &gr, &opts()).is_err());
    assert!(plan_grasps(&TriMesh::default(), None, &[], &gr, &opts()).is_err());
    assert!(plan_grasps(
        &m,
        None,
        &[],
        &gr,
        &GraspOptions {
            friction: 0.0,
            ..opts()
        }
    )
    .is_err());
    // the gripper file round-trips
    let g2 = Gripper::from_toml_str(&gr.to_toml_string(), "g.toml").expect("parse");
    assert_eq!(g2, gr);
    assert!(Gripper::from_toml_str("max_opening = -1", "g.toml").is_err());
    assert!(Gripper::from_toml_str("colour = 1", "g.toml").is_err());
}

#[test]
fn gripper_file_errors_name_file_line_and_key() {
    let e = Gripper::from_toml_str("max_opening = 0.08\ncolour = 1\n", "g.toml").expect_err("unknown key");
    let m = e.to_string();
    assert!(
        m.starts_with("g.toml: line 2: unknown key 'colour' (expected one of"),
        "{m}"
    );
    let m = Gripper::from_toml_str("pad = \"wide\"\n", "g.toml")
        .expect_err("type")
        .to_string();
    assert!(m.contains("line 1, key `pad`") && m.contains("expected f64"), "{m}");
    let m = Gripper::from_toml_str("[x\n", "g.toml")
        .expect_err("syntax")
        .to_string();
    assert!(m.starts_with("g.toml: line 1") && !m.contains('\n'), "{m}");
    // integers are numbers too; the defaults fill what is not given, and print back
    let g = Gripper::from_toml_str("max_opening = 1\n", "g.toml").expect("integer");
    assert_eq!((g.max_opening, g.pad), (1.0, Gripper::default().pad));
    let d = Gripper::default();
    assert_eq!(
        Gripper::from_toml_str(&d.to_toml_string(), "d.toml").expect("round trip"),
        d
    );
}
