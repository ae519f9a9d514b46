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
//! Files: `mod.rs` (options, results, `calibrate`), `target.rs` (finding the target),
//! `solve.rs` (the problem, residuals, Jacobians), `observability.rs` (what the poses
//! can tell, covariance, advice).
//!
//! Must not: read files (the caller gives a log), or change the log.

use super::lm::{self, Huber};
use crate::error::{Error, Result};
use crate::frames::{perpendicular_pair, zyz_to_matrix, HandEye};
use crate::scan::{ScanLog, Scanner};
use crate::segment::{ransac_plane, Plane, PlaneParams};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod observability;
mod solve;
mod target;

use observability::*;
use solve::*;
use target::*;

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
