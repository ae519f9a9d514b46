//! The core's integration tests (one binary, as the style guide asks). Values are
//! computed by hand or by brute force here, never by the code under test.

mod common;
mod frames_tests;
mod graph_tests;
mod io_tests;
mod neighbors_tests;
mod pcl_tests;
mod sim_tests;
