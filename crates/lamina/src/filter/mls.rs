//! PCL `MovingLeastSquares` (Alexa et al. 2003): each point is projected onto a local
//! polynomial surface fitted, with Gaussian weights exp(−d²/r²), to its neighbours within
//! `search_radius`, in the frame of their PCA plane; the normal comes from the
//! polynomial's gradient. As PCL: points with fewer than 3 neighbours are dropped; with
//! fewer neighbours than polynomial coefficients the point is projected on the plane;
//! order 1 is the plane. Upsampling `SampleLocalPlane` adds, around every point, the
//! points of a grid of `step` within `radius` on the local plane, lifted to the polynomial.

use super::normals::pca_normal;
use crate::error::{Error, Result};
use crate::neighbors::{par_map_points, Neighbor, NeighborSearch};
use nalgebra::{DMatrix, DVector, Vector3};

/// PCL's upsampling methods (the ones implemented).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Upsampling {
    None,
    SampleLocalPlane { radius: f64, step: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MlsParams {
    pub search_radius: f64,
    /// 1 (plane), 2 (PCL's default) or 3.
    pub polynomial_order: usize,
    pub upsampling: Upsampling,
}

impl Default for MlsParams {
    fn default() -> Self {
        MlsParams {
            search_radius: 0.01,
            polynomial_order: 2,
            upsampling: Upsampling::None,
        }
    }
}

/// Smoothed points with their normals, curvature and the input point each came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MlsResult {
    pub points: Vec<[f64; 3]>,
    pub normals: Vec<[f64; 3]>,
    pub curvature: Vec<f64>,
    pub source: Vec<u32>,
}

struct Surface {
    mean: Vector3<f64>,
    n: Vector3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    /// Coefficients of the terms uⁱ·vʲ, i outer, j inner, i + j ≤ order (empty: plane).
    c: Vec<f64>,
    order: usize,
    curvature: f64,
}

impl Surface {
    /// Point and unit normal of the surface above (u, v).
    fn project(&self, u: f64, v: f64) -> (Vector3<f64>, Vector3<f64>) {
        if self.c.is_empty() {
            return (self.mean + self.u * u + self.v * v, self.n);
        }
        let (mut w, mut wu, mut wv) = (0.0, 0.0, 0.0);
        let mut j = 0;
        for i in 0..=self.order {
            for k in 0..=self.order - i {
                let c = self.c[j];
                j += 1;
                w += c * u.powi(i as i32) * v.powi(k as i32);
                if i > 0 {
                    wu += c * i as f64 * u.powi(i as i32 - 1) * v.powi(k as i32);
                }
                if k > 0 {
                    wv += c * k as f64 * u.powi(i as i32) * v.powi(k as i32 - 1);
                }
            }
        }
        let normal = (self.n - self.u * wu - self.v * wv).normalize();
        (self.mean + self.u * u + self.v * v + self.n * w, normal)
    }
}

/// Eigen's `unitOrthogonal`: a unit vector orthogonal to `n`.
fn unit_orthogonal(n: &Vector3<f64>) -> Vector3<f64> {
    if n.x.abs() > 1e-12 * n.z.abs() || n.y.abs() > 1e-12 * n.z.abs() {
        Vector3::new(-n.y, n.x, 0.0).normalize()
    } else {
        Vector3::new(0.0, -n.z, n.y).normalize()
    }
}

fn fit(points: &[[f64; 3]], q: &[f64; 3], nb: &[Neighbor], p: &MlsParams) -> Option<Surface> {
    let (c, n, curvature, _) = pca_normal(points, nb.iter().map(|x| x.index as usize))?;
    let n = Vector3::from(n);
    let qv = Vector3::from(*q);
    let mean = qv - n * (qv - Vector3::from(c)).dot(&n);
    let v = unit_orthogonal(&n);
    let u = n.cross(&v);
    let order = p.polynomial_order;
    let nc = (order + 1) * (order + 2) / 2;
    let mut coef = vec![];
    if order > 1 && nb.len() >= nc {
        let r2 = p.search_radius * p.search_radius;
        let mut a = DMatrix::<f64>::zeros(nc, nc);
        let mut b = DVector::<f64>::zeros(nc);
        let mut terms = vec![0.0; nc];
        for x in nb {
            let d = Vector3::from(points[x.index as usize]) - mean;
            let w = (-d.norm_squared() / r2).exp();
            let (uu, vv, f) = (d.dot(&u), d.dot(&v), d.dot(&n));
            let mut j = 0;
            let mut up = 1.0;
            for i in 0..=order {
                let mut vp = 1.0;
                for _ in 0..=order - i {
                    terms[j] = up * vp;
                    j += 1;
                    vp *= vv;
                }
                up *= uu;
            }
            for r in 0..nc {
                b[r] += w * terms[r] * f;
                for s in 0..nc {
                    a[(r, s)] += w * terms[r] * terms[s];
                }
            }
        }
        if let Some(ch) = a.cholesky() {
            let sol = ch.solve(&b);
            if crate::geom::all_finite(sol.as_slice()) {
                coef = sol.iter().copied().collect();
            }
        }
    }
    Some(Surface {
        mean,
        n,
        u,
        v,
        c: coef,
        order,
        curvature,
    })
}

/// Runs MLS over `points` with neighbours from `search` (built over `points`).
///
/// # Errors
/// `Error::Invalid` for a radius that is not > 0, an order outside 1–3, or an
/// upsampling grid of more than 10⁴ points per input point.
pub fn moving_least_squares(points: &[[f64; 3]], search: &dyn NeighborSearch, p: &MlsParams) -> Result<MlsResult> {
    if !(p.search_radius > 0.0 && p.search_radius.is_finite()) {
        return Err(Error::invalid(format!(
            "MLS search radius {} must be > 0",
            p.search_radius
        )));
    }
    if !(1..=3).contains(&p.polynomial_order) {
        return Err(Error::invalid(format!(
            "MLS polynomial order {} must be 1, 2 or 3",
            p.polynomial_order
        )));
    }
    let offsets: Vec<(f64, f64)> = match p.upsampling {
        Upsampling::None => vec![(0.0, 0.0)],
        Upsampling::SampleLocalPlane { radius, step } => {
            if !(radius > 0.0 && step > 0.0 && (radius / step) < 50.0) {
                return Err(Error::invalid(
                    "MLS upsampling needs radius > 0, step > 0 and radius/step < 50",
                ));
            }
            let mut o = vec![];
            let mut u = -radius;
            while u <= radius {
                let mut v = -radius;
                while v <= radius {
                    if u * u + v * v < radius * radius {
                        o.push((u, v));
                    }
                    v += step;
                }
                u += step;
            }
            o
        }
    };
    let per: Vec<Vec<([f64; 3], [f64; 3], f64)>> = par_map_points(search, points, vec![], |_, q, buf| {
        search.within_unsorted(q, p.search_radius, buf);
        if buf.len() < 3 {
            return vec![];
        }
        let Some(s) = fit(points, q, buf, p) else { return vec![] };
        offsets
            .iter()
            .map(|&(u, v)| {
                let (x, n) = s.project(u, v);
                ([x.x, x.y, x.z], [n.x, n.y, n.z], s.curvature)
            })
            .collect()
    });
    let mut out = MlsResult::default();
    for (i, v) in per.into_iter().enumerate() {
        for (x, n, c) in v {
            out.points.push(x);
            out.normals.push(n);
            out.curvature.push(c);
            out.source.push(i as u32);
        }
    }
    Ok(out)
}
