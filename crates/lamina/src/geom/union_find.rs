//! Disjoint sets over `0..n` (union–find with path halving).

/// Disjoint sets of the indices `0..len()`. Which element names a set is part of the
/// contract, as callers number their results by it: [`UnionFind::union`] keeps the
/// first argument's root, [`UnionFind::union_min`] the smaller root.
#[derive(Debug, Clone, Default)]
pub struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.parent.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Adds singletons up to `n` elements (no-op if there are already as many).
    pub fn grow(&mut self, n: usize) {
        let from = self.parent.len() as u32;
        self.parent.extend(from..n as u32);
    }

    /// The root of `x`'s set (halving the path on the way: every step at most doubles
    /// as one, so a find is O(log n) amortised and always terminates).
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let g = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = g;
            x = g;
        }
        x
    }

    /// Joins the sets of `a` and `b`; `a`'s root stays the root. Whether they were apart.
    pub fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        self.parent[rb as usize] = ra;
        true
    }

    /// Joins the sets of `a` and `b` under the smaller root (a set is then named by its
    /// smallest element). Whether they were apart.
    pub fn union_min(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.parent[hi as usize] = lo;
        true
    }

    /// Every element's root.
    pub fn roots(&mut self) -> Vec<u32> {
        (0..self.parent.len() as u32).map(|x| self.find(x)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::UnionFind;

    #[test]
    fn roots_follow_the_rule_asked_for() {
        let mut u = UnionFind::new(6);
        assert!(u.union(3, 1) && u.union(3, 5) && !u.union(1, 5));
        assert_eq!(u.find(5), 3);
        let mut m = UnionFind::new(6);
        assert!(m.union_min(3, 1) && m.union_min(5, 3));
        assert_eq!(m.roots(), vec![0, 1, 2, 1, 4, 1]);
        m.grow(8);
        assert_eq!((m.len(), m.find(7)), (8, 7));
        // a long chain: finds stay correct and halve the path
        let mut c = UnionFind::new(1000);
        for i in (1..1000).rev() {
            c.union(i - 1, i);
        }
        assert!(c.roots().iter().all(|&r| r == 0));
    }
}
