//! The table plane and the objects above it, kept up to date as the live cloud grows:
//! RANSAC on an evenly spaced sample, each point classified against the plane and joined
//! to the object points within the tolerance (radius queries on the graph, union–find).
//!
//! Must not: project or mesh (`session.rs`).

use super::LiveSession;
use crate::error::Result;
use crate::geom::UnionFind;
use crate::segment::ransac_plane;

impl LiveSession {
    /// The sample the RANSAC sees: `plane_sample` evenly spaced indices of the cloud (all
    /// when smaller): index ⌊j · n / m⌋ for j < m.
    pub fn plane_sample(n: usize, m: usize) -> Vec<usize> {
        if n <= m {
            return (0..n).collect();
        }
        (0..m).map(|j| j * n / m).collect()
    }

    pub(super) fn fit_plane(&mut self) -> Result<()> {
        let n = self.cloud.points.len();
        let cand = Self::plane_sample(n, self.p.plane_sample);
        self.plane = ransac_plane(&self.cloud.points, &cand, &self.p.plane)?.map(|(pl, _)| {
            // the normal toward the sensor: objects are on its positive side
            let vp = self
                .cloud
                .viewpoints_or_empty()
                .get(cand[0])
                .copied()
                .unwrap_or([0.0; 3]);
            if pl.distance(&vp) < 0.0 {
                pl.flipped()
            } else {
                pl
            }
        });
        self.above.iter_mut().for_each(|a| *a = false);
        self.parent = UnionFind::new(self.parent.len());
        if self.plane.is_some() {
            for i in 0..n {
                self.classify(i);
            }
        }
        Ok(())
    }

    /// Marks point i as an object point if it lies in the height band, and joins it to
    /// the object points within the tolerance.
    pub(super) fn classify(&mut self, i: usize) {
        let Some(pl) = self.plane else { return };
        let h = pl.distance(&self.cloud.points[i]);
        if !(h > self.p.height.0 && h <= self.p.height.1) {
            return;
        }
        self.above[i] = true;
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        self.graph
            .radius_point(&self.cloud.points[i], self.p.tolerance, &mut buf);
        for nb in &buf {
            let j = nb.index as usize;
            if j != i && j < self.above.len() && self.above[j] {
                // the smaller index is the root: objects are named by their first point
                self.parent.union_min(i as u32, j as u32);
            }
        }
        self.buf = buf;
    }

    /// The objects so far: point indices, each sorted, ordered by their first point;
    /// those under `min_object` points left out.
    pub fn objects(&mut self) -> Vec<Vec<u32>> {
        let mut groups: rustc_hash::FxHashMap<u32, Vec<u32>> = Default::default();
        for i in 0..self.above.len() {
            if self.above[i] {
                let r = self.parent.find(i as u32);
                groups.entry(r).or_default().push(i as u32);
            }
        }
        let mut out: Vec<Vec<u32>> = groups.into_values().filter(|g| g.len() >= self.p.min_object).collect();
        out.sort_by_key(|g| g[0]);
        out
    }
}
