//! Bindings of `lamina::parts`: Reeb-graph parts of a mesh.

use crate::convert::vec_to_py;
use crate::errors::run;
use crate::io::mesh_from_py;
use lamina::parts as p;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Parts of a mesh → dict(mu per vertex, face_part, parts, nodes [dict], arcs [(a, b)]).
#[pyfunction]
#[pyo3(signature = (vertices, faces, bases=150, levels=16, min_area=0.03))]
fn segment_parts<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    bases: usize,
    levels: usize,
    min_area: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = mesh_from_py(&vertices, &faces)?;
    let opts = p::PartOptions {
        bases,
        levels,
        min_area,
    };
    let r = run(py, || p::segment_parts(&m, &opts))?;
    let d = PyDict::new(py);
    d.set_item("mu", vec_to_py(py, r.mu))?;
    d.set_item("face_part", vec_to_py(py, r.face_part))?;
    d.set_item("parts", r.parts)?;
    let nodes = PyList::empty(py);
    for n in &r.nodes {
        let x = PyDict::new(py);
        x.set_item("band", n.band)?;
        x.set_item("mu", n.mu)?;
        x.set_item("area", n.area)?;
        x.set_item("centroid", n.centroid)?;
        x.set_item("part", n.part)?;
        nodes.append(x)?;
    }
    d.set_item("nodes", nodes)?;
    d.set_item("arcs", r.arcs)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(segment_parts, m)?)?;
    Ok(())
}
