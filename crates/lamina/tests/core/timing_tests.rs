//! Clocks, counters, the lower-envelope fit and per-ray projection, against constructed
//! truths.

use lamina::frames::HandEye;
use lamina::scan::{transform_log, transform_rays, Scanner};
use lamina::timing::{fit_clock, Counter16, CounterStep, OnlineConfig, OnlineSync, PoseTrack, Unwrap32};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn unwrap_and_counters() {
    let mut u = Unwrap32::default();
    assert_eq!(u.push(u32::MAX - 5), (u32::MAX - 5) as u64);
    assert_eq!(u.push(10), (1u64 << 32) + 10);
    // a reordered telegram from before the wrap keeps its epoch
    assert_eq!(u.push(u32::MAX - 2), (u32::MAX - 2) as u64);
    assert_eq!(u.push(20), (1u64 << 32) + 20);
    let mut c = Counter16::default();
    assert_eq!(c.push(65_534), CounterStep::Next { lost: 0 });
    assert_eq!(c.push(65_535), CounterStep::Next { lost: 0 });
    assert_eq!(c.push(2), CounterStep::Next { lost: 2 });
    assert_eq!(c.push(2), CounterStep::Repeat);
    assert_eq!(c.push(1), CounterStep::Old);
}

#[test]
fn clock_fit_recovers_offset_and_drift_under_jitter() {
    let mut g = ChaCha8Rng::seed_from_u64(5);
    // device clock runs 100 ppm slow against the host; start-up offset 1234.5 s
    let (offset, drift) = (1234.5, 1e-4);
    let dev: Vec<f64> = (0..6000).map(|i| 10.0 + i as f64 / 600.0).collect();
    let host: Vec<f64> = dev
        .iter()
        .map(|&d| {
            let delay = 0.0005 + g.random::<f64>() * 0.003; // ≥ 0.5 ms, up to 3.5 ms
            offset + d * (1.0 + drift) + delay
        })
        .collect();
    let f = fit_clock(&dev, &host).expect("fit");
    for &d in &[dev[0], dev[3000], dev[5999]] {
        let truth = offset + d * (1.0 + drift) + 0.0005; // the minimum latency is not observable
        assert!((f.host(d) - truth).abs() < 50e-6, "error {} s", f.host(d) - truth);
    }
    assert!((f.drift - drift).abs() < 2e-6, "drift {}", f.drift);
    assert!(f.residual_median > 0.001 && f.residual_median < 0.0025);
    assert!(f.uncertainty < 1e-4 && f.uncertainty >= 0.0);
    // bad input
    assert!(fit_clock(&[1.0], &[1.0]).is_err());
    assert!(fit_clock(&[1.0, 1.0], &[1.0, 2.0]).is_err());
    assert!(fit_clock(&[1.0, f64::NAN], &[1.0, 2.0]).is_err());
}

#[test]
fn pose_track_interpolates_and_never_guesses() {
    // a tool moving on a line at 0.5 m/s, turning at 0.2 rad/s about z, sampled at 500 Hz
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.002).collect();
    let p: Vec<[f64; 6]> = t.iter().map(|&s| [0.5 * s, 0.2, 0.3, 0.2 * s, 0.7, 0.1]).collect();
    let tr = PoseTrack::new(&t, &p).expect("track");
    let q = tr.at(0.1011).expect("inside");
    assert!((q[0] - 0.5 * 0.1011).abs() < 1e-12);
    assert!((q[3] - 0.2 * 0.1011).abs() < 1e-9, "{}", q[3]);
    assert!(tr.at(0.198 + 0.0015).is_some()); // within one period beyond the last sample
    assert!(tr.at(0.198 + 0.0025).is_none());
    assert!(tr.at(-0.0025).is_none());
    // a gap of 10 periods: nothing inside it
    let t2: Vec<f64> = t.iter().map(|&s| if s > 0.1 { s + 0.02 } else { s }).collect();
    let tr2 = PoseTrack::new(&t2, &p).expect("track");
    assert!(tr2.at(0.11).is_none());
    assert!(PoseTrack::new(&[0.0, -1.0], &p[..2]).is_err());
}

#[test]
fn per_ray_projection_matches_brute_force() {
    let sc = Scanner::default();
    let he = HandEye::default();
    let n = sc.rays();
    let ranges: Vec<f64> = (0..2 * n).map(|i| 0.8 + (i % 37) as f64 * 0.03).collect();
    let first = [[0.1, 0.9, 1.1, 0.2, 2.9, -0.4], [0.2, 0.8, 1.0, 0.1, 3.0, 0.0]];
    let last = [[0.1005, 0.9, 1.1002, 0.21, 2.89, -0.41], [0.2, 0.8, 1.0, 0.1, 3.0, 0.0]];
    let c = transform_rays(&ranges, n, &first, &last, &sc, &he).expect("rays");
    // scan 1 does not move: the per-scan projection
    let c1 = transform_log(&ranges[n..], n, &first[1..], &sc, &he).expect("log");
    let off = c
        .scan
        .as_ref()
        .expect("scan")
        .iter()
        .position(|&s| s == 1)
        .expect("scan 1");
    for (a, b) in c.points[off..].iter().zip(&c1.points) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-12);
        }
    }
    // scan 0, ray k: brute force with the pose interpolated independently (ZYZ matrices
    // through nalgebra's own slerp)
    use nalgebra::{Rotation3, UnitQuaternion, Vector3};
    let rot = |p: &[f64; 6]| {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(lamina::frames::zyz_to_matrix(
            p[3], p[4], p[5],
        )))
    };
    for (j, &k) in c.ray.as_ref().expect("ray")[..off].iter().enumerate() {
        let f = k as f64 / (n - 1) as f64;
        let q = rot(&first[0]).slerp(&rot(&last[0]), f);
        let o = Vector3::new(first[0][0], first[0][1], first[0][2]) * (1.0 - f)
            + Vector3::new(last[0][0], last[0][1], last[0][2]) * f;
        let m = he.matrix();
        let (s, cth) = sc.angle(k as usize).sin_cos();
        let rho = ranges[k as usize];
        let pl = nalgebra::Vector4::new(rho * s, rho * cth, 0.0, 1.0);
        let pt = m * pl;
        let w = q * Vector3::new(pt.x, pt.y, pt.z) + o;
        for i in 0..3 {
            assert!((c.points[j][i] - w[i]).abs() < 1e-12, "ray {k}");
        }
    }
}

#[test]
fn arm_motion_agrees_with_the_rigs_acquisitions() {
    use lamina::io::read_path_str;
    use lamina::sim::{follow, ArmMotion};
    let traj = read_path_str(
        "100 800 1200 0 180 0\n1 50 20\n400 800 1100 10 170 5\n0 30 50\n400 900 1100 10 170 -20\n1 40 10\n100 900 1200 0 180 0\n",
        "t.path",
    )
    .expect("path");
    let acq = follow(&traj, &Scanner::default()).expect("follow");
    let m = ArmMotion::new(&traj).expect("motion");
    for (s, p) in acq.stamps.iter().zip(&acq.poses) {
        let q = m.at(*s);
        for i in 0..6 {
            assert!((q[i] - p[i]).abs() < 1e-9, "{i}: {} vs {}", q[i], p[i]);
        }
    }
    // waits before the start and after the end
    let first = traj.pose_si(0);
    let a = m.at(-1.0);
    assert!((a[0] - first[0]).abs() < 1e-12);
    let z = m.at(m.duration() + 5.0);
    assert!((z[0] - traj.pose_si(traj.segments.len())[0]).abs() < 1e-12);
}

#[test]
fn live_sessions_project_moving_scans_as_the_offline_path_does() {
    use lamina::live::{LiveParams, LiveSession};
    let sc = Scanner::default();
    let he = HandEye::default();
    let n = sc.rays();
    let ranges: Vec<f64> = (0..3 * n).map(|i| 0.9 + (i % 23) as f64 * 0.02).collect();
    let first = [
        [0.1, 0.9, 1.1, 0.2, 2.9, -0.4],
        [0.11, 0.9, 1.1, 0.2, 2.9, -0.4],
        [0.12, 0.9, 1.1, 0.2, 2.9, -0.4],
    ];
    let last = [
        [0.105, 0.9, 1.1, 0.21, 2.9, -0.41],
        [0.115, 0.9, 1.1, 0.21, 2.9, -0.41],
        [0.125, 0.9, 1.1, 0.2, 2.9, -0.4],
    ];
    let offline = transform_rays(&ranges, n, &first, &last, &sc, &he).expect("rays");
    let mut live = LiveSession::new(sc, he.clone(), LiveParams::default()).expect("session");
    for s in 0..3 {
        live.push_moving(&ranges[s * n..(s + 1) * n], &first[s], Some(&last[s]))
            .expect("push");
    }
    assert_eq!(live.cloud().len(), offline.points.len());
    for (a, b) in live.cloud().points.iter().zip(&offline.points) {
        assert_eq!(a, b);
    }
}

#[test]
fn online_sync_releases_scans_with_the_true_poses() {
    // host time h; scanner clock d = 50 + (h − 2)·(1 − 80e-6); controller c = 700 + h.
    // The tool moves along x at 0.5 m/s and turns about z at 0.2 rad/s. Telegrams are
    // 0.5–3.5 ms late, arm packets 0.5–1.5 ms; the scanner's latency floor (0.5 ms) is
    // as the arm's: both fits map onto host time + 0.5 ms, and the poses agree.
    let mut g = ChaCha8Rng::seed_from_u64(11);
    let dev = |h: f64| 50.0 + (h - 2.0) * (1.0 - 80e-6);
    let pose = |h: f64| [0.5 * h, 0.1, 0.8, 0.2 * h, 0.3, -0.1];
    let (first_s, last_s) = (0.0002, 0.0018);
    let cfg = OnlineConfig {
        window_s: 5.0,
        refit_s: 0.25,
        first_ray_s: first_s,
        last_ray_s: last_s,
        max_pending: 64,
    };
    let mut sync = OnlineSync::new(cfg).expect("config");
    // events in host-arrival order: scans every 1/500 s, arm samples every 1/250 s
    let mut ev: Vec<(f64, bool, f64)> = Vec::new(); // arrival, is_scan, true time
    for i in 0..4000 {
        let t0 = i as f64 / 500.0; // scan zero index, host time
        ev.push((t0 + 0.002 + 0.0005 + g.random::<f64>() * 0.003, true, t0));
    }
    for j in 0..2000 {
        let t = j as f64 / 250.0;
        ev.push((t + 0.0005 + g.random::<f64>() * 0.001, false, t));
    }
    ev.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut released = Vec::new();
    for (id, &(arr, scan, t)) in ev.iter().enumerate() {
        if scan {
            let tx = t + 0.002; // the telegram leaves 2 ms after the zero index
            sync.add_scan(id as u64, dev(t), dev(tx), arr, vec![1.0; 4])
                .expect("scan");
        } else {
            sync.add_sample(700.0 + t, arr, pose(t)).expect("sample");
        }
        for r in sync.drain(arr) {
            released.push((ev[r.id as usize].2, r));
        }
    }
    assert!(released.len() > 3900, "{} of 4000 released", released.len());
    assert!(sync.pending() < 64);
    // after the first seconds (the fits settle), every scan leaves with the poses at
    // its first and last ray: linear motion, so the arm samples interpolate exactly
    let mut worst: f64 = 0.0;
    for (t, r) in released.iter().filter(|(t, _)| *t > 2.0) {
        for (got, want) in [(r.first, pose(t + first_s)), (r.last, pose(t + last_s))] {
            worst = worst.max(((got[0] - want[0]).powi(2) + (got[1] - want[1]).powi(2)).sqrt());
        }
        let want = t + first_s + 0.0005;
        assert!((r.t_first - want).abs() < 3e-4, "t_first {} vs {want}", r.t_first);
    }
    // the envelope's residual scatter (fastest of 16 within 3 ms, per block) is ≲ 0.3 ms,
    // 0.15 mm at 0.5 m/s
    assert!(worst < 2e-4, "worst position error {worst} m");
    // released in order, each once
    let ids: Vec<u64> = released.iter().map(|(_, r)| r.id).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn online_sync_is_bounded_and_drops_what_it_cannot_pose() {
    let cfg = OnlineConfig {
        window_s: 1.0,
        refit_s: 0.1,
        first_ray_s: 0.0,
        last_ray_s: 0.001,
        max_pending: 10,
    };
    let mut sync = OnlineSync::new(cfg).expect("config");
    // scans but no arm: at most 10 wait, the rest are dropped as backlog
    for i in 0..100 {
        let t = i as f64 * 0.01;
        sync.add_scan(i, t, t + 0.001, t + 0.002, vec![]).expect("scan");
        assert!(sync.drain(t + 0.002).is_empty());
    }
    assert_eq!(sync.pending(), 10);
    assert_eq!(sync.dropped_backlog, 90);
    // non-finite input is refused, not taken
    assert!(sync.add_sample(f64::NAN, 0.0, [0.0; 6]).is_err());
    assert!(sync.add_scan(0, f64::INFINITY, 0.0, 0.0, vec![]).is_err());
    assert!(OnlineSync::new(OnlineConfig { window_s: 0.0, ..cfg }).is_err());
    // an arm that stalls for 0.5 s: the scans inside the gap cannot be posed
    let mut sync = OnlineSync::new(OnlineConfig {
        max_pending: 1000,
        ..cfg
    })
    .expect("config");
    let mut got = 0;
    for k in 0..2000 {
        let h = k as f64 * 0.001;
        if k % 4 == 0 && !(800..1300).contains(&k) {
            sync.add_sample(h, h, [h, 0.0, 0.0, 0.0, 0.0, 0.0]).expect("sample");
        }
        if k % 5 == 0 {
            sync.add_scan(k as u64, h, h + 0.001, h + 0.001, vec![]).expect("scan");
        }
        got += sync.drain(h + 0.001).len();
    }
    assert!(sync.dropped_no_pose >= 90, "dropped {}", sync.dropped_no_pose);
    assert!(got > 250, "released {got}");
}
