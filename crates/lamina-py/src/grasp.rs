//! Bindings of `lamina::grasp`: antipodal grasps for a parallel-jaw gripper.

use crate::convert::{mesh_from_py, pose_rows};
use crate::errors::{invalid, run};
use crate::types::{list, record};
use lamina::frames::matrix_to_zyz;
use lamina::grasp as g;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

record! {
    /// One grasp: its part and score, the gripper pose (position, quaternion x y z w,
    /// ZYZ degrees, 4 × 4 rows), closing axis and approach in the base frame, opening and
    /// object width (m), the two contacts and their normals, the friction angle used
    /// (degrees) and the squeeze force (N).
    Grasp as "Grasp" {
        part: u32,
        score: f64,
        position: [f64; 3],
        quaternion_xyzw: [f64; 4],
        zyz_deg: [f64; 3],
        matrix: Vec<[f64; 4]>,
        closing_axis: [f64; 3],
        approach: [f64; 3],
        opening: f64,
        width: f64,
        contacts: [[f64; 3]; 2],
        normals: [[f64; 3]; 2],
        friction_angle_deg: f64,
        force: f64,
    }
}

record! {
    /// Grasps on one mesh, best first per part, with the mass (kg) and centre of mass they
    /// assume, how many antipodal pairs were found and how many were collision-free, and
    /// the gripper's name.
    GraspPlan as "GraspPlan" {
        grasps: Vec<Py<Grasp>>,
        mass: f64,
        centre_of_mass: [f64; 3],
        antipodal: usize,
        collision_free: usize,
        gripper: String,
    }
}

/// The default gripper (Schunk PG 70) as TOML text.
#[pyfunction]
fn default_gripper_toml() -> String {
    g::Gripper::default().to_toml_string()
}

/// Grasps on one mesh (faces labelled by `parts`), avoiding `obstacles` ([(V, F), …]) and
/// the table → GraspPlan.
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
) -> PyResult<GraspPlan> {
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
    let grasps = plan.grasps.iter().map(|x| {
        let t = x.pose.translation.vector;
        let q = x.pose.rotation;
        let r = q.to_rotation_matrix();
        let (ax, ap) = (r * nalgebra::Vector3::x(), r * nalgebra::Vector3::z());
        Grasp {
            part: x.part,
            score: x.score,
            position: [t.x, t.y, t.z],
            quaternion_xyzw: [q.i, q.j, q.k, q.w],
            zyz_deg: matrix_to_zyz(r.matrix()).map(f64::to_degrees),
            matrix: pose_rows(&x.pose),
            closing_axis: [ax.x, ax.y, ax.z],
            approach: [ap.x, ap.y, ap.z],
            opening: x.opening,
            width: x.width,
            contacts: x.contacts,
            normals: x.normals,
            friction_angle_deg: x.friction_angle.to_degrees(),
            force: x.force,
        }
    });
    Ok(GraspPlan {
        grasps: list(py, grasps.collect())?,
        mass: plan.mass,
        centre_of_mass: plan.centre_of_mass,
        antipodal: plan.antipodal,
        collision_free: plan.collision_free,
        gripper: gripper.name,
    })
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
    m.add_class::<Grasp>()?;
    m.add_class::<GraspPlan>()?;
    Ok(())
}
