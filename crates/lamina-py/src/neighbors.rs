//! Bindings of the proximity graphs (`lamina::neighbors`): node ids are int64, missing
//! neighbours are −1 / inf, distances are metres.

use crate::convert::{flat1, matrix_to_py, rows, vec_to_py};
use crate::errors::{invalid, run, to_py, with_threads};
use crate::types::PyCloud;
use lamina::geom::Cloud;
use lamina::neighbors::{
    GraphParams, IncrementalNeighbors, Neighbor, ProximityGraph as Graph, ThesisGraph as Thesis, ThesisParams,
};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

type Pair<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);
type Mat<'py> = (Bound<'py, PyArray2<i64>>, Bound<'py, PyArray2<f64>>);

fn node_id(node: i64, len: usize) -> PyResult<u32> {
    if node >= 0 && (node as usize) < len {
        Ok(node as u32)
    } else {
        Err(invalid(format!("node {node} is not in the graph ({len} nodes)")))
    }
}

fn pair(py: Python<'_>, nb: Vec<Neighbor>) -> Pair<'_> {
    let i = nb.iter().map(|n| n.index as i64).collect();
    let d = nb.iter().map(|n| n.dist_squared.sqrt()).collect();
    (vec_to_py(py, i), vec_to_py(py, d))
}

fn mat(py: Python<'_>, (i, d): (Vec<u32>, Vec<f64>), n: usize, k: usize) -> PyResult<Mat<'_>> {
    let i = i
        .into_iter()
        .map(|x| if x == u32::MAX { -1 } else { x as i64 })
        .collect();
    Ok((matrix_to_py(py, i, n, k)?, matrix_to_py(py, d, n, k)?))
}

fn point3(xyz: &[f64]) -> PyResult<[f64; 3]> {
    <[f64; 3]>::try_from(xyz).map_err(|_| invalid(format!("a point has 3 coordinates, not {}", xyz.len())))
}

// What both graphs answer alike, through `IncrementalNeighbors`.

fn insert_into<G: IncrementalNeighbors + Send>(
    py: Python<'_>,
    g: &mut G,
    points: &PyReadonlyArray2<'_, f64>,
    viewpoint: Option<[f64; 3]>,
) -> PyResult<i64> {
    let p = rows::<3>(points, "points")?.into_owned();
    Ok(run(py, || g.insert_scan(&p, viewpoint))? as i64)
}

fn knn_of<'py, G: IncrementalNeighbors>(py: Python<'py>, g: &G, node: i64, k: usize) -> PyResult<Pair<'py>> {
    let n = node_id(node, g.nodes())?;
    let mut out = vec![];
    g.knn_node(n, k, &mut out).map_err(to_py)?;
    Ok(pair(py, out))
}

fn knn_every<'py, G: IncrementalNeighbors + Sync>(
    py: Python<'py>,
    g: &G,
    k: usize,
    threads: usize,
) -> PyResult<Mat<'py>> {
    let r = run(py, || with_threads(threads, || Ok(g.knn_every(k))))?;
    mat(py, r, g.nodes(), k)
}

fn remove_from<G: IncrementalNeighbors>(g: &mut G, node: i64) -> PyResult<bool> {
    let n = node_id(node, g.nodes())?;
    g.remove_node(n).map_err(to_py)
}

/// lamina's proximity graph: every node keeps its v nearest neighbours, exact, while
/// scans are inserted and points removed (docs/neighbors.md).
#[pyclass(module = "lamina._lamina")]
pub struct ProximityGraph {
    g: Graph,
}

#[pymethods]
impl ProximityGraph {
    #[new]
    #[pyo3(signature = (v=10, cell=None, cell_factor=1.5, warmup_points=2048))]
    fn new(v: usize, cell: Option<f64>, cell_factor: f64, warmup_points: usize) -> PyResult<Self> {
        let g = Graph::new(GraphParams {
            v,
            cell,
            cell_factor,
            warmup_points,
        })
        .map_err(to_py)?;
        Ok(ProximityGraph { g })
    }

    /// Graph over a whole cloud, scan by scan when the cloud knows its scans.
    #[staticmethod]
    #[pyo3(signature = (cloud, v=10, cell=None, cell_factor=1.5, warmup_points=2048))]
    fn from_cloud(
        py: Python<'_>,
        cloud: &Bound<'_, PyCloud>,
        v: usize,
        cell: Option<f64>,
        cell_factor: f64,
        warmup_points: usize,
    ) -> PyResult<Self> {
        let c = cloud.get().to_core(py)?;
        let cloud = Cloud {
            points: c.points,
            viewpoints: c.viewpoints,
            scan: c.scan,
            ..Default::default()
        };
        let prm = GraphParams {
            v,
            cell,
            cell_factor,
            warmup_points,
        };
        let g = run(py, || {
            cloud.validate()?;
            Graph::from_cloud(&cloud, prm)
        })?;
        Ok(ProximityGraph { g })
    }

    /// Appends one scan (n × 3, ray order); returns its first node id.
    #[pyo3(signature = (points, viewpoint=None))]
    fn insert_scan(
        &mut self,
        py: Python<'_>,
        points: PyReadonlyArray2<'_, f64>,
        viewpoint: Option<Vec<f64>>,
    ) -> PyResult<i64> {
        let vp = viewpoint.map(|v| point3(&v)).transpose()?;
        insert_into(py, &mut self.g, &points, vp)
    }

    /// Chooses the cell (if still open) and links every pending point.
    fn flush(&mut self, py: Python<'_>) -> PyResult<()> {
        let g = &mut self.g;
        run(py, || {
            g.flush();
            Ok(())
        })
    }

    /// The k nearest other nodes of `node` → (ids, distances), nearest first.
    fn knn<'py>(&self, py: Python<'py>, node: i64, k: usize) -> PyResult<Pair<'py>> {
        knn_of(py, &self.g, node, k)
    }

    /// The k nearest nodes to any point (a node there included).
    fn knn_point<'py>(&self, py: Python<'py>, xyz: Vec<f64>, k: usize) -> PyResult<Pair<'py>> {
        let x = point3(&xyz)?;
        let mut out = vec![];
        self.g.knn_point(&x, k, &mut out);
        Ok(pair(py, out))
    }

    /// Every other node within `r` of `node`, nearest first.
    fn radius<'py>(&self, py: Python<'py>, node: i64, r: f64) -> PyResult<Pair<'py>> {
        let n = node_id(node, self.g.len())?;
        let mut out = vec![];
        self.g.radius(n, r, &mut out).map_err(to_py)?;
        Ok(pair(py, out))
    }

    /// k nearest other nodes of every node → (n × k ids, n × k distances).
    #[pyo3(signature = (k, threads=0))]
    fn knn_all<'py>(&self, py: Python<'py>, k: usize, threads: usize) -> PyResult<Mat<'py>> {
        knn_every(py, &self.g, k, threads)
    }

    /// The node's out-edges (its v nearest within the ball radius), nearest first.
    fn neighbors<'py>(&self, py: Python<'py>, node: i64) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let n = node_id(node, self.g.len())?;
        Ok(vec_to_py(py, self.g.neighbors(n).iter().map(|&q| q as i64).collect()))
    }

    /// Removes a node (Alg. 4.11); False if it was already gone.
    fn remove(&mut self, node: i64) -> PyResult<bool> {
        remove_from(&mut self.g, node)
    }

    /// Removes many nodes; returns how many were live.
    fn remove_many(&mut self, py: Python<'_>, nodes: PyReadonlyArray1<'_, i64>) -> PyResult<usize> {
        let len = self.g.len();
        let ids = flat1(&nodes)
            .iter()
            .map(|&q| node_id(q, len))
            .collect::<PyResult<Vec<u32>>>()?;
        let g = &mut self.g;
        run(py, || g.remove_many(&ids))
    }

    fn __len__(&self) -> usize {
        self.g.len()
    }

    /// Nodes indexed (finite, not removed).
    #[getter]
    fn live(&self) -> usize {
        self.g.live()
    }

    #[getter]
    fn v(&self) -> usize {
        self.g.v()
    }

    /// Ball radius / grid cell (metres), once chosen.
    #[getter]
    fn cell(&self) -> Option<f64> {
        self.g.cell()
    }

    #[getter]
    fn scans(&self) -> usize {
        self.g.scans()
    }

    fn memory_bytes(&self) -> usize {
        self.g.memory_bytes()
    }
}

/// The thesis's proximity graph as written (Alg. 4.8–4.11): approximate.
#[pyclass(module = "lamina._lamina")]
pub struct ThesisGraph {
    g: Thesis,
}

#[pymethods]
impl ThesisGraph {
    #[new]
    #[pyo3(signature = (v=10, m=30, d=0.02, w_s=5, w_p=5))]
    fn new(v: usize, m: usize, d: f64, w_s: usize, w_p: usize) -> PyResult<Self> {
        let g = Thesis::new(ThesisParams { v, m, d, w_s, w_p }).map_err(to_py)?;
        Ok(ThesisGraph { g })
    }

    /// Appends one scan (Alg. 4.8); returns its first node id.
    fn insert_scan(&mut self, py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<i64> {
        insert_into(py, &mut self.g, &points, None)
    }

    /// Alg. 4.10 → (ids, distances).
    fn knn<'py>(&self, py: Python<'py>, node: i64, k: usize) -> PyResult<Pair<'py>> {
        knn_of(py, &self.g, node, k)
    }

    #[pyo3(signature = (k, threads=0))]
    fn knn_all<'py>(&self, py: Python<'py>, k: usize, threads: usize) -> PyResult<Mat<'py>> {
        knn_every(py, &self.g, k, threads)
    }

    /// Alg. 4.11; False if already gone.
    fn remove(&mut self, node: i64) -> PyResult<bool> {
        remove_from(&mut self.g, node)
    }

    fn __len__(&self) -> usize {
        self.g.len()
    }

    /// Insertions that needed the whole-cloud seed search.
    #[getter]
    fn global_searches(&self) -> usize {
        self.g.global_searches
    }

    fn memory_bytes(&self) -> usize {
        self.g.memory_bytes()
    }
}

/// lamina's kd-tree (exact), built once and queried many times.
#[pyclass(module = "lamina._lamina")]
pub struct KdTree {
    t: lamina::neighbors::KdTree,
    n: usize,
}

#[pymethods]
impl KdTree {
    #[new]
    fn new(py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        let p = rows::<3>(&points, "points")?.into_owned();
        let n = p.len();
        let t = run(py, || Ok(lamina::neighbors::KdTree::build(&p)))?;
        Ok(KdTree { t, n })
    }

    /// k nearest indexed points of each query (a query at an indexed point finds it
    /// first) → (m × k ids, m × k distances), padded with −1 / inf.
    #[pyo3(signature = (queries, k, threads=0))]
    fn knn<'py>(
        &self,
        py: Python<'py>,
        queries: PyReadonlyArray2<'py, f64>,
        k: usize,
        threads: usize,
    ) -> PyResult<Mat<'py>> {
        let q = rows::<3>(&queries, "queries")?.into_owned();
        let t = &self.t;
        let (i, d) = run(py, || {
            with_threads(threads, || Ok(lamina::neighbors::knn_all(t, &q, k)))
        })?;
        let d = d.into_iter().map(f64::sqrt).collect();
        mat(py, (i, d), q.len(), k)
    }

    fn __len__(&self) -> usize {
        self.n
    }
}

/// `[start, end)` of each run of equal scan ids, in cloud order (`lamina::geom::scan_runs`).
#[pyfunction]
fn scan_runs(scan: PyReadonlyArray1<'_, u32>) -> Vec<(usize, usize)> {
    lamina::geom::scan_runs(&flat1(&scan))
}

/// kiddo 5's ImmutableKdTree, built and queried for every point (k nearest other points)
/// on one thread, for the benchmarks only → (build s, query s, ids, distances).
#[cfg(feature = "bench")]
#[pyfunction]
fn kiddo_knn<'py>(py: Python<'py>, points: PyReadonlyArray2<'py, f64>, k: usize) -> PyResult<(f64, f64, Mat<'py>)> {
    use kiddo::immutable::float::kdtree::ImmutableKdTree;
    use kiddo::SquaredEuclidean;
    use std::num::NonZero;
    let p = rows::<3>(&points, "points")?.into_owned();
    let n = p.len();
    let kk = NonZero::new(k + 1).ok_or_else(|| invalid("k must be ≥ 1"))?;
    let (tb, tq, ids, d) = run(py, || {
        let t0 = std::time::Instant::now();
        let tree: ImmutableKdTree<f64, u32, 3, 32> = ImmutableKdTree::new_from_slice(&p);
        let tb = t0.elapsed().as_secs_f64();
        let mut ids = vec![u32::MAX; n * k];
        let mut d = vec![f64::INFINITY; n * k];
        let t1 = std::time::Instant::now();
        for (i, x) in p.iter().enumerate() {
            let r = tree.nearest_n::<SquaredEuclidean>(x, kk);
            let mut j = 0;
            for nb in r {
                if nb.item as usize != i && j < k {
                    ids[i * k + j] = nb.item;
                    d[i * k + j] = nb.distance.sqrt();
                    j += 1;
                }
            }
        }
        let tq = t1.elapsed().as_secs_f64();
        Ok((tb, tq, ids, d))
    })?;
    Ok((tb, tq, mat(py, (ids, d), n, k)?))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scan_runs, m)?)?;
    m.add_class::<ProximityGraph>()?;
    m.add_class::<ThesisGraph>()?;
    m.add_class::<KdTree>()?;
    #[cfg(feature = "bench")]
    m.add_function(wrap_pyfunction!(kiddo_knn, m)?)?;
    Ok(())
}
