//! Bindings of `lamina::eval`: a mesh against the truth, and a mesh's topology, as records.

use crate::convert::{mesh_from_py, opt_rows3};
use crate::errors::{run, with_threads};
use crate::types::{list, record};
use lamina::eval as e;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

record! {
    /// A mesh's topology: counts, manifoldness, boundary loops, components, watertight,
    /// oriented, self-intersections, genus (None when not a closed orientable manifold)
    /// and Euler characteristic.
    Topology as "Topology" {
        vertices: usize,
        faces: usize,
        edges: usize,
        degenerate_faces: usize,
        components: usize,
        boundary_edges: usize,
        boundary_loops: usize,
        non_manifold_edges: usize,
        non_manifold_vertices: usize,
        edge_manifold: bool,
        vertex_manifold: bool,
        watertight: bool,
        oriented: bool,
        self_intersections: usize,
        genus: Option<i64>,
        euler_characteristic: i64,
    }
}

impl From<e::Topology> for Topology {
    fn from(t: e::Topology) -> Self {
        Topology {
            vertices: t.vertices,
            faces: t.faces,
            edges: t.edges,
            degenerate_faces: t.degenerate_faces,
            components: t.components,
            boundary_edges: t.boundary_edges,
            boundary_loops: t.boundary_loops,
            non_manifold_edges: t.non_manifold_edges,
            non_manifold_vertices: t.non_manifold_vertices,
            edge_manifold: t.edge_manifold,
            vertex_manifold: t.vertex_manifold,
            watertight: t.watertight,
            oriented: t.oriented,
            self_intersections: t.self_intersections,
            genus: t.genus,
            euler_characteristic: t.euler_characteristic,
        }
    }
}

record! {
    /// The F-score at one distance τ (m): precision, recall and their harmonic mean.
    FScore as "FScore" {
        tau: f64,
        precision: f64,
        recall: f64,
        f: f64,
    }
}

record! {
    /// A mesh against the truth (docs/evaluation.md): distances in metres, the F-scores,
    /// normal consistency (None without normals), the truth's bounding-box diagonal, the
    /// sample counts, and the mesh's topology.
    MeshEvaluation as "MeshEvaluation" {
        accuracy: f64,
        completeness: f64,
        chamfer_l1: f64,
        hausdorff: f64,
        fscore: Vec<Py<FScore>>,
        normal_consistency: Option<f64>,
        diagonal: f64,
        mesh_samples: usize,
        truth_samples: usize,
        topology: Py<Topology>,
    }
}

/// Topology of a mesh.
#[pyfunction]
fn mesh_topology<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
) -> PyResult<Topology> {
    let m = mesh_from_py(&vertices, &faces)?;
    Ok(run(py, || Ok(e::topology(&m)))?.into())
}

/// A mesh against the truth (a mesh, or points with optional normals) → MeshEvaluation.
#[pyfunction]
#[pyo3(signature = (vertices, faces, truth_vertices, truth_faces=None, truth_normals=None, samples=100_000, seed=0, taus=vec![0.001, 0.002, 0.005], threads=0))]
#[allow(clippy::too_many_arguments)]
fn evaluate_mesh<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    truth_vertices: PyReadonlyArray2<'py, f64>,
    truth_faces: Option<PyReadonlyArray2<'py, u32>>,
    truth_normals: Option<PyReadonlyArray2<'py, f64>>,
    samples: usize,
    seed: u64,
    taus: Vec<f64>,
    threads: usize,
) -> PyResult<MeshEvaluation> {
    let m = mesh_from_py(&vertices, &faces)?;
    let truth = match truth_faces {
        Some(f) if f.as_array().shape()[0] > 0 => e::Truth::Mesh(mesh_from_py(&truth_vertices, &f)?),
        _ => e::Truth::Points {
            points: crate::convert::rows::<3>(&truth_vertices, "truth_vertices")?.into_owned(),
            normals: opt_rows3(truth_normals, "truth_normals")?,
        },
    };
    let (a, t) = run(py, || {
        with_threads(threads, || {
            Ok((e::accuracy(&m, &truth, samples, seed, &taus)?, e::topology(&m)))
        })
    })?;
    let fscore = a.fscores.iter().map(|f| FScore {
        tau: f.tau,
        precision: f.precision,
        recall: f.recall,
        f: f.f,
    });
    Ok(MeshEvaluation {
        accuracy: a.accuracy,
        completeness: a.completeness,
        chamfer_l1: a.chamfer_l1,
        hausdorff: a.hausdorff,
        fscore: list(py, fscore.collect())?,
        normal_consistency: a.normal_consistency,
        diagonal: a.diagonal,
        mesh_samples: a.mesh_samples,
        truth_samples: a.truth_samples,
        topology: Py::new(py, Topology::from(t))?,
    })
}

/// Exact distance of each point (n × 3) to a triangle mesh.
#[pyfunction]
#[pyo3(signature = (points, vertices, triangles, threads=0))]
fn point_mesh_distance<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    vertices: PyReadonlyArray2<'py, f64>,
    triangles: numpy::PyReadonlyArray2<'py, u32>,
    threads: usize,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let m = mesh_from_py(&vertices, &triangles)?;
    let p = crate::convert::rows::<3>(&points, "points")?;
    let d = run(py, || with_threads(threads, || e::point_distances(&m, &p)))?;
    Ok(crate::convert::vec_to_py(py, d))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(point_mesh_distance, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_topology, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_mesh, m)?)?;
    m.add_class::<Topology>()?;
    m.add_class::<FScore>()?;
    m.add_class::<MeshEvaluation>()?;
    Ok(())
}
