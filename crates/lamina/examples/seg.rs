use lamina::frames::HandEye;
use lamina::scan::*;
use lamina::segment::*;
use lamina::sim::*;
fn main() {
    let scene = Scene::builtin("tabletop", 1.0).unwrap();
    let spacing: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.002);
    let passes: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(1);
    let traj = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            spacing,
            passes,
            ..Default::default()
        },
    )
    .unwrap();
    let (log, _) = simulate(&scene, &traj, &SimConfig::default()).unwrap();
    let cloud = transform_log(
        &log.ranges,
        log.rays,
        &log.poses,
        &Scanner::default(),
        &HandEye::default(),
    )
    .unwrap();
    println!("points {}", cloud.len());
    let near = |c: &Cloud| {
        c.points
            .iter()
            .filter(|p| (p[0] + 0.3).abs() < 0.05 && (p[1] - 1.02).abs() < 0.03 && p[2] > 0.03 && p[2] < 0.19)
            .count()
    };
    println!("doll body raw {}", near(&cloud));
    let mut cfg = PipelineConfig::default();
    for kv in std::env::args().skip(3) {
        let (k, v) = kv.split_once('=').unwrap();
        cfg.set(k, v).unwrap();
    }
    let t = std::time::Instant::now();
    let r = run_pipeline(&cloud, &cfg).unwrap();
    println!("pipeline {:?}", t.elapsed());
    for s in &r.stages {
        println!("  {} {} -> {} {:.3}s", s.name, s.points_in, s.points_out, s.seconds);
    }
    for p in &r.planes {
        println!("plane {:?} inl {} rms {:.5}", p.plane, p.inliers, p.rms);
    }
    println!("doll body filtered {}", near(&r.filtered));
    for (i, c) in r.clusters.iter().enumerate() {
        println!("   doll-body pts in cluster {}", near(c));
        let n = c.len() as f64;
        let m = c
            .points
            .iter()
            .fold([0.0; 3], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]);
        println!("cluster {i}: {} at {:?}", c.len(), m);
    }
    for o in &scene.objects {
        let (lo, hi) = o.mesh.bounds().unwrap();
        println!(
            "{} center {:?}",
            o.name,
            [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0]
        );
    }
}
#[allow(dead_code)]
fn x() {}
