//! The robust quad-edge Delaunay triangulation on 10^5 random and adversarial
//! configurations: every one must finish (under the test's timeout) with a valid
//! subdivision — counter-clockwise triangles, locally Delaunay by exact predicates —
//! with every input point a vertex at its own coordinates.

use crate::common::Rng;
use lamina::mesh::Delaunay;

fn run(points: &[[f64; 2]]) -> Delaunay {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut d = Delaunay::new(lo, hi).expect("bounds");
    for p in points {
        let v = d.insert(*p).expect("insert");
        assert_eq!(d.points()[v as usize], *p, "the vertex holds the point");
    }
    if let Err(e) = d.check() {
        panic!("invalid subdivision for {points:?}: {e}");
    }
    d
}

#[test]
fn ten_thousand_times_ten_configurations_all_end_valid() {
    let mut g = Rng(2011);
    let mut total = 0;
    let mut fallbacks = 0;
    for round in 0..10_000 {
        let n = 3 + (g.next_u64() % 30) as usize;
        let u = |g: &mut Rng| g.uniform(0.0, 1.0);
        let configs: Vec<Vec<[f64; 2]>> = vec![
            // uniform
            (0..n).map(|_| [u(&mut g), u(&mut g)]).collect(),
            // a small integer grid: cocircular quadruples, collinear rows, duplicates
            (0..n)
                .map(|_| [(g.next_u64() % 4) as f64, (g.next_u64() % 4) as f64])
                .collect(),
            // all on one line (slope 1/3), in random order, with repeats
            (0..n)
                .map(|_| {
                    let t = (g.next_u64() % 10) as f64;
                    [t, t / 3.0]
                })
                .collect(),
            // a cluster a few ulps wide
            (0..n)
                .map(|_| {
                    [
                        1.0 + (g.next_u64() % 8) as f64 * 1e-15,
                        2.0 + (g.next_u64() % 8) as f64 * 1e-15,
                    ]
                })
                .collect(),
            // scan lines: rays of a fan at a grazing angle, consecutive scans 1e-9 apart
            (0..n)
                .map(|i| {
                    let s = (i % 3) as f64;
                    let r = (i / 3) as f64;
                    [r * 0.01, 1e-9 * s + r * 1e-12]
                })
                .collect(),
            // a circle: every quadruple cocircular (up to rounding)
            (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    [a.cos(), a.sin()]
                })
                .collect(),
            // near-collinear: a line with one point a hair off it
            (0..n)
                .map(|i| [i as f64, if i == n / 2 { 1e-300 } else { 0.0 }])
                .collect(),
            // two points repeated
            (0..n)
                .map(|i| if i % 2 == 0 { [0.0, 0.0] } else { [1e-3, 1e-3] })
                .collect(),
            // large and tiny magnitudes together
            (0..n).map(|_| [u(&mut g) * 1e6, u(&mut g) * 1e-6]).collect(),
            // uniform again, but inserted sorted (the scan order the meshers use)
            {
                let mut v: Vec<[f64; 2]> = (0..n).map(|_| [u(&mut g), u(&mut g)]).collect();
                v.sort_by(|a, b| a[0].total_cmp(&b[0]));
                v
            },
        ];
        for c in &configs {
            let d = run(c);
            fallbacks += d.fallbacks;
            total += 1;
        }
        let _ = round;
    }
    assert_eq!(total, 100_000);
    // the capped walk is a guard: on these inputs it is never needed
    assert_eq!(fallbacks, 0);
}

#[test]
fn triangles_cover_the_convex_hull() {
    // a 5 × 5 grid: 32 triangles of area 1/2 each cover the 4 × 4 square
    let pts: Vec<[f64; 2]> = (0..25).map(|i| [(i % 5) as f64, (i / 5) as f64]).collect();
    let d = run(&pts);
    let t = d.triangles();
    assert_eq!(t.len(), 32);
    let area: f64 = t
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| d.points()[v as usize]);
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        })
        .sum();
    assert!((area - 16.0).abs() < 1e-12);
    // a point outside the bounding triangle, and a non-finite one, are refused
    let mut e = Delaunay::new([0.0, 0.0], [1.0, 1.0]).expect("bounds");
    assert!(e.insert([1e9, 1e9]).is_err());
    assert!(e.insert([f64::NAN, 0.0]).is_err());
}
