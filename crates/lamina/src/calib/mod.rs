//! Calibration: absolute orientation in closed form (Horn's quaternions, Umeyama's SVD)
//! and the laser → tool (hand-eye) calibration the thesis left open, by robust
//! Levenberg–Marquardt on scans of a sphere of known radius or of a plane (the table),
//! with an observability report of the pose set.
//!
//! This module estimates transforms; it must not read or write files (the CLI does) nor
//! change the logs it is given.

mod absolute;
mod hand_eye;
mod lm;

pub use absolute::{absolute_orientation, Method, Similarity};
pub use hand_eye::{calibrate, CalibOptions, Calibration, Direction, Observability, Target, TargetEstimate};
pub use lm::Huber;
