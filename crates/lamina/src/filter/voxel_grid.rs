//! PCL `VoxelGrid`: one point per occupied voxel of a regular grid.
//!
//! Voxel indices are computed exactly as PCL computes them — in single precision,
//! `floor(p · (1/leaf))` relative to the floor of the minimum corner, linearised x fastest
//! — so that voxel counts match PCL's on PCL's data. Output points are the centroid of
//! each voxel's points (the thesis's choice) or the voxel centre, in increasing voxel
//! index. Optional filter limits on one axis (PCL `setFilterFieldName/Limits`) drop
//! points before gridding; `min_points_per_voxel` drops sparse voxels.

use super::finite;
use super::pass_through::Axis;
use crate::error::{Error, Result};
use crate::scan::Cloud;
use rayon::prelude::*;

/// What a voxel becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoxelMode {
    /// Centroid of its points (PCL's behaviour, the thesis's choice).
    Centroid,
    /// Centre of the voxel.
    Center,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelGridParams {
    /// Leaf size per axis (metres, > 0).
    pub leaf: [f64; 3],
    pub mode: VoxelMode,
    /// Voxels with fewer points are dropped (PCL default 0).
    pub min_points_per_voxel: usize,
    /// Keep only points with `limits.0 ≤ p[axis] ≤ limits.1` (or outside, if `negative`).
    pub filter: Option<(Axis, f64, f64, bool)>,
}

impl Default for VoxelGridParams {
    fn default() -> Self {
        VoxelGridParams {
            leaf: [0.01; 3],
            mode: VoxelMode::Centroid,
            min_points_per_voxel: 0,
            filter: None,
        }
    }
}

/// Downsamples `cloud`; normals and viewpoints are averaged (normals renormalised),
/// scan and ray indices dropped (a voxel mixes scans).
///
/// # Errors
/// `Error::Invalid` for a leaf that is not > 0, or a grid with more than 2⁶³ cells.
pub fn voxel_grid(cloud: &Cloud, p: &VoxelGridParams) -> Result<Cloud> {
    if p.leaf.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(Error::invalid(format!("voxel grid leaf {:?} must be > 0", p.leaf)));
    }
    let inv: [f32; 3] = p.leaf.map(|l| 1.0f32 / l as f32);
    let pts = &cloud.points;
    let keep = |q: &[f64; 3]| -> bool {
        finite(q)
            && match p.filter {
                None => true,
                Some((axis, lo, hi, neg)) => (q[axis.index()] >= lo && q[axis.index()] <= hi) != neg,
            }
    };
    let cand: Vec<usize> = (0..pts.len()).filter(|&i| keep(&pts[i])).collect();
    let mut out = Cloud {
        normals: cloud.normals.as_ref().map(|_| vec![]),
        viewpoints: cloud.viewpoints.as_ref().map(|_| vec![]),
        ..Default::default()
    };
    if cand.is_empty() {
        return Ok(out);
    }
    let cell = |q: &[f64; 3]| -> [i64; 3] { [0, 1, 2].map(|k| ((q[k] as f32) * inv[k]).floor() as i64) };
    let mut lo = [i64::MAX; 3];
    let mut hi = [i64::MIN; 3];
    // PCL takes floor(min·inv) of the (float) bounding box: the same as the minimum cell
    for &i in &cand {
        let c = cell(&pts[i]);
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let div: [u128; 3] = [0, 1, 2].map(|k| (hi[k] - lo[k] + 1) as u128);
    if div[0] * div[1] * div[2] > (1u128 << 63) {
        return Err(Error::invalid(format!(
            "voxel grid leaf {:?} is too small for the cloud's extent",
            p.leaf
        )));
    }
    let (m1, m2) = (div[0] as u64, (div[0] * div[1]) as u64);
    let mut keyed: Vec<(u64, u32)> = cand
        .par_iter()
        .map(|&i| {
            let c = cell(&pts[i]);
            let key = (c[0] - lo[0]) as u64 + (c[1] - lo[1]) as u64 * m1 + (c[2] - lo[2]) as u64 * m2;
            (key, i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    let mut s = 0;
    while s < keyed.len() {
        let mut e = s + 1;
        while e < keyed.len() && keyed[e].0 == keyed[s].0 {
            e += 1;
        }
        let members = &keyed[s..e];
        if members.len() >= p.min_points_per_voxel.max(1) {
            let n = members.len() as f64;
            let mean = |v: &Vec<[f64; 3]>| -> [f64; 3] {
                let mut a = [0.0; 3];
                for &(_, i) in members {
                    for k in 0..3 {
                        a[k] += v[i as usize][k];
                    }
                }
                a.map(|x| x / n)
            };
            let point = match p.mode {
                VoxelMode::Centroid => mean(pts),
                VoxelMode::Center => {
                    let c = cell(&pts[members[0].1 as usize]);
                    [0, 1, 2].map(|k| (c[k] as f64 + 0.5) * p.leaf[k])
                }
            };
            out.points.push(point);
            if let (Some(o), Some(v)) = (out.normals.as_mut(), cloud.normals.as_ref()) {
                let m = mean(v);
                let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                o.push(if l > 0.0 { m.map(|x| x / l) } else { m });
            }
            if let (Some(o), Some(v)) = (out.viewpoints.as_mut(), cloud.viewpoints.as_ref()) {
                o.push(mean(v));
            }
        }
        s = e;
    }
    Ok(out)
}
