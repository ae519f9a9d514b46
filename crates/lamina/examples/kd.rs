use lamina::neighbors::*;
fn main() {
    let mut pts = vec![];
    for i in 0..300 {
        for j in 0..300 {
            pts.push([i as f64 * 0.01, j as f64 * 0.01, 0.0]);
        }
    }
    for i in 0..1000 {
        pts.push([0.5, 0.5, i as f64 * 0.001]);
    }
    let t = std::time::Instant::now();
    let kd = KdTree::build(&pts);
    println!("built {:?}", t.elapsed());
    let mut out = vec![];
    let mut bad = 0;
    for q in pts.iter().step_by(97) {
        kd.knn(q, 10, &mut out);
        let mut d: Vec<f64> = pts.iter().map(|p| dist_squared(p, q)).collect();
        d.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for j in 0..10 {
            if (d[j] - out[j].dist_squared).abs() > 1e-12 {
                bad += 1;
                break;
            }
        }
    }
    println!("bad {bad}");
}
