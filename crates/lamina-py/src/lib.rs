//! Python bindings of lamina: the only crate that knows Python.
//!
//! Thin by design: converts numpy arrays to core slices (no copy when the array is
//! C-contiguous float64), calls the core with the GIL released and panics caught, and
//! maps core errors to the `lamina` exception hierarchy. No algorithm lives here.

mod active;
mod calib;
mod convert;
mod errors;
mod eval;
mod frames;
mod grasp;
mod io;
mod live;
mod mesh;
mod motion;
mod neighbors;
mod parts;
mod rig;
mod scan;
mod segment;
mod sim;
mod types;

use pyo3::prelude::*;

#[pymodule]
fn _lamina(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    types::register(m)?;
    active::register(m)?;
    calib::register(m)?;
    eval::register(m)?;
    frames::register(m)?;
    grasp::register(m)?;
    scan::register(m)?;
    segment::register(m)?;
    io::register(m)?;
    live::register(m)?;
    mesh::register(m)?;
    motion::register(m)?;
    neighbors::register(m)?;
    parts::register(m)?;
    rig::register(m)?;
    sim::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
