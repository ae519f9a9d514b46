//! The pick-and-place plan in the five phases of the thesis (SPEC §11), timed into a
//! joint trajectory a controller can be sent:
//!
//! 1. fast approach: RRT-Connect from the start configuration to the pre-grasp (the
//!    grasp backed off `approach` along the approach axis), at `speeds.approach` × the
//!    joint speeds;
//! 2. pre-grasp: a straight TCP line onto the grasp at `speeds.pregrasp` m/s, then the
//!    jaws close at the PG 70's speed (35 mm per jaw in 1.1 s) and hold `settle` s;
//! 3. lift: straight up by `lift` at `speeds.lift` m/s;
//! 4. fast transfer: RRT-Connect, the object held, to `lift` above the place pose (the
//!    grasp moved by goal − the object's reference point), at `speeds.transfer`;
//! 5. lower slowly (`speeds.lower` m/s) to `release_gap` above the goal, open, and back
//!    off `approach` along the approach axis.
//!
//! Grasps are tried in the order given (and each also turned 180° about its approach,
//! which swaps the fingers); the first whose every phase plans is used. Each segment of a
//! joint path is timed by a quintic (zero speed and acceleration at its ends) whose peak
//! joint speed is the phase's; straight lines are sampled every 2 mm and solved by IK on
//! the branch of the previous sample (a jump over `max_jump` rad rejects the line).
//! Must not: read files or run the physics (python/lamina/pick.py does).

use super::arm::{joint_distance, Arm};
use super::collide::{flange_for_tcp, Check, Held, World};
use super::rrt::{motion_valid, rrt_connect, RrtOptions, Q};
use crate::error::{Error, Result};
use crate::grasp::Gripper;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Phase speeds: fractions of the joint speeds (approach, transfer) or TCP speeds (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseSpeeds {
    pub approach: f64,
    pub pregrasp: f64,
    pub lift: f64,
    pub transfer: f64,
    pub lower: f64,
}

impl Default for PhaseSpeeds {
    fn default() -> Self {
        PhaseSpeeds {
            approach: 0.4,
            pregrasp: 0.04,
            lift: 0.05,
            transfer: 0.4,
            lower: 0.04,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PickOptions {
    /// Pre-grasp and retreat distance along the approach axis (m).
    pub approach: f64,
    /// Lift height, and the height above the place pose the transfer ends at (m).
    pub lift: f64,
    /// Height above the goal at which the jaws open (m; 0: set down onto it).
    pub release_gap: f64,
    /// Time the jaws hold still after closing and after opening (s).
    pub settle: f64,
    /// Trajectory sample rate (Hz).
    pub rate: f64,
    /// Largest joint step between two 2 mm samples of a straight line (rad).
    pub max_jump: f64,
    /// Clearance of the free motions (m).
    pub margin: f64,
    /// Jaw speed (m/s per jaw): the PG 70 moves 35 mm in 1.1 s.
    pub jaw_speed: f64,
    pub speeds: PhaseSpeeds,
    pub rrt: RrtOptions,
    /// Grasps tried at most.
    pub max_grasps: usize,
}

impl Default for PickOptions {
    fn default() -> Self {
        PickOptions {
            approach: 0.08,
            lift: 0.10,
            release_gap: 0.0,
            settle: 0.4,
            rate: 100.0,
            max_jump: 0.15,
            margin: 0.01,
            jaw_speed: 0.035 / 1.1,
            speeds: PhaseSpeeds::default(),
            rrt: RrtOptions::default(),
            max_grasps: 12,
        }
    }
}

/// A grasp to try: the TCP pose in the base frame, the opening to approach with.
#[derive(Debug, Clone, Copy)]
pub struct GraspTarget {
    pub tcp: Isometry3<f64>,
    pub opening: f64,
}

/// One trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub q: Q,
    /// Commanded jaw opening (m); 0 = close on whatever is between them.
    pub gripper: f64,
    /// Phase 1–5.
    pub phase: u8,
}

/// The plan.
#[derive(Debug, Clone)]
pub struct PickPlan {
    pub samples: Vec<Sample>,
    /// Which grasp (index into the list given) and whether it was turned 180°.
    pub grasp: usize,
    pub flipped: bool,
    /// The TCP at the grasp and at the release.
    pub grasp_tcp: Isometry3<f64>,
    pub place_tcp: Isometry3<f64>,
    /// When each phase ends (s).
    pub phase_end: [f64; 5],
    /// Why earlier grasps were passed over.
    pub rejected: Vec<String>,
}

fn quintic(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Peak speed of the quintic over its mean speed.
const QUINTIC_PEAK: f64 = 1.875;

struct Timeline {
    samples: Vec<Sample>,
    t: f64,
    dt: f64,
}

impl Timeline {
    fn push_segment(&mut self, dur: f64, phase: u8, at: impl Fn(f64) -> (Q, f64)) {
        let n = (dur / self.dt).ceil().max(1.0) as usize;
        for k in 1..=n {
            let tau = k as f64 / n as f64;
            let (q, g) = at(tau);
            self.samples.push(Sample {
                t: self.t + tau * dur,
                q,
                gripper: g,
                phase,
            });
        }
        self.t += dur;
    }
    fn last(&self) -> Sample {
        *self.samples.last().expect("the timeline starts with a sample")
    }
    /// A joint path, each segment a quintic at `frac` × the joint speeds.
    fn joint_path(&mut self, arm: &Arm, path: &[Q], frac: f64, phase: u8) {
        let g = self.last().gripper;
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let dur = (0..6)
                .map(|j| QUINTIC_PEAK * (b[j] - a[j]).abs() / (frac * arm.max_speed[j]))
                .fold(0.05, f64::max);
            self.push_segment(dur, phase, |tau| {
                let s = quintic(tau);
                (std::array::from_fn(|j| a[j] + (b[j] - a[j]) * s), g)
            });
        }
    }
    /// A straight TCP line given by IK samples `qs` (equally spaced along `length`).
    fn line(&mut self, arm: &Arm, qs: &[Q], length: f64, speed: f64, phase: u8) {
        let g = self.last().gripper;
        let travel: [f64; 6] = std::array::from_fn(|j| qs.windows(2).map(|w| (w[1][j] - w[0][j]).abs()).sum());
        let dur = (0..6)
            .map(|j| QUINTIC_PEAK * travel[j] / (0.5 * arm.max_speed[j]))
            .fold(QUINTIC_PEAK * length / speed, f64::max)
            .max(0.05);
        let m = qs.len() - 1;
        self.push_segment(dur, phase, |tau| {
            let u = quintic(tau) * m as f64;
            let i = (u.floor() as usize).min(m.saturating_sub(1));
            let f = u - i as f64;
            let j = (i + 1).min(m);
            (std::array::from_fn(|k| qs[i][k] + (qs[j][k] - qs[i][k]) * f), g)
        });
    }
    /// The jaws move to `to` at `speed` (m/s per jaw), then hold `settle`.
    fn jaws(&mut self, to: f64, speed: f64, settle: f64, phase: u8) {
        let s = self.last();
        let dur = ((s.gripper - to).abs() / (2.0 * speed)).max(0.05);
        self.push_segment(dur, phase, |tau| (s.q, s.gripper + (to - s.gripper) * tau));
        self.push_segment(settle.max(0.01), phase, |_| (s.q, to));
    }
}

struct Ctx<'a> {
    arm: &'a Arm,
    gripper: &'a Gripper,
    world: &'a World,
    o: &'a PickOptions,
}

impl Ctx<'_> {
    fn valid(&self, check: &Check) -> impl Fn(&Q) -> bool + '_ {
        let c = *check;
        move |q: &Q| self.world.free(self.arm, self.gripper, q, &c)
    }

    /// IK samples every 2 mm along the TCP line a → b (same orientation), starting at `q0`.
    fn line(
        &self,
        what: &str,
        q0: &Q,
        a: &Isometry3<f64>,
        b: &Isometry3<f64>,
        check: &Check,
    ) -> std::result::Result<Vec<Q>, String> {
        let d = b.translation.vector - a.translation.vector;
        let n = (d.norm() / 0.002).ceil().max(1.0) as usize;
        let valid = self.valid(check);
        let mut qs = vec![*q0];
        for k in 1..=n {
            let p = a.translation.vector + d * (k as f64 / n as f64);
            let tcp = Isometry3::from_parts(Translation3::from(p), a.rotation);
            let prev = *qs.last().expect("non-empty");
            let q = self
                .arm
                .ik(&flange_for_tcp(self.gripper, &tcp), &prev)
                .into_iter()
                .next()
                .ok_or(format!("the {what} leaves the arm's reach"))?;
            let jump = joint_distance(&q, &prev);
            if jump > self.o.max_jump {
                return Err(format!(
                    "the {what} leaves its IK branch (joint limit or singularity: a {jump:.2} rad jump)"
                ));
            }
            if !motion_valid(&prev, &q, self.o.rrt.resolution, &valid) {
                return Err(format!("the {what} collides"));
            }
            qs.push(q);
        }
        Ok(qs)
    }

    fn ik_free(&self, tcp: &Isometry3<f64>, reference: &Q, check: &Check) -> Vec<Q> {
        let valid = self.valid(check);
        self.arm
            .ik(&flange_for_tcp(self.gripper, tcp), reference)
            .into_iter()
            .filter(|q| valid(q))
            .collect()
    }
}

fn up(tcp: &Isometry3<f64>, h: f64) -> Isometry3<f64> {
    Translation3::new(0.0, 0.0, h) * tcp
}

fn back(tcp: &Isometry3<f64>, d: f64) -> Isometry3<f64> {
    tcp * Translation3::new(0.0, 0.0, -d)
}

/// Plans the pick of object `target` of `world` with the first grasp of `grasps` that
/// works, starting from `start`, so that the object's `reference` point (base frame)
/// ends at `goal`.
#[allow(clippy::too_many_arguments)]
pub fn plan_pick(
    arm: &Arm,
    gripper: &Gripper,
    world: &World,
    target: usize,
    grasps: &[GraspTarget],
    reference: [f64; 3],
    goal: [f64; 3],
    start: &Q,
    o: &PickOptions,
) -> Result<PickPlan> {
    if target >= world.n_objects() {
        return Err(Error::invalid(format!(
            "object {target} does not exist ({} objects)",
            world.n_objects()
        )));
    }
    if grasps.is_empty() {
        return Err(Error::invalid("no grasps to try"));
    }
    if !(o.rate > 0.0 && o.approach >= 0.0 && o.lift > 0.0 && o.jaw_speed > 0.0)
        || [
            o.speeds.approach,
            o.speeds.pregrasp,
            o.speeds.lift,
            o.speeds.transfer,
            o.speeds.lower,
        ]
        .iter()
        .any(|s| !(*s > 0.0))
    {
        return Err(Error::invalid(
            "rate, lift, jaw speed and phase speeds must be > 0, approach ≥ 0",
        ));
    }
    if !arm.within_limits(start) {
        return Err(Error::invalid("the start configuration is outside the joint limits"));
    }
    let ctx = Ctx { arm, gripper, world, o };
    let shift = Vector3::from(goal) - Vector3::from(reference) + Vector3::new(0.0, 0.0, o.release_gap);
    let mut rejected = vec![];
    let mut tried = 0;
    for (gi, g) in grasps.iter().enumerate() {
        for flipped in [false, true] {
            if tried >= o.max_grasps {
                break;
            }
            tried += 1;
            let tcp = if flipped {
                g.tcp * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI)
            } else {
                g.tcp
            };
            match plan_one(&ctx, target, &tcp, g.opening, &shift, start) {
                Ok((samples, phase_end, place)) => {
                    return Ok(PickPlan {
                        samples,
                        grasp: gi,
                        flipped,
                        grasp_tcp: tcp,
                        place_tcp: place,
                        phase_end,
                        rejected,
                    })
                }
                Err(why) => rejected.push(format!("grasp {gi}{}: {why}", if flipped { " (turned)" } else { "" })),
            }
        }
    }
    Err(Error::invalid(format!(
        "no grasp could be planned: {}",
        rejected.join("; ")
    )))
}

type Planned = (Vec<Sample>, [f64; 5], Isometry3<f64>);

fn plan_one(
    ctx: &Ctx,
    target: usize,
    tcp: &Isometry3<f64>,
    opening: f64,
    shift: &Vector3<f64>,
    start: &Q,
) -> std::result::Result<Planned, String> {
    let o = ctx.o;
    let free = Check {
        touching: None,
        ignore: None,
        held: None,
        held_above_table: false,
        opening,
    };
    let touching = Check {
        touching: Some(target),
        ..free
    };
    let held = Held {
        object: target,
        grasp_tcp: *tcp,
    };
    let carrying = Check {
        touching: None,
        ignore: None,
        held: Some(held),
        held_above_table: true,
        opening,
    };
    let lifting = Check {
        held_above_table: false,
        ..carrying
    };
    let pre = back(tcp, o.approach);
    let lifted = up(tcp, o.lift);
    let place = Translation3::from(*shift) * tcp;
    let above = up(&place, o.lift);
    let retreat = back(&place, o.approach);
    // pre-grasp configuration, then the lines that hang on it
    let pres = ctx.ik_free(&pre, start, &free);
    if pres.is_empty() {
        return Err("no collision-free IK at the pre-grasp".into());
    }
    let mut why = String::new();
    for q_pre in pres.iter().take(4) {
        let r = (|| {
            let down = ctx.line("descent onto the grasp", q_pre, &pre, tcp, &touching)?;
            let q_grasp = *down.last().expect("non-empty");
            let lift = ctx.line("lift", &q_grasp, tcp, &lifted, &lifting)?;
            let q_lift = *lift.last().expect("non-empty");
            let aboves = ctx.ik_free(&above, &q_lift, &carrying);
            let q_above = *aboves.first().ok_or("no collision-free IK above the goal")?;
            let lower = ctx.line("lowering", &q_above, &above, &place, &lifting)?;
            let q_place = *lower.last().expect("non-empty");
            let released = Check {
                ignore: Some(target),
                ..free
            };
            let up_lines = ctx.line("retreat", &q_place, &place, &retreat, &released)?;
            let valid = ctx.valid(&free);
            let p1 =
                rrt_connect(start, q_pre, &ctx.arm.limits, &valid, &o.rrt).map_err(|e| format!("approach: {e}"))?;
            let valid4 = ctx.valid(&carrying);
            let rrt4 = RrtOptions {
                seed: o.rrt.seed.wrapping_add(4),
                ..o.rrt
            };
            let p4 = rrt_connect(&q_lift, &q_above, &ctx.arm.limits, &valid4, &rrt4)
                .map_err(|e| format!("transfer: {e}"))?;
            Ok::<_, String>((p1, down, lift, p4, lower, up_lines))
        })();
        match r {
            Ok((p1, down, lift, p4, lower, up_lines)) => {
                let mut tl = Timeline {
                    samples: vec![Sample {
                        t: 0.0,
                        q: *start,
                        gripper: opening,
                        phase: 1,
                    }],
                    t: 0.0,
                    dt: 1.0 / o.rate,
                };
                let mut ends = [0.0; 5];
                tl.joint_path(ctx.arm, &p1, o.speeds.approach, 1);
                ends[0] = tl.t;
                tl.line(ctx.arm, &down, o.approach, o.speeds.pregrasp, 2);
                tl.jaws(0.0, o.jaw_speed, o.settle, 2);
                ends[1] = tl.t;
                tl.line(ctx.arm, &lift, o.lift, o.speeds.lift, 3);
                ends[2] = tl.t;
                tl.joint_path(ctx.arm, &p4, o.speeds.transfer, 4);
                ends[3] = tl.t;
                tl.line(ctx.arm, &lower, o.lift, o.speeds.lower, 5);
                tl.jaws(opening, o.jaw_speed, o.settle, 5);
                tl.line(ctx.arm, &up_lines, o.approach, o.speeds.lift, 5);
                ends[4] = tl.t;
                return Ok((tl.samples, ends, place));
            }
            Err(e) => why = e,
        }
    }
    Err(why)
}
