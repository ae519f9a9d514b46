//! Frames: rotations (ZYZ Euler as the Comau C4G gives them, roll-pitch-yaw and
//! quaternions as ROS gives them), rigid transforms and the hand-eye transform
//! between the laser and the tool flange.
//!
//! Radians and metres inside; degrees and millimetres only at the edges (file
//! formats, CLI). This module must not know about scans, files other than the
//! hand-eye TOML, or the simulator.

mod hand_eye;

pub use hand_eye::HandEye;
// the rotations and rigid transforms are the base layer's (`geom`); named here too, as
// the frames they convert between are this stage's subject
pub use crate::geom::{
    matrix_to_quaternion, matrix_to_rpy, matrix_to_zyz, perpendicular_pair, quaternion_to_matrix, rot_x, rot_y, rot_z,
    rpy_to_matrix, zyz_to_matrix,
};
pub use crate::geom::{pose_from_matrix4, pose_from_zyz, pose_to_matrix4, pose_to_zyz, Pose};
