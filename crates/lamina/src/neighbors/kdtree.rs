//! A kd-tree over a cloud (kiddo's immutable tree, f64, 32 points per bucket).

use super::{Neighbor, NeighborSearch};
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use std::num::NonZero;

/// kd-tree over the finite points of a cloud; indices refer to the original cloud.
pub struct KdTree {
    tree: ImmutableKdTree<f64, u32, 3, 32>,
    /// Original index of each indexed point (only finite points are indexed).
    ids: Option<Vec<u32>>,
    n: usize,
    indexed: usize,
}

impl KdTree {
    /// Builds the tree (O(n log n)); non-finite points are left out.
    pub fn build(points: &[[f64; 3]]) -> KdTree {
        let finite = points.iter().all(|p| p.iter().all(|v| v.is_finite()));
        if finite {
            return KdTree {
                tree: ImmutableKdTree::new_from_slice(points),
                ids: None,
                n: points.len(),
                indexed: points.len(),
            };
        }
        let ids: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| points[i as usize].iter().all(|v| v.is_finite()))
            .collect();
        let sub: Vec<[f64; 3]> = ids.iter().map(|&i| points[i as usize]).collect();
        KdTree {
            tree: ImmutableKdTree::new_from_slice(&sub),
            indexed: sub.len(),
            ids: Some(ids),
            n: points.len(),
        }
    }

    #[inline]
    fn map(&self, i: u32) -> u32 {
        match &self.ids {
            None => i,
            Some(ids) => ids[i as usize],
        }
    }
}

impl NeighborSearch for KdTree {
    fn len(&self) -> usize {
        self.n
    }

    fn knn(&self, query: &[f64; 3], k: usize, out: &mut Vec<Neighbor>) {
        out.clear();
        let k = k.min(self.indexed);
        let Some(k) = NonZero::new(k) else { return };
        for nb in self.tree.nearest_n::<SquaredEuclidean>(query, k) {
            out.push(Neighbor {
                index: self.map(nb.item),
                dist_squared: nb.distance,
            });
        }
    }

    fn within_unsorted(&self, query: &[f64; 3], r: f64, out: &mut Vec<Neighbor>) {
        out.clear();
        if self.indexed == 0 || !(r >= 0.0) {
            return;
        }
        for nb in self.tree.within_unsorted::<SquaredEuclidean>(query, r * r) {
            out.push(Neighbor {
                index: self.map(nb.item),
                dist_squared: nb.distance,
            });
        }
    }
}
