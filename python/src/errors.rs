//! The library's failures as the exceptions of `rodflow.errors`.

use pyo3::prelude::*;
use rodflow::scenario::ScenarioError;
use rodflow::Failure;
use std::path::Path;

/// An instance of the exception class `name` of `rodflow.errors`, built
/// with `args`, as an error to raise.
fn raise<'py>(py: Python<'py>, name: &str, args: impl pyo3::call::PyCallArgs<'py>) -> PyErr {
    let built = py
        .import("rodflow.errors")
        .and_then(|m| m.getattr(name))
        .and_then(|class| class.call1(args));
    match built {
        Ok(instance) => PyErr::from_value(instance),
        Err(e) => e,
    }
}

/// A scenario error as `ScenarioError(message, field, value, allowed)`;
/// `path` names the file it came from.
pub fn scenario_error(py: Python<'_>, e: &ScenarioError, path: Option<&Path>) -> PyErr {
    let message = match (path, e) {
        (Some(p), ScenarioError::Parse { .. } | ScenarioError::Invalid { .. }) => {
            format!("{}: {e}", p.display())
        }
        _ => e.to_string(),
    };
    let (field, value, allowed) = match e {
        ScenarioError::Invalid { field, value, rule } => {
            (Some(field.clone()), Some(value.clone()), Some(rule.clone()))
        }
        // "." is the whole document.
        ScenarioError::Parse { field, .. } => ((field != ".").then(|| field.clone()), None, None),
        ScenarioError::Read { .. } => (None, None, None),
    };
    raise(py, "ScenarioError", (message, field, value, allowed))
}

/// Invalid input that is not a scenario field (e.g. an argument).
pub fn input_error(py: Python<'_>, message: &str) -> PyErr {
    raise(py, "InputError", (message,))
}

/// A failure of the library as its exception: `InputError`, `Diagnosis`
/// (with `.kind` and `.height_m`) or `SolverError`.
pub fn failure(py: Python<'_>, f: &Failure) -> PyErr {
    match f {
        Failure::Input(m) => input_error(py, m),
        Failure::Diagnosis(d) => raise(
            py,
            "Diagnosis",
            (d.message.clone(), d.kind.name(), d.height_m),
        ),
        Failure::Other(m) => raise(py, "SolverError", (m.clone(),)),
    }
}

/// Issue a `rodflow.errors.RodflowWarning`.
pub fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let category = py.import("rodflow.errors")?.getattr("RodflowWarning")?;
    let message = std::ffi::CString::new(message).unwrap_or_default();
    PyErr::warn(py, &category, &message, 2)
}
