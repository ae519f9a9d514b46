//! PCL `EuclideanClusterExtraction` (thesis Alg. 3.1): region growing where two points
//! are connected when within `tolerance`; clusters outside [min_size, max_size] are
//! dropped, the rest returned largest first (ties: lowest first index), each ascending.

use crate::error::{Error, Result};
use crate::neighbors::NeighborSearch;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterParams {
    /// Connection distance (PCL `setClusterTolerance`), metres.
    pub tolerance: f64,
    pub min_size: usize,
    pub max_size: usize,
}

impl Default for ClusterParams {
    fn default() -> Self {
        ClusterParams {
            tolerance: 0.01,
            min_size: 50,
            max_size: usize::MAX,
        }
    }
}

/// Clusters of the finite points among `cand`; `search` must be built over exactly the
/// points `points[cand]` in that order (its indices are positions in `cand`).
pub fn euclidean_clusters(
    points: &[[f64; 3]],
    cand: &[usize],
    search: &dyn NeighborSearch,
    p: &ClusterParams,
) -> Result<Vec<Vec<usize>>> {
    if !(p.tolerance > 0.0 && p.tolerance.is_finite()) {
        return Err(Error::invalid(format!("cluster tolerance {} must be > 0", p.tolerance)));
    }
    if p.min_size > p.max_size {
        return Err(Error::invalid(format!(
            "cluster sizes [{}, {}] are not an interval",
            p.min_size, p.max_size
        )));
    }
    if search.len() != cand.len() {
        return Err(Error::invalid(
            "cluster search structure does not match the candidate points",
        ));
    }
    let mut seen = vec![false; cand.len()];
    let mut clusters = vec![];
    let mut queue = vec![];
    let mut buf = vec![];
    for s in 0..cand.len() {
        if seen[s] || !crate::filter::finite(&points[cand[s]]) {
            continue;
        }
        queue.clear();
        queue.push(s);
        seen[s] = true;
        let mut head = 0;
        while head < queue.len() {
            let q = points[cand[queue[head]]];
            head += 1;
            search.within_unsorted(&q, p.tolerance, &mut buf);
            for nb in &buf {
                let j = nb.index as usize;
                if !seen[j] {
                    seen[j] = true;
                    queue.push(j);
                }
            }
        }
        if queue.len() >= p.min_size && queue.len() <= p.max_size {
            let mut c: Vec<usize> = queue.iter().map(|&j| cand[j]).collect();
            c.sort_unstable();
            clusters.push(c);
        }
    }
    clusters.sort_by(|a: &Vec<usize>, b: &Vec<usize>| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    Ok(clusters)
}
