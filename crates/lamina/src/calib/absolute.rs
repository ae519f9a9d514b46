//! Absolute orientation: the similarity (rotation, translation, optional uniform scale)
//! that maps points `src[i]` onto `dst[i]` best in (weighted) least squares, in closed
//! form — Horn's unit-quaternion method (1987) and Umeyama's SVD method (1991).
//!
//! Both minimise Σ wᵢ |dstᵢ − (s R srcᵢ + t)|². Horn: the rotation is the eigenvector of
//! the largest eigenvalue of the symmetric 4 × 4 matrix N built from the cross-covariance
//! (a unit quaternion, so never a reflection). Umeyama: R = U S Vᵀ from the SVD of the
//! cross-covariance, with S = diag(1, 1, det(U Vᵀ)) — the reflection guard. The scale is
//! Horn's symmetric-free form s = Σ wᵢ (R s̃ᵢ)·d̃ᵢ / Σ wᵢ |s̃ᵢ|² (centred points), which is
//! also Umeyama's.
//! Degenerate input is refused: fewer than 3 points, non-finite coordinates, negative or
//! all-zero weights, or source points (with positive weight) on one line — the rotation
//! about that line is then undetermined.

use crate::error::{Error, Result};
use nalgebra::{Matrix3, Matrix4, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// A similarity dst ≈ scale · rotation · src + translation, and its fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
    /// 1 unless the scale was estimated.
    pub scale: f64,
    /// √(Σ wᵢ |residualᵢ|² / Σ wᵢ), metres.
    pub rms: f64,
}

impl Similarity {
    /// The transform applied to a point.
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        let q = self.scale * (self.rotation * Vector3::from(*p)) + self.translation;
        [q.x, q.y, q.z]
    }
}

/// Which closed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Horn,
    Umeyama,
}

/// Centroids, centred points and the weighted cross-covariance Σ wᵢ d̃ᵢ s̃ᵢᵀ / Σ wᵢ.
struct Moments {
    cs: Vector3<f64>,
    cd: Vector3<f64>,
    cov: Matrix3<f64>,
    /// Σ wᵢ |s̃ᵢ|² / Σ wᵢ.
    var_s: f64,
}

fn moments(src: &[[f64; 3]], dst: &[[f64; 3]], w: &[f64]) -> Result<Moments> {
    let sw: f64 = w.iter().sum();
    let mut cs = Vector3::zeros();
    let mut cd = Vector3::zeros();
    for i in 0..src.len() {
        cs += w[i] * Vector3::from(src[i]);
        cd += w[i] * Vector3::from(dst[i]);
    }
    cs /= sw;
    cd /= sw;
    let mut cov = Matrix3::zeros();
    let mut ss = Matrix3::zeros();
    let mut var_s = 0.0;
    for i in 0..src.len() {
        let s = Vector3::from(src[i]) - cs;
        let d = Vector3::from(dst[i]) - cd;
        cov += w[i] * d * s.transpose();
        ss += w[i] * s * s.transpose();
        var_s += w[i] * s.norm_squared();
    }
    cov /= sw;
    ss /= sw;
    var_s /= sw;
    // collinear (or coincident) sources: the second principal variance vanishes
    let ev = ss.symmetric_eigenvalues();
    let mut ev: Vec<f64> = ev.iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    if !(ev[0] > 0.0) || ev[1] <= 1e-12 * ev[0] {
        return Err(Error::invalid(
            "absolute orientation: the source points are collinear or coincident (the rotation about their line is undetermined)",
        ));
    }
    Ok(Moments { cs, cd, cov, var_s })
}

/// The best similarity mapping `src` onto `dst` (see the module header).
///
/// # Errors
/// `Error::Invalid` for mismatched lengths, fewer than 3 points, non-finite values, bad
/// weights or collinear source points.
pub fn absolute_orientation(
    src: &[[f64; 3]],
    dst: &[[f64; 3]],
    weights: Option<&[f64]>,
    with_scale: bool,
    method: Method,
) -> Result<Similarity> {
    if src.len() != dst.len() {
        return Err(Error::invalid(format!(
            "absolute orientation: {} source points but {} destination points",
            src.len(),
            dst.len()
        )));
    }
    if src.len() < 3 {
        return Err(Error::invalid(format!(
            "absolute orientation needs at least 3 point pairs, got {}",
            src.len()
        )));
    }
    if let Some(i) = (0..src.len()).find(|&i| src[i].iter().chain(&dst[i]).any(|v| !v.is_finite())) {
        return Err(Error::invalid(format!(
            "absolute orientation: point pair {i} is not finite"
        )));
    }
    let ones = vec![1.0; src.len()];
    let w = match weights {
        Some(w) if w.len() != src.len() => {
            return Err(Error::invalid(format!(
                "absolute orientation: {} weights for {} point pairs",
                w.len(),
                src.len()
            )))
        }
        Some(w) => {
            if let Some(i) = w.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(Error::invalid(format!(
                    "absolute orientation: weight {i} is {} (weights must be finite and ≥ 0)",
                    w[i]
                )));
            }
            if w.iter().filter(|&&x| x > 0.0).count() < 3 {
                return Err(Error::invalid(
                    "absolute orientation: fewer than 3 point pairs have a positive weight",
                ));
            }
            w
        }
        None => &ones[..],
    };
    let m = moments(src, dst, w)?;
    let rotation = match method {
        Method::Horn => horn_rotation(&m.cov),
        Method::Umeyama => umeyama_rotation(&m.cov)?,
    };
    let scale = if with_scale {
        // Σ w (R s̃)·d̃ / Σ w |s̃|² = trace(Rᵀ cov) / var_s
        let s = (rotation.transpose() * m.cov).trace() / m.var_s;
        if !(s > 0.0) {
            return Err(Error::invalid("absolute orientation: the best scale is not positive"));
        }
        s
    } else {
        1.0
    };
    let translation = m.cd - scale * rotation * m.cs;
    let mut out = Similarity {
        rotation,
        translation,
        scale,
        rms: 0.0,
    };
    let sw: f64 = w.iter().sum();
    let e: f64 = (0..src.len())
        .map(|i| {
            let q = out.apply(&src[i]);
            w[i] * ((q[0] - dst[i][0]).powi(2) + (q[1] - dst[i][1]).powi(2) + (q[2] - dst[i][2]).powi(2))
        })
        .sum();
    out.rms = (e / sw).sqrt();
    Ok(out)
}

/// Horn 1987: with M = Σ s̃ d̃ᵀ (Horn's S_xy = Σ x_s y_d), the rotation quaternion is the
/// eigenvector of the largest eigenvalue of N(M).
fn horn_rotation(cov: &Matrix3<f64>) -> Matrix3<f64> {
    let s = cov.transpose(); // S[a][b] = Σ s̃_a d̃_b
    let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    #[rustfmt::skip]
    let n = Matrix4::new(
        sxx + syy + szz, syz - szy,        szx - sxz,        sxy - syx,
        syz - szy,       sxx - syy - szz,  sxy + syx,        szx + sxz,
        szx - sxz,       sxy + syx,        -sxx + syy - szz, syz + szy,
        sxy - syx,       szx + sxz,        syz + szy,        -sxx - syy + szz,
    );
    let eig = n.symmetric_eigen();
    let k = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(k);
    let q = UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]));
    *q.to_rotation_matrix().matrix()
}

/// Umeyama 1991: R = U S Vᵀ, cov = U D Vᵀ, S = diag(1, 1, det(U)det(V)).
fn umeyama_rotation(cov: &Matrix3<f64>) -> Result<Matrix3<f64>> {
    let svd = cov.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Err(Error::invalid("absolute orientation: the SVD did not converge"));
    };
    let mut s = Matrix3::identity();
    if (u * vt).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let r = u * s * vt;
    // re-orthonormalise against rounding
    Ok(*Rotation3::from_matrix(&r).matrix())
}
