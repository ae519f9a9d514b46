//! Bindings of `lamina::neighbors`, `lamina::filter` and `lamina::segment`: numpy in,
//! numpy out; index results are int64 arrays into the input.

use crate::convert::{flat1, opt_rows3, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run, to_py, with_threads};
use crate::types::{clouds, list, record, PyCloud};
use lamina::filter as f;
use lamina::geom::Cloud;
use lamina::neighbors::{knn_all, KdTree, NeighborSearch};
use lamina::segment as s;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

type Idx<'py> = Bound<'py, PyArray1<i64>>;

fn idx_out(py: Python<'_>, v: Vec<usize>) -> Idx<'_> {
    vec_to_py(py, v.into_iter().map(|i| i as i64).collect())
}

fn idx_in(points: usize, idx: Option<PyReadonlyArray1<'_, i64>>) -> PyResult<Vec<usize>> {
    match idx {
        None => Ok((0..points).collect()),
        Some(a) => flat1(&a)
            .iter()
            .map(|&i| {
                if i >= 0 && (i as usize) < points {
                    Ok(i as usize)
                } else {
                    Err(invalid(format!("index {i} outside the {points} points")))
                }
            })
            .collect(),
    }
}

fn pts(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
    Ok(rows::<3>(a, "points")?.into_owned())
}

/// k nearest neighbours of every point among `points` (kd-tree) → (indices n × k int64, distances n × k).
#[pyfunction]
#[pyo3(signature = (points, k, queries=None, threads=0))]
fn knn<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    k: usize,
    queries: Option<PyReadonlyArray2<'py, f64>>,
    threads: usize,
) -> PyResult<(Bound<'py, PyArray2<i64>>, Bound<'py, PyArray2<f64>>)> {
    let p = pts(&points)?;
    let q = match queries {
        Some(q) => rows::<3>(&q, "queries")?.into_owned(),
        None => p.clone(),
    };
    if k == 0 || k > p.len() {
        return Err(invalid(format!(
            "k = {k} must be in 1…{} (the number of points)",
            p.len()
        )));
    }
    let (i, d) = run(py, || {
        with_threads(threads, || {
            let kd = KdTree::build(&p);
            Ok(knn_all(&kd, &q, k))
        })
    })?;
    let n = q.len();
    let i: Vec<i64> = i
        .into_iter()
        .map(|x| if x == u32::MAX { -1 } else { x as i64 })
        .collect();
    let d: Vec<f64> = d.into_iter().map(f64::sqrt).collect();
    Ok((
        crate::convert::matrix_to_py(py, i, n, k)?,
        crate::convert::matrix_to_py(py, d, n, k)?,
    ))
}

#[pyfunction]
#[pyo3(signature = (points, axis="z", min=f64::MIN, max=f64::MAX, negative=false))]
fn pass_through<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    axis: &str,
    min: f64,
    max: f64,
    negative: bool,
) -> PyResult<Idx<'py>> {
    let p = pts(&points)?;
    let prm = f::PassThroughParams {
        axis: f::Axis::parse(axis).map_err(to_py)?,
        min,
        max,
        negative,
    };
    Ok(idx_out(py, run(py, || f::pass_through(&p, &prm))?))
}

#[pyfunction]
#[pyo3(signature = (points, min, max, negative=false))]
fn crop_box<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    min: [f64; 3],
    max: [f64; 3],
    negative: bool,
) -> PyResult<Idx<'py>> {
    let p = pts(&points)?;
    Ok(idx_out(
        py,
        run(py, || f::crop_box(&p, &f::CropBoxParams { min, max, negative }))?,
    ))
}

/// PCL StatisticalOutlierRemoval → (kept indices, mean kNN distance per point, threshold).
#[pyfunction]
#[pyo3(signature = (points, mean_k=50, stddev_mul=1.0, negative=false, threads=0))]
fn statistical_outlier<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    mean_k: usize,
    stddev_mul: f64,
    negative: bool,
    threads: usize,
) -> PyResult<(Idx<'py>, Bound<'py, PyArray1<f64>>, f64)> {
    let p = pts(&points)?;
    let prm = f::SorParams {
        mean_k,
        stddev_mul,
        negative,
    };
    let r = run(py, || {
        with_threads(threads, || f::statistical_outlier(&p, &KdTree::build(&p), &prm))
    })?;
    Ok((idx_out(py, r.kept), vec_to_py(py, r.mean_distances), r.threshold))
}

#[pyfunction]
#[pyo3(signature = (points, radius, min_neighbors, negative=false, threads=0))]
fn radius_outlier<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    radius: f64,
    min_neighbors: usize,
    negative: bool,
    threads: usize,
) -> PyResult<Idx<'py>> {
    let p = pts(&points)?;
    let prm = f::RadiusOutlierParams {
        radius,
        min_neighbors,
        negative,
    };
    Ok(idx_out(
        py,
        run(py, || {
            with_threads(threads, || f::radius_outlier(&p, &KdTree::build(&p), &prm))
        })?,
    ))
}

/// PCL VoxelGrid → the voxelised cloud (normals and viewpoints averaged when the cloud
/// has them; scan and ray dropped).
#[pyfunction]
#[pyo3(signature = (cloud, leaf, mode="centroid", min_points_per_voxel=0, filter_axis=None, filter_limits=None, filter_negative=false))]
#[allow(clippy::too_many_arguments)]
fn voxel_grid<'py>(
    py: Python<'py>,
    cloud: &Bound<'py, PyCloud>,
    leaf: Vec<f64>,
    mode: &str,
    min_points_per_voxel: usize,
    filter_axis: Option<&str>,
    filter_limits: Option<(f64, f64)>,
    filter_negative: bool,
) -> PyResult<Py<PyCloud>> {
    let leaf = match leaf.as_slice() {
        [l] => [*l; 3],
        [a, b, c] => [*a, *b, *c],
        _ => return Err(invalid("leaf must be one number or three")),
    };
    let mode = match mode {
        "centroid" => f::VoxelMode::Centroid,
        "center" => f::VoxelMode::Center,
        o => return Err(invalid(format!("mode '{o}' is not centroid or center"))),
    };
    let filter = match (filter_axis, filter_limits) {
        (Some(a), Some((lo, hi))) => Some((f::Axis::parse(a).map_err(to_py)?, lo, hi, filter_negative)),
        (None, None) => None,
        _ => return Err(invalid("give both filter_axis and filter_limits, or neither")),
    };
    let cloud = cloud.get().to_core(py)?;
    let prm = f::VoxelGridParams {
        leaf,
        mode,
        min_points_per_voxel,
        filter,
    };
    let out = run(py, || {
        cloud.validate()?;
        f::voxel_grid(&cloud, &prm)
    })?;
    PyCloud::from_core(py, out)
}

/// Normals by PCA → (normals n × 3 toward the viewpoint(s), curvature n).
#[pyfunction]
#[pyo3(signature = (points, k=None, radius=None, viewpoints=None, viewpoint=[0.0, 0.0, 0.0], threads=0))]
#[allow(clippy::too_many_arguments)]
fn estimate_normals<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    k: Option<usize>,
    radius: Option<f64>,
    viewpoints: Option<PyReadonlyArray2<'py, f64>>,
    viewpoint: [f64; 3],
    threads: usize,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
    let p = pts(&points)?;
    let prm = match (k, radius) {
        (Some(k), None) => f::NormalParams::K(k),
        (None, Some(r)) => f::NormalParams::Radius(r),
        (None, None) => f::NormalParams::default(),
        _ => return Err(invalid("give k or radius, not both")),
    };
    let vps = opt_rows3(viewpoints, "viewpoints")?;
    let r = run(py, || {
        with_threads(threads, || {
            f::estimate_normals(&p, &KdTree::build(&p), &prm, vps.as_deref(), viewpoint)
        })
    })?;
    Ok((rows_to_py(py, r.normals)?, vec_to_py(py, r.curvature)))
}

/// PCL MovingLeastSquares → (points, normals, curvature, source index per output point).
#[pyfunction]
#[pyo3(signature = (points, search_radius, polynomial_order=2, upsampling="none", upsampling_radius=0.0, upsampling_step=0.0, threads=0))]
#[allow(clippy::too_many_arguments)]
fn moving_least_squares<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    search_radius: f64,
    polynomial_order: usize,
    upsampling: &str,
    upsampling_radius: f64,
    upsampling_step: f64,
    threads: usize,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Idx<'py>,
)> {
    let p = pts(&points)?;
    let up = match upsampling {
        "none" => f::Upsampling::None,
        "sample_local_plane" => f::Upsampling::SampleLocalPlane {
            radius: upsampling_radius,
            step: upsampling_step,
        },
        o => return Err(invalid(format!("upsampling '{o}' is not none or sample_local_plane"))),
    };
    let prm = f::MlsParams {
        search_radius,
        polynomial_order,
        upsampling: up,
    };
    let r = run(py, || {
        with_threads(threads, || f::moving_least_squares(&p, &KdTree::build(&p), &prm))
    })?;
    let src = r.source.iter().map(|&i| i as usize).collect();
    Ok((
        rows_to_py(py, r.points)?,
        rows_to_py(py, r.normals)?,
        vec_to_py(py, r.curvature),
        idx_out(py, src),
    ))
}

/// RANSAC plane → (coefficients [a, b, c, d] with unit normal, inlier indices), or None.
#[pyfunction]
#[pyo3(signature = (points, threshold, iterations=1000, probability=0.99, optimize=true, axis=None, eps_angle=0.0, seed=0, indices=None, threads=0))]
#[allow(clippy::too_many_arguments)]
fn ransac_plane<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    threshold: f64,
    iterations: usize,
    probability: f64,
    optimize: bool,
    axis: Option<[f64; 3]>,
    eps_angle: f64,
    seed: u64,
    indices: Option<PyReadonlyArray1<'py, i64>>,
    threads: usize,
) -> PyResult<Option<([f64; 4], Idx<'py>)>> {
    let p = pts(&points)?;
    let cand = idx_in(p.len(), indices)?;
    let prm = s::PlaneParams {
        threshold,
        iterations,
        probability,
        optimize,
        axis: axis.map(|a| (a, eps_angle)),
        seed,
    };
    let r = run(py, || with_threads(threads, || s::ransac_plane(&p, &cand, &prm)))?;
    Ok(r.map(|(pl, inl)| (pl.coefficients(), idx_out(py, inl))))
}

#[pyfunction]
fn convex_hull_2d<'py>(py: Python<'py>, points: PyReadonlyArray2<'py, f64>) -> PyResult<Idx<'py>> {
    let p = rows::<2>(&points, "points")?;
    Ok(idx_out(py, s::convex_hull_2d(&p)))
}

/// 3D convex hull → (vertices, triangles).
#[pyfunction]
fn convex_hull_3d<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<u32>>)> {
    let p = pts(&points)?;
    let (v, t) = run(py, || s::convex_hull_3d(&p))?;
    Ok((rows_to_py(py, v)?, rows_to_py(py, t)?))
}

fn plane_of(c: [f64; 4]) -> PyResult<s::Plane> {
    let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    if !(l > 0.0 && l.is_finite() && c[3].is_finite()) {
        return Err(invalid("plane coefficients need a non-zero finite normal"));
    }
    Ok(s::Plane {
        normal: [c[0] / l, c[1] / l, c[2] / l],
        d: c[3] / l,
    })
}

#[pyfunction]
fn project_on_plane<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    coefficients: [f64; 4],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = pts(&points)?;
    rows_to_py(py, s::project_on_plane(&p, &plane_of(coefficients)?))
}

/// Points in the prism above a hull on a plane, heights in [height_min, height_max].
#[pyfunction]
#[pyo3(signature = (points, coefficients, hull, height_min=0.0, height_max=f64::MAX, indices=None))]
fn polygonal_prism<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    coefficients: [f64; 4],
    hull: PyReadonlyArray2<'py, f64>,
    height_min: f64,
    height_max: f64,
    indices: Option<PyReadonlyArray1<'py, i64>>,
) -> PyResult<Idx<'py>> {
    let p = pts(&points)?;
    let h = rows::<3>(&hull, "hull")?.into_owned();
    let cand = idx_in(p.len(), indices)?;
    let pl = plane_of(coefficients)?;
    let prm = s::PrismParams { height_min, height_max };
    Ok(idx_out(py, run(py, || s::polygonal_prism(&p, &cand, &pl, &h, &prm))?))
}

/// Euclidean clusters → list of index arrays, largest first.
#[pyfunction]
#[pyo3(signature = (points, tolerance, min_size=1, max_size=usize::MAX, indices=None))]
fn euclidean_clusters<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    tolerance: f64,
    min_size: usize,
    max_size: usize,
    indices: Option<PyReadonlyArray1<'py, i64>>,
) -> PyResult<Vec<Idx<'py>>> {
    let p = pts(&points)?;
    let cand = idx_in(p.len(), indices)?;
    let prm = s::ClusterParams {
        tolerance,
        min_size,
        max_size,
    };
    let cl = run(py, || {
        let sub: Vec<[f64; 3]> = cand.iter().map(|&i| p[i]).collect();
        let kd = KdTree::build(&sub);
        debug_assert_eq!(kd.len(), cand.len());
        s::euclidean_clusters(&p, &cand, &kd, &prm)
    })?;
    Ok(cl.into_iter().map(|c| idx_out(py, c)).collect())
}

/// The default pipeline configuration as TOML.
#[pyfunction]
fn pipeline_defaults() -> String {
    s::PipelineConfig::default().to_toml_string()
}

record! {
    /// A plane the pipeline found: a x + b y + c z + d = 0, its inliers and their RMS
    /// distance (m).
    PlaneFit as "PlaneFit" {
        coefficients: [f64; 4],
        inliers: usize,
        rms: f64,
    }
}

record! {
    /// One stage of a pipeline run: points in and out, seconds.
    StageTime as "StageTime" {
        name: String,
        points_in: usize,
        points_out: usize,
        seconds: f64,
    }
}

record! {
    /// What `run_pipeline` found: the filtered cloud, the planes, the table (its points
    /// and hull, n × 3), the objects above it, per-stage timings and the effective config.
    PipelineResult as "PipelineResult" {
        filtered: Py<PyCloud>,
        planes: Vec<Py<PlaneFit>>,
        table: Option<Py<PyCloud>>,
        table_hull: Py<PyArray2<f64>>,
        clusters: Vec<Py<PyCloud>>,
        stages: Vec<Py<StageTime>>,
        config: String,
    }
}

/// Runs the pipeline on a cloud → PipelineResult. `config`: TOML text (read from
/// `config_name`, for messages); `sets`: (STAGE.PARAM, VALUE) overrides.
#[pyfunction]
#[pyo3(signature = (cloud, config=None, config_name="config", sets=vec![], threads=0))]
fn run_pipeline(
    py: Python<'_>,
    cloud: &Bound<'_, PyCloud>,
    config: Option<&str>,
    config_name: &str,
    sets: Vec<(String, String)>,
    threads: usize,
) -> PyResult<PipelineResult> {
    // the pipeline's outputs carry no intensity (as before the typed boundary)
    let c = Cloud {
        intensity: None,
        ..cloud.get().to_core(py)?
    };
    let mut cfg = match config {
        None => s::PipelineConfig::default(),
        Some(t) => s::PipelineConfig::from_toml_str(t, config_name).map_err(to_py)?,
    };
    for (k, v) in &sets {
        cfg.set(k, v).map_err(to_py)?;
    }
    let r = run(py, || with_threads(threads, || s::run_pipeline(&c, &cfg)))?;
    let planes = r.planes.iter().map(|p| PlaneFit {
        coefficients: p.plane.coefficients(),
        inliers: p.inliers,
        rms: p.rms,
    });
    let stages = r.stages.iter().map(|x| StageTime {
        name: x.name.clone(),
        points_in: x.points_in,
        points_out: x.points_out,
        seconds: x.seconds,
    });
    Ok(PipelineResult {
        filtered: PyCloud::from_core(py, r.filtered)?,
        planes: list(py, planes.collect())?,
        table: r.table.map(|t| PyCloud::from_core(py, t)).transpose()?,
        table_hull: rows_to_py(py, r.table_hull)?.unbind(),
        clusters: clouds(py, r.clusters)?,
        stages: list(py, stages.collect())?,
        config: cfg.to_toml_string(),
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(knn, m)?)?;
    m.add_function(wrap_pyfunction!(pass_through, m)?)?;
    m.add_function(wrap_pyfunction!(crop_box, m)?)?;
    m.add_function(wrap_pyfunction!(statistical_outlier, m)?)?;
    m.add_function(wrap_pyfunction!(radius_outlier, m)?)?;
    m.add_function(wrap_pyfunction!(voxel_grid, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_normals, m)?)?;
    m.add_function(wrap_pyfunction!(moving_least_squares, m)?)?;
    m.add_function(wrap_pyfunction!(ransac_plane, m)?)?;
    m.add_function(wrap_pyfunction!(convex_hull_2d, m)?)?;
    m.add_function(wrap_pyfunction!(convex_hull_3d, m)?)?;
    m.add_function(wrap_pyfunction!(project_on_plane, m)?)?;
    m.add_function(wrap_pyfunction!(polygonal_prism, m)?)?;
    m.add_function(wrap_pyfunction!(euclidean_clusters, m)?)?;
    m.add_function(wrap_pyfunction!(pipeline_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(run_pipeline, m)?)?;
    m.add_class::<PlaneFit>()?;
    m.add_class::<StageTime>()?;
    m.add_class::<PipelineResult>()?;
    Ok(())
}
