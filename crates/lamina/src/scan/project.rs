//! Polar readings → base-frame points, one matrix product per scan (thesis §3.2.1):
//! p_base = T_tool^base · T_laser^tool · (ρ sin θ, ρ cos θ, 0, 1)ᵀ, with ρ the reading
//! plus the hand-eye file's range offset (0 unless calibrated).
//!
//! Since z = 0 in the scan plane, the 4×4 product with the 4×N matrix of scan-plane
//! points reduces to the 3×2 block times the 2×N (x, y) rows plus the translation;
//! that is what is computed, scan by scan, in parallel over scans, in log order.

use super::scanner::Scanner;
use crate::error::{Error, Result};
use crate::frames::{zyz_to_matrix, HandEye};
use crate::geom::Cloud;
use nalgebra::Matrix4;
use rayon::prelude::*;

/// Writes the valid points of one scan into the front of the given slices; returns how many.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn fill_scan(
    ranges: &[f64],
    scanner: &Scanner,
    table: &[(f64, f64)],
    m: &Matrix4<f64>,
    scan_index: u32,
    offset: f64,
    points: &mut [[f64; 3]],
    viewpoints: &mut [[f64; 3]],
    scan: &mut [u32],
    ray: &mut [u32],
) -> usize {
    let (r00, r01, r10, r11, r20, r21) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)], m[(2, 0)], m[(2, 1)]);
    let vp = [m[(0, 3)], m[(1, 3)], m[(2, 3)]];
    let mut j = 0;
    for (k, (&rho, &(s, c))) in ranges.iter().zip(table).enumerate() {
        if !scanner.is_valid(rho) {
            continue;
        }
        let rho = rho + offset;
        let (x, y) = (rho * s, rho * c);
        points[j] = [
            r00 * x + r01 * y + vp[0],
            r10 * x + r11 * y + vp[1],
            r20 * x + r21 * y + vp[2],
        ];
        viewpoints[j] = vp;
        scan[j] = scan_index;
        ray[j] = k as u32;
        j += 1;
    }
    j
}

/// Like [`fill_scan`] with the tool moving during the scan: ray k from `sweep`'s pose k
/// (the rule of [`transform_rays`]); each point's viewpoint is its ray's laser origin.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fill_scan_moving(
    ranges: &[f64],
    scanner: &Scanner,
    table: &[(f64, f64)],
    sweep: &RaySweep,
    hand_eye: &HandEye,
    scan_index: u32,
    points: &mut [[f64; 3]],
    viewpoints: &mut [[f64; 3]],
    scan: &mut [u32],
    ray: &mut [u32],
) -> usize {
    let he = hand_eye.matrix();
    let he_r = he.fixed_view::<3, 3>(0, 0).into_owned();
    let he_t = nalgebra::Vector3::new(he[(0, 3)], he[(1, 3)], he[(2, 3)]);
    let offset = hand_eye.range_offset();
    let mut j = 0;
    for (k, (&rho, &(s, c))) in ranges.iter().zip(table).enumerate() {
        if !scanner.is_valid(rho) {
            continue;
        }
        let (rm, org) = sweep.base_from_tool(k);
        let rho = rho + offset;
        let pt = rm * (he_r * nalgebra::Vector3::new(rho * s, rho * c, 0.0) + he_t) + org;
        let vp = rm * he_t + org;
        points[j] = [pt.x, pt.y, pt.z];
        viewpoints[j] = [vp.x, vp.y, vp.z];
        scan[j] = scan_index;
        ray[j] = k as u32;
        j += 1;
    }
    j
}

/// S × N ranges for S poses, every pose finite.
fn check_scans(ranges: &[f64], rays: usize, poses: &[[f64; 6]]) -> Result<()> {
    if ranges.len() != rays * poses.len() {
        return Err(Error::invalid(format!(
            "{} ranges for {} scans of {rays} rays",
            ranges.len(),
            poses.len()
        )));
    }
    if let Some(i) = crate::geom::first_non_finite(poses) {
        return Err(Error::invalid(format!("scan {i} has a non-finite pose")));
    }
    Ok(())
}

/// `base_from_laser` (4×4) for a tool pose `x y z α β γ` and a hand-eye transform:
/// `base_from_tool · tool_from_laser`, with `base_from_tool` built straight from the
/// ZYZ angles (no quaternion in between).
pub fn base_from_laser(pose_zyz: &[f64; 6], hand_eye: &HandEye) -> Matrix4<f64> {
    let r = zyz_to_matrix(pose_zyz[3], pose_zyz[4], pose_zyz[5]);
    let mut t = Matrix4::identity();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    for i in 0..3 {
        t[(i, 3)] = pose_zyz[i];
    }
    t * hand_eye.matrix()
}

/// Transforms a whole log (S × N ranges, S ZYZ tool poses) to a cloud in the base
/// frame: valid readings only, scan by scan, ray by ray, with per-point viewpoint,
/// scan index and ray index.
///
/// # Errors
/// `Error::Invalid` if the sizes disagree, N differs from the scanner's ray count,
/// or a pose is not finite.
pub fn transform_log(
    ranges: &[f64],
    rays: usize,
    poses: &[[f64; 6]],
    scanner: &Scanner,
    hand_eye: &HandEye,
) -> Result<Cloud> {
    scanner.validate()?;
    if rays != scanner.rays() {
        return Err(Error::invalid(format!(
            "the log has {rays} readings per scan, the scanner model has {} rays \
             (start {:.2}°, end {:.2}°, step {:.3}°)",
            scanner.rays(),
            scanner.start_angle.to_degrees(),
            scanner.end_angle.to_degrees(),
            scanner.step.to_degrees()
        )));
    }
    check_scans(ranges, rays, poses)?;
    let table = scanner.sin_cos_table();
    if rays == 0 || poses.is_empty() {
        return Ok(Cloud {
            viewpoints: Some(vec![]),
            scan: Some(vec![]),
            ray: Some(vec![]),
            ..Default::default()
        });
    }
    // Two passes: count the valid readings of every scan, then fill the final arrays in
    // place, in parallel over blocks of scans (no intermediate buffers, log order kept).
    let counts: Vec<usize> = ranges
        .par_chunks(rays)
        .map(|r| r.iter().filter(|&&x| scanner.is_valid(x)).count())
        .collect();
    let total: usize = counts.iter().sum();
    let mut points = vec![[0.0f64; 3]; total];
    let mut viewpoints = vec![[0.0f64; 3]; total];
    let mut scan = vec![0u32; total];
    let mut ray = vec![0u32; total];
    const BLOCK: usize = 512;
    {
        // split the outputs into one disjoint slice per block of scans
        let mut blocks = Vec::with_capacity(poses.len().div_ceil(BLOCK));
        let (mut p, mut v, mut s, mut r) = (&mut points[..], &mut viewpoints[..], &mut scan[..], &mut ray[..]);
        for (b, c) in counts.chunks(BLOCK).enumerate() {
            let n: usize = c.iter().sum();
            let (p0, p1) = std::mem::take(&mut p).split_at_mut(n);
            let (v0, v1) = std::mem::take(&mut v).split_at_mut(n);
            let (s0, s1) = std::mem::take(&mut s).split_at_mut(n);
            let (r0, r1) = std::mem::take(&mut r).split_at_mut(n);
            blocks.push((b * BLOCK, p0, v0, s0, r0));
            (p, v, s, r) = (p1, v1, s1, r1);
        }
        blocks.into_par_iter().for_each(|(first, p, v, s, r)| {
            let mut k = 0;
            for (si, pose) in poses.iter().enumerate().skip(first).take(BLOCK) {
                let m = base_from_laser(pose, hand_eye);
                k += fill_scan(
                    &ranges[si * rays..(si + 1) * rays],
                    scanner,
                    &table,
                    &m,
                    si as u32,
                    hand_eye.range_offset(),
                    &mut p[k..],
                    &mut v[k..],
                    &mut s[k..],
                    &mut r[k..],
                );
            }
        });
    }
    let cloud = Cloud {
        points,
        normals: None,
        curvature: None,
        viewpoints: Some(viewpoints),
        scan: Some(scan),
        ray: Some(ray),
        intensity: None,
    };
    Ok(cloud)
}

/// Like [`transform_log`], but the tool moves during each scan: ray k of scan s is seen
/// from the pose interpolated between `first[s]` (the pose at ray 0) and `last[s]` (at
/// ray N − 1) at the fraction k/(N − 1) — position linearly, orientation along the
/// shortest rotation at constant rate (slerp). With `first == last` this is the same
/// cloud as `transform_log` (to rounding). Each point's viewpoint is its own ray's
/// laser origin.
///
/// # Errors
/// As [`transform_log`], and for `first`/`last` of different lengths.
pub fn transform_rays(
    ranges: &[f64],
    rays: usize,
    first: &[[f64; 6]],
    last: &[[f64; 6]],
    scanner: &Scanner,
    hand_eye: &HandEye,
) -> Result<Cloud> {
    RayProjector::new(scanner, hand_eye, rays)?.project(ranges, first, last)
}

/// [`transform_rays`] for one scanner and hand-eye, its per-ray table computed once:
/// for a stream of scans projected a few at a time (a live rig).
#[derive(Debug, Clone)]
pub struct RayProjector {
    scanner: Scanner,
    hand_eye: HandEye,
    rays: usize,
    table: Vec<(f64, f64)>,
}

impl RayProjector {
    /// # Errors
    /// `Error::Invalid` for an invalid scanner or a ray count other than the scanner's.
    pub fn new(scanner: &Scanner, hand_eye: &HandEye, rays: usize) -> Result<Self> {
        // checks the scanner and the ray count exactly as the per-scan path does
        transform_log(&[], rays, &[], scanner, hand_eye)?;
        Ok(RayProjector {
            scanner: *scanner,
            hand_eye: hand_eye.clone(),
            rays,
            table: scanner.sin_cos_table(),
        })
    }

    pub fn rays(&self) -> usize {
        self.rays
    }

    /// Scans (S × N ranges) seen from `first[s]` → `last[s]`, as [`transform_rays`].
    ///
    /// # Errors
    /// As [`transform_rays`].
    pub fn project(&self, ranges: &[f64], first: &[[f64; 6]], last: &[[f64; 6]]) -> Result<Cloud> {
        let rays = self.rays;
        if first.len() != last.len() {
            return Err(Error::invalid(format!(
                "{} first-ray poses, {} last-ray poses",
                first.len(),
                last.len()
            )));
        }
        if let Some(i) = crate::geom::first_non_finite(last) {
            return Err(Error::invalid(format!("scan {i} has a non-finite last-ray pose")));
        }
        check_scans(ranges, rays, first)?;
        let one = |s: usize| {
            let sweep = RaySweep::new(&first[s], &last[s], rays);
            let r = &ranges[s * rays..(s + 1) * rays];
            let (mut p, mut v, mut sc, mut k) = (
                vec![[0.0; 3]; rays],
                vec![[0.0; 3]; rays],
                vec![0u32; rays],
                vec![0u32; rays],
            );
            let n = fill_scan_moving(
                r,
                &self.scanner,
                &self.table,
                &sweep,
                &self.hand_eye,
                s as u32,
                &mut p,
                &mut v,
                &mut sc,
                &mut k,
            );
            p.truncate(n);
            v.truncate(n);
            k.truncate(n);
            (p, v, k)
        };
        // a few scans (live use: one at a time) are not worth waking the thread pool
        let per_scan: Vec<_> = if first.len() < 8 {
            (0..first.len()).map(one).collect()
        } else {
            (0..first.len()).into_par_iter().map(one).collect()
        };
        let total: usize = per_scan.iter().map(|o| o.0.len()).sum();
        let mut cloud = Cloud {
            points: Vec::with_capacity(total),
            viewpoints: Some(Vec::with_capacity(total)),
            scan: Some(Vec::with_capacity(total)),
            ray: Some(Vec::with_capacity(total)),
            ..Default::default()
        };
        for (s, (p, v, k)) in per_scan.into_iter().enumerate() {
            let n = p.len();
            cloud.points.extend(p);
            if let (Some(vv), Some(ss), Some(rr)) = (&mut cloud.viewpoints, &mut cloud.scan, &mut cloud.ray) {
                vv.extend(v);
                ss.extend(std::iter::repeat_n(s as u32, n));
                rr.extend(k);
            }
        }
        Ok(cloud)
    }
}

/// The tool's motion during one scan: from the pose at ray 0 to the pose at ray N − 1,
/// position linear and orientation at a constant rate about one axis (slerp), ray k at
/// the fraction k/(N − 1). Shared by the per-ray projection and the simulated laser,
/// so that a moving scan is cast and projected by the same rule.
#[derive(Debug, Clone, Copy)]
pub struct RaySweep {
    r0: nalgebra::UnitQuaternion<f64>,
    axis: nalgebra::Unit<nalgebra::Vector3<f64>>,
    angle: f64,
    p0: nalgebra::Vector3<f64>,
    dp: nalgebra::Vector3<f64>,
    denom: f64,
}

impl RaySweep {
    /// From ZYZ tool poses (m, rad) at the first and last ray of a scan of `rays` rays.
    pub fn new(first: &[f64; 6], last: &[f64; 6], rays: usize) -> Self {
        use nalgebra::{Rotation3, Unit, UnitQuaternion, Vector3};
        let q = |p: &[f64; 6]| {
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(zyz_to_matrix(p[3], p[4], p[5])))
        };
        let (r0, r1) = (q(first), q(last));
        let (axis, angle) = (r0.inverse() * r1)
            .axis_angle()
            .unwrap_or((Unit::new_unchecked(Vector3::z()), 0.0));
        let p0 = Vector3::new(first[0], first[1], first[2]);
        RaySweep {
            r0,
            axis,
            angle,
            p0,
            dp: Vector3::new(last[0], last[1], last[2]) - p0,
            denom: (rays.max(2) - 1) as f64,
        }
    }

    /// `base_from_tool` of ray `k`: rotation and translation.
    #[inline]
    pub fn base_from_tool(&self, k: usize) -> (nalgebra::Rotation3<f64>, nalgebra::Vector3<f64>) {
        let f = k as f64 / self.denom;
        let rot = if self.angle == 0.0 {
            self.r0
        } else {
            self.r0 * nalgebra::UnitQuaternion::from_axis_angle(&self.axis, self.angle * f)
        };
        (rot.to_rotation_matrix(), self.p0 + self.dp * f)
    }

    /// `base_from_laser` (4×4) of ray `k`.
    pub fn base_from_laser(&self, k: usize, hand_eye: &HandEye) -> Matrix4<f64> {
        let (r, t) = self.base_from_tool(k);
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(r.matrix());
        for i in 0..3 {
            m[(i, 3)] = t[i];
        }
        m * hand_eye.matrix()
    }
}
