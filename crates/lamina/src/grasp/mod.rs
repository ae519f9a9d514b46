//! Grasps for a parallel-jaw gripper (default: the thesis's Schunk PG 70): antipodal
//! contact pairs sampled on each part of a mesh, Coulomb friction cones, collision of the
//! fingers and palm with the object, the other objects and the table, a documented
//! quality score and a ranked list per part.
//!
//! This module plans where to hold an object; it must not plan the arm's motion or read
//! files.

mod antipodal;
mod gripper;

pub use antipodal::{plan_grasps, Grasp, GraspOptions, GraspPlan};
pub use gripper::Gripper;
