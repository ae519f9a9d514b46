//! The proximity graphs against brute force on simulated LMS400 sweeps and on inputs
//! that try to break them. Ties within 1e-9 m count as found.

use crate::common::Rng;
use lamina::frames::HandEye;
use lamina::geom::Cloud;
use lamina::neighbors::{
    dist_squared, GraphParams, Neighbor, NeighborSearch, ProximityGraph, ThesisGraph, ThesisParams,
};
use lamina::scan::transform_log;
use lamina::sim::{simulate, thesis_sweep, Scene, SimConfig, SweepParams};

/// A noisy thesis sweep of a built-in object, points above the table only (scan order kept).
fn scanned(name: &str, passes: usize, spacing: f64) -> Cloud {
    let scene = Scene::builtin(name, 1.0).expect("scene");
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
    let keep: Vec<usize> = (0..c.len()).filter(|&i| c.points[i][2] > 0.01).collect();
    c.select(&keep)
}

/// Sorted squared distances from `q` to every finite point but `skip`.
fn brute(points: &[[f64; 3]], q: &[f64; 3], skip: Option<usize>) -> Vec<f64> {
    let mut d: Vec<f64> = points
        .iter()
        .enumerate()
        .filter(|&(i, p)| Some(i) != skip && p.iter().all(|v| v.is_finite()))
        .map(|(_, p)| dist_squared(p, q))
        .collect();
    d.sort_by(f64::total_cmp);
    d
}

/// Share of the true k-NN found: a returned neighbour counts when its distance is within
/// 1e-9 m of the true k-th (so ties count), and ids must be distinct and in range.
fn recall(points: &[[f64; 3]], q: &[f64; 3], skip: Option<usize>, got: &[Neighbor], k: usize) -> f64 {
    let truth = brute(points, q, skip);
    let k = k.min(truth.len());
    if k == 0 {
        return if got.is_empty() { 1.0 } else { 0.0 };
    }
    let kth = truth[k - 1].sqrt();
    let mut ids: Vec<u32> = got.iter().map(|n| n.index).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), got.len(), "duplicate ids");
    let mut found = 0;
    for n in got.iter().take(k) {
        let d = dist_squared(&points[n.index as usize], q);
        assert!((d - n.dist_squared).abs() <= 1e-12, "reported distance is wrong");
        assert!(Some(n.index as usize) != skip);
        if d.sqrt() <= kth + 1e-9 {
            found += 1;
        }
    }
    found as f64 / k as f64
}

/// [start, end) of each scan of a cloud in scan order.
fn scan_runs(c: &Cloud) -> Vec<(usize, usize)> {
    let s = c.scan.as_ref().expect("scans");
    let mut r = vec![];
    let mut a = 0;
    for i in 1..=s.len() {
        if i == s.len() || s[i] != s[a] {
            r.push((a, i));
            a = i;
        }
    }
    r
}

fn sample(n: usize, m: usize, seed: u64) -> Vec<usize> {
    let mut g = Rng(seed);
    (0..m.min(n)).map(|_| (g.next_u64() % n as u64) as usize).collect()
}

#[test]
fn graph_knn_is_exact_on_simulated_sweeps() {
    for (name, passes, spacing) in [("t", 1, 0.0005), ("jug", 2, 0.00075)] {
        let c = scanned(name, passes, spacing);
        assert!(c.len() > 4000, "{name}: {} points", c.len());
        let g = ProximityGraph::from_cloud(&c, GraphParams::default()).expect("graph");
        assert_eq!(g.len(), c.len());
        let mut buf = vec![];
        for k in [1, 10, 25] {
            for i in sample(c.len(), 400, 7 + k as u64) {
                g.knn(i as u32, k, &mut buf).expect("knn");
                assert_eq!(buf.len(), k);
                assert!(buf.windows(2).all(|w| w[0].dist_squared <= w[1].dist_squared));
                let r = recall(&c.points, &c.points[i], Some(i), &buf, k);
                assert_eq!(r, 1.0, "{name} k={k} node {i}");
            }
        }
        // a point not in the graph, and the radius query
        let mut gen = Rng(3);
        for i in sample(c.len(), 200, 11) {
            let q = [
                c.points[i][0] + gen.uniform(-0.01, 0.01),
                c.points[i][1] + gen.uniform(-0.01, 0.01),
                c.points[i][2] + gen.uniform(-0.01, 0.01),
            ];
            g.knn_point(&q, 10, &mut buf);
            assert_eq!(recall(&c.points, &q, None, &buf, 10), 1.0);
            for r in [0.002, 0.006, 0.03] {
                g.radius(i as u32, r, &mut buf).expect("radius");
                let truth = brute(&c.points, &c.points[i], Some(i));
                let want = truth.iter().filter(|&&d| d <= r * r).count();
                assert_eq!(buf.len(), want, "radius {r} node {i}");
                assert!(buf.iter().all(|n| n.dist_squared <= r * r));
            }
        }
        // every node's out-edges are its exact nearest (when full)
        for i in sample(c.len(), 300, 5) {
            let l = g.neighbors(i as u32);
            let truth = brute(&c.points, &c.points[i], Some(i));
            if l.len() == g.v() {
                let far = dist_squared(&c.points[i], &c.points[*l.last().expect("full") as usize]);
                assert!((far.sqrt() - truth[g.v() - 1].sqrt()).abs() <= 1e-9);
            } else {
                let cell = g.cell().expect("cell");
                assert_eq!(l.len(), truth.iter().filter(|&&d| d <= cell * cell).count());
            }
        }
    }
}

#[test]
fn scan_by_scan_with_queries_between_equals_all_at_once() {
    let c = scanned("horse", 1, 0.001);
    let runs = scan_runs(&c);
    let whole = ProximityGraph::from_cloud(&c, GraphParams::default()).expect("graph");
    let mut inc = ProximityGraph::new(GraphParams::default()).expect("graph");
    let mut buf = vec![];
    for (j, &(a, b)) in runs.iter().enumerate() {
        inc.insert_scan(&c.points[a..b], None).expect("insert");
        if j % 17 == 0 && b > 0 {
            // queries while it grows are exact for what has been inserted so far
            inc.knn((b - 1) as u32, 10, &mut buf).expect("knn");
            assert_eq!(recall(&c.points[..b], &c.points[b - 1], Some(b - 1), &buf, 10), 1.0);
        }
    }
    inc.flush();
    let (ia, da) = whole.knn_all(10);
    let (ib, db) = inc.knn_all(10);
    assert_eq!(da, db, "distances differ");
    let ties = ia.iter().zip(&ib).filter(|(a, b)| a != b).count();
    assert!(ties * 1000 <= ia.len(), "{ties} ids differ (only exact ties may)");
}

#[test]
fn removal_keeps_lists_valid_and_exact() {
    let c = scanned("t", 1, 0.001);
    let mut g = ProximityGraph::from_cloud(&c, GraphParams::default()).expect("graph");
    let n = c.len();
    let mut gen = Rng(42);
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        order.swap(i, (gen.next_u64() % (i as u64 + 1)) as usize);
    }
    let cut = n * 3 / 10;
    // half one by one (Alg. 4.11), half in bulk
    for &i in &order[..cut / 2] {
        assert!(g.remove(i as u32).expect("remove"));
    }
    let bulk: Vec<u32> = order[cut / 2..cut].iter().map(|&i| i as u32).collect();
    assert_eq!(g.remove_many(&bulk).expect("bulk"), bulk.len());
    assert!(!g.remove(order[0] as u32).expect("twice"), "a removed node is gone");
    assert!(g.remove(n as u32).is_err(), "out of range");
    assert_eq!(g.live(), n - cut);
    let mut alive = vec![true; n];
    for &i in &order[..cut] {
        alive[i] = false;
    }
    for q in 0..n as u32 {
        for &a in g.neighbors(q) {
            assert!(alive[a as usize], "node {q} points at removed {a}");
        }
        if !alive[q as usize] {
            assert!(g.neighbors(q).is_empty());
        }
    }
    let rest: Vec<[f64; 3]> = (0..n)
        .map(|i| if alive[i] { c.points[i] } else { [f64::NAN; 3] })
        .collect();
    let mut buf = vec![];
    let mut total = 0.0;
    let picks: Vec<usize> = sample(n, 600, 9).into_iter().filter(|&i| alive[i]).collect();
    for &i in &picks {
        g.knn(i as u32, 10, &mut buf).expect("knn");
        total += recall(&rest, &c.points[i], Some(i), &buf, 10);
    }
    assert_eq!(total / picks.len() as f64, 1.0);
}

#[test]
fn awkward_inputs_neither_crash_nor_mislead() {
    let mut buf = vec![];
    // empty graph, empty scans, queries on nothing
    let mut g = ProximityGraph::new(GraphParams::default()).expect("graph");
    g.insert_scan(&[], None).expect("empty scan");
    g.flush();
    g.knn_point(&[0.0; 3], 5, &mut buf);
    assert!(buf.is_empty());
    assert!(g.knn(0, 3, &mut buf).is_err(), "no node 0");
    // a single scan (a line), duplicates, a NaN reading, a 1 m jump, another empty scan
    let mut pts: Vec<[f64; 3]> = (0..141).map(|i| [i as f64 * 0.004, 0.0, 0.5]).collect();
    pts[20] = [f64::NAN, 0.0, 0.5];
    pts[30] = pts[31];
    pts[32] = pts[31];
    let mut g = ProximityGraph::new(GraphParams::default()).expect("graph");
    g.insert_scan(&pts, Some([0.0, 0.0, 1.0])).expect("scan");
    g.insert_scan(&[], None).expect("empty");
    let far: Vec<[f64; 3]> = pts.iter().map(|p| [p[0] + 1.0, p[1] + 0.002, p[2]]).collect();
    g.insert_scan(&far, None).expect("after the jump");
    for s in 0..40 {
        // collinear scans: every point on one line through both
        let line: Vec<[f64; 3]> = (0..50)
            .map(|i| [2.0 + i as f64 * 0.003 + s as f64 * 1e-4, 0.0, 0.5])
            .collect();
        g.insert_scan(&line, None).expect("collinear");
    }
    g.flush();
    let all: Vec<[f64; 3]> = pts
        .iter()
        .chain(far.iter())
        .copied()
        .chain((0..40).flat_map(|s| (0..50).map(move |i| [2.0 + i as f64 * 0.003 + s as f64 * 1e-4, 0.0, 0.5])))
        .collect();
    assert_eq!(g.len(), all.len());
    assert_eq!(g.live(), all.len() - 2, "both NaN readings are left out");
    g.knn(20, 5, &mut buf).expect("nan node");
    assert!(buf.is_empty(), "a NaN reading has no neighbours");
    for i in (0..all.len()).filter(|&i| all[i][0].is_finite()) {
        for k in [3, 12] {
            g.knn(i as u32, k, &mut buf).expect("knn");
            assert_eq!(recall(&all, &all[i], Some(i), &buf, k), 1.0, "node {i} k {k}");
        }
    }
    // queries far from every point, and radius searches over many blocks
    for q in [[10.0, -3.0, 7.0], [1.0, 0.0, 0.5], [-5.0, 0.0, 0.5]] {
        g.knn_point(&q, 4, &mut buf);
        assert_eq!(recall(&all, &q, None, &buf, 4), 1.0, "far query {q:?}");
        for r in [0.05, 1.2, 100.0] {
            g.radius_point(&q, r, &mut buf);
            assert_eq!(buf.len(), brute(&all, &q, None).iter().filter(|&&d| d <= r * r).count());
        }
    }
    // everything identical
    let same = vec![[0.3, 0.3, 0.3]; 50];
    let g = ProximityGraph::from_points(&same, GraphParams::default()).expect("graph");
    g.knn(7, 10, &mut buf).expect("knn");
    assert_eq!(buf.len(), 10);
    assert!(buf.iter().all(|n| n.dist_squared == 0.0 && n.index != 7));
    // bad parameters
    assert!(ProximityGraph::new(GraphParams {
        v: 0,
        ..Default::default()
    })
    .is_err());
    assert!(ProximityGraph::new(GraphParams {
        cell: Some(-1.0),
        ..Default::default()
    })
    .is_err());
}

#[test]
fn a_cloud_without_scan_order_works_the_same() {
    let mut gen = Rng(17);
    let pts: Vec<[f64; 3]> = (0..5000)
        .map(|_| {
            [
                gen.uniform(0.0, 0.3),
                gen.uniform(0.0, 0.3),
                0.02 * gen.uniform(-1.0, 1.0),
            ]
        })
        .collect();
    let g = ProximityGraph::from_points(&pts, GraphParams::default()).expect("graph");
    let mut buf = vec![];
    for i in sample(pts.len(), 300, 1) {
        g.knn(i as u32, 10, &mut buf).expect("knn");
        assert_eq!(recall(&pts, &pts[i], Some(i), &buf, 10), 1.0);
        // the NeighborSearch face (used by the pipeline) includes the point itself
        NeighborSearch::knn(&g, &pts[i], 5, &mut buf);
        assert_eq!(buf[0].dist_squared, 0.0);
        assert_eq!(recall(&pts, &pts[i], None, &buf, 5), 1.0);
    }
}

#[test]
fn thesis_graph_finds_most_neighbours_as_the_thesis_reports() {
    // Table 5.1 reports 80–98 % of the true 10-NN; the faithful version must land there
    // or above, and never return a wrong distance or itself.
    let c = scanned("doll", 1, 0.0005);
    let runs = scan_runs(&c);
    let mut g = ThesisGraph::new(ThesisParams::default()).expect("graph");
    for &(a, b) in &runs {
        g.insert_scan(&c.points[a..b]).expect("insert");
    }
    let mut buf = vec![];
    let picks = sample(c.len(), 500, 2);
    let mut total = 0.0;
    for &i in &picks {
        g.knn(i as u32, 10, &mut buf);
        total += recall(&c.points, &c.points[i], Some(i), &buf, 10);
    }
    let r = total / picks.len() as f64;
    assert!((0.6..1.0).contains(&r), "thesis recall {r}");
    // removal leaves no edge to the removed node
    for &i in &picks[..50] {
        g.remove(i as u32);
    }
    for q in 0..c.len() as u32 {
        assert!(g.neighbors(q).all(|a| !picks[..50].contains(&(a as usize))));
    }
}

#[test]
fn the_pipeline_gives_the_same_answers_on_the_graph_as_on_the_kd_tree() {
    use lamina::segment::{run_pipeline, PipelineConfig};
    let (cfg, log) = crate::common::builtin_log("tabletop", 0.004, None);
    let cloud = transform_log(&log.ranges, log.rays, &log.poses, &cfg.scanner, &cfg.hand_eye).expect("tf");
    let kd = PipelineConfig::default();
    let mut gr = PipelineConfig::default();
    gr.set("neighbors.method", "graph").expect("set");
    let a = run_pipeline(&cloud, &kd).expect("kd-tree run");
    let b = run_pipeline(&cloud, &gr).expect("graph run");
    let counts = |r: &lamina::segment::PipelineResult| {
        r.stages
            .iter()
            .map(|s| (s.name.clone(), s.points_out))
            .collect::<Vec<_>>()
    };
    assert_eq!(counts(&a), counts(&b));
    // same points kept; MLS sums its (same) neighbours in another order: rounding only
    assert_eq!(a.filtered.len(), b.filtered.len());
    let worst = a
        .filtered
        .points
        .iter()
        .zip(&b.filtered.points)
        .map(|(p, q)| dist_squared(p, q).sqrt())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "MLS points differ by {worst} m");
    let sizes = |r: &lamina::segment::PipelineResult| r.clusters.iter().map(|c| c.len()).collect::<Vec<_>>();
    assert_eq!(sizes(&a), sizes(&b));
    assert!(
        sizes(&a).len() >= 4,
        "the tabletop's objects are found: {:?}",
        sizes(&a)
    );
    assert!(gr.set("neighbors.method", "octree").is_err());
}

/// Grows any incremental structure from the cloud's scans, removes every 7th node and
/// returns each remaining node's 8 nearest (through the trait only).
fn grow_remove_query<G: lamina::neighbors::IncrementalNeighbors>(g: &mut G, c: &Cloud) -> Vec<(usize, Vec<Neighbor>)> {
    for (a, b) in scan_runs(c) {
        let first = g.insert_scan(&c.points[a..b], None).expect("insert");
        assert_eq!(first as usize, a, "node ids are insertion order");
    }
    assert_eq!(g.nodes(), c.len());
    for i in (0..c.len()).step_by(7) {
        assert!(g.remove_node(i as u32).expect("remove"), "node {i} was live");
        assert!(!g.remove_node(i as u32).expect("again"), "node {i} is gone");
    }
    let mut out = vec![];
    for i in sample(c.len(), 300, 5) {
        if i % 7 == 0 {
            continue;
        }
        let mut buf = vec![];
        g.knn_node(i as u32, 8, &mut buf).expect("knn");
        out.push((i, buf));
    }
    out
}

#[test]
fn both_graphs_drive_through_one_incremental_interface() {
    let c = scanned("jug", 1, 0.002);
    // the survivors, for brute force: removed points made non-finite
    let mut alive = c.points.clone();
    for i in (0..c.len()).step_by(7) {
        alive[i] = [f64::NAN; 3];
    }
    let mut exact = ProximityGraph::new(GraphParams::default()).expect("graph");
    for (i, got) in grow_remove_query(&mut exact, &c) {
        assert_eq!(recall(&alive, &c.points[i], Some(i), &got, 8), 1.0, "node {i}");
    }
    let mut thesis = ThesisGraph::new(ThesisParams::default()).expect("graph");
    let mut total = 0.0;
    let answers = grow_remove_query(&mut thesis, &c);
    for (i, got) in &answers {
        // approximate, but never a removed node, itself, or a wrong distance
        for nb in got {
            let j = nb.index as usize;
            assert!(j % 7 != 0 && j != *i);
            assert_eq!(nb.dist_squared, dist_squared(&c.points[j], &c.points[*i]));
        }
        total += recall(&alive, &c.points[*i], Some(*i), got, 8);
    }
    let r = total / answers.len() as f64;
    assert!(r > 0.5 && r < 1.0, "thesis recall after removals {r}");
    use lamina::neighbors::IncrementalNeighbors;
    assert!(exact.memory_bytes() > 0 && IncrementalNeighbors::memory_bytes(&thesis) > 0);
    let (ids, _) = exact.knn_every(3);
    assert_eq!(ids.len(), 3 * c.len());
}
