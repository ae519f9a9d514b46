//! The typed boundary: the classes that results cross as — `Cloud` (checked once, when
//! made), and frozen records for what the stages return (meshes, pipeline results,
//! grasp and pick plans, calibrations …). Built here and only here; no algorithm.
//!
//! A record's fields are read-only attributes; `to_dict()` gives them as plain Python
//! values (nested records as dicts, arrays as lists), which is what JSON reports want —
//! the one mapping that crosses, by design (ARCHITECTURE.md).

use crate::convert::{flat1, rows, rows_to_py, vec_to_py};
use crate::errors::invalid;
use lamina::geom::Cloud;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

/// A value as plain Python data: records by their `to_dict`, numpy arrays and scalars by
/// `tolist`, lists and tuples element by element.
pub fn plain<'py>(v: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let out = PyList::empty(v.py());
        for x in v.try_iter()? {
            out.append(plain(x?)?)?;
        }
        return Ok(out.into_any());
    }
    if v.hasattr("to_dict")? {
        return v.call_method0("to_dict");
    }
    if v.hasattr("tolist")? {
        return v.call_method0("tolist");
    }
    Ok(v)
}

/// A frozen `#[pyclass]` whose fields are read-only attributes, with `__match_args__`
/// (the field names), `to_dict()` and a `repr` naming the class and its fields.
macro_rules! record {
    ($(#[$m:meta])* $name:ident as $py:literal { $($(#[$fm:meta])* $f:ident : $t:ty),* $(,)? }) => {
        $(#[$m])*
        #[pyclass(module = "lamina._lamina", name = $py, frozen, get_all)]
        pub struct $name { $($(#[$fm])* pub $f: $t),* }

        #[pymethods]
        impl $name {
            /// The names of the fields, in order (also what `match` uses).
            #[classattr]
            fn __match_args__(py: Python<'_>) -> PyResult<Py<pyo3::types::PyTuple>> {
                Ok(pyo3::types::PyTuple::new(py, [$(stringify!($f)),*])?.unbind())
            }
            /// The fields as plain Python values (nested records as dicts, arrays as lists).
            fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
                let d = pyo3::types::PyDict::new(slf.py());
                $( d.set_item(stringify!($f), $crate::types::plain(slf.getattr(stringify!($f))?)?)?; )*
                Ok(d)
            }
            fn __repr__(&self) -> &'static str {
                concat!($py, "(", stringify!($($f),*), ")")
            }
        }
    };
}
pub(crate) use record;

/// A point cloud at the boundary: points n × 3 (metres) and optional per-point
/// attributes, each checked for one entry per point when the cloud is made. The arrays
/// are shared with the caller, not copied.
#[pyclass(module = "lamina._lamina", name = "Cloud", frozen, get_all)]
pub struct PyCloud {
    pub points: Py<PyArray2<f64>>,
    pub normals: Option<Py<PyArray2<f64>>>,
    pub viewpoints: Option<Py<PyArray2<f64>>>,
    pub scan: Option<Py<PyArray1<u32>>>,
    pub ray: Option<Py<PyArray1<u32>>>,
    pub intensity: Option<Py<PyArray1<f64>>>,
    pub curvature: Option<Py<PyArray1<f64>>>,
}

#[pymethods]
impl PyCloud {
    #[new]
    #[pyo3(signature = (points, normals=None, viewpoints=None, scan=None, ray=None, intensity=None, curvature=None))]
    fn new(
        points: Bound<'_, PyArray2<f64>>,
        normals: Option<Bound<'_, PyArray2<f64>>>,
        viewpoints: Option<Bound<'_, PyArray2<f64>>>,
        scan: Option<Bound<'_, PyArray1<u32>>>,
        ray: Option<Bound<'_, PyArray1<u32>>>,
        intensity: Option<Bound<'_, PyArray1<f64>>>,
        curvature: Option<Bound<'_, PyArray1<f64>>>,
    ) -> PyResult<Self> {
        let n = points.shape()[0];
        let rows3 = |a: &Bound<'_, PyArray2<f64>>, what: &str| {
            let s = a.shape();
            if s[1] != 3 || (what != "points" && s[0] != n) {
                return Err(invalid(format!("{what} must be {n} × 3, got {} × {}", s[0], s[1])));
            }
            Ok(())
        };
        rows3(&points, "points")?;
        for (a, what) in [(&normals, "normals"), (&viewpoints, "viewpoints")] {
            if let Some(a) = a {
                rows3(a, what)?;
            }
        }
        let one = |len: Option<usize>, what: &str| match len {
            Some(l) if l != n => Err(invalid(format!("{what} needs one entry per point: {l} for {n} points"))),
            _ => Ok(()),
        };
        one(scan.as_ref().map(|a| a.len()), "scan")?;
        one(ray.as_ref().map(|a| a.len()), "ray")?;
        one(intensity.as_ref().map(|a| a.len()), "intensity")?;
        one(curvature.as_ref().map(|a| a.len()), "curvature")?;
        Ok(PyCloud {
            points: points.unbind(),
            normals: normals.map(Bound::unbind),
            viewpoints: viewpoints.map(Bound::unbind),
            scan: scan.map(Bound::unbind),
            ray: ray.map(Bound::unbind),
            intensity: intensity.map(Bound::unbind),
            curvature: curvature.map(Bound::unbind),
        })
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.points.bind(py).shape()[0]
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let has: Vec<&str> = [
            ("normals", self.normals.is_some()),
            ("viewpoints", self.viewpoints.is_some()),
            ("scan", self.scan.is_some()),
            ("ray", self.ray.is_some()),
            ("intensity", self.intensity.is_some()),
            ("curvature", self.curvature.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, h)| h.then_some(k))
        .collect();
        format!("Cloud({} points; {})", self.__len__(py), has.join(", "))
    }
}

impl PyCloud {
    /// The core's cloud (a copy of the arrays).
    pub fn to_core(&self, py: Python<'_>) -> PyResult<Cloud> {
        let r3 = |a: &Py<PyArray2<f64>>, what: &str| -> PyResult<Vec<[f64; 3]>> {
            Ok(rows::<3>(&a.bind(py).readonly(), what)?.into_owned())
        };
        let u = |a: &Py<PyArray1<u32>>| flat1(&a.bind(py).readonly()).into_owned();
        let f = |a: &Py<PyArray1<f64>>| flat1(&a.bind(py).readonly()).into_owned();
        Ok(Cloud {
            points: r3(&self.points, "points")?,
            normals: self.normals.as_ref().map(|a| r3(a, "normals")).transpose()?,
            viewpoints: self.viewpoints.as_ref().map(|a| r3(a, "viewpoints")).transpose()?,
            scan: self.scan.as_ref().map(u),
            ray: self.ray.as_ref().map(u),
            intensity: self.intensity.as_ref().map(f),
            curvature: self.curvature.as_ref().map(f),
        })
    }

    /// A core cloud handed over to Python (its buffers moved into numpy, not copied).
    pub fn from_core(py: Python<'_>, c: Cloud) -> PyResult<Py<PyCloud>> {
        let r3 = |v: Vec<[f64; 3]>| rows_to_py(py, v).map(Bound::unbind);
        let cloud = PyCloud {
            points: r3(c.points)?,
            normals: c.normals.map(r3).transpose()?,
            viewpoints: c.viewpoints.map(r3).transpose()?,
            scan: c.scan.map(|v| vec_to_py(py, v).unbind()),
            ray: c.ray.map(|v| vec_to_py(py, v).unbind()),
            intensity: c.intensity.map(|v| vec_to_py(py, v).unbind()),
            curvature: c.curvature.map(|v| vec_to_py(py, v).unbind()),
        };
        Py::new(py, cloud)
    }
}

/// Cloud lists for records.
pub fn clouds(py: Python<'_>, cs: Vec<Cloud>) -> PyResult<Vec<Py<PyCloud>>> {
    cs.into_iter().map(|c| PyCloud::from_core(py, c)).collect()
}

/// Records as a list field.
pub fn list<T: pyo3::PyClass + Into<pyo3::PyClassInitializer<T>>>(py: Python<'_>, v: Vec<T>) -> PyResult<Vec<Py<T>>> {
    v.into_iter().map(|x| Py::new(py, x)).collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCloud>()?;
    Ok(())
}
