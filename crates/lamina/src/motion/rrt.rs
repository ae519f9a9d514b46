//! RRT-Connect (Kuffner & LaValle 2000) in joint space, and shortcutting of its path.
//!
//! Two trees grow from the start and the goal; each iteration extends one toward a
//! random sample by at most `step` (max-norm, rad) and then connects the other greedily
//! toward the new node; the trees swap roles. A motion is valid when every configuration
//! along it, at most `resolution` apart, is. Bounded: at most `max_iterations`
//! iterations (then an error, never a loop), each with bounded work (a connect stops
//! after ⌈range / step⌉ extensions). Shortcutting tries `shortcuts` random pairs of path
//! nodes and joins those that see each other. Deterministic for a seed.

use super::arm::joint_distance;
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub type Q = [f64; 6];

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtOptions {
    pub step: f64,
    pub resolution: f64,
    pub max_iterations: usize,
    pub shortcuts: usize,
    pub seed: u64,
}

impl Default for RrtOptions {
    fn default() -> Self {
        RrtOptions {
            step: 0.2,
            resolution: 0.005,
            max_iterations: 4000,
            shortcuts: 150,
            seed: 0,
        }
    }
}

fn lerp(a: &Q, b: &Q, t: f64) -> Q {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// Whether the straight joint motion a → b is valid at `resolution`.
pub fn motion_valid(a: &Q, b: &Q, resolution: f64, valid: &dyn Fn(&Q) -> bool) -> bool {
    let n = (joint_distance(a, b) / resolution).ceil().max(1.0) as usize;
    (1..=n).all(|k| valid(&lerp(a, b, k as f64 / n as f64)))
}

struct Tree {
    nodes: Vec<Q>,
    parent: Vec<usize>,
}

impl Tree {
    fn nearest(&self, q: &Q) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, n) in self.nodes.iter().enumerate() {
            let d: f64 = n.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }
    fn path_to_root(&self, mut i: usize) -> Vec<Q> {
        let mut p = vec![self.nodes[i]];
        while i != 0 {
            i = self.parent[i];
            p.push(self.nodes[i]);
        }
        p
    }
}

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

fn extend(t: &mut Tree, q: &Q, o: &RrtOptions, valid: &dyn Fn(&Q) -> bool) -> Extend {
    let near = t.nearest(q);
    let a = t.nodes[near];
    let d = joint_distance(&a, q);
    let (target, reached) = if d <= o.step {
        (*q, true)
    } else {
        (lerp(&a, q, o.step / d), false)
    };
    if !motion_valid(&a, &target, o.resolution, valid) {
        return Extend::Trapped;
    }
    t.nodes.push(target);
    t.parent.push(near);
    let i = t.nodes.len() - 1;
    if reached {
        Extend::Reached(i)
    } else {
        Extend::Advanced(i)
    }
}

/// A valid joint path from `start` to `goal` (both included), sampled within `limits`.
pub fn rrt_connect(
    start: &Q,
    goal: &Q,
    limits: &[(f64, f64); 6],
    valid: &dyn Fn(&Q) -> bool,
    o: &RrtOptions,
) -> Result<Vec<Q>> {
    if !(o.step > 0.0 && o.resolution > 0.0) {
        return Err(Error::invalid("RRT step and resolution must be > 0"));
    }
    if !valid(start) {
        return Err(Error::invalid("the start configuration is in collision"));
    }
    if !valid(goal) {
        return Err(Error::invalid("the goal configuration is in collision"));
    }
    if motion_valid(start, goal, o.resolution, valid) {
        return Ok(vec![*start, *goal]);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let mut a = Tree {
        nodes: vec![*start],
        parent: vec![0],
    };
    let mut b = Tree {
        nodes: vec![*goal],
        parent: vec![0],
    };
    let mut a_is_start = true;
    let span = limits.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
    let max_connect = (span / o.step).ceil() as usize + 1;
    for _ in 0..o.max_iterations {
        let s: Q = std::array::from_fn(|i| rng.random_range(limits[i].0..=limits[i].1));
        if let Extend::Advanced(i) | Extend::Reached(i) = extend(&mut a, &s, o, valid) {
            let qn = a.nodes[i];
            // connect b toward qn
            for _ in 0..max_connect {
                match extend(&mut b, &qn, o, valid) {
                    Extend::Trapped => break,
                    Extend::Advanced(_) => continue,
                    Extend::Reached(j) => {
                        let mut pa = a.path_to_root(i);
                        let pb = b.path_to_root(j);
                        pa.reverse();
                        pa.extend(pb.into_iter().skip(1));
                        if !a_is_start {
                            pa.reverse();
                        }
                        return Ok(shortcut(pa, o, valid));
                    }
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    Err(Error::invalid(format!(
        "RRT-Connect found no collision-free path in {} iterations",
        o.max_iterations
    )))
}

/// Joins random pairs of path nodes that see each other (keeps the ends).
pub fn shortcut(mut p: Vec<Q>, o: &RrtOptions, valid: &dyn Fn(&Q) -> bool) -> Vec<Q> {
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed ^ 0x5eed);
    for _ in 0..o.shortcuts {
        if p.len() < 3 {
            break;
        }
        let i = rng.random_range(0..p.len() - 2);
        let j = rng.random_range(i + 2..p.len());
        if motion_valid(&p[i], &p[j], o.resolution, valid) {
            p.drain(i + 1..j);
        }
    }
    p
}
