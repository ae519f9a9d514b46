//! A 6-axis anthropomorphic arm with a spherical wrist (standard Denavit–Hartenberg):
//! forward kinematics, the closed-form inverse kinematics (up to 8 solutions), joint
//! limits and speeds, and the capsules the planner checks for collisions.
//!
//! The default is a Comau Smart SiX 6-1.4-class arm, from the published dimensions
//! (mm): d₁ = 450 (shoulder height), a₁ = 150 (shoulder offset), a₂ = 590 (upper arm),
//! a₃ = 130 (elbow offset), d₄ = 647.07 (forearm), d₆ = 95 (wrist centre → flange).
//! lamina's joint zero: upper arm vertical, forearm horizontal and forward, wrist
//! straight (flange z along the forearm). Limits and speeds follow the datasheet's
//! ranges (J1 ±170°, J4 ±210°, J5 ±130°; J6 restricted to ±360° for planning), J2/J3
//! written in lamina's convention; docs/pick.md gives the table.

use crate::frames::matrix_to_zyz;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// One standard DH row: the transform from frame i−1 to i is
/// Rz(θ + offset) · Tz(d) · Tx(a) · Rx(α).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    pub a: f64,
    pub alpha: f64,
    pub d: f64,
    pub offset: f64,
}

/// The arm (metres, radians, seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    pub name: String,
    pub dh: [Dh; 6],
    /// Joint limits (lamina's joint angles, i.e. θ without the DH offset).
    pub limits: [(f64, f64); 6],
    /// Largest joint speeds (rad/s).
    pub max_speed: [f64; 6],
    /// Radii of the link capsules: upper arm, elbow, forearm, wrist.
    pub radii: [f64; 4],
}

impl Default for Arm {
    fn default() -> Self {
        Arm::smart_six()
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut x = (a + PI).rem_euclid(2.0 * PI) - PI;
    if x <= -PI {
        x += 2.0 * PI;
    }
    x
}

impl Arm {
    /// The Comau Smart SiX 6-1.4-class arm (module header).
    pub fn smart_six() -> Arm {
        let d = |a: f64, alpha: f64, d: f64, offset: f64| Dh { a, alpha, d, offset };
        Arm {
            name: "Comau Smart SiX 6-1.4 (class model)".into(),
            dh: [
                d(0.150, FRAC_PI_2, 0.450, 0.0),
                d(0.590, 0.0, 0.0, FRAC_PI_2),
                d(0.130, FRAC_PI_2, 0.0, 0.0),
                d(0.0, -FRAC_PI_2, 0.64707, 0.0),
                d(0.0, FRAC_PI_2, 0.0, 0.0),
                d(0.0, 0.0, 0.095, 0.0),
            ],
            limits: [
                (-170f64.to_radians(), 170f64.to_radians()),
                (-155f64.to_radians(), 60f64.to_radians()),
                (-80f64.to_radians(), 170f64.to_radians()),
                (-210f64.to_radians(), 210f64.to_radians()),
                (-130f64.to_radians(), 130f64.to_radians()),
                (-2.0 * PI, 2.0 * PI),
            ],
            max_speed: [140f64, 160.0, 170.0, 450.0, 375.0, 550.0].map(f64::to_radians),
            radii: [0.09, 0.08, 0.065, 0.05],
        }
    }

    /// A ready pose: tool pointing down in front of the robot, toward +y.
    pub fn home(&self) -> [f64; 6] {
        [FRAC_PI_2, 0.0, 0.0, 0.0, -FRAC_PI_2, 0.0]
    }

    pub fn within_limits(&self, q: &[f64; 6]) -> bool {
        q.iter().zip(&self.limits).all(|(x, (lo, hi))| *x >= *lo && *x <= *hi)
    }

    fn link(&self, i: usize, q: f64) -> Isometry3<f64> {
        let r = self.dh[i];
        let th = q + r.offset;
        Isometry3::from_parts(
            Translation3::new(r.a * th.cos(), r.a * th.sin(), r.d),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::new(
                th.cos(),
                -th.sin() * r.alpha.cos(),
                th.sin() * r.alpha.sin(),
                th.sin(),
                th.cos() * r.alpha.cos(),
                -th.cos() * r.alpha.sin(),
                0.0,
                r.alpha.sin(),
                r.alpha.cos(),
            ))),
        )
    }

    /// Frames 0 (base) … 6 (flange) at `q`.
    pub fn frames(&self, q: &[f64; 6]) -> [Isometry3<f64>; 7] {
        let mut f = [Isometry3::identity(); 7];
        for i in 0..6 {
            f[i + 1] = f[i] * self.link(i, q[i]);
        }
        f
    }

    /// The flange pose at `q`.
    pub fn flange(&self, q: &[f64; 6]) -> Isometry3<f64> {
        self.frames(q)[6]
    }

    /// The capsules (end points, radius) of the upper arm, elbow, forearm and wrist at `q`,
    /// in the base frame (the base column and the tool are not included).
    pub fn capsules(&self, q: &[f64; 6]) -> [(Point3<f64>, Point3<f64>, f64); 4] {
        self.capsules_of(&self.frames(q))
    }

    /// The capsules of [`Arm::capsules`] from frames already computed by [`Arm::frames`].
    pub fn capsules_of(&self, f: &[Isometry3<f64>; 7]) -> [(Point3<f64>, Point3<f64>, f64); 4] {
        let o = |i: usize| Point3::from(f[i].translation.vector);
        // frame 3's origin is the elbow offset's end; the wrist centre is frame 4's origin
        [
            (o(1), o(2), self.radii[0]),
            (o(2), o(3), self.radii[1]),
            (o(3), o(4), self.radii[2]),
            (o(4), o(6), self.radii[3]),
        ]
    }

    /// Every inverse-kinematics solution for the flange pose `target` within the joint
    /// limits (J4 and J6 also tried ±2π), nearest to `reference` first. Closed form:
    /// the wrist centre gives J1 (two: front and back), J2, J3 (elbow up and down); the
    /// wrist's rotation R₃⁶ = Rz(θ₄)·Ry(θ₅)·Rz(θ₆) gives J4–J6 (two: ±θ₅). At the wrist
    /// singularity (θ₅ ≈ 0) J4 keeps the reference's value.
    pub fn ik(&self, target: &Isometry3<f64>, reference: &[f64; 6]) -> Vec<[f64; 6]> {
        let [l1, l2, l3, l4, _, l6] = self.dh;
        let r = target.rotation.to_rotation_matrix();
        let z = r * Vector3::z();
        let w = target.translation.vector - l6.d * z;
        let rho = (w.x * w.x + w.y * w.y).sqrt();
        let (a2, b) = (l2.a, (l3.a * l3.a + l4.d * l4.d).sqrt());
        let phi = l4.d.atan2(l3.a);
        let mut out = Vec::new();
        let base_angle = w.y.atan2(w.x);
        for (t1, rr) in [(base_angle, rho - l1.a), (base_angle + PI, -rho - l1.a)] {
            let s = w.z - l1.d;
            let d2 = rr * rr + s * s;
            let c = (d2 - a2 * a2 - b * b) / (2.0 * a2 * b);
            if !(-1.0..=1.0).contains(&c) {
                continue;
            }
            for delta in [c.acos(), -c.acos()] {
                let th2 = s.atan2(rr) - (b * delta.sin()).atan2(a2 + b * delta.cos());
                let th3 = delta + phi;
                let q1 = wrap(t1 - l1.offset);
                let q2 = wrap(th2 - l2.offset);
                let q3 = wrap(th3 - l3.offset);
                let partial = [q1, q2, q3, 0.0, 0.0, 0.0];
                let f3 = {
                    let mut f = Isometry3::identity();
                    for i in 0..3 {
                        f *= self.link(i, partial[i]);
                    }
                    f
                };
                let r36 = f3.rotation.to_rotation_matrix().matrix().transpose() * r.matrix();
                let [t4, t5, t6] = matrix_to_zyz(&r36);
                let mut wrists = vec![[t4, t5, t6], [t4 + PI, -t5, t6 + PI]];
                if t5.abs() < 1e-9 {
                    // singular: only θ₄ + θ₆ is fixed
                    let sum = t4 + t6;
                    wrists = vec![[reference[3], 0.0, sum - reference[3]]];
                }
                for [t4, t5, t6] in wrists {
                    let q4 = wrap(t4 - self.dh[3].offset);
                    let q5 = wrap(t5 - self.dh[4].offset);
                    let q6 = wrap(t6 - self.dh[5].offset);
                    for k4 in [0.0, 2.0 * PI, -2.0 * PI] {
                        for k6 in [0.0, 2.0 * PI, -2.0 * PI] {
                            let q = [q1, q2, q3, q4 + k4, q5, q6 + k6];
                            if self.within_limits(&q) {
                                out.push(q);
                            }
                        }
                    }
                }
            }
        }
        let dist = |q: &[f64; 6]| joint_distance(q, reference);
        out.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        out.dedup_by(|a, b| joint_distance(a, b) < 1e-9);
        out
    }
}

/// The largest absolute joint difference (the planner's metric).
pub fn joint_distance(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
