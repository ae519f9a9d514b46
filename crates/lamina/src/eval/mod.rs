//! Evaluation of a reconstructed mesh against the truth (a mesh or a dense point
//! sample): accuracy and completeness both ways on area-weighted samples, Chamfer-L1,
//! Hausdorff, F-scores, normal consistency (`accuracy`), and the mesh's topology —
//! manifoldness, boundary loops, components, watertightness, orientation,
//! self-intersections, genus (`topology`).
//!
//! Distances to a mesh are exact point–triangle distances (parry's BVH); to a point
//! sample, nearest-point distances (lamina's kd-tree). This module must not modify
//! meshes or read files.

mod accuracy;
mod topology;

pub use accuracy::{accuracy, point_distances, Accuracy, FScore, Truth};
pub use topology::{topology, Topology};
