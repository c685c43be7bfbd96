//! Values between Python and the library: JSON text both ways, and a
//! described result ([`Described`]) as nested dicts of NumPy arrays.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rodflow::hdf5::described::{Data, Described, Value};

/// A Python value (dict, list, number, string) as JSON text, through
/// `rodflow._support.to_json` (which refuses NaN, naming `field`, the
/// value's dotted path, and converts NumPy values).
pub fn python_to_json(py: Python<'_>, value: &Bound<'_, PyAny>, field: &str) -> PyResult<String> {
    py.import("rodflow._support")?
        .getattr("to_json")?
        .call1((value, field))?
        .extract()
}

/// JSON text as a Python value.
pub fn json_to_python(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    Ok(py
        .import("json")?
        .getattr("loads")?
        .call1((text,))?
        .unbind())
}

/// A described group as a dict: `name`, `attributes` (a dict), `variables`
/// (a list of `(name, dimensions, array, attributes)`) and `groups`.
pub fn described_to_python(py: Python<'_>, d: &Described) -> PyResult<Py<PyAny>> {
    let out = PyDict::new(py);
    out.set_item("name", &d.name)?;
    out.set_item("attributes", attributes(py, &d.attributes)?)?;
    let variables = PyList::empty(py);
    for v in &d.variables {
        let array: Bound<'_, PyAny> = match &v.data {
            Data::Real(x) => PyArray1::from_slice(py, x)
                .reshape(v.shape.clone())?
                .into_any(),
            Data::Integer(x) => PyArray1::from_slice(py, x)
                .reshape(v.shape.clone())?
                .into_any(),
            Data::Text(x) => PyList::new(py, x)?.into_any(),
        };
        let dims = PyTuple::new(py, &v.dimensions)?;
        variables.append((v.name.as_str(), dims, array, attributes(py, &v.attributes)?))?;
    }
    out.set_item("variables", variables)?;
    let groups = PyList::empty(py);
    for g in &d.groups {
        groups.append(described_to_python(py, g)?)?;
    }
    out.set_item("groups", groups)?;
    Ok(out.into_any().unbind())
}

/// Attributes as a dict (reals as float, counts as int, flags as bool).
fn attributes<'py>(py: Python<'py>, list: &[(String, Value)]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let uint8 = py.import("numpy")?.getattr("uint8")?;
    for (name, value) in list {
        match value {
            Value::Real(x) => out.set_item(name, x)?,
            Value::Count(k) => out.set_item(name, k)?,
            // As the file stores it (u8), so that to_netcdf writes it back.
            Value::Flag(f) => out.set_item(name, uint8.call1((u8::from(*f),))?)?,
            Value::Text(t) => out.set_item(name, t)?,
        }
    }
    Ok(out)
}
