//! Bindings of `lamina::sim`: scenes, sweeps, the simulated rig, ray casting.

use crate::convert::{matrix_to_py, rows, rows_to_py, vec_to_py};
use crate::convert::{mesh_from_py, mesh_to_py};
use crate::errors::{invalid, run, with_threads};
use crate::frames::PyHandEye;
use crate::io::{traj_from_py, traj_to_py};
use crate::scan::PyScanner;
use lamina::frames::HandEye;
use lamina::scan::Scanner;
use lamina::sim::{self as s, Bvh, LaserSim, NoiseModel};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A table and objects in the base frame.
#[pyclass(module = "lamina._lamina", name = "Scene")]
#[derive(Clone)]
pub struct PyScene {
    pub inner: s::Scene,
}

#[pymethods]
impl PyScene {
    /// A built-in scene: "tabletop", "calibration" (a 7.5 cm sphere on the table) or one
    /// of doll, jug, horse, table, t.
    #[staticmethod]
    #[pyo3(signature = (name, detail=1.0))]
    fn builtin(py: Python<'_>, name: String, detail: f64) -> PyResult<Self> {
        if !(detail > 0.0 && detail <= 16.0) {
            return Err(invalid(format!("detail must be in (0, 16], got {detail}")));
        }
        Ok(PyScene {
            inner: run(py, || s::Scene::builtin(&name, detail))?,
        })
    }
    /// Reads a scene TOML file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(PyScene {
            inner: run(py, || lamina::io::read_scene(&path))?,
        })
    }
    /// Every surface in base coordinates → (vertices, triangles).
    fn ground_truth<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<u32>>)> {
        mesh_to_py(py, self.inner.ground_truth())
    }
    /// [(name, vertices, triangles)] of the objects (table excluded).
    fn objects<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Vec<(String, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<u32>>)>> {
        self.inner
            .objects
            .iter()
            .map(|o| {
                let (v, f) = mesh_to_py(py, o.mesh.clone())?;
                Ok((o.name.clone(), v, f))
            })
            .collect()
    }
    /// Table top height (m), or None.
    #[getter]
    fn table_height(&self) -> Option<f64> {
        self.inner.table.as_ref().map(|t| t.height)
    }
    fn __repr__(&self) -> String {
        let names: Vec<&str> = self.inner.objects.iter().map(|o| o.name.as_str()).collect();
        format!("Scene(table={}, objects={names:?})", self.inner.table.is_some())
    }
}

/// The thesis-style sweep for a scene → (poses P × 6 mm/deg, segments (P−1) × 3).
#[pyfunction]
#[pyo3(signature = (scene, hand_eye=None, passes=1, spacing=0.002, height=None, half_length=None, aim_ratio=0.5, speed=1.0))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    scene: &PyScene,
    hand_eye: Option<PyHandEye>,
    passes: usize,
    spacing: f64,
    height: Option<f64>,
    half_length: Option<f64>,
    aim_ratio: f64,
    speed: f64,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
    let he = hand_eye.map(|h| h.inner).unwrap_or_default();
    let p = s::SweepParams {
        passes,
        height,
        half_length,
        aim_ratio,
        spacing,
        speed,
        ..Default::default()
    };
    let t = run(py, || s::thesis_sweep(&scene.inner, &he, &p))?;
    traj_to_py(py, t)
}

/// Calibration poses spread in orientation around the scene's target, with a sweep of
/// `sweep` scans at each → (poses P × 6 mm/deg, segments (P−1) × 3).
#[pyfunction]
#[pyo3(signature = (scene, hand_eye=None, poses=30, sweep=10, spread_deg=35.0, distance=(0.75, 1.4), fan_deg=25.0,
                    offset=0.6, speed=20.0, seed=0))]
#[allow(clippy::too_many_arguments)]
fn calibration_trajectory<'py>(
    py: Python<'py>,
    scene: &PyScene,
    hand_eye: Option<PyHandEye>,
    poses: usize,
    sweep: usize,
    spread_deg: f64,
    distance: (f64, f64),
    fan_deg: f64,
    offset: f64,
    speed: f64,
    seed: u64,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
    let he = hand_eye.map(|h| h.inner).unwrap_or_default();
    let p = s::CalibPoses {
        poses,
        sweep,
        spread: spread_deg.to_radians(),
        distance,
        fan: fan_deg.to_radians(),
        offset,
        speed,
        seed,
    };
    let t = run(py, || s::calibration_trajectory(&scene.inner, &he, &p))?;
    traj_to_py(py, t)
}

/// The simulated rig on a trajectory; `run(start, stop)` scans a range of acquisitions
/// (so callers can show progress and stop between chunks; the result does not depend
/// on how the run is split).
#[pyclass(module = "lamina._lamina", name = "Simulation")]
pub struct PySimulation {
    bvh: Bvh,
    scanner: Scanner,
    hand_eye: HandEye,
    noise: Option<NoiseModel>,
    seed: u64,
    acq: s::Acquisitions,
    motion: s::ArmMotion,
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scene, poses, segments, scanner=None, hand_eye=None, noise=true, seed=0, noise_scale=1.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &PyScene,
        poses: PyReadonlyArray2<'_, f64>,
        segments: PyReadonlyArray2<'_, f64>,
        scanner: Option<PyScanner>,
        hand_eye: Option<PyHandEye>,
        noise: bool,
        seed: u64,
        noise_scale: f64,
    ) -> PyResult<Self> {
        let traj = traj_from_py(&poses, &segments)?;
        let scanner = scanner.map_or_else(Scanner::default, |s| s.inner);
        let scene = &scene.inner;
        let (bvh, acq, motion) = run(py, || {
            Ok((
                Bvh::build(&scene.ground_truth()),
                s::follow(&traj, &scanner)?,
                s::ArmMotion::new(&traj)?,
            ))
        })?;
        Ok(PySimulation {
            bvh,
            scanner,
            hand_eye: hand_eye.map(|h| h.inner).unwrap_or_default(),
            noise: (noise && noise_scale > 0.0).then(|| NoiseModel::lms400().scaled(noise_scale)),
            seed,
            acq,
            motion,
        })
    }
    /// Number of acquisitions.
    #[getter]
    fn n_scans(&self) -> usize {
        self.acq.poses.len()
    }
    #[getter]
    fn rays(&self) -> usize {
        self.scanner.rays()
    }
    /// Tool poses (S × 6, m and rad ZYZ) of every acquisition.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows_to_py(py, self.acq.poses.clone())
    }
    #[getter]
    fn stamps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.acq.stamps.clone())
    }
    /// Tool poses (n × 6, ZYZ) at times (s from the trajectory's start) along the whole
    /// trajectory, laser on or off; before the start and after the end the arm waits.
    fn arm_pose<'py>(
        &self,
        py: Python<'py>,
        times: numpy::PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = crate::convert::flat1(&times);
        rows_to_py(py, t.iter().map(|&s| self.motion.at(s)).collect())
    }
    /// Duration of the trajectory (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.motion.duration()
    }
    /// What the real rig could not have done.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.acq.warnings.clone()
    }
    /// Ranges of acquisitions start…stop−1 → (stop − start) × N. With `last_poses`
    /// ((stop − start) × 6), the tool moves during each scan from the acquisition's pose
    /// (at ray 0) to that pose (at ray N − 1) and every ray is cast from its own pose.
    #[pyo3(signature = (start, stop, threads=0, last_poses=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        start: usize,
        stop: usize,
        threads: usize,
        last_poses: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if start > stop || stop > self.acq.poses.len() {
            return Err(invalid(format!(
                "scan range {start}…{stop} outside 0…{}",
                self.acq.poses.len()
            )));
        }
        let sim = LaserSim {
            bvh: &self.bvh,
            scanner: self.scanner,
            hand_eye: self.hand_eye.clone(),
            noise: self.noise,
            seed: self.seed,
        };
        let poses = &self.acq.poses[start..stop];
        let last = last_poses.as_ref().map(|l| rows::<6>(l, "last_poses")).transpose()?;
        if let Some(l) = &last {
            if l.len() != poses.len() {
                return Err(invalid(format!("{} last poses for {} scans", l.len(), poses.len())));
            }
        }
        let r = run(py, || {
            with_threads(threads, || {
                Ok(match &last {
                    Some(l) => sim.run_moving(poses, l, start as u64),
                    None => sim.run(poses, start as u64),
                })
            })
        })?;
        matrix_to_py(py, r, stop - start, self.scanner.rays())
    }
}

/// A triangle mesh prepared for ray casting (the simulator's BVH).
#[pyclass(module = "lamina._lamina", name = "RayMesh")]
pub struct PyRayMesh {
    bvh: Bvh,
}

#[pymethods]
impl PyRayMesh {
    #[new]
    fn new(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        triangles: PyReadonlyArray2<'_, u32>,
    ) -> PyResult<Self> {
        let m = mesh_from_py(&vertices, &triangles)?;
        Ok(PyRayMesh {
            bvh: run(py, || Ok(Bvh::build(&m)))?,
        })
    }
    /// Nearest hits → (t: n, inf on a miss; triangle: n, -1 on a miss). Directions need
    /// not be unit; t is in units of their length.
    #[pyo3(signature = (origins, directions, t_max=f64::INFINITY, threads=0))]
    fn cast<'py>(
        &self,
        py: Python<'py>,
        origins: PyReadonlyArray2<'py, f64>,
        directions: PyReadonlyArray2<'py, f64>,
        t_max: f64,
        threads: usize,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i64>>)> {
        use rayon::prelude::*;
        let o = rows::<3>(&origins, "origins")?;
        let d = rows::<3>(&directions, "directions")?;
        if o.len() != d.len() {
            return Err(invalid("origins and directions must have the same length"));
        }
        let bvh = &self.bvh;
        let hits: Vec<(f64, i64)> = run(py, || {
            with_threads(threads, || {
                Ok(o.par_iter()
                    .zip(d.par_iter())
                    .with_min_len(1024)
                    .map(|(o, d)| {
                        bvh.cast(*o, *d, 0.0, t_max)
                            .map_or((f64::INFINITY, -1), |h| (h.t, h.triangle as i64))
                    })
                    .collect())
            })
        })?;
        let (t, i): (Vec<f64>, Vec<i64>) = hits.into_iter().unzip();
        Ok((vec_to_py(py, t), vec_to_py(py, i)))
    }
}

/// Seconds the rig model takes to run a trajectory (poses P × 6 mm/deg, segments (P−1) × 3).
#[pyfunction]
fn trajectory_duration(poses: PyReadonlyArray2<'_, f64>, segments: PyReadonlyArray2<'_, f64>) -> PyResult<f64> {
    let traj = traj_from_py(&poses, &segments)?;
    Ok(s::ArmMotion::new(&traj).map_err(crate::errors::to_py)?.duration())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(trajectory_duration, m)?)?;
    m.add_class::<PyScene>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyRayMesh>()?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(calibration_trajectory, m)?)?;
    Ok(())
}
