//! Bindings of `lamina::io`.

use crate::convert::{flat, flat1, matrix_to_py, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run};
use crate::types::{record, PyCloud};
use lamina::io as lio;
use lamina::scan::ScanLog;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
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

/// Reads a point cloud (.ply, .pcd, .obj).
#[pyfunction]
fn read_cloud(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyCloud>> {
    let c = run(py, || lio::read_cloud(&path))?;
    PyCloud::from_core(py, c)
}

record! {
    /// A PCD file's header: organisation (width × height), the VIEWPOINT line
    /// (tx ty tz qw qx qy qz), the FIELDS and the DATA encoding.
    PcdHeader as "PcdHeader" {
        width: usize,
        height: usize,
        viewpoint: [f64; 7],
        fields: Vec<String>,
        encoding: String,
    }
}

/// Reads a PCD → (cloud, header).
#[pyfunction]
fn read_pcd(py: Python<'_>, path: PathBuf) -> PyResult<(Py<PyCloud>, PcdHeader)> {
    let (c, h) = run(py, || lio::read_pcd(&path))?;
    let header = PcdHeader {
        width: h.width,
        height: h.height,
        viewpoint: h.viewpoint,
        fields: h.fields,
        encoding: format!("{:?}", h.encoding).to_lowercase(),
    };
    Ok((PyCloud::from_core(py, c)?, header))
}

/// Writes a point cloud by extension; `encoding`: for PLY ascii | binary (little-endian)
/// | binary_big_endian, for PCD ascii | binary | binary_compressed; `precision`: float
/// (float32, what PCL loads) | double.
#[pyfunction]
#[pyo3(signature = (path, cloud, encoding="binary", precision="float"))]
fn write_cloud(
    py: Python<'_>,
    path: PathBuf,
    cloud: &Bound<'_, PyCloud>,
    encoding: &str,
    precision: &str,
) -> PyResult<()> {
    let cloud = cloud.get().to_core(py)?;
    let prec = match precision {
        "float" | "single" | "float32" => lio::Precision::Single,
        "double" | "float64" => lio::Precision::Double,
        o => return Err(invalid(format!("precision '{o}' is not float or double"))),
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
            run(py, || lio::write_ply_cloud(&path, &cloud, enc, prec))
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
            run(py, || lio::write_pcd(&path, &cloud, enc, prec))
        }
        _ => run(py, || lio::write_cloud(&path, &cloud)),
    }
}

/// Reads a triangle mesh (.obj, .ply, .stl) → (vertices V × 3, triangles F × 3).
#[pyfunction]
fn read_mesh(py: Python<'_>, path: PathBuf) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<u32>>)> {
    let m = run(py, || lio::read_mesh(&path))?;
    crate::convert::mesh_to_py(py, m)
}

/// Writes a triangle mesh (.ply or .obj).
#[pyfunction]
fn write_mesh(
    py: Python<'_>,
    path: PathBuf,
    vertices: PyReadonlyArray2<'_, f64>,
    triangles: PyReadonlyArray2<'_, u32>,
) -> PyResult<()> {
    let m = crate::convert::mesh_from_py(&vertices, &triangles)?;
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
    m.add_class::<PcdHeader>()?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    Ok(())
}
