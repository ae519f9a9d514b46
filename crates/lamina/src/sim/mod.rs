//! The simulated rig — lamina's embedded default, so that everything runs without
//! hardware: an arm following a `.path` (`rig`), a SICK LMS400 casting rays into a
//! scene with the sensor's noise (`laser`, `noise`, `bvh`), scenes of a table and
//! objects (`scene`, `shapes`) and trajectories made for a scene (`sweep`).
//!
//! It produces scan logs exactly like the real acquisition program; turning them into
//! points is `scan`'s job, so simulated and real data take the same path. This module
//! must not filter or segment.

mod bvh;
mod calibration;
mod laser;
mod noise;
mod rig;
mod scene;
pub mod shapes;
mod sweep;

pub use bvh::{Bvh, Hit};
pub use calibration::{calibration_trajectory, CalibPoses};
pub use laser::LaserSim;
pub use noise::NoiseModel;
pub use rig::{follow, Acquisitions, ArmMotion, MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED};
pub use scene::{Placement, Scene, SceneObject, Table};
pub use sweep::{thesis_sweep, SweepParams};

use crate::error::Result;
use crate::frames::HandEye;
use crate::geom::Trajectory;
use crate::scan::{ScanLog, Scanner};

/// Settings of one simulated acquisition.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub scanner: Scanner,
    /// The rig's true hand-eye transform.
    pub hand_eye: HandEye,
    pub noise: Option<NoiseModel>,
    pub seed: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            scanner: Scanner::default(),
            hand_eye: HandEye::default(),
            noise: Some(NoiseModel::lms400()),
            seed: 0,
        }
    }
}

/// Runs the arm along `traj` in `scene` and returns the log (and the rig's warnings).
pub fn simulate(scene: &Scene, traj: &Trajectory, cfg: &SimConfig) -> Result<(ScanLog, Vec<String>)> {
    cfg.scanner.validate()?;
    let acq = follow(traj, &cfg.scanner)?;
    let bvh = Bvh::build(&scene.ground_truth());
    let sim = LaserSim {
        bvh: &bvh,
        scanner: cfg.scanner,
        hand_eye: cfg.hand_eye.clone(),
        noise: cfg.noise,
        seed: cfg.seed,
    };
    let ranges = sim.run(&acq.poses, 0);
    let log = ScanLog {
        rays: cfg.scanner.rays(),
        ranges,
        poses: acq.poses,
        stamps: acq.stamps,
    };
    Ok((log, acq.warnings))
}
