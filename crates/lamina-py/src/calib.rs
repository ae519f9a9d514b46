//! Bindings of `lamina::calib`: absolute orientation and the hand-eye calibration.

use crate::convert::{flat, mat3, rows};
use crate::errors::{invalid, run};
use crate::frames::PyHandEye;
use crate::scan::PyScanner;
use lamina::calib as c;
use lamina::scan::{ScanLog, Scanner};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The similarity mapping src onto dst → dict(rotation 3×3, translation, scale, rms).
#[pyfunction]
#[pyo3(signature = (src, dst, weights=None, scale=false, method="horn"))]
fn absolute_orientation<'py>(
    py: Python<'py>,
    src: PyReadonlyArray2<'py, f64>,
    dst: PyReadonlyArray2<'py, f64>,
    weights: Option<PyReadonlyArray1<'py, f64>>,
    scale: bool,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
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
    let out = PyDict::new(py);
    out.set_item("rotation", mat3(&r.rotation))?;
    out.set_item("translation", [r.translation.x, r.translation.y, r.translation.z])?;
    out.set_item("scale", r.scale)?;
    out.set_item("rms", r.rms)?;
    Ok(out)
}

/// Hand-eye calibration from a log (ranges S × N, poses S × 6) → (HandEye, report dict).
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
) -> PyResult<(PyHandEye, Bound<'py, PyDict>)> {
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
    let d = PyDict::new(py);
    match r.target {
        c::TargetEstimate::Sphere { centre, radius } => {
            d.set_item("target", "sphere")?;
            d.set_item("centre", centre)?;
            d.set_item("radius", radius)?;
        }
        c::TargetEstimate::Plane { normal, d: off } => {
            d.set_item("target", "plane")?;
            d.set_item("normal", normal)?;
            d.set_item("d", off)?;
        }
    }
    d.set_item("std_translation", r.std_translation)?;
    d.set_item("std_rotation", r.std_rotation)?;
    d.set_item("std_range_offset", r.std_range_offset)?;
    d.set_item("rms", r.rms)?;
    d.set_item("initial_rms", r.initial_rms)?;
    d.set_item("scans", r.scans)?;
    d.set_item("points", r.points)?;
    d.set_item("rounds", r.rounds)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("converged", r.converged)?;
    d.set_item("condition", r.condition)?;
    d.set_item("lever", r.lever)?;
    let dirs = PyList::empty(py);
    for x in &r.directions {
        let e = PyDict::new(py);
        e.set_item("vector", x.vector.clone())?;
        e.set_item("ratio", x.ratio)?;
        e.set_item("std", x.std)?;
        e.set_item(
            "kind",
            match x.kind {
                c::Observability::Observable => "observable",
                c::Observability::Weak => "weak",
                c::Observability::Unobservable => "unobservable",
            },
        )?;
        e.set_item("description", &x.description)?;
        e.set_item("advice", &x.advice)?;
        dirs.append(e)?;
    }
    d.set_item("directions", dirs)?;
    Ok((PyHandEye { inner: r.hand_eye }, d))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(absolute_orientation, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    Ok(())
}
