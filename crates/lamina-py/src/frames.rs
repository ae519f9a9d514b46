//! Bindings of `lamina::frames`.

use crate::convert::{mat3, mat3_from, mat4_from, matrix_to_py};
use crate::errors::{invalid, run, to_py};
use lamina::frames as f;
use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use std::path::PathBuf;

fn m3<'py>(py: Python<'py>, m: nalgebra::Matrix3<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix_to_py(py, mat3(&m).concat(), 3, 3)
}

/// R = Rz(alpha)·Ry(beta)·Rz(gamma), radians (Comau ZYZ).
#[pyfunction]
fn zyz_to_matrix(py: Python<'_>, alpha: f64, beta: f64, gamma: f64) -> PyResult<Bound<'_, PyArray2<f64>>> {
    m3(py, f::zyz_to_matrix(alpha, beta, gamma))
}

/// (alpha, beta, gamma) in radians, beta in [0, pi].
#[pyfunction]
fn matrix_to_zyz(r: PyReadonlyArray2<'_, f64>) -> PyResult<(f64, f64, f64)> {
    let a = f::matrix_to_zyz(&mat3_from(&r, "rotation")?);
    Ok((a[0], a[1], a[2]))
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll), radians (ROS convention).
#[pyfunction]
fn rpy_to_matrix(py: Python<'_>, roll: f64, pitch: f64, yaw: f64) -> PyResult<Bound<'_, PyArray2<f64>>> {
    m3(py, f::rpy_to_matrix(roll, pitch, yaw))
}

#[pyfunction]
fn matrix_to_rpy(r: PyReadonlyArray2<'_, f64>) -> PyResult<(f64, f64, f64)> {
    let a = f::matrix_to_rpy(&mat3_from(&r, "rotation")?);
    Ok((a[0], a[1], a[2]))
}

/// Quaternion (x, y, z, w) → rotation matrix.
#[pyfunction]
fn quaternion_to_matrix(py: Python<'_>, q: [f64; 4]) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let m = f::quaternion_to_matrix(q).ok_or_else(|| invalid("quaternion must be finite and non-zero"))?;
    m3(py, m)
}

/// Rotation matrix → unit quaternion (x, y, z, w), w ≥ 0.
#[pyfunction]
fn matrix_to_quaternion(r: PyReadonlyArray2<'_, f64>) -> PyResult<(f64, f64, f64, f64)> {
    let q = f::matrix_to_quaternion(&mat3_from(&r, "rotation")?);
    Ok((q[0], q[1], q[2], q[3]))
}

/// The rigid transform a fraction `f` of the way from `a` to `b` (4×4 each): position
/// linearly, orientation by shortest-arc slerp (`geom::pose_lerp`).
#[pyfunction]
fn interpolate_pose<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    f: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    use lamina::geom::{pose_from_matrix4, pose_lerp, pose_to_matrix4};
    if !f.is_finite() {
        return Err(invalid("the fraction must be finite"));
    }
    let pa = pose_from_matrix4(&mat4_from(&a, "a")?, 1e-6).map_err(to_py)?;
    let pb = pose_from_matrix4(&mat4_from(&b, "b")?, 1e-6).map_err(to_py)?;
    let m = pose_to_matrix4(&pose_lerp(&pa, &pb, f));
    matrix_to_py(py, m.transpose().as_slice().to_vec(), 4, 4)
}

/// The fixed laser → tool transform. `HandEye()` is the thesis calibration.
#[pyclass(module = "lamina._lamina", name = "HandEye")]
#[derive(Clone)]
pub struct PyHandEye {
    pub inner: f::HandEye,
}

#[pymethods]
impl PyHandEye {
    #[new]
    #[pyo3(signature = (matrix=None, range_offset=0.0))]
    fn new(matrix: Option<PyReadonlyArray2<'_, f64>>, range_offset: f64) -> PyResult<Self> {
        if !(range_offset.is_finite() && range_offset.abs() < 1.0) {
            return Err(crate::errors::invalid(format!(
                "range_offset must be finite and below 1 m, got {range_offset}"
            )));
        }
        let inner = match matrix {
            None => f::HandEye::default(),
            Some(m) => f::HandEye::from_matrix(&mat4_from(&m, "matrix")?).map_err(to_py)?,
        };
        Ok(PyHandEye {
            inner: inner.with_range_offset(range_offset),
        })
    }

    /// Added to every valid range reading (metres).
    #[getter]
    fn range_offset(&self) -> f64 {
        self.inner.range_offset()
    }

    /// Reads a hand-eye TOML file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(PyHandEye {
            inner: run(py, || lamina::io::read_hand_eye(&path))?,
        })
    }

    /// Writes the TOML file (atomically).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        run(py, || lamina::io::write_hand_eye(&path, &self.inner))
    }

    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// 4 × 4 laser → tool matrix (metres).
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.inner.matrix();
        matrix_to_py(py, (0..16).map(|k| m[(k / 4, k % 4)]).collect(), 4, 4)
    }

    fn __repr__(&self) -> String {
        let t = self.inner.translation().map(|v| v * 1e3);
        format!("HandEye(translation_mm=[{:.4}, {:.4}, {:.4}])", t[0], t[1], t[2])
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(zyz_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(matrix_to_zyz, m)?)?;
    m.add_function(wrap_pyfunction!(rpy_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(matrix_to_rpy, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(matrix_to_quaternion, m)?)?;
    m.add_function(wrap_pyfunction!(interpolate_pose, m)?)?;
    m.add_class::<PyHandEye>()?;
    Ok(())
}
