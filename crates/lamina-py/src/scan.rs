//! Bindings of `lamina::scan`: the scanner model and the log → cloud transform.

use crate::convert::{flat, rows, vec_to_py};
use crate::errors::{run, to_py, with_threads};
use crate::frames::PyHandEye;
use crate::types::PyCloud;
use lamina::scan::Scanner;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

/// A 2D line scanner; angles in degrees at this boundary. `Scanner()` is the thesis's
/// SICK LMS400: 55°…125° at 0.5° (141 rays), 0.7–3 m, 190 Hz.
#[pyclass(module = "lamina._lamina", name = "Scanner")]
#[derive(Clone)]
pub struct PyScanner {
    pub inner: Scanner,
}

#[pymethods]
impl PyScanner {
    #[new]
    #[pyo3(signature = (start_deg=55.0, end_deg=125.0, step_deg=0.5, range_min=0.7, range_max=3.0, rate_hz=190.0))]
    fn new(
        start_deg: f64,
        end_deg: f64,
        step_deg: f64,
        range_min: f64,
        range_max: f64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let inner = Scanner {
            start_angle: start_deg.to_radians(),
            end_angle: end_deg.to_radians(),
            step: step_deg.to_radians(),
            range_min,
            range_max,
            rate_hz,
        };
        inner.validate().map_err(to_py)?;
        Ok(PyScanner { inner })
    }
    #[getter]
    fn rays(&self) -> usize {
        self.inner.rays()
    }
    #[getter]
    fn start_deg(&self) -> f64 {
        self.inner.start_angle.to_degrees()
    }
    #[getter]
    fn end_deg(&self) -> f64 {
        self.inner.end_angle.to_degrees()
    }
    #[getter]
    fn step_deg(&self) -> f64 {
        self.inner.step.to_degrees()
    }
    #[getter]
    fn range_min(&self) -> f64 {
        self.inner.range_min
    }
    #[getter]
    fn range_max(&self) -> f64 {
        self.inner.range_max
    }
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.inner.rate_hz
    }
    /// Ray angles in radians.
    fn angles<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_to_py(py, (0..self.inner.rays()).map(|k| self.inner.angle(k)).collect())
    }
    fn __repr__(&self) -> String {
        format!(
            "Scanner(start_deg={:.6}, end_deg={:.6}, step_deg={:.6}, range_min={}, range_max={}, rate_hz={}, rays={})",
            self.start_deg(),
            self.end_deg(),
            self.step_deg(),
            self.inner.range_min,
            self.inner.range_max,
            self.inner.rate_hz,
            self.inner.rays()
        )
    }
}

/// Log → cloud in the base frame: valid readings, scan by scan, ray by ray.
///
/// ranges: S × N (m); poses: S × 6 tool poses x y z (m) α β γ (rad, ZYZ).
/// Returns a Cloud with points, viewpoints (n × 3), scan, ray (n).
#[pyfunction]
#[pyo3(signature = (ranges, poses, scanner=None, hand_eye=None, threads=0))]
fn transform<'py>(
    py: Python<'py>,
    ranges: PyReadonlyArray2<'py, f64>,
    poses: PyReadonlyArray2<'py, f64>,
    scanner: Option<PyScanner>,
    hand_eye: Option<PyHandEye>,
    threads: usize,
) -> PyResult<Py<PyCloud>> {
    let n = ranges.as_array().shape()[1];
    let r = flat(&ranges);
    let p = rows::<6>(&poses, "poses")?;
    let sc = scanner.map_or_else(Scanner::default, |s| s.inner);
    let he = hand_eye.map(|h| h.inner).unwrap_or_default();
    let cloud = run(py, || {
        with_threads(threads, || lamina::scan::transform_log(&r, n, &p, &sc, &he))
    })?;
    PyCloud::from_core(py, cloud)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScanner>()?;
    m.add_function(wrap_pyfunction!(transform, m)?)?;
    Ok(())
}
