//! The core's integration tests (one binary, as the style guide asks). Values are
//! computed by hand or by brute force here, never by the code under test.

// sampling bounds near ±π are bounds, not π; PCD values are written as the file has them
#![allow(clippy::approx_constant, clippy::excessive_precision)]

mod active_tests;
mod calib_tests;
mod common;
mod device_tests;
mod eval_tests;
mod frames_tests;
mod graph_tests;
mod grasp_tests;
mod io_tests;
mod live_tests;
mod mesh_tests;
mod motion_tests;
mod neighbors_tests;
mod parts_tests;
mod pcl_tests;
mod planarity_tests;
mod quadedge_tests;
mod sim_tests;
mod timing_tests;
