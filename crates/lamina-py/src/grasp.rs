//! Bindings of `lamina::grasp`: antipodal grasps for a parallel-jaw gripper.

use crate::convert::pose_rows;
use crate::errors::{invalid, run};
use crate::io::mesh_from_py;
use lamina::frames::matrix_to_zyz;
use lamina::grasp as g;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The default gripper (Schunk PG 70) as TOML text.
#[pyfunction]
fn default_gripper_toml() -> String {
    g::Gripper::default().to_toml_string()
}

/// Grasps on one mesh (faces labelled by `parts`), avoiding `obstacles` ([(V, F), …]) and
/// the table → dict(grasps: [dict], mass, centre_of_mass, antipodal, collision_free).
#[pyfunction]
#[pyo3(signature = (vertices, faces, parts=None, obstacles=vec![], gripper_toml=None, gripper_file="gripper",
                    friction=0.4, table_z=None, samples=2000, approaches=12, clearance=0.005, density=500.0,
                    mass=None, per_part=10, seed=0))]
#[allow(clippy::too_many_arguments)]
fn plan_grasps<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    parts: Option<PyReadonlyArray1<'py, u32>>,
    obstacles: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, u32>)>,
    gripper_toml: Option<String>,
    gripper_file: &str,
    friction: f64,
    table_z: Option<f64>,
    samples: usize,
    approaches: usize,
    clearance: f64,
    density: f64,
    mass: Option<f64>,
    per_part: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = mesh_from_py(&vertices, &faces)?;
    let obs = obstacles
        .iter()
        .map(|(v, f)| mesh_from_py(v, f))
        .collect::<PyResult<Vec<_>>>()?;
    let labels: Option<Vec<u32>> = parts.map(|p| p.as_array().iter().copied().collect());
    let gripper = match gripper_toml {
        None => g::Gripper::default(),
        Some(t) => g::Gripper::from_toml_str(&t, gripper_file).map_err(crate::errors::to_py)?,
    };
    if !(samples <= 1_000_000 && approaches <= 360) {
        return Err(invalid("samples ≤ 10⁶ and approaches ≤ 360"));
    }
    let opts = g::GraspOptions {
        friction,
        table_z,
        samples,
        approaches,
        clearance,
        density,
        mass,
        per_part,
        seed,
        ..Default::default()
    };
    let plan = run(py, || g::plan_grasps(&m, labels.as_deref(), &obs, &gripper, &opts))?;
    let out = PyDict::new(py);
    let list = PyList::empty(py);
    for x in &plan.grasps {
        let d = PyDict::new(py);
        let t = x.pose.translation.vector;
        let q = x.pose.rotation;
        let r = q.to_rotation_matrix();
        let zyz = matrix_to_zyz(r.matrix());
        d.set_item("part", x.part)?;
        d.set_item("score", x.score)?;
        d.set_item("position", [t.x, t.y, t.z])?;
        d.set_item("quaternion_xyzw", [q.i, q.j, q.k, q.w])?;
        d.set_item("zyz_deg", zyz.map(f64::to_degrees))?;
        d.set_item("matrix", pose_rows(&x.pose))?;
        let (ax, ap) = (r * nalgebra::Vector3::x(), r * nalgebra::Vector3::z());
        d.set_item("closing_axis", [ax.x, ax.y, ax.z])?;
        d.set_item("approach", [ap.x, ap.y, ap.z])?;
        d.set_item("opening", x.opening)?;
        d.set_item("width", x.width)?;
        d.set_item("contacts", x.contacts)?;
        d.set_item("normals", x.normals)?;
        d.set_item("friction_angle_deg", x.friction_angle.to_degrees())?;
        d.set_item("force", x.force)?;
        list.append(d)?;
    }
    out.set_item("grasps", list)?;
    out.set_item("mass", plan.mass)?;
    out.set_item("centre_of_mass", plan.centre_of_mass)?;
    out.set_item("antipodal", plan.antipodal)?;
    out.set_item("collision_free", plan.collision_free)?;
    out.set_item("gripper", gripper.name)?;
    Ok(out)
}

/// The gripper's fingers and palm at `opening` as (centre, half extents) boxes in the
/// gripper frame, the swept volume `behind` included (`Gripper::boxes`).
#[pyfunction]
#[pyo3(signature = (opening, behind=0.0, gripper_toml=None))]
fn gripper_boxes(opening: f64, behind: f64, gripper_toml: Option<String>) -> PyResult<Vec<([f64; 3], [f64; 3])>> {
    let gr = match gripper_toml {
        None => g::Gripper::default(),
        Some(t) => g::Gripper::from_toml_str(&t, "gripper").map_err(crate::errors::to_py)?,
    };
    Ok(gr.boxes(opening, behind).to_vec())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(gripper_boxes, m)?)?;
    m.add_function(wrap_pyfunction!(default_gripper_toml, m)?)?;
    m.add_function(wrap_pyfunction!(plan_grasps, m)?)?;
    Ok(())
}
