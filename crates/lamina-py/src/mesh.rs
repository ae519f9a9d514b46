//! Bindings of the meshers (`lamina::mesh`): numpy in, a dict with the mesh out.

use crate::convert::{flat1, rows, rows_to_py, vec_to_py};
use crate::errors::{invalid, run};
use lamina::geom::Cloud;
use lamina::mesh as m;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A mesher's output as a dict: vertices, faces and the cloud index of each vertex.
fn mesh_dict(py: Python<'_>, mesh: lamina::geom::TriMesh, source: Vec<u32>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("vertices", rows_to_py(py, mesh.vertices)?)?;
    d.set_item("faces", rows_to_py(py, mesh.triangles)?)?;
    d.set_item("source", vec_to_py(py, source.into_iter().map(i64::from).collect()))?;
    Ok(d)
}

/// A cloud with its scan grid and viewpoints, checked for one entry per point.
fn grid_cloud(
    points: &PyReadonlyArray2<'_, f64>,
    scan: &PyReadonlyArray1<'_, u32>,
    ray: &PyReadonlyArray1<'_, u32>,
    viewpoints: &PyReadonlyArray2<'_, f64>,
) -> PyResult<Cloud> {
    let cloud = Cloud {
        points: rows::<3>(points, "points")?.into_owned(),
        viewpoints: Some(rows::<3>(viewpoints, "viewpoints")?.into_owned()),
        scan: Some(flat1(scan).into_owned()),
        ray: Some(flat1(ray).into_owned()),
        ..Default::default()
    };
    if cloud.scan.as_ref().map(Vec::len) != Some(cloud.len()) || cloud.ray.as_ref().map(Vec::len) != Some(cloud.len()) {
        return Err(invalid("scan and ray need one entry per point"));
    }
    Ok(cloud)
}

/// A grid mesher's result as a dict: the mesh, the pass of each triangle and what the
/// tests and the pass merging did.
#[allow(clippy::too_many_arguments)]
fn grid_mesher<'py>(
    py: Python<'py>,
    mesher: fn(&Cloud, &m::GridMeshParams) -> lamina::Result<m::GridMesh>,
    points: PyReadonlyArray2<'py, f64>,
    scan: PyReadonlyArray1<'py, u32>,
    ray: PyReadonlyArray1<'py, u32>,
    viewpoints: PyReadonlyArray2<'py, f64>,
    p: m::GridMeshParams,
) -> PyResult<Bound<'py, PyDict>> {
    let cloud = grid_cloud(&points, &scan, &ray, &viewpoints)?;
    let r = run(py, || mesher(&cloud, &p))?;
    let d = mesh_dict(py, r.mesh, r.source)?;
    d.set_item("pass", vec_to_py(py, r.pass))?;
    d.set_item("max_edge", r.max_edge)?;
    d.set_item("passes", r.passes)?;
    d.set_item("rejected_edge", r.rejected_edge)?;
    d.set_item("rejected_view", r.rejected_view)?;
    d.set_item("rejected_overlap", r.merge.rejected_overlap)?;
    d.set_item("zipped_seams", r.merge.zipped_seams)?;
    d.set_item("zip_triangles", r.merge.zip_triangles)?;
    d.set_item("open_seams", r.merge.open_seams)?;
    Ok(d)
}

/// The scan-grid mesher → dict(vertices, faces, source, pass, max_edge, passes,
/// rejected_edge, rejected_view, rejected_overlap, zipped_seams, zip_triangles, open_seams).
#[pyfunction]
#[pyo3(signature = (points, scan, ray, viewpoints, max_edge=None, min_view_cos=0.1, overlap=None, pass_jump=20.0, zip=true))]
#[allow(clippy::too_many_arguments)]
fn scan_grid_mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    scan: PyReadonlyArray1<'py, u32>,
    ray: PyReadonlyArray1<'py, u32>,
    viewpoints: PyReadonlyArray2<'py, f64>,
    max_edge: Option<f64>,
    min_view_cos: f64,
    overlap: Option<f64>,
    pass_jump: f64,
    zip: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let p = m::GridMeshParams {
        max_edge,
        min_view_cos,
        overlap,
        pass_jump,
        zip,
    };
    grid_mesher(py, m::scan_grid_mesh, points, scan, ray, viewpoints, p)
}

/// Watertight closing (signed distance from the rays with free-space carving, marching
/// tetrahedra) → (vertices, faces).
#[pyfunction]
#[pyo3(signature = (points, viewpoints, voxel=0.0025, truncation=0.01, floor=None, max_vertices=64_000_000, shadow_depth=0.03, min_component=0.0, scan=None, ray=None))]
#[allow(clippy::too_many_arguments)]
fn watertight_mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    viewpoints: PyReadonlyArray2<'py, f64>,
    voxel: f64,
    truncation: f64,
    floor: Option<f64>,
    max_vertices: usize,
    shadow_depth: f64,
    min_component: f64,
    scan: Option<PyReadonlyArray1<'py, u32>>,
    ray: Option<PyReadonlyArray1<'py, u32>>,
) -> PyResult<(Bound<'py, numpy::PyArray2<f64>>, Bound<'py, numpy::PyArray2<u32>>)> {
    let cloud = Cloud {
        points: rows::<3>(&points, "points")?.into_owned(),
        viewpoints: Some(rows::<3>(&viewpoints, "viewpoints")?.into_owned()),
        scan: scan.map(|s| flat1(&s).into_owned()),
        ray: ray.map(|r| flat1(&r).into_owned()),
        ..Default::default()
    };
    if cloud.scan.as_ref().is_some_and(|s| s.len() != cloud.len())
        || cloud.ray.as_ref().is_some_and(|r| r.len() != cloud.len())
    {
        return Err(invalid("scan and ray need one entry per point"));
    }
    let p = m::WatertightParams {
        voxel,
        truncation,
        floor,
        max_vertices,
        shadow_depth,
        min_component,
    };
    let r = run(py, || m::watertight_mesh(&cloud, &p))?;
    crate::io::mesh_to_py(py, r)
}

/// The robust incremental viewpoint triangulation (quad-edge Delaunay in the scanner's
/// domain) → the same dict as the scan-grid mesher's.
#[pyfunction]
#[pyo3(signature = (points, scan, ray, viewpoints, max_edge=None, min_view_cos=0.1, overlap=None, pass_jump=20.0, zip=true))]
#[allow(clippy::too_many_arguments)]
fn viewpoint_mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    scan: PyReadonlyArray1<'py, u32>,
    ray: PyReadonlyArray1<'py, u32>,
    viewpoints: PyReadonlyArray2<'py, f64>,
    max_edge: Option<f64>,
    min_view_cos: f64,
    overlap: Option<f64>,
    pass_jump: f64,
    zip: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let p = m::GridMeshParams {
        max_edge,
        min_view_cos,
        overlap,
        pass_jump,
        zip,
    };
    grid_mesher(py, m::viewpoint_mesh, points, scan, ray, viewpoints, p)
}

/// The proximity mesher (MIS, graph Voronoi diagram, planar embedding) → dict(vertices,
/// faces, source, sites, l_edges, kept_edges). `scan`/`ray` are optional.
#[pyfunction]
#[pyo3(signature = (points, scan=None, ray=None, viewpoints=None, k=8, h=3, max_face=6))]
#[allow(clippy::too_many_arguments)]
fn proximity_mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    scan: Option<PyReadonlyArray1<'py, u32>>,
    ray: Option<PyReadonlyArray1<'py, u32>>,
    viewpoints: Option<PyReadonlyArray2<'py, f64>>,
    k: usize,
    h: usize,
    max_face: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let cloud = Cloud {
        points: rows::<3>(&points, "points")?.into_owned(),
        viewpoints: crate::convert::opt_rows3(viewpoints, "viewpoints")?,
        scan: scan.map(|s| flat1(&s).into_owned()),
        ray: ray.map(|r| flat1(&r).into_owned()),
        ..Default::default()
    };
    let p = m::ProximityParams { k, h, max_face };
    let r = run(py, || m::proximity_mesh(&cloud, &p))?;
    let d = mesh_dict(py, r.mesh, r.source)?;
    d.set_item("sites", r.sites)?;
    d.set_item("l_edges", r.l_edges)?;
    d.set_item("kept_edges", r.kept_edges)?;
    Ok(d)
}

/// Mass properties of the solid a closed mesh bounds, at unit density →
/// (signed volume m³, centre of mass [3], inertia about it 3 × 3 m⁵; multiply by the
/// density for kg·m²). `lamina::geom::TriMesh::mass_properties`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn mesh_mass_properties<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
) -> PyResult<(f64, Bound<'py, numpy::PyArray1<f64>>, Bound<'py, numpy::PyArray2<f64>>)> {
    let mesh = crate::io::mesh_from_py(&vertices, &faces)?;
    let mp = run(py, || Ok(mesh.mass_properties()))?;
    Ok((
        mp.volume,
        vec_to_py(py, mp.centroid.to_vec()),
        rows_to_py(py, mp.inertia.to_vec())?,
    ))
}

pub fn register(md: &Bound<'_, PyModule>) -> PyResult<()> {
    md.add_function(wrap_pyfunction!(mesh_mass_properties, md)?)?;
    md.add_function(wrap_pyfunction!(proximity_mesh, md)?)?;
    md.add_function(wrap_pyfunction!(viewpoint_mesh, md)?)?;
    md.add_function(wrap_pyfunction!(scan_grid_mesh, md)?)?;
    md.add_function(wrap_pyfunction!(watertight_mesh, md)?)?;
    Ok(())
}
