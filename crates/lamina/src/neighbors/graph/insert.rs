//! Inserting scans into the proximity graph: every point linked to its v nearest within
//! the ball radius, and entered into the lists of the points that now have it among theirs.

use super::*;

impl ProximityGraph {
    /// Appends one scan (its points in ray order) and links every point; returns the
    /// first node id of the scan. Non-finite points get a node that has no neighbours.
    ///
    /// # Errors
    /// `Error::Invalid` if the graph would exceed 2³² − 2 nodes.
    pub fn insert_scan(&mut self, points: &[[f64; 3]], viewpoint: Option<[f64; 3]>) -> Result<u32> {
        let first = self.pts.len();
        if first + points.len() >= NONE as usize - 1 {
            return Err(Error::invalid("proximity graph: more than 2^32 - 2 points"));
        }
        let v = self.p.v;
        self.scan_start.push(first as u32);
        self.viewpoints.push(viewpoint.unwrap_or([f64::NAN; 3]));
        self.pts.extend_from_slice(points);
        self.nbr.resize(self.pts.len() * v, NONE);
        self.kth.resize(self.pts.len(), f32::INFINITY);
        self.next.resize(self.pts.len(), NONE);
        self.dead.resize(self.pts.len().div_ceil(64), 0);
        for i in first..self.pts.len() {
            if finite(&self.pts[i]) {
                self.live += 1;
            } else {
                self.dead[i / 64] |= 1 << (i % 64);
            }
        }
        if self.c > 0.0 {
            for i in first..self.pts.len() {
                if !self.is_dead(i as u32) {
                    self.index(i as u32);
                }
            }
        } else if self.pts.len() >= self.p.warmup_points {
            self.flush();
        }
        Ok(first as u32)
    }

    /// Chooses the cell (if still open) and links every pending point. Called by the
    /// builders; queries before it are answered by brute force.
    pub fn flush(&mut self) {
        if self.c > 0.0 {
            return;
        }
        let c = self.estimate_cell();
        self.set_cell(c);
        for i in 0..self.pts.len() {
            if !self.is_dead(i as u32) {
                self.index(i as u32);
            }
        }
    }

    /// Links node `i` (finite, not yet indexed): its list, the lists it enters, its cell.
    /// Cells are visited nearest first; a cell is scanned when it can hold one of p's v
    /// nearest (box within p's current v-th distance) or a node that p would enter (box
    /// within the cell's largest v-th distance, `cell_max`, which the scan then makes
    /// exact again).
    pub(super) fn index(&mut self, i: u32) {
        let x = self.pts[i as usize];
        let key = self.key(&x);
        if self.cache_key != Some(key) {
            self.fill_cache(key);
        }
        let v = self.p.v;
        let c2 = self.c * self.c;
        // own cell first (it holds the nearest points, which tighten the bound early)
        let dists = self.box_dists(&x, &key);
        let mut order = [(0.0f64, 0u32); 27];
        let mut n = 0;
        if self.cache[13] != NONE {
            order[0] = (0.0, self.cache[13]);
            n = 1;
        }
        for j in 0..27 {
            let ci = self.cache[j];
            if ci != NONE && j != 13 && dists[j] <= c2 * SLACK {
                order[n] = (dists[j], ci);
                n += 1;
            }
        }
        // d = c² marks "not yet found": points at exactly c² are offered with `<=` below
        let mut top = Best::new(v, f64::INFINITY);
        for &(md, ci) in &order[..n] {
            let rev = md <= self.cell_max[ci as usize] as f64 * SLACK;
            if !rev && md > top.bound().min(c2) * SLACK {
                continue;
            }
            let mut q = self.heads[ci as usize];
            let mut newmax = 0.0f64;
            while q != NONE {
                let xq = self.pts[q as usize];
                let d2 = dist_squared(&x, &xq);
                if d2 <= c2 && d2 < top.bound() {
                    top.push(d2, q);
                }
                if rev {
                    let kq = self.kth[q as usize];
                    if d2 <= kq as f64 {
                        let (a, b) = (q as usize * v, q as usize * v + v);
                        let k2 = enter(&self.pts, &mut self.nbr[a..b], &xq, d2, i, c2);
                        self.kth[q as usize] = up(k2);
                        newmax = newmax.max(k2);
                    } else {
                        newmax = newmax.max(kq as f64);
                    }
                }
                q = self.next[q as usize];
            }
            if rev {
                self.cell_max[ci as usize] = up(newmax);
            }
        }
        let base = i as usize * v;
        self.nbr[base..base + top.n].copy_from_slice(&top.id[..top.n]);
        let kp = if top.n == v { top.d[v - 1] } else { c2 };
        self.kth[i as usize] = up(kp);
        // link into the cell
        let ci = self.cell_id_or_create(&key);
        self.next[i as usize] = self.heads[ci as usize];
        self.heads[ci as usize] = i;
        self.cell_max[ci as usize] = self.cell_max[ci as usize].max(up(kp));
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(x[k]);
            self.hi[k] = self.hi[k].max(x[k]);
        }
    }
}

/// `x` (≥ 0) rounded up to an f32, so that the f32 is an upper bound.
#[inline]
pub(super) fn up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f
    }
}

/// Puts node `i` (at squared distance d2) into the sorted list `l` of a node at `xq`
/// if the list is short and i within the ball (d2 ≤ c2), or i is nearer than its
/// farthest; returns the list's v-th squared distance afterwards (c2 while short).
#[inline]
pub(super) fn enter(pts: &[[f64; 3]], l: &mut [u32], xq: &[f64; 3], d2: f64, i: u32, c2: f64) -> f64 {
    let v = l.len();
    let full = l[v - 1] != NONE;
    let mut j = if full {
        let far = dist_squared(xq, &pts[l[v - 1] as usize]);
        if !(d2 < far) {
            return far;
        }
        v - 1
    } else {
        let n = l.iter().position(|&a| a == NONE).unwrap_or(v - 1);
        if !(d2 <= c2) {
            return c2;
        }
        n
    };
    while j > 0 {
        let a = l[j - 1];
        if dist_squared(xq, &pts[a as usize]) <= d2 {
            break;
        }
        l[j] = a;
        j -= 1;
    }
    l[j] = i;
    if l[v - 1] != NONE {
        dist_squared(xq, &pts[l[v - 1] as usize])
    } else {
        c2
    }
}
