//! Profiling helper: builds the proximity graph over a simulated object sweep and times
//! insertion and queries (`cargo run --release --example graph_profile -- table 1 0.0005`).
use lamina::frames::HandEye;
use lamina::neighbors::{GraphParams, ProximityGraph};
use lamina::scan::transform_log;
use lamina::sim::{simulate, thesis_sweep, Scene, SimConfig, SweepParams};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map_or("table", |s| s.as_str());
    let passes: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let spacing: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.0005);
    let cf: f64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(1.5);
    let reps: usize = a.get(5).and_then(|s| s.parse().ok()).unwrap_or(5);
    let keep_table = name.ends_with('+');
    let name = name.trim_end_matches('+');
    let mut scene = Scene::builtin(name, 1.0).expect("scene");
    if !keep_table {
        scene.table = None;
    }
    let traj = thesis_sweep(
        &scene,
        &HandEye::default(),
        &SweepParams {
            passes,
            spacing,
            ..Default::default()
        },
    )
    .expect("sweep");
    let cfg = SimConfig::default();
    let (log, _) = simulate(&scene, &traj, &cfg).expect("sim");
    let c = transform_log(&log.ranges, log.rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf");
    let n = c.len();
    let mut tb = f64::INFINITY;
    let mut tq = f64::INFINITY;
    let mut g = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let gg = ProximityGraph::from_cloud(
            &c,
            GraphParams {
                cell_factor: cf,
                ..Default::default()
            },
        )
        .expect("graph");
        tb = tb.min(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let mut buf = vec![];
        let mut s = 0usize;
        for i in 0..n as u32 {
            gg.knn(i, 10, &mut buf).expect("knn");
            s += buf.len();
        }
        tq = tq.min(t1.elapsed().as_secs_f64());
        assert!(s > 0);
        g = Some(gg);
    }
    let g = g.expect("built");
    let full = (0..n as u32).filter(|&i| g.neighbors(i).len() == 10).count();
    println!(
        "{name}: {n} points, cell {:.4}, insert {:.3} µs/pt, query {:.3} µs, full {:.3}, {:.1} B/pt",
        g.cell().unwrap_or(0.0),
        tb * 1e6 / n as f64,
        tq * 1e6 / n as f64,
        full as f64 / n as f64,
        g.memory_bytes() as f64 / n as f64
    );
}
