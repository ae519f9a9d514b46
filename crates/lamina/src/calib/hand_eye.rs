//! Hand-eye calibration of the laser: the laser → tool transform X (and optionally a
//! range offset b) from scans of a known target taken from many tool poses, by robust
//! nonlinear least squares (`lm`).
//!
//! Model: reading ρ on ray θ of scan s gives the base-frame point
//!     p = R_s (R_X (ρ + b) u(θ) + t_X) + t_s,   u(θ) = (sin θ, cos θ, 0),
//! with (R_s, t_s) the logged tool pose. Targets and their residuals:
//! - a sphere of known radius r at an unknown centre c: e = |p − c| − r;
//! - a plane at an unknown place (n, d), e.g. the table: e = n·p + d.
//!
//! Unknowns: X (6: a rotation perturbed on the left, exp(ω)·R_X, and t_X), b if asked,
//! and the target's own (c; or n on its tangent plane and d). Jacobians are analytic.
//!
//! Target points are found with the initial X: the dominant plane by RANSAC (for the
//! sphere, the points off it, then a RANSAC sphere of the known radius), within a wide
//! band; after each solve the band shrinks to 4 × the residual RMS (at least 5 mm) and
//! the points are chosen again, until the choice settles (at most 6 rounds).
//!
//! Observability: at the solution, the Gauss–Newton information of X (and b) with the
//! target's unknowns marginalised out (a Schur complement), in units where a rotation
//! counts as the displacement it causes at the median range L. Its eigenvectors are the
//! parameter directions; their singular values give the condition number, and each
//! direction is *unobservable* (singular value below 1e-3 of the largest: the poses
//! cannot tell it; the solver does not move along it), *weak* (standard deviation above `weak_std`) or observable. Standard
//! deviations come from the cluster-robust (sandwich) covariance H⁺ (Σₛ gₛ gₛᵀ) H⁺ with
//! H = JᵀWJ and gₛ the weighted score of scan s — the readings of one scan share its
//! range bias, so the textbook σ̂² H⁻¹ would be several times too optimistic.
//! Unobservable directions get none and are left at the initial guess (the damped steps
//! have no component along them).
//! Must not: read files (the caller gives a log), or change the log.

use super::lm::{self, Huber};
use crate::error::{Error, Result};
use crate::frames::{perpendicular_pair, zyz_to_matrix, HandEye};
use crate::scan::{ScanLog, Scanner};
use crate::segment::{ransac_plane, Plane, PlaneParams};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The calibration target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A sphere of this radius (metres) at an unknown place.
    Sphere { radius: f64 },
    /// A plane at an unknown place (the table top).
    Plane,
}

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibOptions {
    pub target: Target,
    /// Also estimate a range offset b (added to every reading).
    pub range_offset: bool,
    /// Huber threshold (metres).
    pub huber: f64,
    /// Band around the target, with the initial guess, within which points are taken
    /// (metres); it must cover the initial error's smear.
    pub initial_band: f64,
    /// Most LM iterations per round.
    pub max_iterations: usize,
    /// A direction is weak when its standard deviation exceeds this (metres; rotations
    /// as the displacement at the median range).
    pub weak_std: f64,
    pub seed: u64,
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            target: Target::Plane,
            range_offset: false,
            huber: 0.01,
            initial_band: 0.05,
            max_iterations: 100,
            weak_std: 2.5e-4,
            seed: 0,
        }
    }
}

/// The target as estimated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetEstimate {
    Sphere {
        centre: [f64; 3],
        radius: f64,
    },
    /// n·p + d = 0, |n| = 1.
    Plane {
        normal: [f64; 3],
        d: f64,
    },
}

/// How well the poses determine a direction of the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observability {
    Observable,
    Weak,
    Unobservable,
}

/// One eigen-direction of the marginal information of X (and b).
#[derive(Debug, Clone, PartialEq)]
pub struct Direction {
    /// Components on (rx, ry, rz, tx, ty, tz[, b]): rotations about the tool axes scaled
    /// by the median range, translations along them, the range offset; unit length.
    pub vector: Vec<f64>,
    /// Its singular value over the largest one.
    pub ratio: f64,
    /// Standard deviation along it (metres-equivalent); `None` if unobservable.
    pub std: Option<f64>,
    pub kind: Observability,
    /// E.g. "0.97 tx − 0.24 rz".
    pub description: String,
    /// What poses to add (empty when observable).
    pub advice: String,
}

/// What [`calibrate`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub hand_eye: HandEye,
    pub target: TargetEstimate,
    /// Standard deviations: translation along the tool axes (m), rotation about them
    /// (rad), range offset (m); `None` where unobservable (or not estimated).
    pub std_translation: [Option<f64>; 3],
    pub std_rotation: [Option<f64>; 3],
    pub std_range_offset: Option<f64>,
    /// Residual RMS on the target points (m), after and with the initial guess.
    pub rms: f64,
    pub initial_rms: f64,
    pub scans: usize,
    pub points: usize,
    pub rounds: usize,
    pub iterations: usize,
    pub converged: bool,
    /// σ_max / σ_min of the marginal information (∞ when a direction is unobservable).
    pub condition: f64,
    /// The median range L used to scale rotations (m).
    pub lever: f64,
    /// Eigen-directions, weakest first.
    pub directions: Vec<Direction>,
}

/// One reading: the tool pose of its scan, its ray direction in the scan plane, its range.
#[derive(Debug, Clone, Copy)]
struct Obs {
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
    u: Vector3<f64>,
    rho: f64,
    scan: u32,
}

#[derive(Debug, Clone, Copy)]
struct State {
    r: Matrix3<f64>,
    t: Vector3<f64>,
    b: f64,
    /// Sphere: centre; plane: unit normal.
    v: Vector3<f64>,
    /// Plane: d (n·p + d = 0); sphere: unused.
    d: f64,
}

impl State {
    fn point(&self, o: &Obs) -> Vector3<f64> {
        o.rot * (self.r * ((o.rho + self.b) * o.u) + self.t) + o.pos
    }
}

/// The problem: which readings, which target, which unknowns.
struct Problem<'a> {
    obs: &'a [Obs],
    target: Target,
    with_b: bool,
    /// Number of scans in the log (the scores are grouped by scan).
    scans: usize,
}

impl<'a> Problem<'a> {
    fn new(obs: &'a [Obs], opts: &CalibOptions, scans: usize) -> Self {
        Problem {
            obs,
            target: opts.target,
            with_b: opts.range_offset,
            scans,
        }
    }
    fn n_he(&self) -> usize {
        6 + usize::from(self.with_b)
    }
    fn n(&self) -> usize {
        self.n_he() + 3
    }

    fn residual(&self, st: &State, o: &Obs) -> f64 {
        let p = st.point(o);
        match self.target {
            Target::Sphere { radius } => (p - st.v).norm() - radius,
            Target::Plane => st.v.dot(&p) + st.d,
        }
    }

    fn eval(&self, st: &State) -> (DVector<f64>, DMatrix<f64>) {
        let n = self.n();
        let nh = self.n_he();
        let mut r = DVector::zeros(self.obs.len());
        let mut j = DMatrix::zeros(self.obs.len(), n);
        let (ta, tb) = perpendicular_pair(&st.v);
        for (i, o) in self.obs.iter().enumerate() {
            let q = st.r * ((o.rho + st.b) * o.u);
            let p = o.rot * (q + st.t) + o.pos;
            // ∂e/∂p
            let (e, g) = match self.target {
                Target::Sphere { radius } => {
                    let d = p - st.v;
                    let l = d.norm().max(1e-12);
                    (l - radius, d / l)
                }
                Target::Plane => (st.v.dot(&p) + st.d, st.v),
            };
            r[i] = e;
            let gr = o.rot.transpose() * g; // ∂e/∂(tool-frame point)
                                            // ∂p/∂ω = −R_s [q]×  →  ∂e/∂ω = −grᵀ [q]× = (q × gr)ᵀ
            let dw = q.cross(&gr);
            for k in 0..3 {
                j[(i, k)] = dw[k];
                j[(i, 3 + k)] = gr[k];
            }
            if self.with_b {
                j[(i, 6)] = gr.dot(&(st.r * o.u));
            }
            match self.target {
                Target::Sphere { .. } => {
                    for k in 0..3 {
                        j[(i, nh + k)] = -g[k];
                    }
                }
                Target::Plane => {
                    j[(i, nh)] = ta.dot(&p);
                    j[(i, nh + 1)] = tb.dot(&p);
                    j[(i, nh + 2)] = 1.0;
                }
            }
        }
        (r, j)
    }

    fn retract(&self, st: &State, dx: &DVector<f64>) -> State {
        let nh = self.n_he();
        let w = Vector3::new(dx[0], dx[1], dx[2]);
        let mut out = *st;
        out.r = Rotation3::new(w).matrix() * st.r;
        out.t += Vector3::new(dx[3], dx[4], dx[5]);
        if self.with_b {
            out.b += dx[6];
        }
        match self.target {
            Target::Sphere { .. } => out.v += Vector3::new(dx[nh], dx[nh + 1], dx[nh + 2]),
            Target::Plane => {
                let (ta, tb) = perpendicular_pair(&st.v);
                out.v = (st.v + dx[nh] * ta + dx[nh + 1] * tb).normalize();
                out.d += dx[nh + 2];
            }
        }
        out
    }
}

/// Every valid reading of the log with its tool pose.
fn observations(log: &ScanLog, scanner: &Scanner) -> Vec<Obs> {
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
fn sphere4(p: [Vector3<f64>; 4]) -> Option<(Vector3<f64>, f64)> {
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
fn detect(points: &[[f64; 3]], opts: &CalibOptions) -> Result<(Vector3<f64>, f64, Vec<bool>)> {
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
fn table(points: &[[f64; 3]], band: f64, iterations: usize, seed: u64) -> Result<Option<(Plane, Vec<usize>)>> {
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
fn near_table(points: &[[f64; 3]], table: &Option<(Plane, Vec<usize>)>, band: f64) -> Vec<bool> {
    match table {
        Some((pl, inl)) if inl.len() >= 50 => points.iter().map(|p| pl.distance(p).abs() < band).collect(),
        _ => vec![false; points.len()],
    }
}

fn rms(p: &Problem<'_>, st: &State) -> f64 {
    let s: f64 = p.obs.iter().map(|o| p.residual(st, o).powi(2)).sum();
    (s / p.obs.len().max(1) as f64).sqrt()
}

/// Calibrates the laser → tool transform from `log` (see the module header), starting
/// from `initial`.
///
/// # Errors
/// `Error::Invalid` for bad options, a log without the target, or too few points or scans on it.
pub fn calibrate(log: &ScanLog, scanner: &Scanner, initial: &HandEye, opts: &CalibOptions) -> Result<Calibration> {
    log.validate()?;
    scanner.validate()?;
    if let Target::Sphere { radius } = opts.target {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(Error::invalid(format!(
                "calibration: sphere radius {radius} must be > 0"
            )));
        }
    }
    if !(opts.huber > 0.0 && opts.initial_band > 0.0 && opts.weak_std > 0.0 && opts.max_iterations > 0) {
        return Err(Error::invalid(
            "calibration: huber, initial_band and weak_std must be > 0, max_iterations ≥ 1",
        ));
    }
    if log.rays != scanner.rays() {
        return Err(Error::invalid(format!(
            "calibration: the log has {} readings per scan, the scanner model {} rays",
            log.rays,
            scanner.rays()
        )));
    }
    let all = observations(log, scanner);
    if all.len() < 50 {
        return Err(Error::invalid(format!(
            "calibration: the log has only {} valid readings",
            all.len()
        )));
    }
    let m0 = initial.matrix();
    let t0 = initial.translation();
    let mut st = State {
        r: m0.fixed_view::<3, 3>(0, 0).into_owned(),
        t: Vector3::from(t0),
        b: initial.range_offset(),
        v: Vector3::zeros(),
        d: 0.0,
    };
    // the target, found among the readings projected with the initial guess
    let pts: Vec<[f64; 3]> = all.iter().map(|o| st.point(o).into()).collect();
    let (v, d, skip) = detect(&pts, opts)?;
    (st.v, st.d) = (v, d);
    let loss = Huber { delta: opts.huber };
    let mut band = opts.initial_band;
    let mut chosen: Vec<usize> = vec![];
    let (mut rounds, mut iterations, mut converged) = (0, 0, false);
    let mut initial_rms = f64::NAN;
    let full = Problem::new(&all, opts, log.len());
    let need = 3 * full.n();
    let mut skip = skip;
    for round in 0..6 {
        if round > 0 && matches!(opts.target, Target::Sphere { .. }) {
            // the table, found again with the current estimate, is left out
            let pts: Vec<[f64; 3]> = all.iter().map(|o| st.point(o).into()).collect();
            skip = near_table(&pts, &table(&pts, band, 1000, opts.seed)?, band);
        }
        let pick: Vec<usize> = (0..all.len())
            .filter(|&i| !skip[i] && full.residual(&st, &all[i]).abs() < band)
            .collect();
        if pick == chosen {
            break;
        }
        chosen = pick;
        let obs: Vec<Obs> = chosen.iter().map(|&i| all[i]).collect();
        let scans = count_scans(&obs);
        if obs.len() < need.max(30) || scans < 3 {
            return Err(Error::invalid(format!(
                "calibration: only {} points in {scans} scans lie on the target (need ≥ {} points in ≥ 3 scans); \
                 is the initial hand-eye close enough (band {:.0} mm)?",
                obs.len(),
                need.max(30),
                band * 1e3
            )));
        }
        let p = Problem::new(&obs, opts, log.len());
        if round == 0 {
            initial_rms = rms(&p, &st);
        }
        let out = lm::solve(
            st,
            |x| p.eval(x),
            |x, dx| p.retract(x, dx),
            loss,
            opts.max_iterations,
            1e-12,
            NULL_RATIO,
        );
        st = out.state;
        rounds += 1;
        iterations += out.iterations;
        converged = out.converged;
        band = (4.0 * rms(&p, &st)).max(0.005);
    }
    let obs: Vec<Obs> = chosen.iter().map(|&i| all[i]).collect();
    let p = Problem::new(&obs, opts, log.len());
    let lever = crate::geom::median(obs.iter().map(|o| o.rho).collect()).max(0.1);
    // a result the data cannot back is refused, not returned
    let final_rms = rms(&p, &st);
    let moved = (st.t - Vector3::from(t0)).norm();
    let r_init: Matrix3<f64> = m0.fixed_view::<3, 3>(0, 0).into_owned();
    let turned = Rotation3::from_matrix(&(st.r * r_init.transpose())).angle();
    if !(final_rms <= opts.huber) {
        return Err(Error::invalid(format!(
            "calibration: the target points do not fit the target (residual RMS {:.1} mm above the Huber \
             threshold {:.1} mm); is it the right target and size?",
            final_rms * 1e3,
            opts.huber * 1e3
        )));
    }
    if moved > 2.0 * opts.initial_band || turned * lever > 2.0 * opts.initial_band {
        return Err(Error::invalid(format!(
            "calibration: the estimate moved {:.0} mm and turned {:.1}° from the initial guess, more than the \
             initial band ({:.0} mm) allows: the target was probably not found; give a closer --initial",
            moved * 1e3,
            turned.to_degrees(),
            opts.initial_band * 1e3
        )));
    }
    let an = analyse(&p, &st, loss, lever, opts.weak_std);
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&st.r);
    for k in 0..3 {
        m[(k, 3)] = st.t[k];
    }
    let hand_eye = HandEye::from_matrix(&m)?.with_range_offset(st.b);
    let target = match opts.target {
        Target::Sphere { radius } => TargetEstimate::Sphere {
            centre: st.v.into(),
            radius,
        },
        Target::Plane => TargetEstimate::Plane {
            normal: st.v.into(),
            d: st.d,
        },
    };
    Ok(Calibration {
        hand_eye,
        target,
        std_translation: [an.std[3], an.std[4], an.std[5]],
        std_rotation: [an.std[0], an.std[1], an.std[2]],
        std_range_offset: if opts.range_offset { an.std[6] } else { None },
        rms: final_rms,
        initial_rms,
        scans: count_scans(&obs),
        points: obs.len(),
        rounds,
        iterations,
        converged,
        condition: an.condition,
        lever,
        directions: an.directions,
    })
}

fn count_scans(obs: &[Obs]) -> usize {
    let mut s: Vec<u32> = obs.iter().map(|o| o.scan).collect();
    s.sort_unstable();
    s.dedup();
    s.len()
}

struct Analysis {
    /// Per parameter (ω, t, b, target), unscaled; `None` if unobservable.
    std: Vec<Option<f64>>,
    condition: f64,
    directions: Vec<Direction>,
}

/// Singular-value ratio below which a direction counts as unobservable (the data pin it
/// down a thousand times worse than the best one): neither moved nor given a σ.
const NULL_RATIO: f64 = 1e-3;

/// Symmetric pseudo-inverse (eigenvalues below `NULL_RATIO²` of the largest dropped) and
/// the eigen-decomposition it came from.
fn pinv(a: &DMatrix<f64>) -> (DMatrix<f64>, nalgebra::SymmetricEigen<f64, nalgebra::Dyn>) {
    let e = a.clone().symmetric_eigen();
    let top = e.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut inv = DMatrix::zeros(a.nrows(), a.ncols());
    for k in 0..e.eigenvalues.len() {
        let l = e.eigenvalues[k];
        if l > NULL_RATIO * NULL_RATIO * top {
            let v = e.eigenvectors.column(k);
            inv += (v * v.transpose()) / l;
        }
    }
    (inv, e)
}

fn analyse(p: &Problem<'_>, st: &State, loss: Huber, lever: f64, weak_std: f64) -> Analysis {
    let (r, j) = p.eval(st);
    let n = p.n();
    let nh = p.n_he();
    // scale: rotations (and the plane's normal) by the lever arm
    let scale: Vec<f64> = (0..n)
        .map(|k| {
            let rot = k < 3 || (matches!(p.target, Target::Plane) && (k == nh || k == nh + 1));
            if rot {
                lever
            } else {
                1.0
            }
        })
        .collect();
    // information H = JᵀWJ and, per scan, the score gₛ = Σᵢ∈ₛ wᵢ rᵢ Jᵢ (scaled units)
    let mut h = DMatrix::zeros(n, n);
    let mut g: Vec<DVector<f64>> = vec![DVector::zeros(n); p.scans];
    for i in 0..r.len() {
        let w = loss.weight(r[i]);
        let gs = &mut g[p.obs[i].scan as usize];
        for a in 0..n {
            let ja = j[(i, a)] / scale[a];
            gs[a] += w * r[i] * ja;
            for b in 0..n {
                h[(a, b)] += w * ja * j[(i, b)] / scale[b];
            }
        }
    }
    // cluster-robust ("sandwich") covariance H⁺ (Σₛ gₛ gₛᵀ) H⁺, clusters = scans: the
    // readings of one scan share its range bias, so they are not independent
    let mut meat = DMatrix::zeros(n, n);
    let mut clusters = 0usize;
    for gs in &g {
        if gs.iter().any(|&x| x != 0.0) {
            meat += gs * gs.transpose();
            clusters += 1;
        }
    }
    let c = clusters as f64;
    meat *= c / (c - n as f64).max(1.0);
    let (hinv, eig) = pinv(&h);
    let cov = &hinv * meat * &hinv;
    let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let std: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let null: f64 = (0..n)
                .filter(|&c| eig.eigenvalues[c] <= NULL_RATIO * NULL_RATIO * top)
                .map(|c| eig.eigenvectors[(k, c)].powi(2))
                .sum();
            (null < 1e-6).then(|| cov[(k, k)].max(0.0).sqrt() / scale[k])
        })
        .collect();
    // marginal information of the hand-eye block
    let a = h.view((0, 0), (nh, nh)).into_owned();
    let b = h.view((0, nh), (nh, n - nh)).into_owned();
    let c = h.view((nh, nh), (n - nh, n - nh)).into_owned();
    let (cinv, _) = pinv(&c);
    let mm = &a - &b * cinv * b.transpose();
    let e = mm.symmetric_eigen();
    let top = e.eigenvalues.iter().copied().fold(0.0, f64::max).max(1e-300);
    let mut directions: Vec<Direction> = (0..nh)
        .map(|k| {
            let l = e.eigenvalues[k].max(0.0);
            let ratio = (l / top).sqrt();
            let v: Vec<f64> = e.eigenvectors.column(k).iter().copied().collect();
            let stdv = (ratio >= NULL_RATIO).then(|| {
                let vv = DVector::from_column_slice(&v);
                (vv.transpose() * cov.view((0, 0), (nh, nh)) * &vv)[(0, 0)]
                    .max(0.0)
                    .sqrt()
            });
            let kind = match stdv {
                None => Observability::Unobservable,
                Some(s) if s > weak_std => Observability::Weak,
                Some(_) => Observability::Observable,
            };
            let description = describe(&v);
            let advice = if kind == Observability::Observable {
                String::new()
            } else {
                advise(&v, p.target)
            };
            Direction {
                vector: v,
                ratio,
                std: stdv,
                kind,
                description,
                advice,
            }
        })
        .collect();
    directions.sort_by(|x, y| x.ratio.total_cmp(&y.ratio));
    let condition = match directions.first() {
        Some(d) if d.ratio >= NULL_RATIO => 1.0 / d.ratio,
        _ => f64::INFINITY,
    };
    Analysis {
        std,
        condition,
        directions,
    }
}

const NAMES: [&str; 7] = ["rx", "ry", "rz", "tx", "ty", "tz", "b"];

fn describe(v: &[f64]) -> String {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let sign = if v[idx[0]] < 0.0 { -1.0 } else { 1.0 };
    let mut s = String::new();
    for &k in idx.iter().filter(|&&k| v[k].abs() >= 0.2) {
        let c = sign * v[k];
        if s.is_empty() {
            s.push_str(&format!("{c:.2} {}", NAMES[k]));
        } else {
            s.push_str(&format!(
                " {} {:.2} {}",
                if c < 0.0 { "−" } else { "+" },
                c.abs(),
                NAMES[k]
            ));
        }
    }
    s
}

fn advise(v: &[f64], target: Target) -> String {
    let k = (0..v.len())
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    let axis = ["x", "y", "z"][k % 3];
    match (k, target) {
        (6, _) => "view the target from more different distances (the range offset trades against the \
                   translation along the line of sight)"
            .into(),
        (3..=5, Target::Plane) => format!(
            "tilt the tool by ≥ 20° about axes perpendicular to its {axis} axis between poses, so the plane's \
             normal makes different angles with that axis"
        ),
        (3..=5, _) => format!(
            "view the sphere with the tool's {axis} axis in more different directions (tilt the tool ≥ 20° \
             about the other two axes)"
        ),
        (_, Target::Plane) => {
            format!("rotate the tool about its {axis} axis between poses, and cut the plane at more different angles")
        }
        _ => format!(
            "rotate the tool about its {axis} axis between poses, and cut the sphere at more different offsets \
             from its centre"
        ),
    }
}
