//! A small dense Levenberg–Marquardt solver with a Huber loss (iteratively reweighted),
//! for problems with a handful of parameters and many residuals, on a manifold: the
//! state is updated by a caller-given retraction (here: rotations perturbed on the left
//! by exp(ω)), so no parametrisation singularity enters.
//!
//! Each iteration linearises at the current state, weighs each residual by the Huber
//! weight of its current value and takes the damped Gauss–Newton step of H = JᵀWJ,
//! g = JᵀWr on H's well-determined eigen-directions only: Δ = −Σₖ vₖ (vₖ·g) / (λₖ + λ·μ)
//! over the eigenpairs (λₖ, vₖ) with λₖ > `trunc`² · λ_max (μ: the mean of H's diagonal).
//! Directions the data cannot tell (a pose set that leaves them unobservable) are not
//! moved at all, instead of drifting on the noise. A step is accepted only if the
//! robust cost drops; λ shrinks on success and grows on failure. Bounded: at most
//! `max_iterations` linearisations and, within one, at most 30 damping increases; it
//! stops when the relative cost decrease or the step falls below `tol`.

use nalgebra::{DMatrix, DVector};

/// Huber's loss with threshold `delta` (metres): quadratic within, linear beyond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Huber {
    pub delta: f64,
}

impl Huber {
    pub fn cost(&self, r: f64) -> f64 {
        let a = r.abs();
        if a <= self.delta {
            0.5 * r * r
        } else {
            self.delta * (a - 0.5 * self.delta)
        }
    }
    pub fn weight(&self, r: f64) -> f64 {
        let a = r.abs();
        if a <= self.delta {
            1.0
        } else {
            self.delta / a
        }
    }
}

/// How the solve ended.
#[derive(Debug, Clone)]
pub struct LmOutcome<S> {
    pub state: S,
    pub iterations: usize,
    pub converged: bool,
}

/// Minimises Σ huber(rᵢ(x)). `eval(x)` returns the residuals and their Jacobian with
/// respect to the n local parameters; `retract(x, Δ)` applies a local step.
pub fn solve<S: Clone>(
    x0: S,
    eval: impl Fn(&S) -> (DVector<f64>, DMatrix<f64>),
    retract: impl Fn(&S, &DVector<f64>) -> S,
    loss: Huber,
    max_iterations: usize,
    tol: f64,
    trunc: f64,
) -> LmOutcome<S> {
    let cost_of = |r: &DVector<f64>| r.iter().map(|&e| loss.cost(e)).sum::<f64>();
    let mut x = x0;
    let (mut r, mut j) = eval(&x);
    let mut cost = cost_of(&r);
    let mut lambda = 1e-4;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < max_iterations {
        iterations += 1;
        let n = j.ncols();
        let w = DVector::from_iterator(r.len(), r.iter().map(|&e| loss.weight(e)));
        let mut jw = j.clone();
        for (mut row, &wi) in jw.row_iter_mut().zip(w.iter()) {
            row *= wi;
        }
        let h = j.transpose() * &jw;
        let g = jw.transpose() * &r;
        let mean_diag = (h.trace() / n as f64).max(1e-300);
        let eig = h.clone().symmetric_eigen();
        let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        let keep: Vec<usize> = (0..n).filter(|&k| eig.eigenvalues[k] > trunc * trunc * top).collect();
        let proj: Vec<f64> = keep.iter().map(|&k| eig.eigenvectors.column(k).dot(&g)).collect();
        let mut accepted = false;
        for _ in 0..30 {
            let mut step = DVector::zeros(n);
            for (c, &k) in keep.iter().enumerate() {
                step -= eig.eigenvectors.column(k) * (proj[c] / (eig.eigenvalues[k] + lambda * mean_diag));
            }
            let xn = retract(&x, &step);
            let (rn, jn) = eval(&xn);
            let cn = cost_of(&rn);
            if cn.is_finite() && cn < cost {
                let rel = (cost - cn) / cost.max(1e-300);
                let small = step.norm() < tol * (1.0 + step.len() as f64);
                x = xn;
                r = rn;
                j = jn;
                cost = cn;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                if rel < tol || small {
                    converged = true;
                }
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            // no step lowers the cost: a (local) minimum to the solver's precision
            converged = true;
        }
        if converged {
            break;
        }
    }
    LmOutcome {
        state: x,
        iterations,
        converged,
    }
}
