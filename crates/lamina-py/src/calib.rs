//! Bindings of `lamina::calib`: absolute orientation and the hand-eye calibration.

use crate::convert::{flat, mat3, rows};
use crate::errors::{invalid, run};
use crate::frames::PyHandEye;
use crate::scan::PyScanner;
use crate::types::{list, record};
use lamina::calib as c;
use lamina::scan::{ScanLog, Scanner};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

record! {
    /// The similarity dst ≈ scale · rotation · src + translation, and its RMS residual (m).
    Similarity as "Similarity" {
        rotation: [[f64; 3]; 3],
        translation: [f64; 3],
        scale: f64,
        rms: f64,
    }
}

record! {
    /// A direction of the hand-eye's parameter space: its unit vector, its information
    /// ratio to the best direction, its standard deviation (None when unobservable),
    /// kind (observable | weak | unobservable), what it moves, and advice.
    Direction as "Direction" {
        vector: Vec<f64>,
        ratio: f64,
        std: Option<f64>,
        kind: &'static str,
        description: String,
        advice: String,
    }
}

record! {
    /// A hand-eye calibration's report (docs/calibration.md): the target found (a sphere's
    /// centre and radius, or a plane's unit normal and offset d; the other pair None), the
    /// standard deviations of the translation (m) and the rotation (rad) about the tool
    /// axes (None when unobservable) and of the range offset, residuals before and after
    /// (m), counts, convergence, the condition number and lever, and the directions.
    CalibrationReport as "CalibrationReport" {
        target: &'static str,
        centre: Option<[f64; 3]>,
        radius: Option<f64>,
        normal: Option<[f64; 3]>,
        d: Option<f64>,
        std_translation: [Option<f64>; 3],
        std_rotation: [Option<f64>; 3],
        std_range_offset: Option<f64>,
        rms: f64,
        initial_rms: f64,
        scans: usize,
        points: usize,
        rounds: usize,
        iterations: usize,
        converged: bool,
        condition: f64,
        lever: f64,
        directions: Vec<Py<Direction>>,
    }
}

/// The similarity mapping src onto dst (Horn's or Umeyama's closed form).
#[pyfunction]
#[pyo3(signature = (src, dst, weights=None, scale=false, method="horn"))]
fn absolute_orientation<'py>(
    py: Python<'py>,
    src: PyReadonlyArray2<'py, f64>,
    dst: PyReadonlyArray2<'py, f64>,
    weights: Option<PyReadonlyArray1<'py, f64>>,
    scale: bool,
    method: &str,
) -> PyResult<Similarity> {
    let m = match method {
        "horn" => c::Method::Horn,
        "umeyama" => c::Method::Umeyama,
        other => return Err(invalid(format!("method must be 'horn' or 'umeyama', got '{other}'"))),
    };
    let (s, d) = (
        rows::<3>(&src, "src")?.into_owned(),
        rows::<3>(&dst, "dst")?.into_owned(),
    );
    let w: Option<Vec<f64>> = weights.map(|w| w.as_array().iter().copied().collect());
    let r = run(py, || c::absolute_orientation(&s, &d, w.as_deref(), scale, m))?;
    Ok(Similarity {
        rotation: mat3(&r.rotation),
        translation: [r.translation.x, r.translation.y, r.translation.z],
        scale: r.scale,
        rms: r.rms,
    })
}

/// Hand-eye calibration from a log (ranges S × N, poses S × 6) → (HandEye, CalibrationReport).
#[pyfunction]
#[pyo3(signature = (ranges, poses, target="plane", radius=None, initial=None, scanner=None, range_offset=false,
                    huber=0.01, initial_band=0.05, weak_std=2.5e-4, seed=0))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    ranges: PyReadonlyArray2<'py, f64>,
    poses: PyReadonlyArray2<'py, f64>,
    target: &str,
    radius: Option<f64>,
    initial: Option<PyHandEye>,
    scanner: Option<PyScanner>,
    range_offset: bool,
    huber: f64,
    initial_band: f64,
    weak_std: f64,
    seed: u64,
) -> PyResult<(PyHandEye, CalibrationReport)> {
    let target = match (target, radius) {
        ("plane", None) => c::Target::Plane,
        ("sphere", Some(r)) => c::Target::Sphere { radius: r },
        ("sphere", None) => return Err(invalid("a sphere target needs its radius")),
        ("plane", Some(_)) => return Err(invalid("a plane target takes no radius")),
        (other, _) => return Err(invalid(format!("target must be 'sphere' or 'plane', got '{other}'"))),
    };
    let log = ScanLog {
        rays: ranges.as_array().shape()[1],
        ranges: flat(&ranges).into_owned(),
        poses: rows::<6>(&poses, "poses")?.into_owned(),
        stamps: vec![f64::NAN; poses.as_array().shape()[0]],
    };
    let sc = scanner.map_or_else(Scanner::default, |s| s.inner);
    let init = initial.map(|h| h.inner).unwrap_or_default();
    let opts = c::CalibOptions {
        target,
        range_offset,
        huber,
        initial_band,
        weak_std,
        seed,
        ..Default::default()
    };
    let r = run(py, || c::calibrate(&log, &sc, &init, &opts))?;
    let (target, centre, radius, normal, d) = match r.target {
        c::TargetEstimate::Sphere { centre, radius } => ("sphere", Some(centre), Some(radius), None, None),
        c::TargetEstimate::Plane { normal, d } => ("plane", None, None, Some(normal), Some(d)),
    };
    let directions = r.directions.into_iter().map(|x| Direction {
        vector: x.vector,
        ratio: x.ratio,
        std: x.std,
        kind: match x.kind {
            c::Observability::Observable => "observable",
            c::Observability::Weak => "weak",
            c::Observability::Unobservable => "unobservable",
        },
        description: x.description,
        advice: x.advice,
    });
    let report = CalibrationReport {
        target,
        centre,
        radius,
        normal,
        d,
        std_translation: r.std_translation,
        std_rotation: r.std_rotation,
        std_range_offset: r.std_range_offset,
        rms: r.rms,
        initial_rms: r.initial_rms,
        scans: r.scans,
        points: r.points,
        rounds: r.rounds,
        iterations: r.iterations,
        converged: r.converged,
        condition: r.condition,
        lever: r.lever,
        directions: list(py, directions.collect())?,
    };
    Ok((PyHandEye { inner: r.hand_eye }, report))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(absolute_orientation, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_class::<Similarity>()?;
    m.add_class::<Direction>()?;
    m.add_class::<CalibrationReport>()?;
    Ok(())
}
