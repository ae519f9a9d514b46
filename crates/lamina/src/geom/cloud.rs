//! A point cloud with the attributes lamina keeps: normals, per-point viewpoint
//! (sensor centre), scan index and ray index.

use crate::error::{Error, Result};

/// Points (n × 3, metres) with optional per-point attributes. Every present attribute
/// has exactly one entry per point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cloud {
    pub points: Vec<[f64; 3]>,
    pub normals: Option<Vec<[f64; 3]>>,
    /// Surface variation λ₀ / (λ₀ + λ₁ + λ₂) of the neighbourhood the normal came from
    /// (PCL's `curvature`).
    pub curvature: Option<Vec<f64>>,
    /// Sensor centre the point was seen from (base frame).
    pub viewpoints: Option<Vec<[f64; 3]>>,
    /// Index of the scan the point comes from.
    pub scan: Option<Vec<u32>>,
    /// Index of the ray within its scan.
    pub ray: Option<Vec<u32>>,
    /// Remission (intensity) of the reading, as the scanner reports it.
    pub intensity: Option<Vec<f64>>,
}

/// `[start, end)` of each run of equal values in `scan` (scan ids in cloud order).
pub fn scan_runs(scan: &[u32]) -> Vec<(usize, usize)> {
    let mut runs = vec![];
    let mut a = 0;
    for i in 1..=scan.len() {
        if i == scan.len() || scan[i] != scan[a] {
            if i > a {
                runs.push((a, i));
            }
            a = i;
        }
    }
    runs
}

impl Cloud {
    /// `[start, end)` of each scan's points (runs of equal scan ids; the whole cloud when
    /// it has no scan ids).
    pub fn scan_runs(&self) -> Vec<(usize, usize)> {
        let n = self.points.len();
        match &self.scan {
            Some(s) if s.len() == n => scan_runs(s),
            _ if n > 0 => vec![(0, n)],
            _ => vec![],
        }
    }

    pub fn from_points(points: Vec<[f64; 3]>) -> Self {
        Cloud {
            points,
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Checks that every attribute has one entry per point.
    pub fn validate(&self) -> Result<()> {
        let n = self.points.len();
        let check = |name: &str, len: Option<usize>| match len {
            Some(l) if l != n => Err(Error::invalid(format!("cloud has {n} points but {l} {name}"))),
            _ => Ok(()),
        };
        check("normals", self.normals.as_ref().map(Vec::len))?;
        check("curvatures", self.curvature.as_ref().map(Vec::len))?;
        check("viewpoints", self.viewpoints.as_ref().map(Vec::len))?;
        check("scan indices", self.scan.as_ref().map(Vec::len))?;
        check("ray indices", self.ray.as_ref().map(Vec::len))?;
        check("intensities", self.intensity.as_ref().map(Vec::len))
    }

    /// The sub-cloud of the given point indices (attributes follow).
    pub fn select(&self, idx: &[usize]) -> Cloud {
        fn pick<T: Copy>(v: &Option<Vec<T>>, idx: &[usize]) -> Option<Vec<T>> {
            v.as_ref().map(|v| idx.iter().map(|&i| v[i]).collect())
        }
        Cloud {
            points: idx.iter().map(|&i| self.points[i]).collect(),
            normals: pick(&self.normals, idx),
            curvature: pick(&self.curvature, idx),
            viewpoints: pick(&self.viewpoints, idx),
            scan: pick(&self.scan, idx),
            ray: pick(&self.ray, idx),
            intensity: pick(&self.intensity, idx),
        }
    }

    /// An empty cloud with the scan-grid attributes (viewpoints, scan and ray indices)
    /// present: what a projected log or a live session fills.
    pub fn scan_grid() -> Cloud {
        Cloud {
            viewpoints: Some(vec![]),
            scan: Some(vec![]),
            ray: Some(vec![]),
            ..Default::default()
        }
    }

    /// Every present attribute resized with the points to `n` (new entries zero).
    pub fn resize(&mut self, n: usize) {
        self.points.resize(n, [0.0; 3]);
        for v in [&mut self.normals, &mut self.viewpoints].into_iter().flatten() {
            v.resize(n, [0.0; 3]);
        }
        for v in [&mut self.scan, &mut self.ray].into_iter().flatten() {
            v.resize(n, 0);
        }
        for v in [&mut self.intensity, &mut self.curvature].into_iter().flatten() {
            v.resize(n, 0.0);
        }
    }

    /// Keeps the first `n` points (and their attributes).
    pub fn truncate(&mut self, n: usize) {
        if n < self.points.len() {
            self.resize(n);
        }
    }

    /// Point `from` and its attributes copied over point `to`.
    pub fn copy_point(&mut self, from: usize, to: usize) {
        fn cp<T: Copy>(v: &mut Option<Vec<T>>, a: usize, b: usize) {
            if let Some(v) = v {
                v[b] = v[a];
            }
        }
        self.points[to] = self.points[from];
        cp(&mut self.normals, from, to);
        cp(&mut self.viewpoints, from, to);
        cp(&mut self.scan, from, to);
        cp(&mut self.ray, from, to);
        cp(&mut self.intensity, from, to);
        cp(&mut self.curvature, from, to);
    }

    /// The points, viewpoints, scan and ray indices from index `from` on, as slices to
    /// fill (the grid attributes created, zero, when absent).
    pub(crate) fn grid_from(&mut self, from: usize) -> GridSlices<'_> {
        let n = self.points.len();
        let vp = self.viewpoints.get_or_insert_with(|| vec![[0.0; 3]; n]);
        let sc = self.scan.get_or_insert_with(|| vec![0; n]);
        let ry = self.ray.get_or_insert_with(|| vec![0; n]);
        (
            &mut self.points[from..],
            &mut vp[from..],
            &mut sc[from..],
            &mut ry[from..],
        )
    }

    /// The viewpoints (empty when the cloud has none).
    pub fn viewpoints_or_empty(&self) -> &[[f64; 3]] {
        self.viewpoints.as_deref().unwrap_or(&[])
    }
}

/// Points, viewpoints, scan and ray indices of a stretch of a cloud.
pub(crate) type GridSlices<'a> = (&'a mut [[f64; 3]], &'a mut [[f64; 3]], &'a mut [u32], &'a mut [u32]);
