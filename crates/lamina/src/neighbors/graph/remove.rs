//! Removing nodes from the proximity graph: the node cleared, the lists that held it rebuilt
//! from the points within the ball radius.

use super::*;

impl ProximityGraph {
    /// Removes one node (Alg. 4.11): unlinks it and rebuilds every list that held it.
    /// Returns false if it was already removed or never indexed.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range.
    pub fn remove(&mut self, node: u32) -> Result<bool> {
        self.check_node(node)?;
        if self.is_dead(node) {
            return Ok(false);
        }
        self.mark_removed(node);
        if self.c == 0.0 {
            return Ok(true);
        }
        let x = self.pts[node as usize];
        let mut affected = vec![];
        let key = self.key(&x);
        let cells = self.cells_around(&key);
        let mut heads = [NONE; 27];
        let n = self.near_heads(&x, &key, self.c, &cells, &mut heads);
        for &h in &heads[..n] {
            let mut q = h;
            while q != NONE {
                if self.neighbors(q).contains(&node) {
                    affected.push(q);
                }
                q = self.next[q as usize];
            }
        }
        for q in affected {
            let l = self.ball_list(q);
            self.write_list(q, &l);
        }
        Ok(true)
    }

    /// Removes many nodes at once (what a filter drops); ids already removed or out of
    /// range are errors only when out of range. Returns how many were removed.
    ///
    /// # Errors
    /// `Error::Invalid` for a node id out of range (nothing is removed then).
    pub fn remove_many(&mut self, nodes: &[u32]) -> Result<usize> {
        if let Some(&bad) = nodes.iter().find(|&&q| q as usize >= self.pts.len()) {
            self.check_node(bad)?;
        }
        let mut n = 0;
        for &q in nodes {
            if !self.is_dead(q) {
                self.mark_removed(q);
                n += 1;
            }
        }
        if self.c == 0.0 || n == 0 {
            return Ok(n);
        }
        let v = self.p.v;
        let fix: Vec<(u32, Vec<u32>)> = (0..self.pts.len() as u32)
            .into_par_iter()
            .filter(|&q| {
                !self.is_dead(q)
                    && self.nbr[q as usize * v..q as usize * v + v]
                        .iter()
                        .any(|&a| a != NONE && self.is_dead(a))
            })
            .map(|q| (q, self.ball_list(q)))
            .collect();
        for (q, l) in fix {
            self.write_list(q, &l);
        }
        Ok(n)
    }

    pub(super) fn mark_removed(&mut self, node: u32) {
        let i = node as usize;
        self.dead[i / 64] |= 1 << (i % 64);
        self.live -= 1;
        let v = self.p.v;
        self.nbr[i * v..i * v + v].fill(NONE);
        if self.c == 0.0 {
            return;
        }
        let key = self.key(&self.pts[i]);
        let ci = self.cell_id(&key);
        if ci != NONE {
            let mut prev = NONE;
            let mut q = self.heads[ci as usize];
            while q != NONE && q != node {
                prev = q;
                q = self.next[q as usize];
            }
            if q == node {
                let nx = self.next[i];
                if prev == NONE {
                    self.heads[ci as usize] = nx;
                } else {
                    self.next[prev as usize] = nx;
                }
                self.next[i] = NONE;
            }
        }
    }

    /// The v nearest live nodes within c of node q (q excluded), nearest first.
    pub(super) fn ball_list(&self, q: u32) -> Vec<u32> {
        let x = self.pts[q as usize];
        let key = self.key(&x);
        let cells = self.cells_around(&key);
        let mut heads = [NONE; 27];
        let n = self.near_heads(&x, &key, self.c, &cells, &mut heads);
        let mut top = TopK::default();
        top.reset(self.p.v);
        let c2 = self.c * self.c;
        for &h in &heads[..n] {
            let mut a = h;
            while a != NONE {
                let d2 = dist_squared(&x, &self.pts[a as usize]);
                if a != q && d2 <= c2 {
                    top.offer(d2, a);
                }
                a = self.next[a as usize];
            }
        }
        top.items().iter().map(|&(_, a)| a).collect()
    }

    pub(super) fn write_list(&mut self, q: u32, l: &[u32]) {
        let v = self.p.v;
        let s = &mut self.nbr[q as usize * v..q as usize * v + v];
        s.fill(NONE);
        s[..l.len()].copy_from_slice(l);
        let x = self.pts[q as usize];
        let kq = if l.len() == v {
            dist_squared(&x, &self.pts[l[v - 1] as usize])
        } else {
            self.c * self.c
        };
        self.kth[q as usize] = up(kq);
        let ci = self.cell_id(&self.key(&x));
        if ci != NONE {
            self.cell_max[ci as usize] = self.cell_max[ci as usize].max(up(kq));
        }
    }
}
