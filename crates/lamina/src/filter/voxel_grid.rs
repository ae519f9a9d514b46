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
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A hash for voxel keys: murmur3's finaliser, so that every bit of the hash depends on
/// every bit of the key (the table takes its bucket from the low bits, its tag from the
/// high ones; keys of a grid differ mostly in a few bits).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(self.0 ^ *b as u64);
        }
    }
    fn write_u64(&mut self, k: u64) {
        let mut h = k;
        h = (h ^ (h >> 33)).wrapping_mul(0xff51_afd7_ed55_8ccd);
        h = (h ^ (h >> 33)).wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        self.0 = h ^ (h >> 33);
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
/// Every point's voxel comes from a hash map over the occupied voxels (O(n); the map is
/// as small as the output, so its probes stay in cache where a sort of all n points
/// would move them through memory), its fields summed into the voxel in cloud order —
/// the order PCL sums them in — and only the occupied voxels are sorted.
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
    let mut out = Cloud {
        normals: cloud.normals.as_ref().map(|_| vec![]),
        viewpoints: cloud.viewpoints.as_ref().map(|_| vec![]),
        curvature: cloud.curvature.as_ref().map(|_| vec![]),
        intensity: cloud.intensity.as_ref().map(|_| vec![]),
        ..Default::default()
    };
    let cell = |q: &[f64; 3]| -> [i64; 3] {
        [
            floor_f32((q[0] as f32) * inv[0]),
            floor_f32((q[1] as f32) * inv[1]),
            floor_f32((q[2] as f32) * inv[2]),
        ]
    };
    // PCL's grid origin: floor(min · inv) of the single-precision bounding box (the
    // minimum cell, as rounding a product is monotone)
    let mut lo32 = [f32::INFINITY; 3];
    let mut hi32 = [f32::NEG_INFINITY; 3];
    let mut kept = 0usize;
    for q in pts.iter().filter(|q| keep(q)) {
        kept += 1;
        for k in 0..3 {
            lo32[k] = lo32[k].min(q[k] as f32);
            hi32[k] = hi32[k].max(q[k] as f32);
        }
    }
    if kept == 0 {
        return Ok(out);
    }
    let lo = [0, 1, 2].map(|k| floor_f32(lo32[k] * inv[k]));
    let hi = [0, 1, 2].map(|k| floor_f32(hi32[k] * inv[k]));
    let div: [u128; 3] = [0, 1, 2].map(|k| (hi[k] - lo[k] + 1) as u128);
    if div[0] * div[1] * div[2] > (1u128 << 63) {
        return Err(Error::invalid(format!(
            "voxel grid leaf {:?} is too small for the cloud's extent",
            p.leaf
        )));
    }
    let (m1, m2) = (div[0] as u64, (div[0] * div[1]) as u64);
    // each point's slot (u32::MAX: left out); slots numbered as voxels are first met
    let mut slot_of: HashMap<u64, u32, BuildHasherDefault<KeyHasher>> =
        HashMap::with_capacity_and_hasher(kept.min(1 << 16), Default::default());
    let mut keys: Vec<u64> = vec![];
    let mut first: Vec<u32> = vec![];
    let slot: Vec<u32> = pts
        .iter()
        .enumerate()
        .map(|(i, q)| {
            if !keep(q) {
                return u32::MAX;
            }
            let c = cell(q);
            let k = (c[0] - lo[0]) as u64 + (c[1] - lo[1]) as u64 * m1 + (c[2] - lo[2]) as u64 * m2;
            *slot_of.entry(k).or_insert_with(|| {
                keys.push(k);
                first.push(i as u32);
                (keys.len() - 1) as u32
            })
        })
        .collect();
    drop(slot_of);
    let m = keys.len();
    let mut count = vec![0usize; m];
    for &s in slot.iter().filter(|&&s| s != u32::MAX) {
        count[s as usize] += 1;
    }
    let sum = sums(&slot, pts, m);
    let nsum = cloud.normals.as_ref().map(|v| sums(&slot, v, m));
    let vsum = cloud.viewpoints.as_ref().map(|v| sums(&slot, v, m));
    let csum = cloud.curvature.as_ref().map(|v| sums(&slot, v, m));
    let isum = cloud.intensity.as_ref().map(|v| sums(&slot, v, m));
    drop(slot);
    out.points.reserve(m);
    for s in by_key(&keys) {
        let s = s as usize;
        if count[s] < p.min_points_per_voxel.max(1) {
            continue;
        }
        let n = count[s] as f64;
        out.points.push(match p.mode {
            VoxelMode::Centroid => sum[s].map(|x| x / n),
            VoxelMode::Center => {
                let c = cell(&pts[first[s] as usize]);
                [0, 1, 2].map(|k| (c[k] as f64 + 0.5) * p.leaf[k])
            }
        });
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

/// A field a voxel sums.
trait Field: Copy + Default {
    fn add(&mut self, x: &Self);
}
impl Field for f64 {
    #[inline]
    fn add(&mut self, x: &f64) {
        *self += x;
    }
}
impl Field for [f64; 3] {
    #[inline]
    fn add(&mut self, x: &[f64; 3]) {
        for k in 0..3 {
            self[k] += x[k];
        }
    }
}

/// Values summed per slot, in cloud order (points whose slot is `u32::MAX` left out).
fn sums<T: Field>(slot: &[u32], v: &[T], m: usize) -> Vec<T> {
    let mut acc = vec![T::default(); m];
    for (&s, x) in slot.iter().zip(v) {
        if s != u32::MAX {
            acc[s as usize].add(x);
        }
    }
    acc
}

/// `⌊x⌋` as PCL takes it (`floor` of a float, cast to an integer), without a libm call.
#[inline]
fn floor_f32(x: f32) -> i64 {
    let t = x as i64; // toward zero (saturating)
    t - i64::from((t as f32) > x)
}

/// The slots in increasing key order (keys are distinct).
fn by_key(keys: &[u64]) -> Vec<u32> {
    let mut pairs: Vec<(u64, u32)> = keys.iter().copied().zip(0..).collect();
    pairs.sort_unstable();
    pairs.into_iter().map(|(_, s)| s).collect()
}
