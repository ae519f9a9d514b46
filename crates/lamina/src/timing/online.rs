//! The clocks and the arm track kept up to date while a rig streams: scans wait until
//! the arm's samples cover their last ray, then leave with the tool pose at their first
//! and last ray. What `lamina acquire` does over a whole recording, done as it goes, in
//! bounded memory and constant work per scan.

use super::{fit_clock, ClockFit, PoseTrack};
use crate::error::{Error, Result};
use std::collections::VecDeque;

/// Settings of an [`OnlineSync`].
#[derive(Debug, Clone, Copy)]
pub struct OnlineConfig {
    /// Clock samples and arm poses older than this (host s) are forgotten.
    pub window_s: f64,
    /// The clocks are refitted this often (host s).
    pub refit_s: f64,
    /// Time of the first and the last ray after the scan's zero index (s): the angle's
    /// share of the scan period.
    pub first_ray_s: f64,
    pub last_ray_s: f64,
    /// At most this many scans wait for arm samples (older ones are dropped, counted).
    pub max_pending: usize,
}

/// A scan that may now be projected.
#[derive(Debug, Clone)]
pub struct ReadyScan {
    /// The caller's id of the scan.
    pub id: u64,
    /// Host time of its first ray.
    pub t_first: f64,
    /// Tool poses (ZYZ, m, rad) at its first and last ray.
    pub first: [f64; 6],
    pub last: [f64; 6],
    pub ranges: Vec<f64>,
}

struct Pending {
    id: u64,
    t_zero_dev: f64,
    ranges: Vec<f64>,
}

/// Clock fits on a sliding window and scans released as the arm's samples cover them.
///
/// Every sample is `O(1)` to add; a refit (every `refit_s`) is `O(window)` over the
/// lower-envelope candidates (the fastest of each block of 16 samples), a drain is
/// `O(ready scans + arm samples they span)`. Memory: the window's samples, and at most
/// `max_pending` scans.
pub struct OnlineSync {
    cfg: OnlineConfig,
    scanner: VecDeque<(f64, f64)>,       // device s, host s
    arm: VecDeque<(f64, f64, [f64; 6])>, // stamp s, host s, pose
    pending: VecDeque<Pending>,
    fit_s: Option<ClockFit>,
    fit_a: Option<ClockFit>,
    next_refit: f64,
    period_a: f64,
    /// Scans dropped: no arm pose around them, or too many waiting.
    pub dropped_no_pose: u64,
    pub dropped_backlog: u64,
    pub refits: u64,
}

const BLOCK: usize = 16;

impl OnlineSync {
    /// # Errors
    /// `Error::Invalid` for non-positive or non-finite settings.
    pub fn new(cfg: OnlineConfig) -> Result<Self> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(cfg.window_s) || !ok(cfg.refit_s) || !cfg.first_ray_s.is_finite() || !cfg.last_ray_s.is_finite() {
            return Err(Error::invalid(
                "online sync: window and refit must be positive, ray times finite",
            ));
        }
        if cfg.max_pending == 0 {
            return Err(Error::invalid("online sync: max_pending must be at least 1"));
        }
        Ok(OnlineSync {
            cfg,
            scanner: VecDeque::new(),
            arm: VecDeque::new(),
            pending: VecDeque::new(),
            fit_s: None,
            fit_a: None,
            next_refit: f64::NEG_INFINITY,
            period_a: 0.002,
            dropped_no_pose: 0,
            dropped_backlog: 0,
            refits: 0,
        })
    }

    /// The current fits (scanner, arm), once both streams have 8 samples.
    pub fn fits(&self) -> (Option<ClockFit>, Option<ClockFit>) {
        (self.fit_s, self.fit_a)
    }

    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// An arm sample: controller stamp and host receive time (s), ZYZ pose.
    ///
    /// # Errors
    /// `Error::Invalid` for non-finite values (the sample is not taken).
    pub fn add_sample(&mut self, stamp: f64, host: f64, pose: [f64; 6]) -> Result<()> {
        if !stamp.is_finite() || !host.is_finite() || !crate::geom::all_finite(&pose) {
            return Err(Error::invalid("arm sample with a non-finite value"));
        }
        if let Some(&(s, _, _)) = self.arm.back() {
            if stamp <= s {
                return Ok(()); // repeated or older: the track only goes forward
            }
        }
        self.arm.push_back((stamp, host, pose));
        forget(&mut self.arm, host - self.cfg.window_s, |r| r.1);
        Ok(())
    }

    /// A scan: the device time of its zero index and of its transmission, host receive
    /// time (s), its ranges.
    ///
    /// # Errors
    /// `Error::Invalid` for non-finite times (the scan is not taken).
    pub fn add_scan(&mut self, id: u64, t_zero_dev: f64, t_tx_dev: f64, host: f64, ranges: Vec<f64>) -> Result<()> {
        if !t_zero_dev.is_finite() || !t_tx_dev.is_finite() || !host.is_finite() {
            return Err(Error::invalid("scan with a non-finite time"));
        }
        self.scanner.push_back((t_tx_dev, host));
        forget(&mut self.scanner, host - self.cfg.window_s, |r| r.1);
        if self.pending.len() >= self.cfg.max_pending {
            self.pending.pop_front();
            self.dropped_backlog += 1;
        }
        self.pending.push_back(Pending { id, t_zero_dev, ranges });
        Ok(())
    }

    fn refit(&mut self, now: f64) {
        self.next_refit = now + self.cfg.refit_s;
        if self.scanner.len() < 8 || self.arm.len() < 8 {
            return;
        }
        let (ds, hs) = envelope(self.scanner.iter().map(|r| (r.0, r.1)));
        let (da, ha) = envelope(self.arm.iter().map(|r| (r.0, r.1)));
        if let (Ok(a), Ok(b)) = (fit_clock(&ds, &hs), fit_clock(&da, &ha)) {
            self.fit_s = Some(a);
            self.fit_a = Some(b);
            self.refits += 1;
        }
        let n = self.arm.len();
        let mut dt: Vec<f64> = (n.saturating_sub(64)..n - 1)
            .map(|i| self.arm[i + 1].0 - self.arm[i].0)
            .collect();
        if !dt.is_empty() {
            let k = dt.len() / 2;
            self.period_a = *dt.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1;
        }
    }

    /// The scans the arm's samples now cover, oldest first, each with its first- and
    /// last-ray pose; scans the track cannot pose (a gap in the arm's samples) are
    /// dropped and counted. `now` is the host time (s); the clocks are refitted when due.
    pub fn drain(&mut self, now: f64) -> Vec<ReadyScan> {
        if now >= self.next_refit {
            self.refit(now);
        }
        let (Some(fs), Some(fa)) = (self.fit_s, self.fit_a) else {
            return Vec::new();
        };
        let Some(&(newest_stamp, _, _)) = self.arm.back() else {
            return Vec::new();
        };
        let newest = fa.host(newest_stamp);
        let mut ready: Vec<(Pending, f64, f64)> = Vec::new();
        while let Some(p) = self.pending.front() {
            let t_last = fs.host(p.t_zero_dev + self.cfg.last_ray_s);
            if t_last > newest {
                break;
            }
            let t_first = fs.host(p.t_zero_dev + self.cfg.first_ray_s);
            if let Some(p) = self.pending.pop_front() {
                ready.push((p, t_first, t_last));
            }
        }
        if ready.is_empty() {
            return Vec::new();
        }
        // the arm samples around the ready scans only
        let oldest = ready.iter().map(|r| r.1).fold(f64::INFINITY, f64::min) - 4.0 * self.period_a;
        let from = self.arm.partition_point(|r| fa.host(r.0) < oldest).saturating_sub(2);
        let stamps: Vec<f64> = self.arm.range(from..).map(|r| fa.host(r.0)).collect();
        let poses: Vec<[f64; 6]> = self.arm.range(from..).map(|r| r.2).collect();
        let Ok(track) = PoseTrack::new(&stamps, &poses) else {
            self.dropped_no_pose += ready.len() as u64;
            return Vec::new();
        };
        let mut out = Vec::with_capacity(ready.len());
        for (p, t_first, t_last) in ready {
            match (track.at(t_first), track.at(t_last)) {
                (Some(first), Some(last)) => out.push(ReadyScan {
                    id: p.id,
                    t_first,
                    first,
                    last,
                    ranges: p.ranges,
                }),
                _ => self.dropped_no_pose += 1,
            }
        }
        out
    }
}

/// Drops the rows older than `limit` (by `host(row)`) from the front.
fn forget<T>(q: &mut VecDeque<T>, limit: f64, host: impl Fn(&T) -> f64) {
    while q.len() > 2 && q.front().is_some_and(|r| host(r) < limit) {
        q.pop_front();
    }
}

/// The fastest sample (least host − device) of every block of [`BLOCK`]: the lower
/// envelope's candidates, 16× fewer points for the fit (it only touches the lowest).
fn envelope(rows: impl Iterator<Item = (f64, f64)>) -> (Vec<f64>, Vec<f64>) {
    let rows: Vec<(f64, f64)> = rows.collect();
    if rows.len() < 2 * BLOCK {
        return rows.into_iter().unzip();
    }
    let mut d = Vec::with_capacity(rows.len() / BLOCK + BLOCK);
    let mut h = Vec::with_capacity(d.capacity());
    let full = rows.len() / BLOCK * BLOCK;
    for b in rows[..full].chunks(BLOCK) {
        let best = b
            .iter()
            .min_by(|x, y| (x.1 - x.0).total_cmp(&(y.1 - y.0)))
            .copied()
            .unwrap_or(b[0]);
        d.push(best.0);
        h.push(best.1);
    }
    for r in &rows[full..] {
        d.push(r.0);
        h.push(r.1);
    }
    (d, h)
}
