//! lamina: 3D objects from a 2D laser scanner carried by a robot arm.
//!
//! Data flows one way: scans → cloud → segments → meshes → parts → grasps.
//! Modules, one per pipeline stage (see ARCHITECTURE.md):
//! - [`geom`]: the base layer — `Cloud`, `TriMesh`, union–find, median, finiteness;
//! - [`calib`]: absolute orientation and the hand-eye calibration of the laser;
//! - [`frames`]: rotations (ZYZ, RPY, quaternions), rigid transforms, the hand-eye transform;
//! - [`scan`]: the scanner model, scan logs, polar → base projection, point clouds;
//! - [`io`]: `.path`, `.carmen`, OBJ, PLY, PCD, STL readers and writers;
//! - [`mesh`]: the triangle-mesh type;
//! - [`sim`]: the simulated rig (arm following a `.path`, LMS400 ray casting with noise, scenes);
//! - [`neighbors`]: neighbour search (kd-tree, the thesis's proximity graph, lamina's exact one);
//! - [`filter`], [`segment`]: PCL's point processing and the configurable pipeline;
//! - [`eval`]: a mesh against the truth (distances, F-scores) and its topology;
//! - [`grasp`]: antipodal grasps for a parallel-jaw gripper, per part;
//! - [`motion`]: the arm (kinematics, IK), collisions, RRT-Connect and the five-phase pick plan;
//! - [`live`]: scan-by-scan processing (cloud, graph, mesh, plane, objects kept up to date);
//! - [`active`]: the occupancy map, candidate sweeps checked for the arm, their gain, coverage.

pub mod active;
pub mod calib;
mod config;
pub mod device;
pub mod error;
pub mod eval;
pub mod filter;
pub mod frames;
pub mod geom;
pub mod grasp;
pub mod io;
pub mod live;
pub mod mesh;
pub mod motion;
pub mod neighbors;
pub mod parts;
pub mod scan;
pub mod segment;
pub mod sim;
pub mod timing;

pub use error::{Error, Result};
