//! Parts of an object's mesh: the geodesic integral μ (Hilaga et al. 2001), its Reeb
//! graph over level bands, and the segmentation of the faces into one part per arc.
//!
//! This module labels faces; it must not change the mesh, classify, or read files.

mod reeb;

pub use reeb::{segment_parts, PartOptions, Parts, ReebNode};
