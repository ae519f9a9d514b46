//! Live mode against the offline pipeline on a noisy simulated tabletop: fed one scan at
//! a time, the session's cloud is `transform_log`'s bit for bit, its finished mesh is
//! `scan_grid_mesh`'s (same `max_edge`), its plane `ransac_plane`'s on the same sample,
//! and its objects `euclidean_clusters`' (a kd-tree over the points above the plane).

use crate::common::builtin_log;
use lamina::live::{LiveParams, LiveSession};
use lamina::mesh::{scan_grid_mesh, GridMeshParams};
use lamina::neighbors::KdTree;
use lamina::scan::transform_log;
use lamina::segment::{euclidean_clusters, ransac_plane, ClusterParams};
use lamina::sim::SimConfig;

#[test]
fn live_equals_offline_on_the_tabletop() {
    let (cfg, log) = builtin_log("tabletop", 0.004, Some(0));
    let p = LiveParams::default();
    let mut live = LiveSession::new(cfg.scanner, cfg.hand_eye.clone(), p).expect("session");
    let mut objects_midway = 0;
    let rays = log.rays;
    for (s, pose) in log.poses.iter().enumerate() {
        live.push(&log.ranges[s * rays..(s + 1) * rays], pose).expect("scan");
        if s == log.poses.len() / 2 {
            objects_midway = live.objects().len();
            assert!(!live.triangles().is_empty());
        }
    }
    let mesh = live.finish().expect("finish");
    // the cloud
    let cloud = transform_log(&log.ranges, rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf");
    assert_eq!(live.cloud().points, cloud.points);
    assert_eq!(live.cloud().viewpoints, cloud.viewpoints);
    assert_eq!(live.cloud().scan, cloud.scan);
    assert_eq!(live.cloud().ray, cloud.ray);
    // the mesh, with the max_edge live mode chose from its first scans
    let offline = scan_grid_mesh(
        &cloud,
        &GridMeshParams {
            max_edge: Some(mesh.max_edge),
            ..Default::default()
        },
    )
    .expect("mesh");
    assert!(offline.passes == 1);
    assert_eq!(mesh.mesh.vertices, offline.mesh.vertices);
    assert_eq!(mesh.mesh.triangles, offline.mesh.triangles);
    assert!(mesh.mesh.triangles.len() > 50_000, "{}", mesh.mesh.triangles.len());
    // the early estimate of max_edge is near the offline default (whole grid)
    let default = scan_grid_mesh(&cloud, &GridMeshParams::default()).expect("mesh");
    assert!(
        (mesh.max_edge / default.max_edge - 1.0).abs() < 0.25,
        "{} vs {}",
        mesh.max_edge,
        default.max_edge
    );
    // the plane: RANSAC on the same evenly spaced sample
    let n = cloud.points.len();
    let sample: Vec<usize> = (0..p.plane_sample).map(|j| j * n / p.plane_sample).collect();
    let (plane, _) = ransac_plane(&cloud.points, &sample, &p.plane)
        .expect("ransac")
        .expect("a plane");
    let lp = live.plane().expect("live plane");
    let same = (0..3).all(|k| (lp.normal[k] - plane.normal[k]).abs() < 1e-12) && (lp.d - plane.d).abs() < 1e-12;
    let flipped = (0..3).all(|k| (lp.normal[k] + plane.normal[k]).abs() < 1e-12) && (lp.d + plane.d).abs() < 1e-12;
    assert!(same || flipped);
    assert!(lp.normal[2] > 0.99 && lp.d.abs() < 0.01, "the table z = 0: {lp:?}");
    // the objects: the points 1 cm – 0.5 m above it, clustered offline by a kd-tree
    let cand: Vec<usize> = (0..n)
        .filter(|&i| {
            let h = lp.distance(&cloud.points[i]);
            h > p.height.0 && h <= p.height.1
        })
        .collect();
    let sub: Vec<[f64; 3]> = cand.iter().map(|&i| cloud.points[i]).collect();
    let tree = KdTree::build(&sub);
    let cp = ClusterParams {
        tolerance: p.tolerance,
        min_size: p.min_object,
        max_size: usize::MAX,
    };
    let mut want = euclidean_clusters(&cloud.points, &cand, &tree, &cp).expect("clusters");
    want.sort_by_key(|c| c[0]);
    let got: Vec<Vec<usize>> = live
        .objects()
        .into_iter()
        .map(|c| c.into_iter().map(|i| i as usize).collect())
        .collect();
    assert_eq!(got, want);
    assert_eq!(got.len(), 5, "five objects on the table");
    assert!(objects_midway >= 1);
}

#[test]
fn live_refuses_bad_scans() {
    let cfg = SimConfig::default();
    let mut live = LiveSession::new(cfg.scanner, cfg.hand_eye.clone(), LiveParams::default()).expect("session");
    assert!(live.push(&[1.0; 3], &[0.0; 6]).is_err());
    let n = cfg.scanner.rays();
    assert!(live.push(&vec![1.0; n], &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).is_err());
    // an empty scan (no valid reading) is fine and breaks the grid
    assert_eq!(
        live.push(&vec![0.0; n], &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
            .expect("empty")
            .points,
        0
    );
}

fn jug_logs(seeds: &[u64]) -> (SimConfig, Vec<lamina::scan::ScanLog>) {
    let runs: Vec<_> = seeds.iter().map(|&s| builtin_log("jug", 0.004, Some(s))).collect();
    let cfg = runs[0].0.clone();
    (cfg, runs.into_iter().map(|r| r.1).collect())
}

#[test]
fn a_pose_jump_breaks_the_grid() {
    let (cfg, logs) = jug_logs(&[1]);
    let log = &logs[0];
    let rays = log.rays;
    let half = log.poses.len() / 2;
    let mut live = LiveSession::new(cfg.scanner, cfg.hand_eye.clone(), LiveParams::default()).expect("session");
    let mut jumps = 0;
    for s in 0..log.poses.len() {
        // the second half seen from 30 cm further along x: a jump at `half`
        let mut pose = log.poses[s];
        if s >= half {
            pose[0] += 0.3;
        }
        let u = live.push(&log.ranges[s * rays..(s + 1) * rays], &pose).expect("scan");
        jumps += u.jumped as usize;
        assert_eq!(u.jumped, s == half, "scan {s}");
    }
    assert_eq!(jumps, 1);
    let m = live.finish().expect("finish");
    // no triangle joins a reading before the jump to one after it
    let scan_of = |v: u32| live.cloud().scan.as_ref().expect("scan ids")[m.source[v as usize] as usize] as usize;
    let mut across = 0;
    for t in &m.mesh.triangles {
        let before = t.iter().filter(|&&v| scan_of(v) < half).count();
        across += (before != 0 && before != 3) as usize;
    }
    assert_eq!(across, 0);
    assert!(m.mesh.triangles.len() > 1000);
}

#[test]
fn duplicate_suppression_bounds_a_long_run() {
    // the arm sweeps the jug back and forth 48 times (four noise draws, alternately
    // forward and backward): with dedup the cloud stops growing after the first sweeps
    let (cfg, logs) = jug_logs(&[1, 2, 3, 4]);
    let r = 0.004;
    let p = LiveParams {
        dedup: Some(r),
        ..Default::default()
    };
    let mut live = LiveSession::new(cfg.scanner, cfg.hand_eye.clone(), p).expect("session");
    let rays = logs[0].rays;
    let mut after = vec![];
    let mut scans = 0;
    for sweep in 0..48 {
        let log = &logs[sweep % 4];
        let order: Vec<usize> = if sweep % 2 == 0 {
            (0..log.poses.len()).collect()
        } else {
            (0..log.poses.len()).rev().collect()
        };
        for s in order {
            live.push(&log.ranges[s * rays..(s + 1) * rays], &log.poses[s])
                .expect("scan");
            scans += 1;
        }
        after.push(live.cloud().len());
    }
    let one_sweep = after[0];
    let last = *after.last().expect("sweeps");
    assert!(scans > 10_000, "{scans}");
    // bounded: the last 24 sweeps add under 2 % of the first sweep's points, and the total
    // is under 3 × one sweep (without dedup it would be 48 ×)
    assert!(last - after[23] < one_sweep / 50, "{after:?}");
    assert!(last < 3 * one_sweep, "{after:?}");
    // every turn of the sweep started a new pass
    assert!(live.passes() >= 48, "{}", live.passes());
    // the first sweep kept its whole grid (nothing of its own pass is a duplicate)
    assert_eq!(
        one_sweep,
        (0..logs[0].poses.len() * rays)
            .filter(|&i| cfg.scanner.is_valid(logs[0].ranges[i]))
            .count()
    );
    // the bound's premise, checked by brute force on a sample: points of different
    // sweeps (so of different passes) are more than r apart
    let pts = &live.cloud().points;
    let sweep_of = |i: usize| after.iter().position(|&n| i < n).expect("a sweep");
    for i in (0..pts.len()).step_by(53) {
        for j in 0..pts.len() {
            if sweep_of(j) != sweep_of(i) {
                let d2: f64 = (0..3).map(|k| (pts[i][k] - pts[j][k]).powi(2)).sum();
                assert!(d2 > r * r, "points {i} and {j}");
            }
        }
    }
}
