//! Polar readings → base-frame points, one matrix product per scan (thesis §3.2.1):
//! p_base = T_tool^base · T_laser^tool · (ρ sin θ, ρ cos θ, 0, 1)ᵀ.
//!
//! Since z = 0 in the scan plane, the 4×4 product with the 4×N matrix of scan-plane
//! points reduces to the 3×2 block times the 2×N (x, y) rows plus the translation;
//! that is what is computed, scan by scan, in parallel over scans, in log order.

use super::cloud::Cloud;
use super::log::pose_of;
use super::scanner::Scanner;
use crate::error::{Error, Result};
use crate::frames::{HandEye, Pose};
use nalgebra::Matrix4;
use rayon::prelude::*;

/// Transforms one scan: valid readings only, in ray order.
///
/// Arguments: `ranges` (N readings), `table` = `scanner.sin_cos_table()`,
/// `base_from_laser` (the scan's pose). Appends points and their ray indices.
pub fn scan_to_base(
    ranges: &[f64],
    scanner: &Scanner,
    table: &[(f64, f64)],
    base_from_laser: &Matrix4<f64>,
    points: &mut Vec<[f64; 3]>,
    rays: &mut Vec<u32>,
) {
    let m = base_from_laser;
    let (r00, r01, r10, r11, r20, r21) = (
        m[(0, 0)],
        m[(0, 1)],
        m[(1, 0)],
        m[(1, 1)],
        m[(2, 0)],
        m[(2, 1)],
    );
    let (tx, ty, tz) = (m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    for (k, (&rho, &(s, c))) in ranges.iter().zip(table).enumerate() {
        if !scanner.is_valid(rho) {
            continue;
        }
        let (x, y) = (rho * s, rho * c);
        points.push([
            r00 * x + r01 * y + tx,
            r10 * x + r11 * y + ty,
            r20 * x + r21 * y + tz,
        ]);
        rays.push(k as u32);
    }
}

/// `base_from_laser` for a tool pose `x y z α β γ` and a hand-eye transform.
pub fn base_from_laser(pose_zyz: &[f64; 6], hand_eye: &HandEye) -> Pose {
    pose_of(pose_zyz) * hand_eye.tool_from_laser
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
    if ranges.len() != rays * poses.len() {
        return Err(Error::invalid(format!(
            "{} ranges for {} scans of {rays} rays",
            ranges.len(),
            poses.len()
        )));
    }
    if let Some(i) = poses.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(Error::invalid(format!("scan {i} has a non-finite pose")));
    }
    let table = scanner.sin_cos_table();
    if rays == 0 || poses.is_empty() {
        return Ok(Cloud {
            viewpoints: Some(vec![]),
            scan: Some(vec![]),
            ray: Some(vec![]),
            ..Default::default()
        });
    }
    // Chunks of scans transformed in parallel, concatenated in order.
    const CHUNK: usize = 256;
    let parts: Vec<(Vec<[f64; 3]>, Vec<u32>, Vec<u32>, Vec<[f64; 3]>)> = poses
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(ci, chunk)| {
            let mut pts = Vec::with_capacity(chunk.len() * rays);
            let mut ray = Vec::with_capacity(chunk.len() * rays);
            let mut scan = Vec::with_capacity(chunk.len() * rays);
            let mut vps = Vec::with_capacity(chunk.len() * rays);
            for (j, pose) in chunk.iter().enumerate() {
                let s = ci * CHUNK + j;
                let m = base_from_laser(pose, hand_eye).to_homogeneous();
                let before = pts.len();
                scan_to_base(
                    &ranges[s * rays..(s + 1) * rays],
                    scanner,
                    &table,
                    &m,
                    &mut pts,
                    &mut ray,
                );
                let added = pts.len() - before;
                let vp = [m[(0, 3)], m[(1, 3)], m[(2, 3)]];
                scan.extend(std::iter::repeat_n(s as u32, added));
                vps.extend(std::iter::repeat_n(vp, added));
            }
            (pts, ray, scan, vps)
        })
        .collect();
    let total: usize = parts.iter().map(|p| p.0.len()).sum();
    let mut cloud = Cloud {
        points: Vec::with_capacity(total),
        normals: None,
        viewpoints: Some(Vec::with_capacity(total)),
        scan: Some(Vec::with_capacity(total)),
        ray: Some(Vec::with_capacity(total)),
    };
    for (p, r, s, v) in parts {
        cloud.points.extend(p);
        cloud.ray.as_mut().map(|x| x.extend(r));
        cloud.scan.as_mut().map(|x| x.extend(s));
        cloud.viewpoints.as_mut().map(|x| x.extend(v));
    }
    Ok(cloud)
}
