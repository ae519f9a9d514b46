//! The least-squares problem of the hand-eye calibration: observations, the state
//! (X, b and the target unknowns), residuals and analytic Jacobians.

use super::*;

/// One reading: the tool pose of its scan, its ray direction in the scan plane, its range.
#[derive(Debug, Clone, Copy)]
pub(super) struct Obs {
    pub(super) rot: Matrix3<f64>,
    pub(super) pos: Vector3<f64>,
    pub(super) u: Vector3<f64>,
    pub(super) rho: f64,
    pub(super) scan: u32,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct State {
    pub(super) r: Matrix3<f64>,
    pub(super) t: Vector3<f64>,
    pub(super) b: f64,
    /// Sphere: centre; plane: unit normal.
    pub(super) v: Vector3<f64>,
    /// Plane: d (n·p + d = 0); sphere: unused.
    pub(super) d: f64,
}

impl State {
    pub(super) fn point(&self, o: &Obs) -> Vector3<f64> {
        o.rot * (self.r * ((o.rho + self.b) * o.u) + self.t) + o.pos
    }
}

/// The problem: which readings, which target, which unknowns.
pub(super) struct Problem<'a> {
    pub(super) obs: &'a [Obs],
    pub(super) target: Target,
    pub(super) with_b: bool,
    /// Number of scans in the log (the scores are grouped by scan).
    pub(super) scans: usize,
}

impl<'a> Problem<'a> {
    pub(super) fn new(obs: &'a [Obs], opts: &CalibOptions, scans: usize) -> Self {
        Problem {
            obs,
            target: opts.target,
            with_b: opts.range_offset,
            scans,
        }
    }
    pub(super) fn n_he(&self) -> usize {
        6 + usize::from(self.with_b)
    }
    pub(super) fn n(&self) -> usize {
        self.n_he() + 3
    }

    pub(super) fn residual(&self, st: &State, o: &Obs) -> f64 {
        let p = st.point(o);
        match self.target {
            Target::Sphere { radius } => (p - st.v).norm() - radius,
            Target::Plane => st.v.dot(&p) + st.d,
        }
    }

    pub(super) fn eval(&self, st: &State) -> (DVector<f64>, DMatrix<f64>) {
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

    pub(super) fn retract(&self, st: &State, dx: &DVector<f64>) -> State {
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

pub(super) fn rms(p: &Problem<'_>, st: &State) -> f64 {
    let s: f64 = p.obs.iter().map(|o| p.residual(st, o).powi(2)).sum();
    (s / p.obs.len().max(1) as f64).sqrt()
}
