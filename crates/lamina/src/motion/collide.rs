//! The planner's collision model: the arm's link capsules and the gripper's boxes against
//! the table plane and the objects (triangle meshes, parry's BVH), and an object held in
//! the gripper (its convex hull) against the table and the other objects.
//!
//! Conservative by `margin`: shapes are grown by it before the intersection tests. Must
//! not: plan (rrt.rs) or move objects.

use super::arm::Arm;
use crate::error::{Error, Result};
use crate::geom::TriMesh;
use crate::grasp::Gripper;
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, RoundConvexPolyhedron, TriMesh as PMesh};

/// The gripper's tool centre point (the grasp centre) in the flange frame: along the
/// flange's z, palm depth + finger length − half the pad (grasp/gripper.rs's frame).
pub fn tcp_depth(g: &Gripper) -> f64 {
    g.palm[2] + g.finger_length - g.pad / 2.0
}

/// The flange pose that puts the gripper's TCP at `tcp`.
pub fn flange_for_tcp(g: &Gripper, tcp: &Isometry3<f64>) -> Isometry3<f64> {
    tcp * Translation3::new(0.0, 0.0, -tcp_depth(g))
}

/// The TCP pose for the flange pose `flange`.
pub fn tcp_for_flange(g: &Gripper, flange: &Isometry3<f64>) -> Isometry3<f64> {
    flange * Translation3::new(0.0, 0.0, tcp_depth(g))
}

/// An object held in the gripper: which one, and the TCP pose at which it was taken.
#[derive(Debug, Clone, Copy)]
pub struct Held {
    pub object: usize,
    pub grasp_tcp: Isometry3<f64>,
}

/// What one check includes.
#[derive(Debug, Clone, Copy)]
pub struct Check {
    /// The object (if any) the gripper may touch (it is being grasped or released).
    pub touching: Option<usize>,
    /// An object left out altogether (set down, the gripper backing off it).
    pub ignore: Option<usize>,
    /// The held object, carried with the TCP.
    pub held: Option<Held>,
    /// Whether the held object must stay `margin` above the table (not while lifting
    /// off or setting down).
    pub held_above_table: bool,
    /// The fingers' opening (m).
    pub opening: f64,
}

/// The static world.
pub struct World {
    pub table_z: Option<f64>,
    objects: Vec<PMesh>,
    /// Each object's convex hull grown by the margin (a held object is clear of another
    /// when its grown hull does not meet it), with the hull's vertices.
    hulls: Vec<(RoundConvexPolyhedron, Vec<Point3<f64>>)>,
    /// Clearance kept between the arm (and the held object) and everything else (m).
    margin: f64,
    /// Clearance kept between the gripper and the table (m; the grasp planner's).
    pub table_margin: f64,
}

impl World {
    pub fn new(objects: &[TriMesh], table_z: Option<f64>, margin: f64) -> Result<World> {
        let mut meshes = Vec::with_capacity(objects.len());
        let mut hulls = Vec::with_capacity(objects.len());
        for (i, m) in objects.iter().enumerate() {
            if m.triangles.is_empty() {
                return Err(Error::invalid(format!("object {i} has no triangles")));
            }
            let v: Vec<Point3<f64>> = m.vertices.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
            let hull = ConvexPolyhedron::from_convex_hull(&v)
                .ok_or_else(|| Error::invalid(format!("object {i} is flat: no convex hull")))?;
            let hv = hull.points().to_vec();
            meshes.push(PMesh::new(v, m.triangles.clone()));
            hulls.push((
                RoundConvexPolyhedron {
                    inner_shape: hull,
                    border_radius: margin,
                },
                hv,
            ));
        }
        Ok(World {
            table_z,
            objects: meshes,
            hulls,
            margin,
            table_margin: 0.002,
        })
    }

    pub fn n_objects(&self) -> usize {
        self.objects.len()
    }

    fn hits_object(&self, pose: &Isometry3<f64>, shape: &dyn parry3d_f64::shape::Shape, skip: Option<usize>) -> bool {
        let id = Isometry3::identity();
        self.objects
            .iter()
            .enumerate()
            .any(|(i, m)| Some(i) != skip && intersection_test(&id, m, pose, shape).unwrap_or(true))
    }

    /// Whether `q` is free of collisions under `check`.
    pub fn free(&self, arm: &Arm, gripper: &Gripper, q: &[f64; 6], check: &Check) -> bool {
        let m = self.margin;
        let id = Isometry3::identity();
        // arm links: above the table, away from every object except the one held
        let held = check.held.map(|h| h.object).or(check.ignore);
        let frames = arm.frames(q);
        for (a, b, r) in arm.capsules_of(&frames) {
            if let Some(z) = self.table_z {
                if a.z.min(b.z) - r < z + m {
                    return false;
                }
            }
            if self.hits_object(&id, &Capsule::new(a, b, r + m), held) {
                return false;
            }
        }
        // gripper: fingers and palm
        let tcp = tcp_for_flange(gripper, &frames[6]);
        let skip = check.touching.or(held);
        for (c, h) in gripper.boxes(check.opening, 0.0) {
            let pose = tcp * Translation3::new(c[0], c[1], c[2]);
            if let Some(z) = self.table_z {
                let lowest = (0..8)
                    .map(|k| {
                        let s = |bit: usize, v: f64| if k & bit == 0 { -v } else { v };
                        (pose * Point3::new(s(1, h[0]), s(2, h[1]), s(4, h[2]))).z
                    })
                    .fold(f64::INFINITY, f64::min);
                if lowest < z + self.table_margin {
                    return false;
                }
            }
            // the touched object: the grasp planner already cleared the fingers at the
            // grasp; here only the arm matters. Others: with the margin.
            let grown = Cuboid::new(Vector3::new(h[0] + m, h[1] + m, h[2] + m));
            if self.hits_object(&pose, &grown, skip) {
                return false;
            }
        }
        // the held object
        if let Some(h) = check.held {
            let pose = tcp * h.grasp_tcp.inverse();
            let (hull, pts) = &self.hulls[h.object];
            if check.held_above_table {
                if let Some(z) = self.table_z {
                    if pts.iter().map(|p| (pose * p).z).fold(f64::INFINITY, f64::min) < z + m {
                        return false;
                    }
                }
            }
            // closer than the margin = meeting the hull grown by it (an intersection test
            // visits only the triangles whose boxes meet the grown hull's, where a
            // distance query would rank them all)
            if self.hits_object(&pose, hull, Some(h.object)) {
                return false;
            }
        }
        true
    }
}
