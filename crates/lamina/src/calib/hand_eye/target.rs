//! The target in the scans: the dominant plane (the table) by RANSAC, a sphere of the
//! known radius off it, the readings as observations.

use super::*;

/// Every valid reading of the log with its tool pose.
pub(super) fn observations(log: &ScanLog, scanner: &Scanner) -> Vec<Obs> {
    let table = scanner.sin_cos_table();
    let mut out = vec![];
    for s in 0..log.len() {
        let p = &log.poses[s];
        let rot = zyz_to_matrix(p[3], p[4], p[5]);
        let pos = Vector3::new(p[0], p[1], p[2]);
        for (k, &rho) in log.scan(s).iter().enumerate() {
            if scanner.is_valid(rho) {
                let (sn, cs) = table[k];
                out.push(Obs {
                    rot,
                    pos,
                    u: Vector3::new(sn, cs, 0.0),
                    rho,
                    scan: s as u32,
                });
            }
        }
    }
    out
}

/// Sphere through 4 points (algebraic), `None` if they are (nearly) coplanar.
pub(super) fn sphere4(p: [Vector3<f64>; 4]) -> Option<(Vector3<f64>, f64)> {
    // |x|² + D·x + G = 0 → rows [x y z 1]·[D; G] = −|x|²
    let a = Matrix4::from_fn(|i, j| if j < 3 { p[i][j] } else { 1.0 });
    let b = nalgebra::Vector4::from_fn(|i, _| -p[i].norm_squared());
    let x = a.lu().solve(&b)?;
    let c = -0.5 * Vector3::new(x[0], x[1], x[2]);
    let r2 = c.norm_squared() - x[3];
    (r2 > 0.0 && r2.is_finite()).then(|| (c, r2.sqrt()))
}

/// The initial target (sphere centre, or plane normal and d) from the points computed with
/// the initial guess, and the points to leave out of the first round (the table's, when
/// the target is a sphere on it).
pub(super) fn detect(points: &[[f64; 3]], opts: &CalibOptions) -> Result<(Vector3<f64>, f64, Vec<bool>)> {
    let plane = table(points, opts.initial_band, 2000, opts.seed)?;
    match opts.target {
        Target::Plane => {
            let (pl, inl) = plane.ok_or_else(|| Error::invalid("calibration: no plane found in the scans"))?;
            if inl.len() < 50 {
                return Err(Error::invalid(format!(
                    "calibration: the largest plane has only {} points",
                    inl.len()
                )));
            }
            Ok((Vector3::from(pl.normal), pl.d, vec![false; points.len()]))
        }
        Target::Sphere { radius } => {
            let mut on_plane = vec![false; points.len()];
            for &i in plane.iter().flat_map(|p| &p.1) {
                on_plane[i] = true;
            }
            let rest: Vec<Vector3<f64>> = (0..points.len())
                .filter(|&i| !on_plane[i])
                .map(|i| Vector3::from(points[i]))
                .collect();
            if rest.len() < 20 {
                return Err(Error::invalid(format!(
                    "calibration: only {} points off the table; no sphere of radius {:.1} mm to fit",
                    rest.len(),
                    radius * 1e3
                )));
            }
            let band = opts.initial_band / 2.0;
            let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
            let mut best: Option<(usize, Vector3<f64>)> = None;
            for _ in 0..2000 {
                let pick = [0; 4].map(|_| rest[rng.random_range(0..rest.len())]);
                let Some((c, r)) = sphere4(pick) else { continue };
                if (r - radius).abs() > 0.5 * radius {
                    continue;
                }
                let score = rest.iter().filter(|p| ((*p - c).norm() - radius).abs() < band).count();
                if best.is_none_or(|b| score > b.0) {
                    best = Some((score, c));
                }
            }
            let (score, c) = best.ok_or_else(|| {
                Error::invalid(format!(
                    "calibration: no sphere of radius {:.1} mm found among the {} points off the table",
                    radius * 1e3,
                    rest.len()
                ))
            })?;
            if score < 20 {
                return Err(Error::invalid(format!(
                    "calibration: the best sphere of radius {:.1} mm holds only {score} points",
                    radius * 1e3
                )));
            }
            Ok((c, 0.0, near_table(points, &plane, opts.initial_band)))
        }
    }
}

/// The dominant plane (the table) by RANSAC with inliers within half the band.
pub(super) fn table(
    points: &[[f64; 3]],
    band: f64,
    iterations: usize,
    seed: u64,
) -> Result<Option<(Plane, Vec<usize>)>> {
    let all: Vec<usize> = (0..points.len()).collect();
    ransac_plane(
        points,
        &all,
        &PlaneParams {
            threshold: band / 2.0,
            iterations,
            seed,
            ..Default::default()
        },
    )
}

/// Which points lie within `band` of the table (none when it holds fewer than 50 points).
pub(super) fn near_table(points: &[[f64; 3]], table: &Option<(Plane, Vec<usize>)>, band: f64) -> Vec<bool> {
    match table {
        Some((pl, inl)) if inl.len() >= 50 => points.iter().map(|p| pl.distance(p).abs() < band).collect(),
        _ => vec![false; points.len()],
    }
}
