//! Calibration trajectories: tool orientations spread around a target (the scene's
//! objects — e.g. the `calibration` scene's sphere — or the table's centre), with a
//! short sweep across the target at each (or one scan), for hand-eye calibration (`calib`).
//!
//! Pose k: the laser's central ray points in a direction drawn uniformly (in area)
//! within `spread` of the vertical, its fan turned by a uniform roll about it; the target
//! is seen at a distance drawn in `distance`, at an angle across the fan drawn within
//! ±`fan`, with the scan plane shifted off the target's centre by up to `offset` × the
//! target's half size — so that scans cut a sphere at different heights, with different
//! rays, and the table at different angles. The tool pose is the laser
//! pose times the inverse of the (nominal) hand-eye transform. With `sweep` > 1 scans
//! per orientation, the scan plane is swept along its normal from −`offset` to +`offset`
//! × the half size (a laser-on segment of `sweep` acquisitions), then a laser-off move
//! leads to the next orientation; with `sweep` = 1 each pose gets one acquisition.

use super::scene::Scene;
use crate::error::{Error, Result};
use crate::frames::{matrix_to_zyz, perpendicular_pair, HandEye};
use crate::geom::{PathSegment, Trajectory};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of [`calibration_trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibPoses {
    /// Number of tool orientations.
    pub poses: usize,
    /// Scans per orientation: a short sweep across the target along the scan plane's
    /// normal (1: one scan at the pose).
    pub sweep: usize,
    /// Largest angle between the line of sight and the vertical (radians).
    pub spread: f64,
    /// Range of laser-to-target distances (metres).
    pub distance: (f64, f64),
    /// Largest shift of the scan plane off the target's centre, × its half size.
    pub offset: f64,
    /// Largest angle within the fan at which the target is seen (radians): the target
    /// is put at a random place across the fan, not always on the central ray (a
    /// sphere on the central ray leaves tilts of the scan plane about the fan line
    /// through it unseen).
    pub fan: f64,
    /// Speed of the moves (0–100].
    pub speed: f64,
    pub seed: u64,
}

impl Default for CalibPoses {
    fn default() -> Self {
        CalibPoses {
            poses: 30,
            sweep: 10,
            spread: 35f64.to_radians(),
            distance: (0.75, 1.4),
            offset: 0.6,
            fan: 25f64.to_radians(),
            speed: 20.0,
            seed: 0,
        }
    }
}

/// A trajectory of `p.scans` poses spread in orientation around the scene's target.
///
/// # Errors
/// `Error::Invalid` for parameters out of range or a scene with neither objects nor table.
pub fn calibration_trajectory(scene: &Scene, hand_eye: &HandEye, p: &CalibPoses) -> Result<Trajectory> {
    let (lo_d, hi_d) = p.distance;
    if p.poses == 0
        || p.sweep == 0
        || p.poses * p.sweep > 1_000_000
        || !(p.spread >= 0.0 && p.spread < std::f64::consts::FRAC_PI_2)
        || !(lo_d > 0.0 && hi_d >= lo_d && hi_d.is_finite())
        || !(0.0..=1.0).contains(&p.offset)
        || !(0.0..std::f64::consts::FRAC_PI_2).contains(&p.fan)
        || !(p.speed > 0.0 && p.speed <= 100.0)
    {
        return Err(Error::invalid(
            "calibration poses: poses and sweep ≥ 1 with at most 10⁶ scans in all, spread in [0°, 90°), 0 < distance min ≤ max, offset in [0, 1], \
             fan in [0°, 90°), speed in (0, 100]",
        ));
    }
    let (centre, half) = match scene.objects_bounds() {
        Some((lo, hi)) if !scene.objects.is_empty() => (
            (Vector3::from(lo) + Vector3::from(hi)) / 2.0,
            0.5 * (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max),
        ),
        _ => {
            let t = scene
                .table
                .as_ref()
                .ok_or_else(|| Error::invalid("calibration poses: the scene has neither objects nor a table"))?;
            (Vector3::new(t.center[0], t.center[1], t.height), 0.0)
        }
    };
    let x_m = hand_eye.matrix();
    let r_x: Matrix3<f64> = x_m.fixed_view::<3, 3>(0, 0).into_owned();
    let t_x = Vector3::from(hand_eye.translation());
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let mut traj = Trajectory::default();
    let tool_pose = |o: Vector3<f64>, r_l: &Matrix3<f64>| {
        // base_from_tool = base_from_laser · tool_from_laser⁻¹
        let r_t = r_l * r_x.transpose();
        let t_t = o - r_t * t_x;
        let zyz = matrix_to_zyz(&r_t);
        [
            t_t.x * 1e3,
            t_t.y * 1e3,
            t_t.z * 1e3,
            zyz[0].to_degrees(),
            zyz[1].to_degrees(),
            zyz[2].to_degrees(),
        ]
    };
    for k in 0..p.poses {
        // line of sight: uniform in area on the cap within `spread` of the vertical
        let cos_max = p.spread.cos();
        let cz = 1.0 - rng.random::<f64>() * (1.0 - cos_max);
        let az = rng.random::<f64>() * std::f64::consts::TAU;
        let sz = (1.0 - cz * cz).max(0.0).sqrt();
        let x_l = -Vector3::new(sz * az.cos(), sz * az.sin(), cz);
        let (a, b) = perpendicular_pair(&x_l);
        let roll = rng.random::<f64>() * std::f64::consts::TAU;
        let y_l = roll.cos() * a + roll.sin() * b;
        let z_l = x_l.cross(&y_l);
        let dist = lo_d + rng.random::<f64>() * (hi_d - lo_d);
        let fan = (2.0 * rng.random::<f64>() - 1.0) * p.fan;
        let o = centre - dist * (fan.cos() * x_l + fan.sin() * y_l);
        let r_l = Matrix3::from_columns(&[x_l, y_l, z_l]);
        if p.sweep == 1 {
            let shift = (2.0 * rng.random::<f64>() - 1.0) * p.offset * half;
            traj.poses_mm_deg.push(tool_pose(o + shift * z_l, &r_l));
            traj.segments.push(PathSegment {
                laser_on: true,
                steps: 1,
                speed: p.speed,
            });
        } else {
            // sweep the scan plane across the target, then move on with the laser off
            let s0 = -p.offset * half;
            let step = 2.0 * p.offset * half / p.sweep as f64;
            traj.poses_mm_deg.push(tool_pose(o + s0 * z_l, &r_l));
            traj.segments.push(PathSegment {
                laser_on: true,
                steps: p.sweep as u32,
                speed: p.speed,
            });
            traj.poses_mm_deg
                .push(tool_pose(o + (s0 + step * p.sweep as f64) * z_l, &r_l));
            if k + 1 < p.poses {
                traj.segments.push(PathSegment {
                    laser_on: false,
                    steps: 0,
                    speed: p.speed,
                });
            }
        }
    }
    if p.sweep == 1 {
        // the last acquisition on a segment that stays put
        let last = *traj.poses_mm_deg.last().expect("poses ≥ 1");
        traj.poses_mm_deg.push(last);
    }
    Ok(traj)
}
