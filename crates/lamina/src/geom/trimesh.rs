//! An indexed triangle mesh.

use super::Pose;
use crate::error::{Error, Result};
use nalgebra::Point3;

/// What [`TriMesh::mass_properties`] gives (unit density; multiply mass and inertia by
/// the density).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Signed volume (m³; positive for a closed, outward-oriented mesh).
    pub volume: f64,
    /// Centre of mass (NaN when the volume is zero).
    pub centroid: [f64; 3],
    /// Inertia tensor about the centre of mass per unit density (m⁵), row-major.
    pub inertia: [[f64; 3]; 3],
}

/// Vertices (n × 3, metres) and triangles (m × 3 vertex indices, counter-clockwise
/// seen from outside).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    pub fn new(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        let m = TriMesh { vertices, triangles };
        m.validate()?;
        Ok(m)
    }

    /// Checks indices are in range and coordinates finite.
    pub fn validate(&self) -> Result<()> {
        let n = self.vertices.len();
        if let Some((i, t)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&v| v as usize >= n))
        {
            return Err(Error::invalid(format!(
                "triangle {i} {t:?} refers to a vertex beyond the {n} vertices"
            )));
        }
        if let Some(i) = crate::geom::first_non_finite(&self.vertices) {
            return Err(Error::invalid(format!("vertex {i} has a non-finite coordinate")));
        }
        Ok(())
    }

    /// Appends another mesh (indices shifted).
    pub fn append(&mut self, other: &TriMesh) {
        let off = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }

    /// Axis-aligned bounds `(min, max)`; `None` for a mesh without vertices.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        let mut lo = first;
        let mut hi = first;
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        Some((lo, hi))
    }

    /// The mesh moved by a rigid transform.
    pub fn transformed(&self, p: &Pose) -> TriMesh {
        let vertices = self
            .vertices
            .iter()
            .map(|v| {
                let q = p * Point3::new(v[0], v[1], v[2]);
                [q.x, q.y, q.z]
            })
            .collect();
        TriMesh {
            vertices,
            triangles: self.triangles.clone(),
        }
    }

    /// The mesh scaled about the origin.
    pub fn scaled(&self, s: f64) -> TriMesh {
        TriMesh {
            vertices: self.vertices.iter().map(|v| v.map(|c| c * s)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The mesh moved by a translation.
    pub fn translated(&self, t: [f64; 3]) -> TriMesh {
        TriMesh {
            vertices: self
                .vertices
                .iter()
                .map(|v| [v[0] + t[0], v[1] + t[1], v[2] + t[2]])
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| nalgebra::Vector3::from(self.vertices[i as usize]));
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }

    /// A triangle's area and unit normal (zero for a degenerate one).
    pub fn face_area_normal(&self, t: &[u32; 3]) -> (f64, [f64; 3]) {
        let [a, b, c] = t.map(|i| nalgebra::Vector3::from(self.vertices[i as usize]));
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        let unit = if len > 0.0 { n / len } else { nalgebra::Vector3::zeros() };
        (0.5 * len, [unit.x, unit.y, unit.z])
    }

    /// `n` points spread over the surface in proportion to area (seeded ChaCha8), each
    /// with the unit normal of the triangle it lies on: lamina's one surface sampler
    /// (accuracy and F-scores, shape descriptors, report previews).
    ///
    /// # Errors
    /// `Error::Invalid` for invalid indices or a mesh with no area.
    pub fn sample_surface(&self, n: usize, seed: u64) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>)> {
        use rand::{Rng, SeedableRng};
        self.validate()?;
        let mut cum = Vec::with_capacity(self.triangles.len());
        let mut total = 0.0;
        for t in &self.triangles {
            total += self.face_area_normal(t).0;
            cum.push(total);
        }
        if !(total > 0.0) {
            return Err(Error::invalid("the mesh has no area to sample"));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::with_capacity(n);
        let mut nrm = Vec::with_capacity(n);
        for _ in 0..n {
            let u: f64 = rng.random::<f64>() * total;
            let i = cum.partition_point(|&c| c < u).min(cum.len() - 1);
            let t = &self.triangles[i];
            let (r1, r2): (f64, f64) = (rng.random(), rng.random());
            let s = r1.sqrt();
            let (a, b, c) = (1.0 - s, s * (1.0 - r2), s * r2);
            let p = |k: usize| nalgebra::Vector3::from(self.vertices[t[k] as usize]);
            let q = p(0) * a + p(1) * b + p(2) * c;
            pts.push([q.x, q.y, q.z]);
            nrm.push(self.face_area_normal(t).1);
        }
        Ok((pts, nrm))
    }

    /// Signed volume (positive for a closed, outward-oriented mesh).
    pub fn signed_volume(&self) -> f64 {
        self.mass_properties().volume
    }

    /// Volume, centre of mass and second moments of the solid a closed mesh bounds, at
    /// unit density, from the signed tetrahedra (origin, a, b, c) of its faces (Tonon
    /// 2004). For an open mesh the numbers are those of the cone from the origin.
    pub fn mass_properties(&self) -> MassProperties {
        use nalgebra::{Matrix3, Vector3};
        let tets: Vec<([Vector3<f64>; 3], f64)> = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| Vector3::from(self.vertices[i as usize]));
                ([a, b, c], a.dot(&b.cross(&c)))
            })
            .collect();
        let volume: f64 = tets.iter().map(|(_, v6)| v6).sum::<f64>() / 6.0;
        if volume.abs() <= f64::MIN_POSITIVE {
            return MassProperties {
                volume,
                centroid: [f64::NAN; 3],
                inertia: [[f64::NAN; 3]; 3],
            };
        }
        let c: Vector3<f64> = tets
            .iter()
            .map(|([a, b, d], v6)| (a + b + d) * *v6)
            .sum::<Vector3<f64>>()
            / (24.0 * volume);
        // second moments about the centre of mass, Σ v6 · (aaᵀ + bbᵀ + ccᵀ + ssᵀ) / 120
        let mut cov = Matrix3::zeros();
        for ([a, b, d], v6) in &tets {
            let (a, b, d) = (a - c, b - c, d - c);
            let s = a + b + d;
            cov += (a * a.transpose() + b * b.transpose() + d * d.transpose() + s * s.transpose()) * (*v6 / 120.0);
        }
        let inertia = Matrix3::identity() * cov.trace() - cov;
        MassProperties {
            volume,
            centroid: [c.x, c.y, c.z],
            inertia: [0, 1, 2].map(|i| [0, 1, 2].map(|j| inertia[(i, j)])),
        }
    }

    /// The connected components (faces sharing a vertex), each a list of face indices.
    pub fn components(&self) -> Vec<Vec<usize>> {
        let mut sets = super::UnionFind::new(self.vertices.len());
        for t in &self.triangles {
            for &v in &t[1..] {
                sets.union(t[0], v);
            }
        }
        let mut by_root: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
        for (f, t) in self.triangles.iter().enumerate() {
            by_root.entry(sets.find(t[0])).or_default().push(f);
        }
        by_root.into_values().collect()
    }

    /// The mesh without its smallest components, as many as together make less than
    /// `fraction` of the total size — |signed volume| for closed meshes, area otherwise
    /// (`by_volume`); unused vertices are dropped. Removing whole components keeps a closed
    /// mesh closed.
    pub fn without_small_components(&self, fraction: f64, by_volume: bool) -> TriMesh {
        let comps = self.components();
        if comps.len() < 2 {
            return self.clone();
        }
        let size = |c: &Vec<usize>| -> f64 {
            let part = TriMesh {
                vertices: self.vertices.clone(),
                triangles: c.iter().map(|&f| self.triangles[f]).collect(),
            };
            if by_volume {
                part.signed_volume().abs()
            } else {
                part.area()
            }
        };
        let sizes: Vec<f64> = comps.iter().map(size).collect();
        let total: f64 = sizes.iter().sum();
        let mut order: Vec<usize> = (0..comps.len()).collect();
        order.sort_by(|&a, &b| sizes[a].total_cmp(&sizes[b]));
        let mut keep = vec![true; self.triangles.len()];
        let mut dropped = 0.0;
        for &c in &order[..order.len() - 1] {
            if dropped + sizes[c] >= fraction * total {
                break;
            }
            dropped += sizes[c];
            for &f in &comps[c] {
                keep[f] = false;
            }
        }
        let mut remap = vec![u32::MAX; self.vertices.len()];
        let mut out = TriMesh::default();
        for (f, t) in self.triangles.iter().enumerate() {
            if !keep[f] {
                continue;
            }
            let nt = t.map(|v| {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = out.vertices.len() as u32;
                    out.vertices.push(self.vertices[v as usize]);
                }
                remap[v as usize]
            });
            out.triangles.push(nt);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::TriMesh;

    /// An axis-aligned box [0, a] × [0, b] × [0, c], outward faces, moved by `t`.
    fn cuboid(a: f64, b: f64, c: f64, t: [f64; 3]) -> TriMesh {
        let v = [
            [0., 0., 0.],
            [a, 0., 0.],
            [a, b, 0.],
            [0., b, 0.],
            [0., 0., c],
            [a, 0., c],
            [a, b, c],
            [0., b, c],
        ];
        TriMesh {
            vertices: v.iter().map(|p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]]).collect(),
            triangles: vec![
                [0, 2, 1],
                [0, 3, 2],
                [4, 5, 6],
                [4, 6, 7],
                [0, 1, 5],
                [0, 5, 4],
                [1, 2, 6],
                [1, 6, 5],
                [2, 3, 7],
                [2, 7, 6],
                [3, 0, 4],
                [3, 4, 7],
            ],
        }
    }

    #[test]
    fn mass_properties_of_a_box_are_the_textbook_ones() {
        let (a, b, c) = (0.3, 0.2, 0.5);
        let mp = cuboid(a, b, c, [1.0, -2.0, 0.5]).mass_properties();
        let v = a * b * c;
        assert!((mp.volume - v).abs() < 1e-15);
        for (got, want) in mp.centroid.iter().zip([1.0 + a / 2.0, -2.0 + b / 2.0, 0.5 + c / 2.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        // I = V/12 · diag(b² + c², a² + c², a² + b²), no products of inertia
        let want = [
            v / 12.0 * (b * b + c * c),
            v / 12.0 * (a * a + c * c),
            v / 12.0 * (a * a + b * b),
        ];
        for i in 0..3 {
            for j in 0..3 {
                let w = if i == j { want[i] } else { 0.0 };
                assert!(
                    (mp.inertia[i][j] - w).abs() < 1e-15,
                    "I[{i}][{j}] = {} vs {w}",
                    mp.inertia[i][j]
                );
            }
        }
        // inside out: the volume changes sign; no volume: no centre
        let mut inv = cuboid(a, b, c, [0.0; 3]);
        inv.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!((inv.signed_volume() + v).abs() < 1e-15);
        let flat = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert!(flat.mass_properties().centroid[0].is_nan());
    }
}
