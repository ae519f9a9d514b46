//! A closed surface as compact convex pieces, for a physics engine's contacts.
//!
//! The surface is sampled by area ([`TriMesh::sample_surface`]); k-means (a fixed number
//! of rounds, from `pieces` distinct samples) cuts the samples into compact patches; every
//! mesh vertex joins its nearest patch; each patch becomes a point set — at most 400 of its
//! vertices and 200 of its samples, and the same points moved `thickness` inward along their
//! normals — whose convex hull (the engine builds it) is a thin shell over that patch. The
//! hulls cover the surface, which is all contacts need; they do not fill the inside.
//!
//! Bound as `mesh_convex_pieces`; `lamina.pick` builds its MuJoCo objects from them.
//!
//! Must not: build hulls (the engine does) or change the mesh.

use super::TriMesh;
use crate::error::{Error, Result};
use nalgebra::Vector3;
use rand::seq::index::sample;
use rand::SeedableRng;

/// k-means rounds over the samples.
const ROUNDS: usize = 12;
/// Points of a piece kept from its vertices and from its samples.
const MAX_VERTICES: usize = 400;
const MAX_SAMPLES: usize = 200;

impl TriMesh {
    /// Up to `pieces` point sets (module header); a patch of fewer than 4 points gives none.
    pub fn convex_pieces(
        &self,
        pieces: usize,
        thickness: f64,
        samples: usize,
        seed: u64,
    ) -> Result<Vec<Vec<[f64; 3]>>> {
        if pieces == 0 || samples == 0 {
            return Err(Error::invalid("pieces and samples must be ≥ 1"));
        }
        if !(thickness.is_finite() && thickness >= 0.0) {
            return Err(Error::invalid(format!(
                "thickness must be finite and ≥ 0, got {thickness}"
            )));
        }
        let (smp, snrm) = self.sample_surface(samples, seed)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
        // area-weighted vertex normals
        let mut vn = vec![Vector3::zeros(); self.vertices.len()];
        for t in &self.triangles {
            let p = |k: usize| Vector3::from(self.vertices[t[k] as usize]);
            let n = (p(1) - p(0)).cross(&(p(2) - p(0)));
            for &k in t {
                vn[k as usize] += n;
            }
        }
        let pts: Vec<Vector3<f64>> = smp.iter().chain(&self.vertices).map(|&p| Vector3::from(p)).collect();
        let nrm: Vec<Vector3<f64>> = snrm
            .iter()
            .map(|&n| Vector3::from(n))
            .chain(vn.iter().map(|n| n / n.norm().max(1e-12)))
            .collect();
        let k = pieces.min(samples);
        let mut centres: Vec<Vector3<f64>> = sample(&mut rng, samples, k).into_iter().map(|i| pts[i]).collect();
        let nearest = |p: &Vector3<f64>, c: &[Vector3<f64>]| {
            (0..c.len())
                .min_by(|&a, &b| (p - c[a]).norm_squared().total_cmp(&(p - c[b]).norm_squared()))
                .unwrap_or(0)
        };
        for _ in 0..ROUNDS {
            let mut sum = vec![Vector3::zeros(); k];
            let mut count = vec![0usize; k];
            for p in &pts[..samples] {
                let j = nearest(p, &centres);
                sum[j] += p;
                count[j] += 1;
            }
            for j in 0..k {
                if count[j] > 0 {
                    centres[j] = sum[j] / count[j] as f64;
                }
            }
        }
        let mut members: Vec<(Vec<usize>, Vec<usize>)> = vec![(Vec::new(), Vec::new()); k];
        for (i, p) in pts.iter().enumerate() {
            let m = &mut members[nearest(p, &centres)];
            if i < samples {
                m.1.push(i);
            } else {
                m.0.push(i);
            }
        }
        let mut out = Vec::new();
        for (verts, smps) in members {
            if verts.len() + smps.len() < 4 {
                continue;
            }
            let pick = |v: Vec<usize>, at_most: usize, rng: &mut rand_chacha::ChaCha8Rng| -> Vec<usize> {
                if v.len() <= at_most {
                    v
                } else {
                    sample(rng, v.len(), at_most).into_iter().map(|i| v[i]).collect()
                }
            };
            let mut sel = pick(verts, MAX_VERTICES, &mut rng);
            sel.extend(pick(smps, MAX_SAMPLES, &mut rng));
            let mut piece: Vec<[f64; 3]> = sel.iter().map(|&i| pts[i].into()).collect();
            piece.extend(
                sel.iter()
                    .map(|&i| -> [f64; 3] { (pts[i] - nrm[i] * thickness).into() }),
            );
            out.push(piece);
        }
        Ok(out)
    }
}
