//! Triangle meshes: the indexed mesh type shared by the simulator (scene geometry),
//! the readers/writers and, later, the meshers and their evaluation.
//!
//! This module holds geometry only; it must not read files (see `io`).

mod trimesh;

pub use trimesh::TriMesh;
