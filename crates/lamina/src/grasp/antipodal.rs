//! Antipodal grasps for a parallel-jaw gripper on a triangle mesh, per part.
//!
//! 1. **Contacts**: points p₁ sampled on the mesh by area (with their face's outward
//!    normal n₁); from each, rays into the object along −n₁ and along directions tilted
//!    within the friction cone; the ray's first exit through the surface is p₂ (normal
//!    n₂). The pair is kept when its width |p₂ − p₁| fits the gripper's stroke.
//! 2. **Friction cone** (Coulomb, μ): finger 1 pushes along a = (p₂ − p₁)/|p₂ − p₁|, finger 2
//!    along −a; each force must lie within its contact's cone: angle(a, −n₁) ≤ atan μ and
//!    angle(−a, −n₂) ≤ atan μ. Two such contacts form a force-closure grasp (Nguyen 1988).
//! 3. **Approach**: the gripper closes along a; its approach z turns about a in
//!    `approaches` steps, tried from the most downward one; the first collision-free one
//!    is the pair's grasp. A candidate is **collision-free** when the fingers (opened by
//!    `clearance` on each side of the contacts, and extended back by `approach_distance`:
//!    the volume swept while approaching), and the palm, intersect neither the object,
//!    nor the other objects, nor lie inside a closed one, and stay `clearance` above the
//!    table plane.
//! 4. **Score** in [0, 1], a documented simpler measure instead of Ferrari–Canny's ε:
//!    0.5 × friction margin (1 − max angle / atan μ) + 0.3 × centring (1 − distance from the
//!    centre of mass to the grasp axis / half the object's size) + 0.2 × approach from above
//!    ((1 − z·ẑ)/2 with z the approach, so straight down scores 1). Grasps whose required
//!    force (m·g·`safety` / 2μ) exceeds the gripper's, or objects above its payload, are
//!    not returned.
//! 5. **Ranking** per part (the part of p₁'s face): by score, keeping a grasp only if it
//!    differs from every kept one by ≥ `distinct` in centre or ≥ 15° in axis.
//!
//! Bounded: a fixed number of samples, rays and approaches; the exit search along a ray
//! is one BVH ray cast. Must not: move the objects (planning the arm is `pick`'s job).

use super::gripper::Gripper;
use crate::error::{Error, Result};
use crate::frames::perpendicular_pair;
use crate::geom::TriMesh;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{intersection_test, Ray, RayCast};
use parry3d_f64::shape::{Cuboid, TriMesh as PMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Options of [`plan_grasps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspOptions {
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Contact points sampled on the object.
    pub samples: usize,
    /// Rays per sample: along −n, and tilted within the friction cone.
    pub rays: usize,
    /// Approach directions tried about each grasp axis.
    pub approaches: usize,
    /// Free space kept around the fingers and above the table (m).
    pub clearance: f64,
    /// How far back the fingers' swept volume reaches (m).
    pub approach_distance: f64,
    /// The table plane z (base frame); `None`: no table.
    pub table_z: Option<f64>,
    /// Object density (kg/m³) for its mass, when `mass` is not given.
    pub density: f64,
    /// The object's mass (kg); `None`: volume × density.
    pub mass: Option<f64>,
    /// Safety factor on the force needed to hold the weight by friction.
    pub safety: f64,
    /// Grasps kept per part.
    pub per_part: usize,
    /// Kept grasps differ by at least this in centre (m) or 15° in axis.
    pub distinct: f64,
    pub seed: u64,
}

impl Default for GraspOptions {
    fn default() -> Self {
        GraspOptions {
            friction: 0.4,
            samples: 2000,
            rays: 3,
            approaches: 12,
            clearance: 0.005,
            approach_distance: 0.05,
            table_z: None,
            density: 500.0,
            mass: None,
            safety: 2.0,
            per_part: 10,
            distinct: 0.01,
            seed: 0,
        }
    }
}

/// One grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// Gripper frame in the base frame (x closing, z approach, origin at the grasp centre).
    pub pose: Isometry3<f64>,
    /// Opening to command before closing (contact width + 2 × clearance), m.
    pub opening: f64,
    /// Distance between the contacts, m.
    pub width: f64,
    pub contacts: [[f64; 3]; 2],
    pub normals: [[f64; 3]; 2],
    /// Part of the first contact's face.
    pub part: u32,
    pub score: f64,
    /// Largest angle between a finger force and its contact's inward normal (rad).
    pub friction_angle: f64,
    /// Grip force needed to hold the weight (N).
    pub force: f64,
}

/// What the planner found.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspPlan {
    /// Ranked per part (best first within each part; parts in order).
    pub grasps: Vec<Grasp>,
    pub mass: f64,
    pub centre_of_mass: [f64; 3],
    /// Candidates: antipodal pairs found, and those that were also collision-free.
    pub antipodal: usize,
    pub collision_free: usize,
}

/// A mesh prepared for ray casts and collision tests.
pub(crate) struct Body {
    mesh: PMesh,
    tris: Vec<[u32; 3]>,
    verts: Vec<[f64; 3]>,
    closed: bool,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// Closed and consistently oriented: every directed edge's reverse is present, once.
fn is_closed(m: &TriMesh) -> bool {
    let mut dir: rustc_hash::FxHashMap<(u32, u32), u32> = rustc_hash::FxHashMap::default();
    for t in &m.triangles {
        for e in 0..3 {
            *dir.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
        }
    }
    dir.iter().all(|(&(a, b), &n)| n == 1 && dir.get(&(b, a)) == Some(&1))
}

impl Body {
    pub(crate) fn new(m: &TriMesh) -> Result<Body> {
        m.validate()?;
        if m.triangles.is_empty() {
            return Err(Error::invalid("a mesh without triangles"));
        }
        let v: Vec<Point3<f64>> = m.vertices.iter().map(|p| Point3::from(*p)).collect();
        let (lo, hi) = m.bounds().expect("non-empty");
        Ok(Body {
            mesh: PMesh::new(v, m.triangles.clone()),
            tris: m.triangles.clone(),
            verts: m.vertices.clone(),
            closed: is_closed(m),
            lo: Vector3::from(lo),
            hi: Vector3::from(hi),
        })
    }

    fn normal(&self, f: usize) -> Vector3<f64> {
        let [a, b, c] = self.tris[f].map(|i| Vector3::from(self.verts[i as usize]));
        (b - a).cross(&(c - a)).normalize()
    }

    /// First hit of the ray (origin, dir) beyond `tmin`: (t, face).
    fn cast(&self, o: Vector3<f64>, d: Vector3<f64>, tmax: f64) -> Option<(f64, usize)> {
        let ray = Ray::new(Point3::from(o), d);
        let hit = self.mesh.cast_local_ray_and_get_normal(&ray, tmax, false)?;
        let f = match hit.feature {
            parry3d_f64::shape::FeatureId::Face(f) => f as usize % self.tris.len(),
            _ => return None,
        };
        Some((hit.time_of_impact, f))
    }

    /// Whether the point is inside the closed mesh (ray parity along a fixed direction,
    /// at most 10 000 crossings).
    fn inside(&self, p: Vector3<f64>) -> bool {
        if !self.closed {
            return false;
        }
        let d = Vector3::new(0.5773, 0.5774, 0.5775).normalize();
        let mut o = p;
        let mut n = 0;
        for _ in 0..10_000 {
            match self.cast(o, d, 1e3) {
                Some((t, _)) => {
                    n += 1;
                    o += d * (t + 1e-9);
                }
                None => break,
            }
        }
        n % 2 == 1
    }

    /// Whether a box (centre, half extents, in the frame `pose`) touches the mesh or lies
    /// inside it.
    fn hits_box(&self, pose: &Isometry3<f64>, c: [f64; 3], h: [f64; 3]) -> bool {
        let at = pose * Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), UnitQuaternion::identity());
        // the box's bounding box against the mesh's: most boxes are far from most meshes
        let r = at.rotation.to_rotation_matrix();
        let ext = Vector3::from_fn(|i, _| (0..3).map(|j| r[(i, j)].abs() * h[j]).sum::<f64>());
        let ctr = at.translation.vector;
        if (0..3).any(|i| ctr[i] + ext[i] < self.lo[i] || ctr[i] - ext[i] > self.hi[i]) {
            return false;
        }
        let cube = Cuboid::new(Vector3::from(h));
        if intersection_test(&at, &cube, &Isometry3::identity(), &self.mesh).unwrap_or(true) {
            return true;
        }
        self.inside(at.translation.vector)
    }
}

/// Mass properties of a closed mesh (volume, centroid); the vertex mean for open ones.
fn mass_properties(m: &TriMesh) -> (f64, Vector3<f64>) {
    let mp = m.mass_properties();
    if mp.volume.abs() > 1e-12 {
        (mp.volume.abs(), Vector3::from(mp.centroid))
    } else {
        let n = m.vertices.len().max(1) as f64;
        (
            0.0,
            m.vertices.iter().map(|p| Vector3::from(*p)).sum::<Vector3<f64>>() / n,
        )
    }
}

/// Plans grasps on `object` (faces labelled by `parts`, or all part 0), avoiding
/// `obstacles` and the table.
///
/// # Errors
/// `Error::Invalid` for bad options, an empty mesh, or a part label list of the wrong length.
pub fn plan_grasps(
    object: &TriMesh,
    parts: Option<&[u32]>,
    obstacles: &[TriMesh],
    gripper: &Gripper,
    opts: &GraspOptions,
) -> Result<GraspPlan> {
    gripper.validate()?;
    if !(opts.friction > 0.0 && opts.friction.is_finite())
        || opts.samples == 0
        || opts.rays == 0
        || opts.approaches == 0
        || !(opts.clearance >= 0.0 && opts.approach_distance >= 0.0 && opts.density > 0.0 && opts.safety >= 1.0)
        || opts.per_part == 0
    {
        return Err(Error::invalid(
            "grasps: friction > 0, samples, rays, approaches and per_part ≥ 1, clearance and approach distance \
             ≥ 0, density > 0, safety ≥ 1",
        ));
    }
    if let Some(p) = parts {
        if p.len() != object.triangles.len() {
            return Err(Error::invalid(format!(
                "grasps: {} part labels for {} faces",
                p.len(),
                object.triangles.len()
            )));
        }
    }
    let body = Body::new(object)?;
    let others: Vec<Body> = obstacles.iter().map(Body::new).collect::<Result<_>>()?;
    let (volume, com) = mass_properties(object);
    let mass = match opts.mass {
        Some(m) if m > 0.0 && m.is_finite() => m,
        Some(m) => return Err(Error::invalid(format!("grasps: mass {m} must be > 0"))),
        None => volume * opts.density,
    };
    let (lo, hi) = object.bounds().expect("non-empty");
    let size = (Vector3::from(hi) - Vector3::from(lo)).norm().max(1e-6);
    let force = mass * 9.81 * opts.safety / (2.0 * opts.friction);
    let mut plan = GraspPlan {
        grasps: vec![],
        mass,
        centre_of_mass: com.into(),
        antipodal: 0,
        collision_free: 0,
    };
    if mass > gripper.payload || force > gripper.force.1 {
        return Ok(plan); // too heavy for this gripper: no grasp holds it
    }
    let cone = opts.friction.atan();
    // 1. contact pairs
    let mut cum = Vec::with_capacity(object.triangles.len());
    let mut total = 0.0;
    for f in 0..object.triangles.len() {
        let [a, b, c] = object.triangles[f].map(|i| Vector3::from(object.vertices[i as usize]));
        total += 0.5 * (b - a).cross(&(c - a)).norm();
        cum.push(total);
    }
    if !(total > 0.0) {
        return Err(Error::invalid("grasps: the mesh has no area"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut pairs: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>, u32, f64)> = vec![];
    let stroke = gripper.max_opening - 2.0 * opts.clearance;
    for _ in 0..opts.samples {
        let r = rng.random::<f64>() * total;
        let f = cum.partition_point(|&c| c < r).min(cum.len() - 1);
        let [a, b, c] = object.triangles[f].map(|i| Vector3::from(object.vertices[i as usize]));
        let (mut u, mut v) = (rng.random::<f64>(), rng.random::<f64>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let p1 = a + u * (b - a) + v * (c - a);
        let n1 = body.normal(f);
        let (e1, e2) = perpendicular_pair(&n1);
        for k in 0..opts.rays {
            // k = 0 straight in; then tilted within 80 % of the cone, in random azimuths
            let dir = if k == 0 {
                -n1
            } else {
                let tilt = 0.8 * cone * rng.random::<f64>();
                let az = rng.random::<f64>() * std::f64::consts::TAU;
                (-n1 * tilt.cos() + (e1 * az.cos() + e2 * az.sin()) * tilt.sin()).normalize()
            };
            let start = p1 + dir * 1e-7;
            let Some((t, f2)) = body.cast(start, dir, stroke + 1e-3) else {
                continue;
            };
            let p2 = start + dir * t;
            let n2 = body.normal(f2);
            let w = (p2 - p1).norm();
            if !(w >= gripper.min_opening && w <= stroke && w > 1e-4) {
                continue;
            }
            let ax = (p2 - p1) / w;
            let a1 = ax.dot(&-n1).clamp(-1.0, 1.0).acos();
            let a2 = (-ax).dot(&-n2).clamp(-1.0, 1.0).acos();
            if a1 <= cone && a2 <= cone {
                let part = parts.map_or(0, |p| p[f]);
                pairs.push((p1, p2, n1, n2, part, a1.max(a2)));
            }
        }
    }
    plan.antipodal = pairs.len();
    // 2. approaches, collisions, scores
    let up = Vector3::z();
    let cands: Vec<Grasp> = pairs
        .par_iter()
        .filter_map(|&(p1, p2, n1, n2, part, ang)| {
            let w = (p2 - p1).norm();
            let ax = (p2 - p1) / w;
            let centre = (p1 + p2) / 2.0;
            let (e1, e2) = perpendicular_pair(&ax);
            let opening = w + 2.0 * opts.clearance;
            let boxes = gripper.boxes(opening, opts.approach_distance);
            let d_com = (com - centre - ax * ax.dot(&(com - centre))).norm();
            // approaches from the most downward one: the first collision-free one is the
            // pair's best (the other score terms do not depend on the approach)
            let mut ks: Vec<(f64, Vector3<f64>)> = (0..opts.approaches)
                .map(|k| {
                    let th = std::f64::consts::TAU * k as f64 / opts.approaches as f64;
                    let z = e1 * th.cos() + e2 * th.sin();
                    (z.dot(&up), z)
                })
                .collect();
            ks.sort_by(|a, b| a.0.total_cmp(&b.0));
            ks.into_iter().find_map(|(_, z)| {
                let y = z.cross(&ax);
                let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[ax, y, z]));
                let pose =
                    Isometry3::from_parts(Translation3::from(centre), UnitQuaternion::from_rotation_matrix(&rot));
                for (c, h) in &boxes {
                    if let Some(tz) = opts.table_z {
                        // every corner above the table
                        for s in 0..8 {
                            let corner = Vector3::new(
                                c[0] + if s & 1 == 0 { -h[0] } else { h[0] },
                                c[1] + if s & 2 == 0 { -h[1] } else { h[1] },
                                c[2] + if s & 4 == 0 { -h[2] } else { h[2] },
                            );
                            if (pose * Point3::from(corner)).z < tz + opts.clearance {
                                return None;
                            }
                        }
                    }
                    if body.hits_box(&pose, *c, *h) || others.iter().any(|o| o.hits_box(&pose, *c, *h)) {
                        return None;
                    }
                }
                let m_f = 1.0 - ang / cone;
                let m_c = (1.0 - d_com / (size / 2.0)).max(0.0);
                let m_a = (1.0 - z.dot(&up)) / 2.0;
                Some(Grasp {
                    pose,
                    opening,
                    width: w,
                    contacts: [p1.into(), p2.into()],
                    normals: [n1.into(), n2.into()],
                    part,
                    score: 0.5 * m_f + 0.3 * m_c + 0.2 * m_a,
                    friction_angle: ang,
                    force: force.max(gripper.force.0),
                })
            })
        })
        .collect();
    plan.collision_free = cands.len();
    // 3. rank per part, keeping distinct grasps
    let mut cands = cands;
    cands.sort_by(|a, b| a.part.cmp(&b.part).then(b.score.total_cmp(&a.score)));
    let cos15 = 15f64.to_radians().cos();
    for g in cands {
        let kept: Vec<&Grasp> = plan.grasps.iter().filter(|k| k.part == g.part).collect();
        if kept.len() >= opts.per_part {
            continue;
        }
        let ax = g.pose.rotation * Vector3::x();
        let same = kept.iter().any(|k| {
            let kx = k.pose.rotation * Vector3::x();
            (k.pose.translation.vector - g.pose.translation.vector).norm() < opts.distinct && kx.dot(&ax).abs() > cos15
        });
        if !same {
            plan.grasps.push(g);
        }
    }
    Ok(plan)
}
