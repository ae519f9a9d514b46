//! A point cloud with the attributes lamina keeps: normals, per-point viewpoint
//! (sensor centre), scan index and ray index.

use crate::error::{Error, Result};

/// Points (n × 3, metres) with optional per-point attributes. Every present attribute
/// has exactly one entry per point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cloud {
    pub points: Vec<[f64; 3]>,
    pub normals: Option<Vec<[f64; 3]>>,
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
            viewpoints: pick(&self.viewpoints, idx),
            scan: pick(&self.scan, idx),
            ray: pick(&self.ray, idx),
            intensity: pick(&self.intensity, idx),
        }
    }
}
