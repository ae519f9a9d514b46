//! Bindings of `lamina::live`: a live session fed scan by scan (or in batches, timed per
//! scan in the core).

use crate::convert::{flat, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run, to_py};
use crate::frames::PyHandEye;
use crate::scan::PyScanner;
use crate::types::{record, PyCloud};
use lamina::live::{LiveParams, LiveSession as Session};
use lamina::neighbors::GraphParams;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::time::Instant;

record! {
    /// What a live session ends with: the scan-grid mesh of the whole cloud (vertices,
    /// faces, the cloud index of each vertex) and its edge bound (m), the table plane
    /// (a, b, c, d) and the objects (point-index arrays).
    LiveResult as "LiveResult" {
        vertices: Py<PyArray2<f64>>,
        faces: Py<PyArray2<u32>>,
        source: Py<PyArray1<u32>>,
        max_edge: f64,
        plane: Option<[f64; 4]>,
        objects: Vec<Py<PyArray1<u32>>>,
    }
}

#[pyclass(module = "lamina._lamina", name = "LiveSession", unsendable)]
pub struct PyLiveSession {
    s: Session,
}

#[pymethods]
impl PyLiveSession {
    #[new]
    #[pyo3(signature = (scanner=None, hand_eye=None, max_edge=None, v=10, plane_threshold=0.01, height=(0.01, 0.5),
                        tolerance=0.02, min_object=100, plane_sample=20_000, first_fit=5_000, dedup=None, jump=20.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scanner: Option<PyScanner>,
        hand_eye: Option<PyHandEye>,
        max_edge: Option<f64>,
        v: usize,
        plane_threshold: f64,
        height: (f64, f64),
        tolerance: f64,
        min_object: usize,
        plane_sample: usize,
        first_fit: usize,
        dedup: Option<f64>,
        jump: f64,
    ) -> PyResult<Self> {
        let mut p = LiveParams {
            graph: GraphParams {
                v,
                ..Default::default()
            },
            max_edge,
            height,
            tolerance,
            min_object,
            plane_sample,
            first_fit,
            dedup,
            jump,
            ..Default::default()
        };
        p.plane.threshold = plane_threshold;
        let s = Session::new(
            scanner.map(|x| x.inner).unwrap_or_default(),
            hand_eye.map(|h| h.inner).unwrap_or_default(),
            p,
        )
        .map_err(to_py)?;
        Ok(PyLiveSession { s })
    }

    /// Consumes scans (S × N ranges, S × 6 poses) in order; returns each scan's time in
    /// the core (seconds). With `last_poses` (S × 6) the tool moves during each scan from
    /// its pose (ray 0) to that one (ray N − 1) and each ray is projected from its own.
    #[pyo3(signature = (ranges, poses, last_poses=None))]
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        ranges: PyReadonlyArray2<'py, f64>,
        poses: PyReadonlyArray2<'py, f64>,
        last_poses: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = rows::<6>(&poses, "poses")?;
        let (count, n) = (ranges.shape()[0], ranges.shape()[1]);
        if count != p.len() {
            return Err(invalid(format!("{count} scans of ranges but {} poses", p.len())));
        }
        let last = last_poses.as_ref().map(|l| rows::<6>(l, "last_poses")).transpose()?;
        if last.as_ref().is_some_and(|l| l.len() != count) {
            return Err(invalid(format!("{count} scans but a different number of last poses")));
        }
        let flat = flat(&ranges);
        let s = &mut self.s;
        let times = py.allow_threads(|| {
            let mut t = Vec::with_capacity(p.len());
            for (i, pose) in p.iter().enumerate() {
                let t0 = Instant::now();
                s.push_moving(&flat[i * n..(i + 1) * n], pose, last.as_ref().map(|l| &l[i]))?;
                t.push(t0.elapsed().as_secs_f64());
            }
            Ok::<_, lamina::Error>(t)
        });
        Ok(vec_to_py(py, times.map_err(to_py)?))
    }

    #[getter]
    fn scans(&self) -> u32 {
        self.s.scans()
    }

    #[getter]
    fn points(&self) -> usize {
        self.s.cloud().len()
    }

    /// The objects so far: a list of point-index arrays.
    fn objects<'py>(&mut self, py: Python<'py>) -> Vec<Bound<'py, PyArray1<u32>>> {
        self.s.objects().into_iter().map(|o| vec_to_py(py, o)).collect()
    }

    /// The plane so far (a, b, c, d with the sensor on the positive side) or None.
    fn plane(&self) -> Option<[f64; 4]> {
        self.s.plane().map(|p| p.coefficients())
    }

    /// The mesh so far: triangles over the cloud's point indices.
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<u32>>> {
        rows_to_py(py, self.s.triangles())
    }

    /// The points from index `start` on (n × 3): what the last scans added.
    fn points_since<'py>(&self, py: Python<'py>, start: usize) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let a = start.min(self.s.cloud().len());
        rows_to_py(py, self.s.cloud().points[a..].to_vec())
    }

    /// The cloud so far (points, viewpoints, scan, ray).
    fn cloud(&self, py: Python<'_>) -> PyResult<Py<PyCloud>> {
        PyCloud::from_core(py, self.s.cloud().clone())
    }

    /// Ends the session → the offline results (docs/live.md).
    fn finish(&mut self, py: Python<'_>) -> PyResult<LiveResult> {
        let s = &mut self.s;
        let m = run(py, || s.finish())?;
        Ok(LiveResult {
            vertices: rows_to_py(py, m.mesh.vertices)?.unbind(),
            faces: rows_to_py(py, m.mesh.triangles)?.unbind(),
            source: vec_to_py(py, m.source).unbind(),
            max_edge: m.max_edge,
            plane: self.s.plane().map(|p| p.coefficients()),
            objects: self.objects(py).into_iter().map(Bound::unbind).collect(),
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLiveSession>()?;
    m.add_class::<LiveResult>()?;
    Ok(())
}
