//! Bindings of `lamina::motion`: the arm model, its kinematics, and the pick plan.

use crate::convert::{mesh_from_py, pose_rows};
use crate::errors::{invalid, run};
use crate::types::record;
use lamina::frames::pose_from_matrix4;
use lamina::grasp::Gripper;
use lamina::motion as mo;
use nalgebra::Matrix4;
use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

record! {
    /// An arm model: its name, DH rows (a, α, d, θ offset; m, rad), joint limits (rad),
    /// top joint speeds (rad/s), link radii for collisions (m) and home configuration.
    ArmModel as "ArmModel" {
        name: String,
        dh: Vec<(f64, f64, f64, f64)>,
        limits: Vec<(f64, f64)>,
        max_speed: [f64; 6],
        radii: [f64; 4],
        home: [f64; 6],
    }
}

record! {
    /// A pick plan: samples n × 9 (t, q1…q6, gripper opening, phase), the grasp used
    /// (index into the grasps given) and whether it was turned by 180°, the grasp and
    /// place TCP poses (4 × 4 rows), each phase's end time (s), and why earlier grasps
    /// were passed over.
    PickPlan as "PickPlan" {
        samples: Py<PyArray2<f64>>,
        grasp: usize,
        flipped: bool,
        grasp_tcp: Vec<[f64; 4]>,
        place_tcp: Vec<[f64; 4]>,
        phase_end: [f64; 5],
        rejected: Vec<String>,
    }
}

fn pose(m: [[f64; 4]; 4]) -> PyResult<nalgebra::Isometry3<f64>> {
    let mm = Matrix4::from_fn(|i, j| m[i][j]);
    pose_from_matrix4(&mm, 1e-6).map_err(crate::errors::to_py)
}

fn gripper(text: Option<String>) -> PyResult<Gripper> {
    match text {
        None => Ok(Gripper::default()),
        Some(t) => Gripper::from_toml_str(&t, "gripper").map_err(crate::errors::to_py),
    }
}

/// The default arm (the thesis's Comau Smart Six).
#[pyfunction]
fn arm_model() -> ArmModel {
    let a = mo::Arm::smart_six();
    ArmModel {
        dh: a.dh.iter().map(|r| (r.a, r.alpha, r.d, r.offset)).collect(),
        limits: a.limits.to_vec(),
        max_speed: a.max_speed,
        radii: a.radii,
        home: a.home(),
        name: a.name,
    }
}

/// Frames 0 (base) … 6 (flange) of the default arm at `q`, as 4 × 4 matrices.
#[pyfunction]
fn arm_frames(q: [f64; 6]) -> Vec<Vec<[f64; 4]>> {
    mo::Arm::smart_six().frames(&q).iter().map(pose_rows).collect()
}

/// Every IK solution for the flange pose `flange` (4 × 4), nearest to `reference` first.
#[pyfunction]
fn arm_ik(flange: [[f64; 4]; 4], reference: [f64; 6]) -> PyResult<Vec<[f64; 6]>> {
    Ok(mo::Arm::smart_six().ik(&pose(flange)?, &reference))
}

/// The TCP's depth along the flange z for a gripper (TOML text; default the PG 70).
#[pyfunction]
#[pyo3(signature = (gripper_toml=None))]
fn tcp_depth(gripper_toml: Option<String>) -> PyResult<f64> {
    Ok(mo::tcp_depth(&gripper(gripper_toml)?))
}

/// Plans the pick of `objects[target]` (meshes [(V, F)]) with the first workable grasp of
/// `grasps` ([(4 × 4 TCP pose, opening)]) so that `reference` ends at `goal` → PickPlan.
#[pyfunction]
#[pyo3(signature = (objects, target, grasps, reference, goal, table_z=None, start=None, gripper_toml=None,
                    approach=0.08, lift=0.10, release_gap=0.0, rate=100.0, margin=0.01,
                    speeds=(0.4, 0.04, 0.05, 0.4, 0.04), seed=0, max_iterations=4000, max_grasps=12))]
#[allow(clippy::too_many_arguments)]
fn plan_pick<'py>(
    py: Python<'py>,
    objects: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, u32>)>,
    target: usize,
    grasps: Vec<([[f64; 4]; 4], f64)>,
    reference: [f64; 3],
    goal: [f64; 3],
    table_z: Option<f64>,
    start: Option<[f64; 6]>,
    gripper_toml: Option<String>,
    approach: f64,
    lift: f64,
    release_gap: f64,
    rate: f64,
    margin: f64,
    speeds: (f64, f64, f64, f64, f64),
    seed: u64,
    max_iterations: usize,
    max_grasps: usize,
) -> PyResult<PickPlan> {
    let meshes = objects
        .iter()
        .map(|(v, f)| mesh_from_py(v, f))
        .collect::<PyResult<Vec<_>>>()?;
    let targets = grasps
        .iter()
        .map(|(m, w)| {
            Ok(mo::GraspTarget {
                tcp: pose(*m)?,
                opening: *w,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let g = gripper(gripper_toml)?;
    if !(rate > 0.0 && rate <= 10_000.0 && max_iterations <= 1_000_000) {
        return Err(invalid("rate must be in (0, 10 000] Hz and max_iterations ≤ 10⁶"));
    }
    let arm = mo::Arm::smart_six();
    let start = start.unwrap_or_else(|| arm.home());
    let o = mo::PickOptions {
        approach,
        lift,
        release_gap,
        rate,
        margin,
        speeds: mo::PhaseSpeeds {
            approach: speeds.0,
            pregrasp: speeds.1,
            lift: speeds.2,
            transfer: speeds.3,
            lower: speeds.4,
        },
        rrt: mo::RrtOptions {
            seed,
            max_iterations,
            ..Default::default()
        },
        max_grasps,
        ..Default::default()
    };
    let plan = run(py, || {
        let world = mo::World::new(&meshes, table_z, margin)?;
        mo::plan_pick(&arm, &g, &world, target, &targets, reference, goal, &start, &o)
    })?;
    let rows: Vec<Vec<f64>> = plan
        .samples
        .iter()
        .map(|s| {
            let mut r = vec![s.t];
            r.extend_from_slice(&s.q);
            r.push(s.gripper);
            r.push(s.phase as f64);
            r
        })
        .collect();
    Ok(PickPlan {
        samples: PyArray2::from_vec2(py, &rows)
            .map_err(|e| invalid(e.to_string()))?
            .unbind(),
        grasp: plan.grasp,
        flipped: plan.flipped,
        grasp_tcp: pose_rows(&plan.grasp_tcp),
        place_tcp: pose_rows(&plan.place_tcp),
        phase_end: plan.phase_end,
        rejected: plan.rejected,
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(arm_model, m)?)?;
    m.add_function(wrap_pyfunction!(arm_frames, m)?)?;
    m.add_function(wrap_pyfunction!(arm_ik, m)?)?;
    m.add_function(wrap_pyfunction!(tcp_depth, m)?)?;
    m.add_function(wrap_pyfunction!(plan_pick, m)?)?;
    m.add_class::<ArmModel>()?;
    m.add_class::<PickPlan>()?;
    Ok(())
}
