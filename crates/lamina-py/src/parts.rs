//! Bindings of `lamina::parts`: Reeb-graph parts of a mesh.

use crate::convert::{mesh_from_py, vec_to_py};
use crate::errors::run;
use crate::types::{list, record};
use lamina::parts as p;
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

record! {
    /// A node of the Reeb graph: its μ band and the interval (lo, hi) it covers, its area
    /// (m²), centroid and part.
    ReebNode as "ReebNode" {
        band: usize,
        mu: (f64, f64),
        area: f64,
        centroid: [f64; 3],
        part: u32,
    }
}

record! {
    /// A mesh's parts: μ per vertex, the part of each face, the number of parts, the
    /// Reeb graph's nodes and arcs (node index pairs).
    Parts as "Parts" {
        mu: Py<PyArray1<f64>>,
        face_part: Py<PyArray1<u32>>,
        parts: usize,
        persistence_threshold: f64,
        nodes: Vec<Py<ReebNode>>,
        arcs: Vec<(u32, u32)>,
    }
}

/// Parts of a mesh (docs/parts.md).
#[pyfunction]
#[pyo3(signature = (vertices, faces, bases=150, levels=16, min_area=0.03))]
fn segment_parts(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    faces: PyReadonlyArray2<'_, u32>,
    bases: usize,
    levels: usize,
    min_area: f64,
) -> PyResult<Parts> {
    let m = mesh_from_py(&vertices, &faces)?;
    let opts = p::PartOptions {
        bases,
        levels,
        min_area,
    };
    let r = run(py, || p::segment_parts(&m, &opts))?;
    let nodes = r.nodes.iter().map(|n| ReebNode {
        band: n.band,
        mu: n.mu,
        area: n.area,
        centroid: n.centroid,
        part: n.part,
    });
    Ok(Parts {
        mu: vec_to_py(py, r.mu).unbind(),
        face_part: vec_to_py(py, r.face_part).unbind(),
        parts: r.parts,
        persistence_threshold: r.persistence_threshold,
        nodes: list(py, nodes.collect())?,
        arcs: r.arcs,
    })
}

/// Geodesic distances over a mesh's surface from vertex `source` by fast marching across
/// the faces, `refine`d or not (docs/parts.md); infinity off its component.
#[pyfunction]
#[pyo3(signature = (vertices, faces, source, refine=true))]
fn geodesic_distances<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    source: u32,
    refine: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = mesh_from_py(&vertices, &faces)?;
    let d = run(py, || p::geodesic_distances(&m, source, refine))?;
    Ok(vec_to_py(py, d))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(segment_parts, m)?)?;
    m.add_function(wrap_pyfunction!(geodesic_distances, m)?)?;
    m.add_class::<ReebNode>()?;
    m.add_class::<Parts>()?;
    Ok(())
}
