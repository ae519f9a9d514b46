use lamina::frames::HandEye;
use lamina::scan::*;
use lamina::sim::*;
fn main() {
    let t0 = std::time::Instant::now();
    let scene = Scene::builtin("tabletop", 1.0).unwrap();
    let gt = scene.ground_truth();
    println!("tris {}", gt.triangles.len());
    let traj = thesis_sweep(&scene, &HandEye::default(), &SweepParams::default()).unwrap();
    println!("poses {} steps {}", traj.poses_mm_deg.len(), traj.segments[0].steps);
    let (log, w) = simulate(&scene, &traj, &SimConfig::default()).unwrap();
    println!("scans {} warn {:?} {:?}", log.len(), w.len(), w.first());
    let cloud = transform_log(
        &log.ranges,
        log.rays,
        &log.poses,
        &Scanner::default(),
        &HandEye::default(),
    )
    .unwrap();
    println!("points {} in {:?}", cloud.len(), t0.elapsed());
    let (mut lo, mut hi) = ([1e9f64; 3], [-1e9f64; 3]);
    for p in &cloud.points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    println!("bounds {:?} {:?}", lo, hi);
    let above = cloud.points.iter().filter(|p| p[2] > 0.01).count();
    println!("above table {}", above);
    for n in lamina::sim::shapes::BUILTIN_OBJECTS {
        let m = lamina::sim::shapes::builtin(n, 1.0).unwrap();
        let (lo, hi) = m.bounds().unwrap();
        println!(
            "{n} {:?} {:?} tris {} vol {}",
            lo,
            hi,
            m.triangles.len(),
            m.signed_volume()
        );
    }
}
#[allow(dead_code)]
fn sizes() {}
