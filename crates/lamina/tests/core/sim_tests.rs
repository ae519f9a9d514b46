use crate::common::Rng;
use lamina::frames::HandEye;
use lamina::geom::TriMesh;
use lamina::io::{PathSegment, Trajectory};
use lamina::scan::{transform_log, Scanner};
use lamina::sim::*;

fn brute(m: &TriMesh, o: [f64; 3], d: [f64; 3]) -> Option<f64> {
    // ray-plane then barycentric inside test, by hand
    let mut best: Option<f64> = None;
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| nalgebra::Vector3::from(m.vertices[i as usize]));
        let n = (b - a).cross(&(c - a));
        let dv = nalgebra::Vector3::from(d);
        let ov = nalgebra::Vector3::from(o);
        let den = n.dot(&dv);
        if den.abs() < 1e-18 {
            continue;
        }
        let s = n.dot(&(a - ov)) / den;
        if s <= 0.0 {
            continue;
        }
        let p = ov + dv * s;
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|(u, v)| (v - u).cross(&(p - u)).dot(&n) >= -1e-12 * n.norm_squared());
        if inside && best.is_none_or(|x| s < x) {
            best = Some(s);
        }
    }
    best
}

#[test]
fn bvh_finds_the_same_nearest_hits_as_brute_force() {
    let mut g = Rng(42);
    let mut m = shapes::sphere([0.0, 0.0, 0.0], 0.3, 0.6);
    m.append(&shapes::cuboid([0.2, -0.1, -0.1], [0.6, 0.1, 0.5]));
    m.append(&shapes::capsule([-0.5, 0.0, 0.0], [-0.2, 0.3, 0.4], 0.05, 0.5));
    let bvh = Bvh::build(&m);
    let mut hits = 0;
    for _ in 0..3000 {
        let o = [g.uniform(-2.0, 2.0), g.uniform(-2.0, 2.0), g.uniform(-2.0, 2.0)];
        let target = [g.uniform(-0.5, 0.6), g.uniform(-0.3, 0.3), g.uniform(-0.3, 0.5)];
        let d = [target[0] - o[0], target[1] - o[1], target[2] - o[2]];
        let want = brute(&m, o, d);
        let got = bvh.cast(o, d, 0.0, f64::INFINITY).map(|h| h.t);
        match (want, got) {
            (Some(a), Some(b)) => {
                hits += 1;
                assert!((a - b).abs() < 1e-9, "t {a} vs {b}");
            }
            (None, None) => {}
            (a, b) => panic!("brute {a:?} vs bvh {b:?} for {o:?} {d:?}"),
        }
    }
    assert!(hits > 1500, "most rays aim at the objects: {hits}");
    // the closed primitives are oriented outward: positive volume
    assert!(shapes::sphere([0.0; 3], 1.0, 1.0).signed_volume() > 4.0);
    assert!(shapes::capsule([0.0; 3], [0.0, 0.0, 1.0], 0.1, 1.0).signed_volume() > 0.0);
    assert!(shapes::tube(&[[0.0; 3], [0.0, 0.0, 1.0], [0.0, 1.0, 1.0]], 0.1, 1.0).signed_volume() > 0.0);
    for name in shapes::BUILTIN_OBJECTS {
        let o = shapes::builtin(name, 1.0).expect("builtin");
        let (lo, hi) = o.bounds().expect("non-empty");
        assert!(lo[2].abs() < 1e-9, "{name} stands on z = 0");
        let longest = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        assert!((0.15..=0.28).contains(&longest), "{name}: {longest}");
        assert!(o.signed_volume() > 0.0, "{name} oriented outward");
    }
}

fn straight(from: [f64; 6], to: [f64; 6], steps: u32, speed: f64) -> Trajectory {
    Trajectory {
        poses_mm_deg: vec![from, to],
        segments: vec![PathSegment {
            laser_on: true,
            steps,
            speed,
        }],
    }
}

#[test]
fn the_arm_interpolates_linearly_and_stamps_by_speed() {
    let t = straight(
        [0.0, 0.0, 1000.0, 90.0, 90.0, 0.0],
        [400.0, 0.0, 1000.0, 90.0, 90.0, 20.0],
        4,
        10.0,
    );
    let acq = follow(&t, &Scanner::default()).expect("valid");
    assert_eq!(acq.poses.len(), 4);
    // 0.4 m at 10% of 2 m/s = 2 s (the 20° turn takes 20°/18°/s ≈ 1.11 s)
    for (j, p) in acq.poses.iter().enumerate() {
        let f = j as f64 / 4.0;
        assert!((p[0] - 0.4 * f).abs() < 1e-12 && (p[2] - 1.0).abs() < 1e-12);
        assert!(
            (p[5] - (20.0 * f).to_radians()).abs() < 1e-9,
            "slerp about one axis is linear in angle"
        );
        assert!((acq.stamps[j] - 2.0 * f).abs() < 1e-12);
    }
    let stopped = straight([0.0; 6], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 3, 0.0);
    assert!(follow(&stopped, &Scanner::default())
        .expect_err("speed 0")
        .to_string()
        .contains("speed 0"));
    let fast = straight([0.0; 6], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 10_000, 100.0);
    assert_eq!(
        follow(&fast, &Scanner::default()).expect("ok").warnings.len(),
        1,
        "20 kHz is beyond the scanner"
    );
}

fn plane_scene(h: f64) -> Scene {
    Scene {
        table: Some(Table {
            height: h,
            center: [0.0, 0.9],
            size: [3.0, 3.0],
            thickness: None,
        }),
        objects: vec![],
    }
}

#[test]
fn a_table_at_known_height_comes_back_at_that_height() {
    let scene = plane_scene(0.1);
    let traj = straight(
        [-300.0, 900.0, 1300.0, 90.0, 90.0, -10.0],
        [300.0, 900.0, 1300.0, 90.0, 90.0, 10.0],
        50,
        5.0,
    );
    let cfg = SimConfig {
        noise: None,
        ..Default::default()
    };
    let (log, _) = simulate(&scene, &traj, &cfg).expect("sim");
    let c = transform_log(&log.ranges, log.rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf");
    assert_eq!(c.len(), 50 * 141, "every ray sees the plane");
    assert!(c.points.iter().all(|p| (p[2] - 0.1).abs() < 1e-9));
}

#[test]
fn noise_is_reproducible_and_independent_of_chunking() {
    let scene = Scene::builtin("t", 1.0).expect("scene");
    let traj = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            spacing: 0.01,
            ..Default::default()
        },
    )
    .expect("sweep");
    let acq = follow(&traj, &Scanner::default()).expect("follow");
    let bvh = Bvh::build(&scene.ground_truth());
    let sim = LaserSim {
        bvh: &bvh,
        scanner: Scanner::default(),
        hand_eye: HandEye::default(),
        noise: Some(NoiseModel::lms400()),
        seed: 3,
    };
    let whole = sim.run(&acq.poses, 0);
    let k = acq.poses.len() / 3;
    let mut parts = sim.run(&acq.poses[..k], 0);
    parts.extend(sim.run(&acq.poses[k..], k as u64));
    assert_eq!(whole, parts);
    let other = LaserSim { seed: 4, ..sim };
    assert_ne!(whole, other.run(&acq.poses, 0));
}

#[test]
fn range_noise_matches_the_model() {
    // the sensor looks straight down at a plane 1.2 m below: the range residual is
    // bias (per scan) + N(0, σ(1.2 m)); σ(1.2) = 3 + 7·(0.5/2.3) mm
    let scene = plane_scene(0.0);
    let he = HandEye::default();
    let h = 1.2;
    let d = nalgebra::Vector3::from(he.translation());
    // α = 90°, β = 90°, γ = 0 points the optical axis down; place the laser at z = h
    let r = lamina::frames::zyz_to_matrix(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2, 0.0);
    let pos = nalgebra::Vector3::new(0.0, 0.9, h) - r * d;
    let p = [pos.x * 1e3, pos.y * 1e3, pos.z * 1e3, 90.0, 90.0, 0.0];
    let mut q = p;
    q[0] += 100.0;
    let traj = straight(p, q, 4000, 1.0);
    let cfg = SimConfig {
        seed: 17,
        ..Default::default()
    };
    let (noisy, _) = simulate(&scene, &traj, &cfg).expect("sim");
    let (exact, _) = simulate(
        &scene,
        &traj,
        &SimConfig {
            noise: None,
            ..cfg.clone()
        },
    )
    .expect("sim");
    let model = NoiseModel::lms400();
    // centre ray only (jitter changes its true range by < 2e-9 m at 0.1°)
    let k = 70;
    let res: Vec<f64> = (0..noisy.len()).map(|s| noisy.scan(s)[k] - exact.scan(s)[k]).collect();
    let mean = res.iter().sum::<f64>() / res.len() as f64;
    assert!(mean.abs() < 0.0004, "bias is zero-mean over scans: {mean}");
    // per-scan bias is common to all rays of a scan: remove it with the scan's mean over
    // the central 21 rays, then the spread is the statistical σ
    let mut ss = 0.0;
    let mut n = 0.0;
    for s in 0..noisy.len() {
        let rr: Vec<f64> = (60..81).map(|k| noisy.scan(s)[k] - exact.scan(s)[k]).collect();
        let m = rr.iter().sum::<f64>() / rr.len() as f64;
        ss += rr.iter().map(|v| (v - m).powi(2)).sum::<f64>();
        n += (rr.len() - 1) as f64;
    }
    let sigma = (ss / n).sqrt();
    let want = model.sigma(h); // the ranges of rays 60…80 differ from h by < 1.6%
    assert!((sigma / want - 1.0).abs() < 0.05, "σ = {sigma}, model {want}");
    assert!(((0.003 + 0.007 * 0.5 / 2.3) - want).abs() < 1e-15);
    // bias spread: uniform ±4 mm has std 4/√3 mm
    let biases: Vec<f64> = (0..noisy.len())
        .map(|s| (60..81).map(|k| noisy.scan(s)[k] - exact.scan(s)[k]).sum::<f64>() / 21.0)
        .collect();
    let bm = biases.iter().sum::<f64>() / biases.len() as f64;
    let bs = (biases.iter().map(|b| (b - bm).powi(2)).sum::<f64>() / (biases.len() - 1) as f64).sqrt();
    let want_b = (0.004f64.powi(2) / 3.0 + want * want / 21.0).sqrt();
    assert!((bs / want_b - 1.0).abs() < 0.1, "bias std {bs} vs {want_b}");
    assert!(biases.iter().all(|b| b.abs() < 0.004 + 5.0 * want / 21f64.sqrt()));
}

#[test]
fn misses_and_out_of_range_readings_are_reported_as_zero() {
    // a plane 5 m below: beyond the 3 m limit, every reading is the invalid 0
    let scene = plane_scene(-5.0);
    let traj = straight(
        [0.0, 900.0, 0.0, 90.0, 90.0, 0.0],
        [10.0, 900.0, 0.0, 90.0, 90.0, 0.0],
        3,
        1.0,
    );
    let (log, _) = simulate(&scene, &traj, &SimConfig::default()).expect("sim");
    assert!(log.ranges.iter().all(|&r| r == 0.0));
    // looking up: nothing at all
    let traj = straight(
        [0.0, 900.0, 0.0, 90.0, -90.0, 0.0],
        [10.0, 900.0, 0.0, 90.0, -90.0, 0.0],
        3,
        1.0,
    );
    let (log, _) = simulate(&plane_scene(-1.0), &traj, &SimConfig::default()).expect("sim");
    assert!(log.ranges.iter().all(|&r| r == 0.0));
}

#[test]
fn scene_toml_places_objects_on_the_table() {
    let d = crate::common::tmpdir();
    let text = "[table]\nheight = 0.05\ncenter = [0.0, 0.9]\nsize = [1.2, 0.8]\nkind = \"box\"\n\n[[object]]\nbuiltin = \"jug\"\nfit = 0.3\nposition = [0.1, 0.95]\nrotation_zyz_deg = [30, 0, 0]\n";
    let file = d.path().join("s.toml");
    let read = |t: &str| {
        std::fs::write(&file, t).expect("write");
        lamina::io::read_scene(&file)
    };
    let s = read(text).expect("scene");
    let (lo, hi) = s.objects[0].mesh.bounds().expect("mesh");
    assert!((lo[2] - 0.05).abs() < 1e-12, "rests on the table");
    let longest = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    assert!(
        longest <= 0.3 + 1e-9 && longest > 0.25,
        "fit before rotation: {longest}"
    );
    assert!(((lo[0] + hi[0]) / 2.0 - 0.1).abs() < 1e-12 && ((lo[1] + hi[1]) / 2.0 - 0.95).abs() < 1e-12);
    for (bad, want) in [
        ("[[object]]\nbuiltin = \"cat\"\n", "unknown builtin 'cat'"),
        ("[[object]]\nmesh = \"none.obj\"\n", "no such file"),
        ("[[object]]\nbuiltin = \"t\"\nfit = 0.1\nscale = 2\n", "not both"),
        (
            "[[object]]\nbuiltin = \"t\"\nposition = [1]\n",
            "`position` must be 2 numbers",
        ),
        ("[tabel]\n", "unknown key 'tabel'"),
        ("[table]\nkind = \"round\"\n", "not 'plane' or 'box'"),
        ("", "neither a [table] nor any [[object]]"),
        ("[table\n", "s.toml"),
    ] {
        let e = read(bad).expect_err(bad).to_string();
        assert!(e.contains(want), "got «{e}», want «{want}»");
    }
}

#[test]
fn sweeps_vary_only_x_z_and_gamma() {
    let scene = Scene::builtin("tabletop", 1.0).expect("scene");
    let t = thesis_sweep(&scene, &HandEye::default(), &SweepParams::default()).expect("sweep");
    let p0 = t.poses_mm_deg[0];
    for p in &t.poses_mm_deg {
        assert!((p[1] - p0[1]).abs() < 1e-9 && p[3] == 90.0 && p[4] == 90.0);
    }
    assert!(t.poses_mm_deg.iter().any(|p| (p[5] - p0[5]).abs() > 10.0));
    let multi = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            passes: 3,
            ..Default::default()
        },
    )
    .expect("sweep");
    let alphas: std::collections::BTreeSet<i64> = multi.poses_mm_deg.iter().map(|p| p[3].round() as i64).collect();
    assert_eq!(alphas.into_iter().collect::<Vec<_>>(), vec![90, 150, 210]);
    assert_eq!(multi.segments.iter().filter(|s| !s.laser_on).count(), 2);
    assert!(thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            passes: 5,
            ..Default::default()
        }
    )
    .is_err());
}
