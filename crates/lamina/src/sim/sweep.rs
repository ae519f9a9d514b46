//! Acquisition trajectories generated for a scene.
//!
//! The thesis sweep (§3.4.1, Fig. 4.9): only x, z and γ vary. The laser centre moves
//! on a straight line at `height` above the table top, from −`half_length` to
//! +`half_length` about the objects' centre, and the tool keeps α = 90°, β = 90° while
//! γ tilts the view toward the centre: the line of sight meets the work volume at
//! `aim_ratio` × the laser's offset from the centre. So the scan plane sweeps across
//! every object (the footprint spans ±`aim_ratio`·`half_length`) and sees its front,
//! top and back at the ends of the sweep, with the fan across the direction of motion.
//! Multi-pass sweeps repeat the line rotated about the vertical through the centre by
//! k·180°/passes (α = 90° + that angle), joined by laser-off moves, so that 2–4 passes
//! see the objects from every side.

use super::scene::Scene;
use crate::error::{Error, Result};
use crate::frames::{zyz_to_matrix, HandEye};
use crate::geom::{PathSegment, Trajectory};
use nalgebra::Vector3;

/// Parameters of the thesis-style sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepParams {
    /// Number of passes, 1–4.
    pub passes: usize,
    /// Laser height above the table top (m); `None`: the objects' height + 0.8 m, at
    /// least 1 m (the LMS400 sees nothing nearer than 0.7 m).
    pub height: Option<f64>,
    /// Half the length of the sweep (m); `None`: enough for the footprint to cover the
    /// objects with 10 cm to spare.
    pub half_length: Option<f64>,
    /// Where the line of sight meets the work volume, as a fraction of the laser's
    /// offset from the centre (0: always at the centre, 1: straight down).
    pub aim_ratio: f64,
    /// Scan spacing along the sweep (m of laser travel): sets acquisitions per segment.
    pub spacing: f64,
    /// Distance between two `.path` poses (m).
    pub waypoint_step: f64,
    /// Speed s ∈ (0, 100].
    pub speed: f64,
}

impl Default for SweepParams {
    fn default() -> Self {
        SweepParams {
            passes: 1,
            height: None,
            half_length: None,
            aim_ratio: 0.5,
            spacing: 0.002,
            waypoint_step: 0.05,
            speed: 1.0,
        }
    }
}

/// The thesis-style sweep (or multi-pass sweep) for `scene`, with the tool poses that
/// put the laser of `hand_eye` on the sweep line.
pub fn thesis_sweep(scene: &Scene, hand_eye: &HandEye, p: &SweepParams) -> Result<Trajectory> {
    if !(1..=4).contains(&p.passes) {
        return Err(Error::invalid(format!("passes must be 1–4, got {}", p.passes)));
    }
    let positive = [
        p.spacing,
        p.waypoint_step,
        p.speed,
        p.height.unwrap_or(1.0),
        p.half_length.unwrap_or(1.0),
    ];
    if positive.iter().any(|v| !(v.is_finite() && *v > 0.0)) || p.speed > 100.0 || !(0.0..1.0).contains(&p.aim_ratio) {
        return Err(Error::invalid(
            "sweep height, length and spacing must be > 0, speed in (0, 100], aim_ratio in [0, 1)",
        ));
    }
    let (lo, hi) = scene
        .objects_bounds()
        .ok_or_else(|| Error::invalid("the scene is empty: nothing to scan"))?;
    let table_z = scene.table.as_ref().map_or(lo[2], |t| t.height);
    let centre = Vector3::new((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, table_z);
    let reach = 0.5 * ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt() + 0.1;
    let height = p.height.unwrap_or(((hi[2] - table_z) + 0.8).max(1.0));
    let half = p.half_length.unwrap_or(reach / p.aim_ratio.max(0.05));
    let aim_z = (hi[2] - table_z) / 2.0;
    let d = Vector3::from(hand_eye.translation());
    let segs = ((2.0 * half / p.waypoint_step).ceil() as usize).max(1);
    let steps = ((2.0 * half / segs as f64) / p.spacing).ceil() as u32;
    let mut t = Trajectory::default();
    for pass in 0..p.passes {
        let psi = std::f64::consts::PI * pass as f64 / p.passes as f64;
        let rz = crate::frames::rot_z(psi);
        for w in 0..=segs {
            let f = w as f64 / segs as f64;
            let f = if pass % 2 == 1 { 1.0 - f } else { f };
            let x = -half + 2.0 * half * f;
            let o = centre + rz * Vector3::new(x, 0.0, height);
            // line of sight from the laser to (aim_ratio·x, aim_z): γ = atan2(Δx, Δz)
            let gamma = ((1.0 - p.aim_ratio) * x).atan2(height - aim_z);
            let (alpha, beta) = (std::f64::consts::FRAC_PI_2 + psi, std::f64::consts::FRAC_PI_2);
            let r = zyz_to_matrix(alpha, beta, gamma);
            let pos = o - r * d;
            t.poses_mm_deg.push([
                pos.x * 1e3,
                pos.y * 1e3,
                pos.z * 1e3,
                alpha.to_degrees(),
                beta.to_degrees(),
                gamma.to_degrees(),
            ]);
            if w < segs {
                t.segments.push(PathSegment {
                    laser_on: true,
                    steps,
                    speed: p.speed,
                });
            }
        }
        if pass + 1 < p.passes {
            t.segments.push(PathSegment {
                laser_on: false,
                steps: 0,
                speed: p.speed.max(20.0),
            });
        }
    }
    Ok(t)
}
