//! Bindings of `lamina::io`.

use crate::convert::{flat, flat1, matrix_to_py, opt_rows3, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run};
use crate::scan::cloud_to_dict;
use lamina::geom::Cloud;
use lamina::geom::TriMesh;
use lamina::io as lio;
use lamina::scan::ScanLog;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

type LogArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

pub fn log_to_py(py: Python<'_>, log: ScanLog) -> PyResult<LogArrays<'_>> {
    let s = log.len();
    Ok((
        matrix_to_py(py, log.ranges, s, log.rays)?,
        rows_to_py(py, log.poses)?,
        vec_to_py(py, log.stamps),
    ))
}

/// Reads a `.carmen` log → (ranges S × N, poses S × 6, stamps S).
#[pyfunction]
fn read_carmen(py: Python<'_>, path: PathBuf) -> PyResult<LogArrays<'_>> {
    let log = run(py, || lio::read_carmen(&path))?;
    log_to_py(py, log)
}

/// Writes a `.carmen` log (atomically).
#[pyfunction]
fn write_carmen(
    py: Python<'_>,
    path: PathBuf,
    ranges: PyReadonlyArray2<'_, f64>,
    poses: PyReadonlyArray2<'_, f64>,
    stamps: PyReadonlyArray1<'_, f64>,
) -> PyResult<()> {
    let rays = ranges.as_array().shape()[1];
    let log = ScanLog {
        rays,
        ranges: flat(&ranges).into_owned(),
        poses: rows::<6>(&poses, "poses")?.into_owned(),
        stamps: flat1(&stamps).into_owned(),
    };
    run(py, || lio::write_carmen(&path, &log))
}

/// Reads a `.path` → (poses P × 6 in mm/deg, segments (P−1) × 3: laser_on, steps, speed).
#[pyfunction]
fn read_path(py: Python<'_>, path: PathBuf) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<f64>>)> {
    let t = run(py, || lio::read_path(&path))?;
    traj_to_py(py, t)
}

pub fn traj_to_py(
    py: Python<'_>,
    t: lio::Trajectory,
) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<f64>>)> {
    let segs: Vec<[f64; 3]> = t
        .segments
        .iter()
        .map(|s| [f64::from(u8::from(s.laser_on)), s.steps as f64, s.speed])
        .collect();
    Ok((rows_to_py(py, t.poses_mm_deg)?, rows_to_py(py, segs)?))
}

pub fn traj_from_py(
    poses: &PyReadonlyArray2<'_, f64>,
    segments: &PyReadonlyArray2<'_, f64>,
) -> PyResult<lio::Trajectory> {
    let poses = rows::<6>(poses, "poses")?.into_owned();
    let segs = rows::<3>(segments, "segments")?;
    let mut out = Vec::with_capacity(segs.len());
    for (i, s) in segs.iter().enumerate() {
        if !(s[1] >= 0.0 && s[1].fract() == 0.0 && s[1] <= u32::MAX as f64) {
            return Err(invalid(format!(
                "segment {i}: steps {} is not a whole number ≥ 0",
                s[1]
            )));
        }
        out.push(lio::PathSegment {
            laser_on: s[0] != 0.0,
            steps: s[1] as u32,
            speed: s[2],
        });
    }
    Ok(lio::Trajectory {
        poses_mm_deg: poses,
        segments: out,
    })
}

/// Writes a `.path` (poses in mm/deg; segments laser_on, steps, speed).
#[pyfunction]
fn write_path(
    py: Python<'_>,
    path: PathBuf,
    poses: PyReadonlyArray2<'_, f64>,
    segments: PyReadonlyArray2<'_, f64>,
) -> PyResult<()> {
    let t = traj_from_py(&poses, &segments)?;
    run(py, || lio::write_path(&path, &t))
}

/// Reads a point cloud (.ply, .pcd, .obj) → dict of arrays.
#[pyfunction]
fn read_cloud(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let c = run(py, || lio::read_cloud(&path))?;
    cloud_to_dict(py, c)
}

/// Reads a PCD → (dict of arrays, header dict with width, height, viewpoint, encoding, fields).
#[pyfunction]
fn read_pcd(py: Python<'_>, path: PathBuf) -> PyResult<(Bound<'_, PyDict>, Bound<'_, PyDict>)> {
    let (c, h) = run(py, || lio::read_pcd(&path))?;
    let d = PyDict::new(py);
    d.set_item("width", h.width)?;
    d.set_item("height", h.height)?;
    d.set_item("viewpoint", h.viewpoint.to_vec())?;
    d.set_item("fields", h.fields)?;
    d.set_item("encoding", format!("{:?}", h.encoding).to_lowercase())?;
    Ok((cloud_to_dict(py, c)?, d))
}

/// Writes a point cloud by extension; `encoding`: for PLY ascii | binary (little-endian)
/// | binary_big_endian, for PCD ascii | binary | binary_compressed.
#[pyfunction]
#[pyo3(signature = (path, points, normals=None, viewpoints=None, scan=None, ray=None, encoding="binary", intensity=None))]
#[allow(clippy::too_many_arguments)]
fn write_cloud(
    py: Python<'_>,
    path: PathBuf,
    points: PyReadonlyArray2<'_, f64>,
    normals: Option<PyReadonlyArray2<'_, f64>>,
    viewpoints: Option<PyReadonlyArray2<'_, f64>>,
    scan: Option<PyReadonlyArray1<'_, u32>>,
    ray: Option<PyReadonlyArray1<'_, u32>>,
    encoding: &str,
    intensity: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<()> {
    let cloud = Cloud {
        points: rows::<3>(&points, "points")?.into_owned(),
        normals: opt_rows3(normals, "normals")?,
        viewpoints: opt_rows3(viewpoints, "viewpoints")?,
        scan: scan.map(|s| flat1(&s).into_owned()),
        ray: ray.map(|s| flat1(&s).into_owned()),
        intensity: intensity.map(|s| flat1(&s).into_owned()),
    };
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match (ext.as_str(), encoding) {
        ("ply", e) => {
            let enc = match e {
                "ascii" => lio::PlyEncoding::Ascii,
                "binary" | "binary_little_endian" => lio::PlyEncoding::BinaryLittleEndian,
                "binary_big_endian" => lio::PlyEncoding::BinaryBigEndian,
                o => {
                    return Err(invalid(format!(
                        "PLY encoding '{o}' is not ascii, binary or binary_big_endian"
                    )))
                }
            };
            run(py, || lio::write_ply_cloud(&path, &cloud, enc))
        }
        ("pcd", e) => {
            let enc = match e {
                "ascii" => lio::PcdEncoding::Ascii,
                "binary" => lio::PcdEncoding::Binary,
                "binary_compressed" => lio::PcdEncoding::BinaryCompressed,
                o => {
                    return Err(invalid(format!(
                        "PCD encoding '{o}' is not ascii, binary or binary_compressed"
                    )))
                }
            };
            run(py, || lio::write_pcd(&path, &cloud, enc))
        }
        _ => run(py, || lio::write_cloud(&path, &cloud)),
    }
}

/// Reads a triangle mesh (.obj, .ply, .stl) → (vertices V × 3, triangles F × 3).
#[pyfunction]
fn read_mesh(py: Python<'_>, path: PathBuf) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<u32>>)> {
    let m = run(py, || lio::read_mesh(&path))?;
    mesh_to_py(py, m)
}

pub fn mesh_to_py(py: Python<'_>, m: TriMesh) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<u32>>)> {
    Ok((rows_to_py(py, m.vertices)?, rows_to_py(py, m.triangles)?))
}

pub fn mesh_from_py(v: &PyReadonlyArray2<'_, f64>, f: &PyReadonlyArray2<'_, u32>) -> PyResult<TriMesh> {
    let fv = f.as_array();
    if fv.shape()[1] != 3 {
        return Err(invalid("triangles must be F × 3"));
    }
    let tris = fv.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    TriMesh::new(rows::<3>(v, "vertices")?.into_owned(), tris).map_err(crate::errors::to_py)
}

/// Writes a triangle mesh (.ply or .obj).
#[pyfunction]
fn write_mesh(
    py: Python<'_>,
    path: PathBuf,
    vertices: PyReadonlyArray2<'_, f64>,
    triangles: PyReadonlyArray2<'_, u32>,
) -> PyResult<()> {
    let m = mesh_from_py(&vertices, &triangles)?;
    run(py, || lio::write_mesh(&path, &m))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_carmen, m)?)?;
    m.add_function(wrap_pyfunction!(write_carmen, m)?)?;
    m.add_function(wrap_pyfunction!(read_path, m)?)?;
    m.add_function(wrap_pyfunction!(write_path, m)?)?;
    m.add_function(wrap_pyfunction!(read_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(read_pcd, m)?)?;
    m.add_function(wrap_pyfunction!(write_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    Ok(())
}
