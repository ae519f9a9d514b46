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
use crate::geom::Cloud;
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A multiplicative hash for voxel keys (they are already well spread integers).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x100000001b3);
        }
    }
    fn write_u64(&mut self, k: u64) {
        self.0 = (k ^ (k >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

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

/// Downsamples `cloud`; normals, viewpoints, curvature and intensity are averaged (as
/// PCL averages every field; normals renormalised), scan and ray indices dropped (a voxel
/// mixes scans).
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
        curvature: cloud.curvature.as_ref().map(|_| vec![]),
        intensity: cloud.intensity.as_ref().map(|_| vec![]),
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
    let keys: Vec<u64> = cand
        .par_iter()
        .map(|&i| {
            let c = cell(&pts[i]);
            (c[0] - lo[0]) as u64 + (c[1] - lo[1]) as u64 * m1 + (c[2] - lo[2]) as u64 * m2
        })
        .collect();
    // voxel of every point through a hash map (O(n)); only the occupied voxels are sorted
    let mut slot_of: HashMap<u64, u32, BuildHasherDefault<KeyHasher>> = HashMap::default();
    let mut slot = Vec::with_capacity(keys.len());
    let mut slot_keys: Vec<u64> = vec![];
    for &k in &keys {
        let next = slot_keys.len() as u32;
        let s = *slot_of.entry(k).or_insert_with(|| {
            slot_keys.push(k);
            next
        });
        slot.push(s);
    }
    let m = slot_keys.len();
    let mut count = vec![0usize; m];
    let mut sum = vec![[0.0f64; 3]; m];
    let mut nsum = cloud.normals.as_ref().map(|_| vec![[0.0f64; 3]; m]);
    let mut vsum = cloud.viewpoints.as_ref().map(|_| vec![[0.0f64; 3]; m]);
    let mut csum = cloud.curvature.as_ref().map(|_| vec![0.0f64; m]);
    let mut isum = cloud.intensity.as_ref().map(|_| vec![0.0f64; m]);
    let mut first = vec![u32::MAX; m];
    for (j, &i) in cand.iter().enumerate() {
        let s = slot[j] as usize;
        count[s] += 1;
        if first[s] == u32::MAX {
            first[s] = i as u32;
        }
        let add = |acc: &mut [f64; 3], v: &[f64; 3]| {
            for k in 0..3 {
                acc[k] += v[k];
            }
        };
        add(&mut sum[s], &pts[i]);
        if let (Some(a), Some(v)) = (nsum.as_mut(), cloud.normals.as_ref()) {
            add(&mut a[s], &v[i]);
        }
        if let (Some(a), Some(v)) = (vsum.as_mut(), cloud.viewpoints.as_ref()) {
            add(&mut a[s], &v[i]);
        }
        if let (Some(a), Some(v)) = (csum.as_mut(), cloud.curvature.as_ref()) {
            a[s] += v[i];
        }
        if let (Some(a), Some(v)) = (isum.as_mut(), cloud.intensity.as_ref()) {
            a[s] += v[i];
        }
    }
    let mut by_key: Vec<u32> = (0..m as u32).collect();
    by_key.sort_unstable_by_key(|&s| slot_keys[s as usize]);
    for s in by_key {
        let s = s as usize;
        if count[s] < p.min_points_per_voxel.max(1) {
            continue;
        }
        let n = count[s] as f64;
        let point = match p.mode {
            VoxelMode::Centroid => sum[s].map(|x| x / n),
            VoxelMode::Center => {
                let c = cell(&pts[first[s] as usize]);
                [0, 1, 2].map(|k| (c[k] as f64 + 0.5) * p.leaf[k])
            }
        };
        out.points.push(point);
        if let (Some(o), Some(a)) = (out.normals.as_mut(), nsum.as_ref()) {
            let v = a[s];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            o.push(if l > 0.0 { v.map(|x| x / l) } else { v });
        }
        if let (Some(o), Some(a)) = (out.viewpoints.as_mut(), vsum.as_ref()) {
            o.push(a[s].map(|x| x / n));
        }
        for (o, a) in [
            (out.curvature.as_mut(), csum.as_ref()),
            (out.intensity.as_mut(), isum.as_ref()),
        ] {
            if let (Some(o), Some(a)) = (o, a) {
                o.push(a[s] / n);
            }
        }
    }
    Ok(out)
}
