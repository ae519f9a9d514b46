//! What the pose set can tell: the information of X (and b) with the target marginalised
//! out, its eigen-directions, the sandwich covariance, and the advice text.

use super::*;

pub(super) fn count_scans(obs: &[Obs]) -> usize {
    let mut s: Vec<u32> = obs.iter().map(|o| o.scan).collect();
    s.sort_unstable();
    s.dedup();
    s.len()
}

pub(super) struct Analysis {
    /// Per parameter (ω, t, b, target), unscaled; `None` if unobservable.
    pub(super) std: Vec<Option<f64>>,
    pub(super) condition: f64,
    pub(super) directions: Vec<Direction>,
}

/// Singular-value ratio below which a direction counts as unobservable (the data pin it
/// down a thousand times worse than the best one): neither moved nor given a σ.
pub(super) const NULL_RATIO: f64 = 1e-3;

/// Symmetric pseudo-inverse (eigenvalues below `NULL_RATIO²` of the largest dropped) and
/// the eigen-decomposition it came from.
pub(super) fn pinv(a: &DMatrix<f64>) -> (DMatrix<f64>, nalgebra::SymmetricEigen<f64, nalgebra::Dyn>) {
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

pub(super) fn analyse(p: &Problem<'_>, st: &State, loss: Huber, lever: f64, weak_std: f64) -> Analysis {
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

pub(super) const NAMES: [&str; 7] = ["rx", "ry", "rz", "tx", "ty", "tz", "b"];

pub(super) fn describe(v: &[f64]) -> String {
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

pub(super) fn advise(v: &[f64], target: Target) -> String {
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
