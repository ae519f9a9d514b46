//! Bindings of `lamina::neighbors`, `lamina::filter` and `lamina::segment`: numpy in,
//! numpy out; index results are int64 arrays into the input.

use crate::convert::{flat1, opt_rows3, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run, to_py, with_threads};
use crate::scan::cloud_to_dict;
use lamina::filter as f;
use lamina::geom::Cloud;
use lamina::neighbors::{knn_all, KdTree, NeighborSearch};
use lamina::segment as s;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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

/// PCL VoxelGrid → dict cloud (points, and normals/viewpoints averaged when given).
#[pyfunction]
#[pyo3(signature = (points, leaf, mode="centroid", min_points_per_voxel=0, normals=None, viewpoints=None, filter_axis=None, filter_limits=None, filter_negative=false))]
#[allow(clippy::too_many_arguments)]
fn voxel_grid<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    leaf: Vec<f64>,
    mode: &str,
    min_points_per_voxel: usize,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    viewpoints: Option<PyReadonlyArray2<'py, f64>>,
    filter_axis: Option<&str>,
    filter_limits: Option<(f64, f64)>,
    filter_negative: bool,
) -> PyResult<Bound<'py, PyDict>> {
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
    let cloud = Cloud {
        points: pts(&points)?,
        normals: opt_rows3(normals, "normals")?,
        viewpoints: opt_rows3(viewpoints, "viewpoints")?,
        ..Default::default()
    };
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
    cloud_to_dict(py, out)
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

/// Runs the pipeline on a cloud dict → dict with filtered, planes, table, table_hull,
/// clusters, stages, config (the effective TOML).
#[pyfunction]
#[pyo3(signature = (cloud, config=None, config_name="config", sets=vec![], threads=0))]
fn run_pipeline<'py>(
    py: Python<'py>,
    cloud: &Bound<'py, PyDict>,
    config: Option<&str>,
    config_name: &str,
    sets: Vec<(String, String)>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let get3 = |k: &str| -> PyResult<Option<Vec<[f64; 3]>>> {
        match cloud.get_item(k)? {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            Some(v) => {
                let a: PyReadonlyArray2<'py, f64> = v.extract()?;
                Ok(Some(rows::<3>(&a, k)?.into_owned()))
            }
        }
    };
    let get1 = |k: &str| -> PyResult<Option<Vec<u32>>> {
        match cloud.get_item(k)? {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            Some(v) => {
                let a: PyReadonlyArray1<'py, u32> = v.extract()?;
                Ok(Some(flat1(&a).into_owned()))
            }
        }
    };
    let c = Cloud {
        points: get3("points")?.ok_or_else(|| invalid("cloud has no points"))?,
        normals: get3("normals")?,
        viewpoints: get3("viewpoints")?,
        scan: get1("scan")?,
        ray: get1("ray")?,
        intensity: None,
    };
    let mut cfg = match config {
        None => s::PipelineConfig::default(),
        Some(t) => s::PipelineConfig::from_toml_str(t, config_name).map_err(to_py)?,
    };
    for (k, v) in &sets {
        cfg.set(k, v).map_err(to_py)?;
    }
    let r = run(py, || with_threads(threads, || s::run_pipeline(&c, &cfg)))?;
    let d = PyDict::new(py);
    d.set_item("filtered", cloud_to_dict(py, r.filtered)?)?;
    let planes = PyList::empty(py);
    for p in &r.planes {
        let x = PyDict::new(py);
        x.set_item("coefficients", p.plane.coefficients().to_vec())?;
        x.set_item("inliers", p.inliers)?;
        x.set_item("rms", p.rms)?;
        planes.append(x)?;
    }
    d.set_item("planes", planes)?;
    d.set_item("table", r.table.map(|t| cloud_to_dict(py, t)).transpose()?)?;
    d.set_item("table_hull", rows_to_py(py, r.table_hull)?)?;
    let cl = PyList::empty(py);
    for c in r.clusters {
        cl.append(cloud_to_dict(py, c)?)?;
    }
    d.set_item("clusters", cl)?;
    let st = PyList::empty(py);
    for s in &r.stages {
        let x = PyDict::new(py);
        x.set_item("name", &s.name)?;
        x.set_item("points_in", s.points_in)?;
        x.set_item("points_out", s.points_out)?;
        x.set_item("seconds", s.seconds)?;
        st.append(x)?;
    }
    d.set_item("stages", st)?;
    d.set_item("config", cfg.to_toml_string())?;
    Ok(d)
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
    Ok(())
}
