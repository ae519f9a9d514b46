//! The hashed grid of the proximity graph: cell keys, blocks of 4 × 4 × 4 cells per
//! hash entry, the 27 cells around a point, cell boxes and their distance bounds.

use super::*;

impl ProximityGraph {
    /// max(`cell_factor` × the median, the 90th percentile) of the v-th neighbour
    /// distances of ≤ 64 points spread over the
    /// pending ones (brute force among all of them); falls back to a share of the extent
    /// when that is zero (duplicates) or there are too few points.
    pub(super) fn estimate_cell(&self) -> f64 {
        let live: Vec<u32> = (0..self.pts.len() as u32).filter(|&i| !self.is_dead(i)).collect();
        let v = self.p.v;
        let mut r = Vec::new();
        if live.len() > v {
            let step = live.len().div_ceil(64);
            let mut top = TopK::default();
            for &s in live.iter().step_by(step) {
                top.reset(v);
                let x = self.pts[s as usize];
                for &q in &live {
                    if q != s {
                        top.offer(dist_squared(&x, &self.pts[q as usize]), q);
                    }
                }
                r.push(top.items()[v - 1].0.sqrt());
            }
            r.sort_by(f64::total_cmp);
        }
        let med = r.get(r.len() / 2).copied().unwrap_or(0.0);
        // sparse tails (outliers) would leave many short lists: cover 90 % of the sample
        let p90 = r.get(r.len() * 9 / 10).copied().unwrap_or(0.0);
        let mut ext = 0.0f64;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &live {
            for k in 0..3 {
                lo[k] = lo[k].min(self.pts[i as usize][k]);
                hi[k] = hi[k].max(self.pts[i as usize][k]);
            }
        }
        if !live.is_empty() {
            ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        }
        let c = (self.p.cell_factor * med).max(p90);
        if c > 1e-9 * ext.max(1.0) {
            c
        } else if ext > 0.0 {
            ext / (live.len() as f64).sqrt().max(1.0)
        } else {
            0.01
        }
    }

    #[inline]
    pub(super) fn is_dead(&self, i: u32) -> bool {
        self.dead[i as usize / 64] >> (i % 64) & 1 == 1
    }

    #[inline]
    pub(super) fn key(&self, x: &[f64; 3]) -> [i64; 3] {
        [
            (x[0] * self.inv_c).floor() as i64,
            (x[1] * self.inv_c).floor() as i64,
            (x[2] * self.inv_c).floor() as i64,
        ]
    }

    /// Per axis, the distances from `x` to the lower and upper faces of cell `key`.
    #[inline]
    pub(super) fn faces(&self, x: &[f64; 3], key: &[i64; 3]) -> [[f64; 2]; 3] {
        let c = self.c;
        let mut f = [[0.0; 2]; 3];
        for k in 0..3 {
            let lo = key[k] as f64 * c;
            f[k] = [(x[k] - lo).max(0.0), (lo + c - x[k]).max(0.0)];
        }
        f
    }

    /// The id of cell `key` (NONE when its block does not exist).
    #[inline]
    pub(super) fn cell_id(&self, key: &[i64; 3]) -> u32 {
        let b = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        match self.blocks.get(&b) {
            Some(&bi) => bi * BS + local(key),
            None => NONE,
        }
    }

    /// The id of cell `key`, creating its block (which invalidates the cache) if needed.
    pub(super) fn cell_id_or_create(&mut self, key: &[i64; 3]) -> u32 {
        let b = [key[0] >> BB, key[1] >> BB, key[2] >> BB];
        let bi = match self.blocks.get(&b) {
            Some(&bi) => bi,
            None => {
                let bi = self.bkeys.len() as u32;
                self.blocks.insert(b, bi);
                self.bkeys.push(b);
                self.heads.extend_from_slice(&[NONE; BS as usize]);
                self.cell_max.extend_from_slice(&[0.0; BS as usize]);
                self.cache_key = None;
                bi
            }
        };
        bi * BS + local(key)
    }

    /// Ids of the 27 cells around `key` (row-major over dx, dy, dz), NONE where absent;
    /// the block of each is found once (≤ 2 blocks per axis, so ≤ 8 lookups).
    pub(super) fn cells_around(&self, key: &[i64; 3]) -> [u32; 27] {
        let mut sel = [[0usize; 3]; 3];
        let mut loc = [[0u32; 3]; 3];
        let mut base = [0i64; 3];
        for a in 0..3 {
            base[a] = (key[a] - 1) >> BB;
            for d in 0..3 {
                let k = key[a] + d as i64 - 1;
                sel[a][d] = ((k >> BB) - base[a]) as usize;
                loc[a][d] = (k & BM) as u32;
            }
        }
        let mut bi = [[[NONE; 2]; 2]; 2];
        for x in 0..=sel[0][2] {
            for y in 0..=sel[1][2] {
                for z in 0..=sel[2][2] {
                    let b = [base[0] + x as i64, base[1] + y as i64, base[2] + z as i64];
                    bi[x][y][z] = self.blocks.get(&b).copied().unwrap_or(NONE);
                }
            }
        }
        let mut cells = [NONE; 27];
        let mut j = 0;
        for dx in 0..3 {
            for dy in 0..3 {
                for dz in 0..3 {
                    let b = bi[sel[0][dx]][sel[1][dy]][sel[2][dz]];
                    if b != NONE {
                        cells[j] = b * BS + (loc[0][dx] | loc[1][dy] << BB | loc[2][dz] << (2 * BB));
                    }
                    j += 1;
                }
            }
        }
        cells
    }

    /// Squared distances from `x` (in cell `key`) to the boxes of the 27 cells around it,
    /// in the order of `cells_around`.
    pub(super) fn box_dists(&self, x: &[f64; 3], key: &[i64; 3]) -> [f64; 27] {
        let f = self.faces(x, key);
        let mut out = [0.0; 27];
        let mut j = 0;
        for dx in 0..3 {
            let ax = [f[0][0], 0.0, f[0][1]][dx];
            for dy in 0..3 {
                let ay = [f[1][0], 0.0, f[1][1]][dy];
                for dz in 0..3 {
                    let az = [f[2][0], 0.0, f[2][1]][dz];
                    out[j] = ax * ax + ay * ay + az * az;
                    j += 1;
                }
            }
        }
        out
    }

    /// Fills the 27-cell cache around `key`.
    pub(super) fn fill_cache(&mut self, key: [i64; 3]) {
        self.cache = self.cells_around(&key);
        self.cache_key = Some(key);
    }

    /// Heads of the cells among the 27 around `key` whose box is within `r` (≤ c) of `x`.
    pub(super) fn near_heads(
        &self,
        x: &[f64; 3],
        key: &[i64; 3],
        r: f64,
        cells: &[u32; 27],
        out: &mut [u32; 27],
    ) -> usize {
        let md = self.box_dists(x, key);
        let r2 = r * r * SLACK;
        let mut n = 0;
        for j in 0..27 {
            let ci = cells[j];
            if ci != NONE && md[j] <= r2 {
                let h = self.heads[ci as usize];
                if h != NONE {
                    out[n] = h;
                    n += 1;
                }
            }
        }
        n
    }
}

/// Squared distance from `x` to the cube of `side` whose lowest corner is `k`·side.
#[inline]
pub(super) fn cube_d2(x: &[f64; 3], k: &[i64; 3], side: f64) -> f64 {
    let mut s = 0.0;
    for a in 0..3 {
        let lo = k[a] as f64 * side;
        let d = (lo - x[a]).max(x[a] - lo - side).max(0.0);
        s += d * d;
    }
    s
}

/// The key of cell `l` of block `b`.
#[inline]
pub(super) fn block_cell(b: &[i64; 3], l: u32) -> [i64; 3] {
    let (bs, m) = (1i64 << BB, BM as u32);
    [
        b[0] * bs + (l & m) as i64,
        b[1] * bs + (l >> BB & m) as i64,
        b[2] * bs + (l >> (2 * BB)) as i64,
    ]
}

/// Index of a cell within its 4 × 4 × 4 block.
#[inline]
pub(super) fn local(key: &[i64; 3]) -> u32 {
    ((key[0] & BM) | (key[1] & BM) << BB | (key[2] & BM) << (2 * BB)) as u32
}

/// Block side = 2^BB cells; BS cells per block.
pub(super) const BB: u32 = 2;

pub(super) const BM: i64 = (1 << BB) - 1;

pub(super) const BS: u32 = 1 << (3 * BB);
