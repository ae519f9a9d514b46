//! An indexed triangle mesh.

use super::Pose;
use crate::error::{Error, Result};
use nalgebra::Point3;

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
        if let Some(i) = self.vertices.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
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

    /// Signed volume (positive for a closed, outward-oriented mesh).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| nalgebra::Vector3::from(self.vertices[i as usize]));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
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
