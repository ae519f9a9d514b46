//! numpy ↔ core conversions. Outputs move their buffers into numpy (no copy); inputs
//! are borrowed when C-contiguous float64 and copied otherwise.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::borrow::Cow;

/// `Vec<[T; K]>` → `Vec<T>` without copying (an array of K `T`s has the layout of K `T`s).
pub fn flatten<T: Copy, const K: usize>(v: Vec<[T; K]>) -> Vec<T> {
    let mut v = std::mem::ManuallyDrop::new(v);
    let (ptr, len, cap) = (v.as_mut_ptr(), v.len(), v.capacity());
    // SAFETY: [T; K] is K contiguous T with T's alignment; length and capacity scale by K.
    unsafe { Vec::from_raw_parts(ptr as *mut T, len * K, cap * K) }
}

pub fn rows_to_py<'py, T: numpy::Element + Copy, const K: usize>(
    py: Python<'py>,
    v: Vec<[T; K]>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let n = v.len();
    let a = Array2::from_shape_vec((n, K), flatten(v)).map_err(|e| crate::errors::invalid(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

pub fn vec_to_py<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    Array1::from_vec(v).into_pyarray(py)
}

pub fn matrix_to_py<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let a = Array2::from_shape_vec((rows, cols), v).map_err(|e| crate::errors::invalid(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// An n × K array as rows (borrowed when possible).
pub fn rows<'a, const K: usize>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Cow<'a, [[f64; K]]>> {
    let shape = a.shape();
    if shape[1] != K {
        return Err(crate::errors::invalid(format!(
            "{what} must be n × {K}, got {} × {}",
            shape[0], shape[1]
        )));
    }
    if let Ok(s) = a.as_slice() {
        // SAFETY: a contiguous n·K slice of f64 is n contiguous [f64; K].
        let r = unsafe { std::slice::from_raw_parts(s.as_ptr() as *const [f64; K], shape[0]) };
        return Ok(Cow::Borrowed(r));
    }
    let v = a.as_array();
    Ok(Cow::Owned(
        v.rows().into_iter().map(|r| std::array::from_fn(|k| r[k])).collect(),
    ))
}

/// An array as a flat slice (borrowed when contiguous).
pub fn flat<'a>(a: &'a PyReadonlyArray2<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

pub fn flat1<'a, T: numpy::Element + Copy>(a: &'a PyReadonlyArray1<'_, T>) -> Cow<'a, [T]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// A rigid pose as the rows of its 4 × 4 matrix (for Python lists and JSON).
pub fn pose_rows(p: &nalgebra::Isometry3<f64>) -> Vec<[f64; 4]> {
    let m = lamina::frames::pose_to_matrix4(p);
    (0..4).map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)], m[(i, 3)]]).collect()
}

pub fn mat3(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

pub fn mat4_from(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<nalgebra::Matrix4<f64>> {
    let v = a.as_array();
    if v.shape() != [4, 4] {
        return Err(crate::errors::invalid(format!(
            "{what} must be 4 × 4, got {:?}",
            v.shape()
        )));
    }
    Ok(nalgebra::Matrix4::from_fn(|i, j| v[[i, j]]))
}

pub fn mat3_from(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<nalgebra::Matrix3<f64>> {
    let v = a.as_array();
    if v.shape() != [3, 3] {
        return Err(crate::errors::invalid(format!(
            "{what} must be 3 × 3, got {:?}",
            v.shape()
        )));
    }
    Ok(nalgebra::Matrix3::from_fn(|i, j| v[[i, j]]))
}

/// An optional n × 3 array as owned rows.
pub fn opt_rows3(a: Option<PyReadonlyArray2<'_, f64>>, what: &str) -> PyResult<Option<Vec<[f64; 3]>>> {
    a.map(|a| rows::<3>(&a, what).map(|r| r.into_owned())).transpose()
}

/// A mesh → (vertices V × 3, triangles F × 3).
pub fn mesh_to_py(
    py: Python<'_>,
    m: lamina::geom::TriMesh,
) -> PyResult<(Bound<'_, PyArray2<f64>>, Bound<'_, PyArray2<u32>>)> {
    Ok((rows_to_py(py, m.vertices)?, rows_to_py(py, m.triangles)?))
}

pub fn mesh_from_py(v: &PyReadonlyArray2<'_, f64>, f: &PyReadonlyArray2<'_, u32>) -> PyResult<lamina::geom::TriMesh> {
    let fv = f.as_array();
    if fv.shape()[1] != 3 {
        return Err(crate::errors::invalid("triangles must be F × 3"));
    }
    let tris = fv.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    lamina::geom::TriMesh::new(rows::<3>(v, "vertices")?.into_owned(), tris).map_err(crate::errors::to_py)
}
