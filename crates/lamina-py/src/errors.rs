//! Core errors → Python exceptions, and the one helper every heavy call goes through.

use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _lamina,
    LaminaError,
    PyException,
    "Base class of every error lamina raises."
);
pyo3::create_exception!(
    _lamina,
    ParseError,
    LaminaError,
    "A file does not follow its format (the message names file and line)."
);
pyo3::create_exception!(
    _lamina,
    ConfigError,
    LaminaError,
    "A configuration (TOML) file or option is wrong."
);

/// `InvalidInputError(LaminaError, ValueError)`: a parameter or input value out of its
/// domain — a `ValueError` too, so that code catching Python's usual exception for
/// bad values catches lamina's. Made once, at import (two bases: not expressible with
/// `create_exception!`).
static INVALID_INPUT: pyo3::sync::GILOnceCell<Py<pyo3::types::PyType>> = pyo3::sync::GILOnceCell::new();

fn invalid_input_type(py: Python<'_>) -> PyResult<&Bound<'_, pyo3::types::PyType>> {
    INVALID_INPUT
        .get_or_try_init(py, || {
            let bases = (
                py.get_type::<LaminaError>(),
                py.get_type::<pyo3::exceptions::PyValueError>(),
            );
            let ns = pyo3::types::PyDict::new(py);
            ns.set_item("__module__", "lamina._lamina")?;
            ns.set_item("__doc__", "A parameter or input value is out of its domain.")?;
            let t = py
                .get_type::<pyo3::types::PyType>()
                .call1(("InvalidInputError", bases, ns))?;
            Ok::<_, PyErr>(t.downcast_into::<pyo3::types::PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

fn invalid_input(msg: String) -> PyErr {
    Python::with_gil(|py| match invalid_input_type(py) {
        Ok(t) => PyErr::from_type(t.clone(), msg),
        Err(e) => e,
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("LaminaError", py.get_type::<LaminaError>())?;
    m.add("ParseError", py.get_type::<ParseError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("InvalidInputError", invalid_input_type(py)?)?;
    Ok(())
}

pub fn to_py(e: lamina::Error) -> PyErr {
    use lamina::Error as E;
    let msg = e.to_string();
    match e {
        E::Parse { .. } | E::ParseBinary { .. } => ParseError::new_err(msg),
        E::NotFound(_) => PyFileNotFoundError::new_err(msg),
        E::Io { .. } => PyOSError::new_err(msg),
        E::Invalid(_) => invalid_input(msg),
        E::Config { .. } => ConfigError::new_err(msg),
    }
}

pub fn invalid(msg: impl Into<String>) -> PyErr {
    invalid_input(msg.into())
}

/// Runs core work with the GIL released; a core error becomes its exception and a
/// panic (a bug) becomes `LaminaError` instead of crossing into Python.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> lamina::Result<T> + Send) -> PyResult<T> {
    let r = py.allow_threads(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py(e)),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(LaminaError::new_err(format!(
                "internal error (a bug in lamina, please report it): {what}"
            )))
        }
    }
}

/// Runs `f` on a pool of `threads` threads (0 = all cores).
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> lamina::Result<T> + Send) -> lamina::Result<T> {
    if threads == 0 {
        return f();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| lamina::Error::invalid(format!("cannot start {threads} threads: {e}")))?;
    pool.install(f)
}
