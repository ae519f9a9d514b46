//! Scan model: the line scanner (angles, range limits, rate), one scan record
//! (ranges + the tool pose it was taken at), a log of scans, and the point cloud
//! they become in the robot base frame.
//!
//! Polar → scan plane → tool → base happens here (`project`), with one matrix
//! product per scan. This module must not read or write files (see `io`) nor
//! simulate anything (see `sim`).

mod log;
pub(crate) mod project;
mod scanner;

pub use log::{pose_of, ScanLog};
pub use project::{base_from_laser, transform_log, transform_rays, RayProjector, RaySweep};
pub use scanner::Scanner;
