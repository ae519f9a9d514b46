//! Queries on the proximity graph: k nearest and within-radius, from the lists when they
//! prove the answer, else walking the grid ring by ring until the k-th distance is proved.

use super::*;

impl ProximityGraph {
    /// The k nearest other nodes of `node` (nearest first; fewer if the graph holds fewer;
    /// none for a removed or non-finite node). Exact.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range.
    pub fn knn(&self, node: u32, k: usize, out: &mut Vec<Neighbor>) -> Result<()> {
        self.check_node(node)?;
        out.clear();
        if self.is_dead(node) || k == 0 {
            return Ok(());
        }
        let x = self.pts[node as usize];
        let list = self.neighbors(node);
        if self.c > 0.0 && k <= list.len() {
            out.extend(list[..k].iter().map(|&q| Neighbor {
                index: q,
                dist_squared: dist_squared(&x, &self.pts[q as usize]),
            }));
            return Ok(());
        }
        let mut top = TopK::default();
        self.search_knn(&x, k, node, f64::INFINITY, &mut top);
        out.extend(top.items().iter().map(|&(d, q)| Neighbor {
            index: q,
            dist_squared: d,
        }));
        Ok(())
    }

    /// The k nearest nodes to any point (a node at `x` itself included). Exact.
    pub fn knn_point(&self, x: &[f64; 3], k: usize, out: &mut Vec<Neighbor>) {
        out.clear();
        if !finite(x) {
            return;
        }
        let mut top = TopK::default();
        self.search_knn(x, k, NONE, f64::INFINITY, &mut top);
        out.extend(top.items().iter().map(|&(d, q)| Neighbor {
            index: q,
            dist_squared: d,
        }));
    }

    /// Every other node within distance `r` of `node` (inclusive), nearest first.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range or a negative or NaN radius.
    pub fn radius(&self, node: u32, r: f64, out: &mut Vec<Neighbor>) -> Result<()> {
        self.check_node(node)?;
        if r.is_nan() || r < 0.0 {
            return Err(Error::invalid(format!("radius {r} must be ≥ 0")));
        }
        out.clear();
        if self.is_dead(node) {
            return Ok(());
        }
        let x = self.pts[node as usize];
        let list = self.neighbors(node);
        let full = list.len() == self.p.v;
        let r2 = r * r;
        let last = list.last().map(|&q| dist_squared(&x, &self.pts[q as usize]));
        // the list holds every node nearer than its last (full) or within c (short)
        let from_list = self.c > 0.0
            && if full {
                last.is_some_and(|l| r2 < l)
            } else {
                r <= self.c
            };
        if from_list {
            for &q in list {
                let d2 = dist_squared(&x, &self.pts[q as usize]);
                if d2 <= r2 {
                    out.push(Neighbor {
                        index: q,
                        dist_squared: d2,
                    });
                }
            }
            return Ok(());
        }
        self.search_within(&x, r, node, out);
        out.sort_by(|a, b| a.dist_squared.total_cmp(&b.dist_squared).then(a.index.cmp(&b.index)));
        Ok(())
    }

    /// Every node within distance `r` of a point (inclusive), in no order.
    pub fn radius_point(&self, x: &[f64; 3], r: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        if finite(x) && r >= 0.0 {
            self.search_within(x, r, NONE, out);
        }
    }

    /// k nearest other nodes of every node, in parallel: n × k ids and distances (metres),
    /// rows ascending, padded with `u32::MAX` / infinity.
    pub fn knn_all(&self, k: usize) -> (Vec<u32>, Vec<f64>) {
        crate::neighbors::knn_rows(self.pts.len(), k, |i, buf| {
            let _ = self.knn(i, k, buf);
        })
    }

    /// Exact k-NN of `x` among live nodes other than `exclude`, by rings of cells around
    /// x's cell; `cap` bounds the k-th squared distance if known. Before the cell is
    /// chosen: brute force.
    pub(super) fn search_knn(&self, x: &[f64; 3], k: usize, exclude: u32, cap: f64, top: &mut TopK) {
        top.reset(k);
        if k == 0 {
            return;
        }
        if self.c == 0.0 {
            for q in 0..self.pts.len() as u32 {
                if q != exclude && !self.is_dead(q) {
                    top.offer(dist_squared(x, &self.pts[q as usize]), q);
                }
            }
            return;
        }
        self.rings(x, top, exclude, cap);
    }

    /// The ring walk of k-NN search: the cells of the first two Chebyshev rings around x's
    /// cell, then whole blocks (4 × 4 × 4 cells, one hash lookup each) in growing rings,
    /// reading a cell only when its box is nearer than the current k-th distance; it stops
    /// when the next ring is farther than that, or past every indexed node. A block ring
    /// larger than the number of blocks is replaced by one pass over the blocks, so a query
    /// far from the cloud costs at most one pass.
    pub(super) fn rings(&self, x: &[f64; 3], top: &mut TopK, exclude: u32, cap: f64) {
        if self.bkeys.is_empty() {
            return;
        }
        let c = self.c;
        let key = self.key(x);
        let scan_cell = |ci: u32, top: &mut TopK| {
            let mut q = self.heads[ci as usize];
            while q != NONE {
                if q != exclude {
                    top.offer(dist_squared(x, &self.pts[q as usize]), q);
                }
                q = self.next[q as usize];
            }
        };
        // distance from x to the outside of the cube of cells (or blocks) [k − r, k + r]
        let ring_lb = |k: &[i64; 3], r: i64, side: f64| -> f64 {
            let mut lb = f64::INFINITY;
            for a in 0..3 {
                let lo = (k[a] - r) as f64 * side;
                let hi = (k[a] + r + 1) as f64 * side;
                lb = lb.min((x[a] - lo).max(0.0)).min((hi - x[a]).max(0.0));
            }
            lb
        };
        const CELL_RINGS: i64 = 1;
        for rho in 0..=CELL_RINGS {
            for dx in -rho..=rho {
                for dy in -rho..=rho {
                    let edge = dx.abs() == rho || dy.abs() == rho;
                    let mut dz = -rho;
                    while dz <= rho {
                        let k2 = [key[0] + dx, key[1] + dy, key[2] + dz];
                        if cube_d2(x, &k2, c) <= top.bound(cap) * SLACK {
                            let ci = self.cell_id(&k2);
                            if ci != NONE {
                                scan_cell(ci, top);
                            }
                        }
                        dz += if edge || rho == 0 { 1 } else { 2 * rho };
                    }
                }
            }
            let lb = ring_lb(&key, rho, c);
            if lb * lb > top.bound(cap) * SLACK {
                return;
            }
        }
        // whole blocks, skipping the cells already read
        let side = c * (1u32 << BB) as f64;
        let bk = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        let blo = self.key(&self.lo).map(|k| k >> BB);
        let bhi = self.key(&self.hi).map(|k| k >> BB);
        let rmax = (0..3)
            .map(|a| (bk[a] - blo[a]).max(bhi[a] - bk[a]).max(0))
            .max()
            .unwrap_or(0);
        let block = |bi: u32, b: &[i64; 3], top: &mut TopK| {
            for l in 0..BS {
                let ci = bi * BS + l;
                if self.heads[ci as usize] == NONE {
                    continue;
                }
                let k2 = block_cell(b, l);
                let cheb = (0..3).map(|a| (k2[a] - key[a]).abs()).max().unwrap_or(0);
                if cheb > CELL_RINGS && cube_d2(x, &k2, c) <= top.bound(cap) * SLACK {
                    scan_cell(ci, top);
                }
            }
        };
        for rb in 0..=rmax {
            if rb >= 1 {
                let lb = ring_lb(&bk, rb - 1, side);
                if lb * lb > top.bound(cap) * SLACK {
                    return;
                }
            }
            let n = 2 * rb + 1;
            let ring = if rb == 0 {
                1
            } else {
                n * n * n - (n - 2) * (n - 2) * (n - 2)
            };
            if ring as usize > self.bkeys.len() {
                for (bi, b) in self.bkeys.iter().enumerate() {
                    let cheb = (0..3).map(|a| (b[a] - bk[a]).abs()).max().unwrap_or(0);
                    if cheb >= rb && cube_d2(x, b, side) <= top.bound(cap) * SLACK {
                        block(bi as u32, b, top);
                    }
                }
                return;
            }
            for dx in -rb..=rb {
                for dy in -rb..=rb {
                    let edge = dx.abs() == rb || dy.abs() == rb;
                    let mut dz = -rb;
                    while dz <= rb {
                        let b = [bk[0] + dx, bk[1] + dy, bk[2] + dz];
                        if cube_d2(x, &b, side) <= top.bound(cap) * SLACK {
                            if let Some(&bi) = self.blocks.get(&b) {
                                block(bi, &b, top);
                            }
                        }
                        dz += if edge || rb == 0 { 1 } else { 2 * rb };
                    }
                }
            }
        }
    }

    /// Every live node (not `exclude`) within r of x, in no order: the cells of the box
    /// [x − r, x + r] when it spans few cells, else its blocks (one lookup per block), or
    /// one pass over all blocks when the box holds more block slots than exist.
    pub(super) fn search_within(&self, x: &[f64; 3], r: f64, exclude: u32, out: &mut Vec<Neighbor>) {
        let r2 = r * r;
        let mut push = |q: u32, d2: f64| {
            if q != exclude && d2 <= r2 {
                out.push(Neighbor {
                    index: q,
                    dist_squared: d2,
                });
            }
        };
        if self.c == 0.0 || self.bkeys.is_empty() {
            for q in 0..self.pts.len() as u32 {
                if !self.is_dead(q) {
                    push(q, dist_squared(x, &self.pts[q as usize]));
                }
            }
            return;
        }
        let c = self.c;
        let mut scan = |ci: u32| {
            let mut q = self.heads[ci as usize];
            while q != NONE {
                push(q, dist_squared(x, &self.pts[q as usize]));
                q = self.next[q as usize];
            }
        };
        if r <= 2.0 * c {
            let lo_k: [i64; 3] = std::array::from_fn(|a| ((x[a] - r) * self.inv_c).floor() as i64);
            let hi_k: [i64; 3] = std::array::from_fn(|a| ((x[a] + r) * self.inv_c).floor() as i64);
            for ix in lo_k[0]..=hi_k[0] {
                for iy in lo_k[1]..=hi_k[1] {
                    for iz in lo_k[2]..=hi_k[2] {
                        let k2 = [ix, iy, iz];
                        if cube_d2(x, &k2, c) <= r2 * SLACK {
                            let ci = self.cell_id(&k2);
                            if ci != NONE {
                                scan(ci);
                            }
                        }
                    }
                }
            }
            return;
        }
        let side = c * (1u32 << BB) as f64;
        let inv = 1.0 / side;
        let lo_b: [i64; 3] = std::array::from_fn(|a| ((x[a] - r) * inv).floor() as i64);
        let hi_b: [i64; 3] = std::array::from_fn(|a| ((x[a] + r) * inv).floor() as i64);
        let span: i128 = (0..3).map(|a| (hi_b[a] - lo_b[a] + 1) as i128).product();
        let mut block = |bi: u32, b: &[i64; 3]| {
            for l in 0..BS {
                let ci = bi * BS + l;
                if self.heads[ci as usize] == NONE {
                    continue;
                }
                let k2 = block_cell(b, l);
                if cube_d2(x, &k2, c) <= r2 * SLACK {
                    scan(ci);
                }
            }
        };
        if span > self.bkeys.len() as i128 {
            for (bi, b) in self.bkeys.iter().enumerate() {
                if cube_d2(x, b, side) <= r2 * SLACK {
                    block(bi as u32, b);
                }
            }
            return;
        }
        for bx in lo_b[0]..=hi_b[0] {
            for by in lo_b[1]..=hi_b[1] {
                for bz in lo_b[2]..=hi_b[2] {
                    let b = [bx, by, bz];
                    if cube_d2(x, &b, side) <= r2 * SLACK {
                        if let Some(&bi) = self.blocks.get(&b) {
                            block(bi, &b);
                        }
                    }
                }
            }
        }
    }
}
