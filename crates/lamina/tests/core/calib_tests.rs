//! Absolute orientation against known transforms, and the hand-eye calibration in the
//! simulator: the rig's true laser → tool transform is the thesis's, perturbed by 5 mm
//! and 2°; the calibration starts from the thesis values and must find the truth.

use crate::common::Rng;
use lamina::calib::{absolute_orientation, calibrate, CalibOptions, Method, Observability, Target, TargetEstimate};
use lamina::frames::HandEye;
use lamina::scan::ScanLog;
use lamina::sim::{calibration_trajectory, simulate, CalibPoses, NoiseModel, Scene, SimConfig};
use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};

/// The thesis hand-eye perturbed by `mm` along a fixed direction and `deg` about a fixed axis.
fn perturbed(mm: f64, deg: f64) -> HandEye {
    let m0 = HandEye::default().matrix();
    let dr = Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)),
        deg.to_radians(),
    );
    let dt = Vector3::new(0.6, 0.7, -0.4).normalize() * mm * 1e-3;
    let mut m = Matrix4::identity();
    let r: Matrix3<f64> = dr.matrix() * m0.fixed_view::<3, 3>(0, 0);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    for k in 0..3 {
        m[(k, 3)] = m0[(k, 3)] + dt[k];
    }
    HandEye::from_matrix(&m).expect("rigid")
}

/// Translation (m) and rotation (rad) between two hand-eye transforms.
fn error(a: &HandEye, b: &HandEye) -> (f64, f64) {
    let (ma, mb) = (a.matrix(), b.matrix());
    let dt = (0..3).map(|k| (ma[(k, 3)] - mb[(k, 3)]).powi(2)).sum::<f64>().sqrt();
    let ra: Matrix3<f64> = ma.fixed_view::<3, 3>(0, 0).into_owned();
    let rb: Matrix3<f64> = mb.fixed_view::<3, 3>(0, 0).into_owned();
    let c = (((ra.transpose() * rb).trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    (dt, c.acos())
}

fn calib_log(truth: &HandEye, poses: usize, sweep: usize, noise: bool, seed: u64) -> ScanLog {
    let scene = Scene::builtin("calibration", 1.0).expect("scene");
    let traj = calibration_trajectory(
        &scene,
        &HandEye::default(),
        &CalibPoses {
            poses,
            sweep,
            seed,
            ..Default::default()
        },
    )
    .expect("poses");
    let cfg = SimConfig {
        hand_eye: truth.clone(),
        noise: noise.then(NoiseModel::lms400),
        seed,
        ..Default::default()
    };
    simulate(&scene, &traj, &cfg).expect("sim").0
}

fn calibrated(log: &ScanLog, opts: &CalibOptions) -> lamina::calib::Calibration {
    calibrate(log, &SimConfig::default().scanner, &HandEye::default(), opts).expect("calibrate")
}

#[test]
fn calibration_from_a_sphere_recovers_the_truth() {
    let truth = perturbed(5.0, 2.0);
    let (t0, r0) = error(&truth, &HandEye::default());
    assert!((t0 - 5e-3).abs() < 1e-9 && (r0.to_degrees() - 2.0).abs() < 1e-9);
    let sphere = CalibOptions {
        target: Target::Sphere { radius: 0.075 },
        ..Default::default()
    };
    // exact readings: 30 single scans pin it down to the sphere's facets (≈ µm)
    let c = calibrated(&calib_log(&truth, 30, 1, false, 7), &sphere);
    let (dt, dr) = error(&c.hand_eye, &truth);
    assert!(
        dt < 2e-5 && dr.to_degrees() < 1e-3,
        "noise-free: {dt} {}",
        dr.to_degrees()
    );
    assert!(
        c.initial_rms > 5e-3 && c.rms < 1e-5 && c.converged,
        "{} {}",
        c.initial_rms,
        c.rms
    );
    assert!(c.directions.iter().all(|d| d.kind == Observability::Observable));
    // LMS400 noise (σ 3–5 mm, a ±4 mm bias per scan, ±0.1° jitter): 300 orientations
    // with a 30-scan sweep each (47 s at 190 Hz)
    let c = calibrated(&calib_log(&truth, 300, 30, true, 7), &sphere);
    let (dt, dr) = error(&c.hand_eye, &truth);
    assert!(dt < 5e-4 && dr.to_degrees() < 0.05, "dt {dt} dr {}", dr.to_degrees());
    assert!(c.scans >= 8000 && c.points > 100_000, "{} {}", c.scans, c.points);
    // the reported uncertainty is honest: the error is within 4 σ on each axis group
    let st = c.std_translation.map(|s| s.expect("observable"));
    let sr = c.std_rotation.map(|s| s.expect("observable"));
    let s_t = (st[0].powi(2) + st[1].powi(2) + st[2].powi(2)).sqrt();
    let s_r = (sr[0].powi(2) + sr[1].powi(2) + sr[2].powi(2)).sqrt();
    assert!(dt < 4.0 * s_t && dr < 4.0 * s_r, "error {dt} {dr} vs σ {s_t} {s_r}");
    assert!(s_t < 1e-3 && s_r < 1e-3f64.to_radians() * 50.0);
    match c.target {
        TargetEstimate::Sphere { centre, .. } => {
            // the sphere rests on the table's centre: (0, 0.9, 0.075)
            let e = ((centre[0]).powi(2) + (centre[1] - 0.9).powi(2) + (centre[2] - 0.075).powi(2)).sqrt();
            assert!(e < 1e-3, "centre {centre:?}");
        }
        t => panic!("{t:?}"),
    }
}

#[test]
fn calibration_from_the_table_plane() {
    let truth = perturbed(5.0, 2.0);
    let log = calib_log(&truth, 300, 30, true, 11);
    let c = calibrated(&log, &CalibOptions::default());
    let (dt, dr) = error(&c.hand_eye, &truth);
    assert!(dt < 1e-3 && dr.to_degrees() < 0.1, "dt {dt} dr {}", dr.to_degrees());
    // nothing unobservable with these poses; the weak directions come with advice
    assert!(c.directions.iter().all(|d| d.kind != Observability::Unobservable));
    assert!(c
        .directions
        .iter()
        .filter(|d| d.kind == Observability::Weak)
        .all(|d| !d.advice.is_empty()));
    assert!(c.condition.is_finite() && c.condition > 1.0);
    // the table is as thin as the sensor makes it: the RMS about the plane after
    // calibration is within 10 % of the RMS about the true table (z = 0) of the same
    // log transformed with the true hand-eye, on the points within its final band (4 × RMS)
    let scanner = SimConfig::default().scanner;
    let true_cloud = lamina::scan::transform_log(&log.ranges, log.rays, &log.poses, &scanner, &truth).expect("tf");
    let near: Vec<f64> = true_cloud
        .points
        .iter()
        .map(|p| p[2])
        .filter(|z| z.abs() < 4.0 * c.rms)
        .collect();
    let sensor = (near.iter().map(|z| z * z).sum::<f64>() / near.len() as f64).sqrt();
    assert!(
        (c.rms - sensor).abs() < 0.1 * sensor,
        "table RMS {} vs sensor {}",
        c.rms,
        sensor
    );
    assert!(c.initial_rms > 2.0 * c.rms, "{} {}", c.initial_rms, c.rms);
    match c.target {
        TargetEstimate::Plane { normal, d } => assert!(normal[2].abs() > 0.99999 && d.abs() < 1e-3, "{normal:?} {d}"),
        t => panic!("{t:?}"),
    }
}

#[test]
fn the_thesis_sweep_leaves_directions_unobservable_and_says_so() {
    // only x, z and γ vary: the plane cannot tell translations along the table, nor
    // every rotation; the report names them instead of pretending
    use lamina::sim::{thesis_sweep, SweepParams};
    let truth = perturbed(5.0, 2.0);
    let scene = Scene::builtin("calibration", 1.0).expect("scene");
    let traj = thesis_sweep(&scene, &HandEye::default(), &SweepParams::default()).expect("sweep");
    let cfg = SimConfig {
        hand_eye: truth,
        ..Default::default()
    };
    let log = simulate(&scene, &traj, &cfg).expect("sim").0;
    let c = calibrated(&log, &CalibOptions::default());
    let bad: Vec<_> = c
        .directions
        .iter()
        .filter(|d| d.kind == Observability::Unobservable)
        .collect();
    assert!(!bad.is_empty(), "{:?}", c.directions);
    assert!(c.condition.is_infinite());
    assert!(bad
        .iter()
        .all(|d| d.std.is_none() && !d.advice.is_empty() && !d.description.is_empty()));
    assert!(c.std_translation.iter().chain(&c.std_rotation).any(|s| s.is_none()));
}

#[test]
fn a_range_offset_is_estimated_with_the_transform() {
    // the rig reads 12 mm short; the calibration finds the offset (and X) from the sphere
    let truth = perturbed(5.0, 2.0).with_range_offset(0.012);
    let log = calib_log(&truth, 300, 30, true, 3);
    let c = calibrated(
        &log,
        &CalibOptions {
            target: Target::Sphere { radius: 0.075 },
            range_offset: true,
            ..Default::default()
        },
    );
    let (dt, dr) = error(&c.hand_eye, &truth);
    let db = (c.hand_eye.range_offset() - 0.012).abs();
    assert!(
        db < 1e-3 && dt < 1e-3 && dr.to_degrees() < 0.05,
        "db {db} dt {dt} dr {}",
        dr.to_degrees()
    );
    assert!(c.std_range_offset.is_some());
}

#[test]
fn calibration_refuses_what_it_cannot_do() {
    let truth = perturbed(5.0, 2.0);
    let log = calib_log(&truth, 5, 1, true, 1);
    let sc = SimConfig::default().scanner;
    let big = CalibOptions {
        target: Target::Sphere { radius: 0.5 },
        ..Default::default()
    };
    let e = calibrate(&log, &sc, &HandEye::default(), &big).expect_err("no such sphere");
    assert!(e.to_string().contains("target"), "{e}");
    let bad = CalibOptions {
        target: Target::Sphere { radius: -1.0 },
        ..Default::default()
    };
    assert!(calibrate(&log, &sc, &HandEye::default(), &bad).is_err());
    assert!(calibrate(&ScanLog::new(141), &sc, &HandEye::default(), &CalibOptions::default()).is_err());
}

#[test]
fn absolute_orientation_recovers_known_transforms() {
    let mut rng = Rng(5);
    let rot = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let t = Vector3::new(0.5, -0.2, 1.3);
    let cloud = |rng: &mut Rng, n: usize| -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)])
            .collect()
    };
    let src = cloud(&mut rng, 50);
    let dst: Vec<[f64; 3]> = src.iter().map(|p| (rot * Vector3::from(*p) + t).into()).collect();
    for m in [Method::Horn, Method::Umeyama] {
        let s = absolute_orientation(&src, &dst, None, false, m).expect("fit");
        assert!(
            (s.rotation - rot.matrix()).norm() < 1e-12 && (s.translation - t).norm() < 1e-12,
            "{m:?}"
        );
        assert!(s.rms < 1e-12 && s.scale == 1.0);
        // with a scale
        let big: Vec<[f64; 3]> = src
            .iter()
            .map(|p| (2.5 * (rot * Vector3::from(*p)) + t).into())
            .collect();
        let s = absolute_orientation(&src, &big, None, true, m).expect("fit");
        assert!((s.scale - 2.5).abs() < 1e-12 && (s.rotation - rot.matrix()).norm() < 1e-12);
    }
    // noise: the rotation error shrinks as 1/√n (mean over 20 trials, σ = 1 mm)
    let gauss = |rng: &mut Rng| {
        let (u, v) = (rng.uniform(1e-12, 1.0), rng.uniform(0.0, 1.0));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut errs = vec![];
    for n in [10usize, 100, 1000, 10_000] {
        let mut e = 0.0;
        for _ in 0..20 {
            let src = cloud(&mut rng, n);
            let dst: Vec<[f64; 3]> = src
                .iter()
                .map(|p| {
                    let q = rot * Vector3::from(*p) + t;
                    [
                        q.x + 1e-3 * gauss(&mut rng),
                        q.y + 1e-3 * gauss(&mut rng),
                        q.z + 1e-3 * gauss(&mut rng),
                    ]
                })
                .collect();
            let h = absolute_orientation(&src, &dst, None, false, Method::Horn).expect("fit");
            let u = absolute_orientation(&src, &dst, None, false, Method::Umeyama).expect("fit");
            assert!((h.rotation - u.rotation).norm() < 1e-9, "Horn and Umeyama agree");
            e += Rotation3::from_matrix(&(h.rotation * rot.matrix().transpose())).angle() / 20.0;
        }
        errs.push(e * (n as f64).sqrt());
    }
    let (lo, hi) = errs.iter().fold((f64::MAX, 0.0f64), |a, &x| (a.0.min(x), a.1.max(x)));
    assert!(hi / lo < 2.0, "error × √n not constant: {errs:?}");
    // weights: a gross outlier with weight 0 is ignored
    let mut dst2 = dst.clone();
    dst2[0] = [10.0, 10.0, 10.0];
    let mut w = vec![1.0; src.len()];
    w[0] = 0.0;
    let s = absolute_orientation(&src, &dst2, Some(&w), false, Method::Umeyama).expect("fit");
    assert!((s.rotation - rot.matrix()).norm() < 1e-12);
    // a mirror image: Umeyama's guard returns a rotation, never a reflection
    let mirrored: Vec<[f64; 3]> = src.iter().map(|p| [-p[0], p[1], p[2]]).collect();
    for m in [Method::Horn, Method::Umeyama] {
        let s = absolute_orientation(&src, &mirrored, None, false, m).expect("fit");
        assert!((s.rotation.determinant() - 1.0).abs() < 1e-12, "{m:?}");
    }
    // degenerate input: a clear error
    let line: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
    let e = absolute_orientation(&line, &line, None, false, Method::Horn).expect_err("collinear");
    assert!(e.to_string().contains("collinear"), "{e}");
    let e = absolute_orientation(&src[..2], &dst[..2], None, false, Method::Horn).expect_err("two points");
    assert!(e.to_string().contains("at least 3"), "{e}");
    assert!(absolute_orientation(&src, &dst[..10], None, false, Method::Horn).is_err());
    let mut nan = src.clone();
    nan[3][1] = f64::NAN;
    assert!(absolute_orientation(&nan, &dst, None, false, Method::Horn).is_err());
    assert!(absolute_orientation(&src, &dst, Some(&vec![-1.0; src.len()]), false, Method::Horn).is_err());
}
