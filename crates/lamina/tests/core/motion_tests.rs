//! The arm model against hand-computed poses, the closed-form IK against forward
//! kinematics on random configurations, RRT-Connect against a joint-space wall checked
//! densely, and a planned pick checked sample by sample (limits, speeds, where the TCP is
//! at each phase's end, links above the table) by forward kinematics alone.

use crate::common::Rng;
use lamina::grasp::{plan_grasps, GraspOptions, Gripper};
use lamina::motion::*;
use lamina::sim::shapes::cuboid;
use nalgebra::{Isometry3, Point3, Vector3};

fn close_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, tol: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < tol && a.rotation.angle_to(&b.rotation) < tol
}

#[test]
fn forward_kinematics_matches_the_drawing() {
    let arm = Arm::smart_six();
    // zero: upper arm up (450 + 590), elbow offset up (130), forearm forward (150 + 647.07),
    // flange 95 further along the forearm, flange z forward
    let f = arm.flange(&[0.0; 6]);
    let p = f.translation.vector;
    assert!(
        (p - Vector3::new(0.15 + 0.64707 + 0.095, 0.0, 0.45 + 0.59 + 0.13)).norm() < 1e-12,
        "{p:?}"
    );
    assert!((f.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
    // J1 = 90° turns it onto +y; J5 = −90° points the flange down (wrist centre fixed)
    let f = arm.flange(&[
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
    ]);
    let p = f.translation.vector;
    assert!(
        (p - Vector3::new(0.0, 0.15 + 0.64707, 1.17 - 0.095)).norm() < 1e-12,
        "{p:?}"
    );
    assert!((f.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    // J2 = −90° lays the upper arm forward: the elbow at 150 + 590 from the axis, 450 up
    let fr = arm.frames(&[0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]);
    assert!((fr[2].translation.vector - Vector3::new(0.74, 0.0, 0.45)).norm() < 1e-12);
}

#[test]
fn inverse_kinematics_inverts_forward_kinematics() {
    let arm = Arm::smart_six();
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let mut n_solutions = 0;
    for _ in 0..300 {
        let q: [f64; 6] = std::array::from_fn(|j| {
            let (lo, hi) = arm.limits[j];
            rng.uniform(lo, hi)
        });
        if q[4].abs() < 0.05 {
            continue; // the wrist singularity: checked below
        }
        let target = arm.flange(&q);
        let sols = arm.ik(&target, &q);
        assert!(!sols.is_empty(), "no IK for {q:?}");
        // the configuration itself comes first (nearest to the reference)
        assert!(joint_distance(&sols[0], &q) < 1e-7, "{:?} vs {q:?}", sols[0]);
        for s in &sols {
            assert!(arm.within_limits(s));
            assert!(close_pose(&arm.flange(s), &target, 1e-9));
        }
        n_solutions += sols.len();
    }
    assert!(n_solutions > 300, "several branches expected: {n_solutions}");
    // wrist singular (J5 = 0): J4 kept from the reference, the pose still reached
    let q = [0.3, -0.4, 0.5, 0.7, 0.0, -0.2];
    let target = arm.flange(&q);
    let sols = arm.ik(&target, &q);
    assert!(close_pose(&arm.flange(&sols[0]), &target, 1e-9));
    assert!((sols[0][3] - 0.7).abs() < 1e-9);
    // out of reach: nothing
    let far = Isometry3::translation(3.0, 0.0, 0.5);
    assert!(arm.ik(&far, &[0.0; 6]).is_empty());
}

#[test]
fn rrt_connect_goes_around_a_wall() {
    let limits = [(-2.0, 2.0); 6];
    // the wall: |q0| < 0.3 unless q1 < −1 (a gap below)
    let valid = |q: &Q| !(q[0].abs() < 0.3 && q[1] > -1.0);
    let start = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let goal = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for seed in 0..5 {
        let o = RrtOptions {
            seed,
            ..Default::default()
        };
        let p = rrt_connect(&start, &goal, &limits, &valid, &o).expect("a path exists");
        assert_eq!(p[0], start);
        assert_eq!(p.last(), Some(&goal));
        // dense independent check of every segment
        for w in p.windows(2) {
            for k in 0..=1000 {
                let t = k as f64 / 1000.0;
                let q: Q = std::array::from_fn(|i| w[0][i] + (w[1][i] - w[0][i]) * t);
                // validity is checked every `resolution` (max-norm): nothing is deeper
                // inside the wall than that
                if q[0].abs() < 0.3 && q[1] > -1.0 {
                    let depth = (0.3 - q[0].abs()).min(q[1] + 1.0);
                    assert!(depth <= o.resolution, "through the wall at {q:?}");
                }
                assert!(q.iter().all(|x| x.abs() <= 2.0));
            }
        }
    }
    // no way through: an error, not a loop
    let closed = |q: &Q| q[0].abs() >= 0.3;
    let o = RrtOptions {
        max_iterations: 200,
        ..Default::default()
    };
    assert!(rrt_connect(&start, &goal, &limits, &closed, &o).is_err());
}

#[test]
fn collision_model_sees_table_and_objects() {
    let arm = Arm::smart_six();
    let g = Gripper::default();
    let home = arm.home();
    let check = Check {
        touching: None,
        ignore: None,
        held: None,
        held_above_table: false,
        opening: 0.05,
    };
    // home: TCP 1.17 − 0.095 − 0.14 above the table at z = 0 — free
    let w = World::new(&[cuboid([0.3, 0.3, 0.0], [0.35, 0.35, 0.05])], Some(0.0), 0.01).expect("a world");
    assert!(w.free(&arm, &g, &home, &check));
    // the table raised to 1.0 m cuts the gripper
    let w_hi = World::new(&[cuboid([0.3, 0.3, 0.0], [0.35, 0.35, 0.05])], Some(1.0), 0.01).expect("a world");
    assert!(!w_hi.free(&arm, &g, &home, &check));
    // an object around the TCP collides, unless it is the one being touched
    let tcp = tcp_for_flange(&g, &arm.flange(&home)).translation.vector;
    let c = [tcp.x - 0.1, tcp.y + 0.02, tcp.z - 0.03];
    let w2 = World::new(&[cuboid(c, [tcp.x + 0.1, tcp.y + 0.05, tcp.z + 0.03])], Some(0.0), 0.01).expect("a world");
    assert!(!w2.free(&arm, &g, &home, &check));
    assert!(w2.free(
        &arm,
        &g,
        &home,
        &Check {
            touching: Some(0),
            ..check
        }
    ));
}

#[test]
fn a_planned_pick_is_continuous_and_reaches_every_pose() {
    let arm = Arm::smart_six();
    let gr = Gripper::default();
    let obj = cuboid([-0.02, 0.87, 0.0], [0.02, 0.93, 0.08]);
    let other = cuboid([0.15, 0.85, 0.0], [0.25, 0.95, 0.15]);
    let plan = plan_grasps(
        &obj,
        None,
        std::slice::from_ref(&other),
        &gr,
        &GraspOptions {
            table_z: Some(0.0),
            ..Default::default()
        },
    )
    .expect("grasps");
    let grasps: Vec<GraspTarget> = plan
        .grasps
        .iter()
        .map(|g| GraspTarget {
            tcp: g.pose,
            opening: g.opening,
        })
        .collect();
    let world = World::new(&[obj.clone(), other], Some(0.0), 0.01).expect("a world");
    let reference = [0.0, 0.9, 0.0];
    let goal = [-0.25, 0.75, 0.0];
    let o = PickOptions::default();
    let p = plan_pick(&arm, &gr, &world, 0, &grasps, reference, goal, &arm.home(), &o).expect("plans");
    let s = &p.samples;
    assert_eq!(s[0].q, arm.home());
    let dt = 1.0 / o.rate;
    for w in s.windows(2) {
        assert!(w[1].t > w[0].t && w[1].t - w[0].t <= dt + 1e-9);
        assert!(w[1].phase >= w[0].phase);
        for j in 0..6 {
            // never faster than the joint's top speed
            assert!(
                (w[1].q[j] - w[0].q[j]).abs() / (w[1].t - w[0].t) <= arm.max_speed[j] * 1.001,
                "joint {j} at {}",
                w[0].t
            );
        }
    }
    for x in s {
        assert!(arm.within_limits(&x.q));
        // links above the table: points along each capsule (frames by FK)
        let f = arm.frames(&x.q);
        for i in 1..6 {
            let (a, b) = (f[i].translation.vector, f[i + 1].translation.vector);
            for k in 0..=10 {
                assert!(
                    (a + (b - a) * (k as f64 / 10.0)).z > 0.04,
                    "a link under the table at t = {}",
                    x.t
                );
            }
        }
    }
    let at = |t: f64| {
        s.iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .expect("samples")
    };
    let tcp = |q: &Q| tcp_for_flange(&gr, &arm.flange(q));
    // end of phase 2: at the grasp, jaws closed
    let e2 = at(p.phase_end[1]);
    assert!(close_pose(&tcp(&e2.q), &p.grasp_tcp, 1e-6));
    assert_eq!(e2.gripper, 0.0);
    // end of phase 3: lifted straight up by `lift`
    let e3 = tcp(&at(p.phase_end[2]).q);
    assert!((e3.translation.vector - p.grasp_tcp.translation.vector - Vector3::new(0.0, 0.0, o.lift)).norm() < 1e-6);
    // the release: the object's reference point carried onto the goal (plus the gap)
    let place = p.place_tcp.translation.vector - p.grasp_tcp.translation.vector;
    assert!(
        (place - (Vector3::from(goal) - Vector3::from(reference) + Vector3::new(0.0, 0.0, o.release_gap))).norm()
            < 1e-12
    );
    let e4 = tcp(&at(p.phase_end[3]).q);
    assert!(close_pose(
        &e4,
        &(nalgebra::Translation3::new(0.0, 0.0, o.lift) * p.place_tcp),
        1e-6
    ));
    let open_at = s
        .iter()
        .position(|x| x.phase == 5 && x.gripper > 0.0)
        .expect("the jaws open");
    assert!(close_pose(&tcp(&s[open_at].q), &p.place_tcp, 1e-6));
    // the held box stays above the table and clear of the other object while carried
    let held = p.grasp_tcp.inverse();
    for x in s.iter().filter(|x| x.phase == 4) {
        let pose = tcp(&x.q) * held;
        for v in &obj.vertices {
            let q = pose * Point3::from(*v);
            assert!(q.z > 0.0 + 0.01 - 1e-9);
            assert!(!(q.x > 0.15 - 0.01 && q.x < 0.25 + 0.01 && q.y > 0.85 - 0.01 && q.y < 0.95 + 0.01 && q.z < 0.16));
        }
    }
}
