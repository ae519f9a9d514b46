//! Passes and jumps of a live session: where the sweep turns back or the pose jumps (a
//! new pass; a jump also breaks the grid), and the readings that repeat an earlier pass.
//!
//! Must not: project, mesh or classify (`session.rs`, `objects.rs`).

use crate::geom::Cloud;
use crate::neighbors::{Neighbor, ProximityGraph};

/// The sensor's recent motion, scan to scan.
#[derive(Debug, Clone, Default)]
pub(super) struct Passes {
    last_vp: Option<[f64; 3]>,
    last_move: Option<[f64; 3]>,
    /// The last (at most 64) scan-to-scan moves that were not jumps.
    moves: Vec<f64>,
    /// The first point of the current pass, and how many passes so far.
    pub(super) start: usize,
    pub(super) count: u32,
    /// Scan index offset: a pose jump skips one, so that no strip spans it.
    pub(super) gap: u32,
}

impl Passes {
    pub(super) fn new() -> Self {
        Passes {
            count: 1,
            ..Default::default()
        }
    }

    /// A scan seen from `vp` whose points start at index `first`: is it a pose jump (the
    /// sensor moved more than `jump` × the median of the recent moves; the grid breaks
    /// there)? A jump or a turn of the sweep (the move reverses) starts a new pass.
    pub(super) fn observe(&mut self, vp: [f64; 3], first: usize, jump: f64) -> bool {
        let mut jumped = false;
        if let Some(l) = self.last_vp {
            let mv = [vp[0] - l[0], vp[1] - l[1], vp[2] - l[2]];
            let d = crate::geom::vec3::dot(&mv, &mv).sqrt();
            if self.moves.len() >= 8 {
                let med = crate::geom::median(self.moves.clone());
                if med > 0.0 && d > jump * med {
                    jumped = true;
                    self.gap += 1;
                }
            }
            let turned = self.last_move.is_some_and(|a| crate::geom::vec3::dot(&a, &mv) < 0.0);
            if jumped || turned {
                self.start = first;
                self.count += 1;
            }
            if !jumped {
                if self.moves.len() == 64 {
                    self.moves.remove(0);
                }
                self.moves.push(d);
            }
            if d > 0.0 {
                self.last_move = Some(mv);
            }
        }
        self.last_vp = Some(vp);
        jumped
    }
}

/// Drops the points `first..total` of `cloud` that lie within `r` of a point of an
/// earlier pass (index below `pass_start`), compacting in place; returns the new end and
/// how many were dropped. The graph holds the points before `first`.
pub(super) fn drop_repeats(
    cloud: &mut Cloud,
    first: usize,
    total: usize,
    r: f64,
    pass_start: usize,
    graph: &ProximityGraph,
    buf: &mut Vec<Neighbor>,
) -> (usize, usize) {
    let mut w = first;
    for i in first..total {
        buf.clear();
        graph.radius_point(&cloud.points[i], r, buf);
        if buf.iter().all(|nb| nb.index as usize >= pass_start) {
            cloud.copy_point(i, w);
            w += 1;
        }
    }
    (w, total - w)
}
