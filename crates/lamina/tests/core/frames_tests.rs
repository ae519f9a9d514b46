use crate::common::Rng;
use lamina::frames::*;
use lamina::scan::{transform_log, Scanner};
use nalgebra::Matrix3;

fn rz(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
}
fn ry(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
}

#[test]
fn zyz_matches_the_product_of_elementary_rotations() {
    let mut g = Rng(7);
    for _ in 0..1000 {
        let (a, b, c) = (g.uniform(-3.1, 3.1), g.uniform(0.0, 3.14), g.uniform(-3.1, 3.1));
        let want = rz(a) * ry(b) * rz(c);
        assert!((zyz_to_matrix(a, b, c) - want).abs().max() < 1e-15);
    }
}

#[test]
fn zyz_round_trips_including_the_singularities() {
    let mut g = Rng(11);
    let mut cases: Vec<[f64; 3]> = (0..2000)
        .map(|_| [g.uniform(-3.14, 3.14), g.uniform(1e-6, 3.1415), g.uniform(-3.14, 3.14)])
        .collect();
    cases.extend([
        [0.3, 0.0, 0.4],
        [0.3, std::f64::consts::PI, 0.4],
        [-2.0, 1e-14, 1.0],
        [1.0, std::f64::consts::FRAC_PI_2, -1.0],
    ]);
    for [a, b, c] in cases {
        let r = zyz_to_matrix(a, b, c);
        let e = matrix_to_zyz(&r);
        assert!((0.0..=std::f64::consts::PI).contains(&e[1]));
        let back = zyz_to_matrix(e[0], e[1], e[2]);
        assert!((back - r).abs().max() < 1e-12, "{a} {b} {c} -> {e:?}");
        if b > 1e-3 && b < 3.14 {
            assert!((e[0] - a).abs() < 1e-9 && (e[1] - b).abs() < 1e-9 && (e[2] - c).abs() < 1e-9);
        }
    }
}

#[test]
fn rpy_and_quaternions_round_trip() {
    let mut g = Rng(3);
    for _ in 0..1000 {
        let (r, p, y) = (g.uniform(-3.1, 3.1), g.uniform(-1.5, 1.5), g.uniform(-3.1, 3.1));
        let m = rpy_to_matrix(r, p, y);
        // ROS: R = Rz(yaw) Ry(pitch) Rx(roll)
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, r.cos(), -r.sin(), 0.0, r.sin(), r.cos());
        assert!((m - rz(y) * ry(p) * rx).abs().max() < 1e-15);
        let e = matrix_to_rpy(&m);
        assert!((e[0] - r).abs() < 1e-9 && (e[1] - p).abs() < 1e-9 && (e[2] - y).abs() < 1e-9);
        let q = matrix_to_quaternion(&m);
        assert!(q[3] >= 0.0);
        let m2 = quaternion_to_matrix(q).expect("unit quaternion");
        assert!((m2 - m).abs().max() < 1e-12);
    }
    // gimbal lock keeps the matrix
    let m = rpy_to_matrix(0.0, std::f64::consts::FRAC_PI_2, 0.7);
    let e = matrix_to_rpy(&m);
    assert!((rpy_to_matrix(e[0], e[1], e[2]) - m).abs().max() < 1e-12);
    // a quaternion about z by 90°: (0, 0, sin45, cos45)
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let m = quaternion_to_matrix([0.0, 0.0, h, h]).expect("unit");
    assert!((m - rz(std::f64::consts::FRAC_PI_2)).abs().max() < 1e-15);
    assert!(quaternion_to_matrix([0.0; 4]).is_none());
}

#[test]
fn thesis_hand_eye_is_ry_phi_times_rx_90_with_d() {
    let he = HandEye::default();
    let m = he.matrix();
    let phi = 1.03914f64.to_radians();
    let (c, s) = (phi.cos(), phi.sin());
    // Ry(φ)·Rx(90°) = [[c, s, 0], [0, 0, -1], [-s, c, 0]]  (by hand)
    let want = [
        [c, s, 0.0, 0.012],
        [0.0, 0.0, -1.0, -0.1053],
        [-s, c, 0.0, 0.1076],
        [0.0, 0.0, 0.0, 1.0],
    ];
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (m[(i, j)] - want[i][j]).abs() < 1e-15,
                "({i},{j}) {} vs {}",
                m[(i, j)],
                want[i][j]
            );
        }
    }
}

#[test]
fn a_reading_of_one_metre_at_ninety_degrees_lands_at_d_plus_r_x() {
    // tool at the identity; θ = 90° is ray 70; ρ = 1 m → laser point (1, 0, 0)
    let sc = Scanner::default();
    assert_eq!(sc.rays(), 141);
    let mut ranges = vec![0.0; 141];
    ranges[70] = 1.0;
    let cloud = transform_log(&ranges, 141, &[[0.0; 6]], &sc, &HandEye::default()).expect("valid");
    assert_eq!(cloud.len(), 1);
    let phi = 1.03914f64.to_radians();
    let want = [0.012 + phi.cos(), -0.1053, 0.1076 - phi.sin()];
    for k in 0..3 {
        assert!((cloud.points[0][k] - want[k]).abs() < 1e-12);
    }
    assert_eq!(cloud.ray.as_ref().expect("rays")[0], 70);
    assert_eq!(cloud.viewpoints.as_ref().expect("vps")[0], [0.012, -0.1053, 0.1076]);
}

#[test]
fn invalid_readings_never_become_points() {
    let sc = Scanner::default();
    let mut r = vec![1.0; 141];
    r[0] = 0.0;
    r[1] = f64::NAN;
    r[2] = 0.69;
    r[3] = 3.01;
    r[4] = f64::INFINITY;
    r[5] = -1.0;
    let c = transform_log(&r, 141, &[[0.0; 6]], &sc, &HandEye::default()).expect("valid");
    assert_eq!(c.len(), 135);
    assert_eq!(c.ray.as_ref().expect("rays")[0], 6);
    // a log whose N differs from the scanner is refused
    assert!(transform_log(&r[..140], 140, &[[0.0; 6]], &sc, &HandEye::default()).is_err());
    assert!(transform_log(&r, 141, &[[f64::NAN; 6]], &sc, &HandEye::default()).is_err());
}

#[test]
fn a_scan_is_one_rigid_transform_of_its_plane_points() {
    // every point of a scan = base_from_laser · (ρ sin θ, ρ cos θ, 0): check against
    // an explicit 4×4 product built from ZYZ by hand
    let sc = Scanner::default();
    let pose = [0.4, 0.9, 1.1, 1.2, 1.5, -0.3];
    let ranges: Vec<f64> = (0..141).map(|k| 0.8 + 0.01 * k as f64).collect();
    let he = HandEye::default();
    let c = transform_log(&ranges, 141, &[pose], &sc, &he).expect("valid");
    let rt = rz(pose[3]) * ry(pose[4]) * rz(pose[5]);
    let tl = he.matrix();
    for (i, p) in c.points.iter().enumerate() {
        let th = (55.0 + 0.5 * i as f64).to_radians();
        let pl = nalgebra::Vector3::new(ranges[i] * th.sin(), ranges[i] * th.cos(), 0.0);
        let in_tool = tl.fixed_view::<3, 3>(0, 0) * pl + tl.fixed_view::<3, 1>(0, 3);
        let want = rt * in_tool + nalgebra::Vector3::new(pose[0], pose[1], pose[2]);
        assert!((nalgebra::Vector3::from(*p) - want).norm() < 1e-12);
    }
}

#[test]
fn hand_eye_toml_round_trips_and_rejects_bad_matrices() {
    let he = HandEye::default();
    let text = he.to_toml_string();
    let back = HandEye::from_toml_str(&text, "x.toml").expect("parses");
    assert_eq!(back.matrix(), he.matrix(), "the matrix key round-trips to the bit");
    assert!(text.contains("translation_mm = [12.0"));
    // readable fields alone are accepted
    let alt = HandEye::from_toml_str(
        "translation_mm = [12.0, -105.3, 107.6]\nrotation_zyz_deg = [0, 0, 0]\n",
        "y.toml",
    )
    .expect("ok");
    assert!((alt.translation()[0] - 0.012).abs() < 1e-15);
    for bad in [
        "matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0]]",
        "matrix = [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
        "matrix = [[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
        "matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]",
        "matrix = [[1,0,0,'a'],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
        "nothing = 1",
        "matrix = [[1,0,0",
    ] {
        let e = HandEye::from_toml_str(bad, "bad.toml").expect_err(bad);
        assert!(e.to_string().starts_with("bad.toml: "), "{e}");
    }
}

#[test]
fn pose_lerp_moves_linearly_and_turns_at_constant_rate() {
    use lamina::geom::{pose_from_zyz, pose_lerp, pose_to_zyz};
    use std::f64::consts::FRAC_PI_2;
    // 90° about z and 2 m along y, a quarter of the way: 22.5° and 0.5 m (by hand)
    let a = pose_from_zyz([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let b = pose_from_zyz([0.0, 2.0, 0.0], [FRAC_PI_2, 0.0, 0.0]);
    let q = pose_lerp(&a, &b, 0.25);
    assert!((q.translation.vector.y - 0.5).abs() < 1e-15);
    assert!((q.rotation.angle() - FRAC_PI_2 / 4.0).abs() < 1e-12);
    // the ends are the poses; the shortest arc: 350° → 10° passes through 0°, not 180°
    let z = pose_to_zyz(&pose_lerp(&a, &b, 1.0));
    assert!((z[1] - 2.0).abs() < 1e-15 && (z[3] - FRAC_PI_2).abs() < 1e-12);
    let c = pose_from_zyz([0.0; 3], [(-10f64).to_radians(), 0.0, 0.0]);
    let d = pose_from_zyz([0.0; 3], [10f64.to_radians(), 0.0, 0.0]);
    assert!(pose_lerp(&c, &d, 0.5).rotation.angle() < 1e-12);
}
