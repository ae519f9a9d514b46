//! Distances between a mesh and the truth, both ways, on seeded area-weighted samples.

use crate::error::{Error, Result};
use crate::geom::TriMesh;
use crate::neighbors::{KdTree, NeighborSearch};
use nalgebra::{Point3, Vector3};
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::TriMesh as ParryMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// What the mesh is compared with.
#[derive(Debug, Clone)]
pub enum Truth {
    Mesh(TriMesh),
    /// A dense sample of the true surface, with normals if known.
    Points {
        points: Vec<[f64; 3]>,
        normals: Option<Vec<[f64; 3]>>,
    },
}

/// Precision, recall and F-score at one threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FScore {
    pub tau: f64,
    /// Share of mesh samples within τ of the truth.
    pub precision: f64,
    /// Share of truth samples within τ of the mesh.
    pub recall: f64,
    pub f: f64,
}

/// Geometric agreement, metres (`diagonal` gives the scale: the truth's bounding-box
/// diagonal).
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    /// Mean distance from mesh samples to the truth.
    pub accuracy: f64,
    /// Mean distance from truth samples to the mesh.
    pub completeness: f64,
    /// (accuracy + completeness) / 2.
    pub chamfer_l1: f64,
    /// Largest distance either way (on the samples).
    pub hausdorff: f64,
    pub fscores: Vec<FScore>,
    /// Mean |n_mesh · n_truth| at the nearest points, both ways; `None` when the truth
    /// has no normals.
    pub normal_consistency: Option<f64>,
    pub diagonal: f64,
    pub mesh_samples: usize,
    pub truth_samples: usize,
}

/// The exact distance of each point to the mesh (nearest point on any triangle).
///
/// # Errors
/// `Error::Invalid` for a mesh without triangles or with invalid indices.
pub fn point_distances(m: &TriMesh, pts: &[[f64; 3]]) -> Result<Vec<f64>> {
    let t = Target::new(m)?;
    Ok(t.query(pts, None).into_iter().map(|(d, _)| d).collect())
}

/// A mesh prepared for exact distance queries.
struct Target {
    mesh: ParryMesh,
    normals: Vec<Vector3<f64>>,
}

impl Target {
    fn new(m: &TriMesh) -> Result<Target> {
        m.validate()?;
        if m.triangles.is_empty() {
            return Err(Error::invalid("the mesh has no triangles"));
        }
        let normals = m
            .triangles
            .iter()
            .map(|t| Vector3::from(m.face_area_normal(t).1))
            .collect();
        let v = m.vertices.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        Ok(Target {
            mesh: ParryMesh::new(v, m.triangles.clone()),
            normals,
        })
    }

    /// (distance, |normal · that of the nearest triangle|) for each point.
    fn query(&self, pts: &[[f64; 3]], nrm: Option<&[[f64; 3]]>) -> Vec<(f64, f64)> {
        pts.par_iter()
            .enumerate()
            .map(|(i, p)| {
                let q = Point3::new(p[0], p[1], p[2]);
                let (proj, (tri, _)) = self.mesh.project_local_point_and_get_location(&q, false);
                let d = (proj.point - q).norm();
                let c = nrm.map_or(f64::NAN, |n| {
                    let a = Vector3::from(n[i]);
                    a.dot(&self.normals[tri as usize]).abs()
                });
                (d, c)
            })
            .collect()
    }
}

fn nearest_points(truth: &[[f64; 3]], tn: Option<&[[f64; 3]]>, pts: &[[f64; 3]], nrm: &[[f64; 3]]) -> Vec<(f64, f64)> {
    let kd = KdTree::build(truth);
    pts.par_iter()
        .enumerate()
        .map_init(Vec::new, |buf, (i, p)| {
            kd.knn(p, 1, buf);
            match buf.first() {
                Some(nb) => {
                    let c = tn.map_or(f64::NAN, |t| {
                        Vector3::from(t[nb.index as usize]).dot(&Vector3::from(nrm[i])).abs()
                    });
                    (nb.dist_squared.sqrt(), c)
                }
                None => (f64::INFINITY, f64::NAN),
            }
        })
        .collect()
}

/// Compares `mesh` with `truth` on `samples` area-weighted samples of each mesh (a point
/// truth is used as given, or a seeded subset of `samples` points if larger). F-scores at
/// each threshold of `taus` (metres).
///
/// # Errors
/// `Error::Invalid` for a mesh without area, an empty truth, or `samples` = 0.
pub fn accuracy(mesh: &TriMesh, truth: &Truth, samples: usize, seed: u64, taus: &[f64]) -> Result<Accuracy> {
    if samples == 0 {
        return Err(Error::invalid("evaluation needs at least one sample"));
    }
    if let Some(t) = taus.iter().find(|t| !(**t > 0.0 && t.is_finite())) {
        return Err(Error::invalid(format!("F-score threshold {t} must be > 0")));
    }
    let (ms, mn) = mesh.sample_surface(samples, seed)?;
    let target = Target::new(mesh)?;
    let (mesh_to_truth, truth_to_mesh, lo, hi) = match truth {
        Truth::Mesh(t) => {
            let (ts, tn) = t.sample_surface(samples, seed.wrapping_add(1))?;
            let tt = Target::new(t)?;
            let (lo, hi) = t.bounds().ok_or_else(|| Error::invalid("the truth is empty"))?;
            (tt.query(&ms, Some(&mn)), target.query(&ts, Some(&tn)), lo, hi)
        }
        Truth::Points { points, normals } => {
            let keep: Vec<usize> = (0..points.len())
                .filter(|&i| points[i].iter().all(|v| v.is_finite()))
                .collect();
            if keep.is_empty() {
                return Err(Error::invalid("the truth has no finite point"));
            }
            let pts: Vec<[f64; 3]> = keep.iter().map(|&i| points[i]).collect();
            let nrm: Option<Vec<[f64; 3]>> = normals.as_ref().map(|n| keep.iter().map(|&i| n[i]).collect());
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in &pts {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            // the truth → mesh direction on (a seeded subset of) the truth's own points
            let sub: Vec<usize> = if pts.len() > samples {
                let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(1));
                (0..samples).map(|_| rng.random_range(0..pts.len())).collect()
            } else {
                (0..pts.len()).collect()
            };
            let ts: Vec<[f64; 3]> = sub.iter().map(|&i| pts[i]).collect();
            let tn: Option<Vec<[f64; 3]>> = nrm.as_ref().map(|n| sub.iter().map(|&i| n[i]).collect());
            (
                nearest_points(&pts, nrm.as_deref(), &ms, &mn),
                target.query(&ts, tn.as_deref()),
                lo,
                hi,
            )
        }
    };
    let mean = |v: &[(f64, f64)]| v.iter().map(|x| x.0).sum::<f64>() / v.len() as f64;
    let acc = mean(&mesh_to_truth);
    let comp = mean(&truth_to_mesh);
    let haus = mesh_to_truth
        .iter()
        .chain(&truth_to_mesh)
        .map(|x| x.0)
        .fold(0.0, f64::max);
    let fscores = taus
        .iter()
        .map(|&tau| {
            let share = |v: &[(f64, f64)]| v.iter().filter(|x| x.0 < tau).count() as f64 / v.len() as f64;
            let (p, r) = (share(&mesh_to_truth), share(&truth_to_mesh));
            FScore {
                tau,
                precision: p,
                recall: r,
                f: if p + r > 0.0 { 2.0 * p * r / (p + r) } else { 0.0 },
            }
        })
        .collect();
    let nc = {
        let all: Vec<f64> = mesh_to_truth.iter().chain(&truth_to_mesh).map(|x| x.1).collect();
        if all.iter().any(|c| c.is_nan()) {
            None
        } else {
            Some(all.iter().sum::<f64>() / all.len() as f64)
        }
    };
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    Ok(Accuracy {
        accuracy: acc,
        completeness: comp,
        chamfer_l1: 0.5 * (acc + comp),
        hausdorff: haus,
        fscores,
        normal_consistency: nc,
        diagonal,
        mesh_samples: mesh_to_truth.len(),
        truth_samples: truth_to_mesh.len(),
    })
}
