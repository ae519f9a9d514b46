//! Criterion benchmarks of the core's hot kernels on one simulated LMS400 sweep of the
//! built-in jug (noise on, 2 mm scan spacing): the log → cloud transform, kd-tree and
//! proximity-graph builds and all-points 10-NN, the voxel grid, the scan-grid mesher,
//! mass properties and union–find. `cargo bench -p lamina --bench kernels`; the
//! comparisons with Open3D and PCL are the Python benches in bench/ (docs/benchmarks.md).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use lamina::filter::{voxel_grid, VoxelGridParams};
use lamina::frames::HandEye;
use lamina::geom::UnionFind;
use lamina::mesh::{scan_grid_mesh, GridMeshParams};
use lamina::neighbors::{knn_all, GraphParams, IncrementalNeighbors, KdTree, ProximityGraph};
use lamina::scan::{transform_log, ScanLog, Scanner};
use lamina::sim::{simulate, thesis_sweep, Scene, SimConfig, SweepParams};
use std::hint::black_box;

fn sweep() -> (ScanLog, Scanner, HandEye, Scene) {
    let scene = Scene::builtin("jug", 1.0).expect("scene");
    let traj = thesis_sweep(&scene, &HandEye::default(), &SweepParams::default()).expect("sweep");
    let cfg = SimConfig::default();
    let (log, _) = simulate(&scene, &traj, &cfg).expect("simulate");
    (log, cfg.scanner, cfg.hand_eye, scene)
}

fn kernels(c: &mut Criterion) {
    let (log, scanner, he, scene) = sweep();
    let cloud = transform_log(&log.ranges, log.rays, &log.poses, &scanner, &he).expect("transform");
    let n = cloud.len();
    let mut g = c.benchmark_group(format!("jug sweep, {n} points"));
    g.sample_size(10);
    g.bench_function("transform_log", |b| {
        b.iter(|| transform_log(black_box(&log.ranges), log.rays, &log.poses, &scanner, &he).expect("transform"))
    });
    g.bench_function("kdtree build", |b| b.iter(|| KdTree::build(black_box(&cloud.points))));
    let tree = KdTree::build(&cloud.points);
    g.bench_function("kdtree knn_all k=10", |b| {
        b.iter(|| knn_all(&tree, black_box(&cloud.points), 10))
    });
    g.bench_function("graph build", |b| {
        b.iter(|| ProximityGraph::from_cloud(black_box(&cloud), GraphParams::default()).expect("graph"))
    });
    let graph = ProximityGraph::from_cloud(&cloud, GraphParams::default()).expect("graph");
    g.bench_function("graph knn_every k=10", |b| b.iter(|| black_box(&graph).knn_every(10)));
    let vg = VoxelGridParams {
        leaf: [0.005; 3],
        ..Default::default()
    };
    g.bench_function("voxel_grid 5 mm", |b| {
        b.iter(|| voxel_grid(black_box(&cloud), &vg).expect("voxel grid"))
    });
    g.bench_function("scan_grid_mesh", |b| {
        b.iter(|| scan_grid_mesh(black_box(&cloud), &GridMeshParams::default()).expect("mesh"))
    });
    g.finish();

    let truth = scene.ground_truth();
    c.bench_function(&format!("mass_properties, {} triangles", truth.triangles.len()), |b| {
        b.iter(|| black_box(&truth).mass_properties())
    });
    let pairs: Vec<(u32, u32)> = (0..n).map(|i| (i as u32, ((i * 7919 + 13) % n) as u32)).collect();
    c.bench_function(&format!("union-find, {n} unions"), |b| {
        b.iter_batched(
            || UnionFind::new(n),
            |mut uf| {
                for &(a, b) in &pairs {
                    uf.union(a, b);
                }
                uf
            },
            BatchSize::LargeInput,
        )
    });
}

criterion_group!(benches, kernels);
criterion_main!(benches);
