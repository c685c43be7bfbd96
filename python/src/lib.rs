//! rodflow in Python: the extension module `rodflow._core`, a thin layer
//! over the `rodflow` library. Scenarios are validated by the library,
//! solves run without the GIL, results come back as the library's
//! description of the file layout ([`rodflow::hdf5::described`]), which the
//! Python package (`python/rodflow`) turns into an xarray `Dataset`.

mod convert;
mod errors;
mod monitor;

use convert::{described_to_python, json_to_python, python_to_json};
use errors::{failure, input_error, scenario_error, warn};
use monitor::PyMonitor;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rodflow::check::report;
use rodflow::hdf5::steady::describe_steady_file;
use rodflow::orientation::{invariants, WallCondition};
use rodflow::solve::{steady as solve_steady, SteadyRequest};
use rodflow::{Problem, Scenario};
use std::path::PathBuf;

/// A validated scenario (docs/scenarios.md). Build one from a dict of the
/// file's fields, a JSON string, or a file.
#[pyclass(name = "Scenario", module = "rodflow", frozen)]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
}

#[pymethods]
impl PyScenario {
    /// A scenario from a dict with the fields of a scenario file (or its
    /// JSON text), validated like a file.
    #[new]
    fn new(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = match data.extract::<String>() {
            Ok(text) if !text.trim_start().starts_with('{') => {
                return Err(input_error(
                    py,
                    "Scenario(str) takes the JSON text of a scenario; \
                     for a file use Scenario.from_file(path)",
                ))
            }
            Ok(text) => text,
            Err(_) => python_to_json(py, data, "")?,
        };
        Scenario::from_json_str(&text)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_error(py, &e, None))
    }

    /// Read and validate a scenario file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Scenario::from_path(&path)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_error(py, &e, Some(&path)))
    }

    /// This scenario with the fields at the dotted paths of `values` set
    /// (e.g. `{"orientation.alpha_bar": 0.004}`), validated like a file.
    fn with_values(&self, py: Python<'_>, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut changes = Vec::with_capacity(values.len());
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            let text = python_to_json(py, &value, &key)?;
            let value: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| input_error(py, &e.to_string()))?;
            changes.push((key, value));
        }
        self.inner
            .with_values(&changes)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_error(py, &e, None))
    }

    /// The number at a dotted path (e.g. `"geometry.slope_deg"`), or None.
    fn get(&self, key: &str) -> Option<f64> {
        self.inner.number_at(key)
    }

    /// The scenario as JSON text, every default filled in.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// The scenario as a dict, every default filled in.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_python(py, &self.inner.to_json())
    }

    /// The numbers `rodflow check` derives, in SI units (a dict).
    fn check(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        check(py, &self.inner)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    /// Pickled as its JSON text (for process pools, copies).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().into_any(), (slf.get().inner.to_json(),)))
    }

    fn __repr__(&self) -> String {
        let name = self.inner.name.as_deref().unwrap_or("unnamed");
        format!("Scenario({name:?}, {} cells)", self.inner.numerics.cells)
    }
}

/// The numbers of `rodflow check` as a dict.
fn check<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Py<PyAny>> {
    let out = PyDict::new(py);
    let Some(r) = report(scenario).map_err(|f| failure(py, &f))? else {
        return check_homogeneous(py, scenario);
    };
    let d = &r.derived;
    out.set_item("geometry", d.kind.name())?;
    out.set_item("height_m", d.height_m)?;
    out.set_item("diameter_m", d.diameter_m)?;
    out.set_item("height_diameters", d.height_m / d.diameter_m)?;
    out.set_item("gravity_m_s2", d.gravity_m_s2)?;
    out.set_item("slope_deg", r.slope_deg)?;
    out.set_item("shape_factor", d.shape_factor)?;
    out.set_item("lambda", d.shape.lambda)?;
    out.set_item("psi", d.shape.psi)?;
    out.set_item("alpha_m2", d.alpha_m2)?;
    for (name, wall) in [("bed", &d.bed), ("top", &d.top)] {
        let nu = match wall {
            WallCondition::Jump { nu, .. } => Some(*nu),
            WallCondition::Fixed(_) | WallCondition::ZeroFlux => None,
        };
        out.set_item(format!("{name}_condition"), wall.name())?;
        out.set_item(format!("{name}_nu_m_s"), nu)?;
    }
    out.set_item("transient_unknowns", r.unknowns)?;
    out.set_item("jacobian_nonzeros", r.jacobian_nonzeros)?;
    out.set_item("no_bulk_orientation", r.no_bulk.as_deref())?;
    if let Some(bulk) = &r.bulk {
        let inv = invariants(bulk);
        out.set_item("bulk_theta_deg", inv.theta.to_degrees())?;
        out.set_item("bulk_a3", inv.nematic_order)?;
        out.set_item("bulk_zeta", inv.ordering)?;
    }
    if let Some(plug) = r.plug {
        out.set_item("plug_yield_stress_ratio", plug.yield_stress_ratio)?;
        out.set_item("plug_half_width_m", plug.half_width_m)?;
        out.set_item("plug_jammed", plug.jammed)?;
    }
    if let Some((window, here)) = r.window {
        out.set_item(
            "flow_window_deg",
            window.map(|(lo, hi)| (lo.to_degrees(), hi.to_degrees())),
        )?;
        out.set_item("regime", here.name())?;
    }
    if let Some(a) = &r.annular {
        out.set_item("inner_radius_m", a.inner_radius_m)?;
        out.set_item("outer_radius_m", a.outer_radius_m)?;
        out.set_item("yield_radius_isotropic_m", a.yield_radius_isotropic_m)?;
        out.set_item("yield_radius_bulk_m", a.yield_radius_bulk_m)?;
        out.set_item(
            "inner_shear_stress_isotropic_pa",
            a.inner_shear_stress_isotropic_pa,
        )?;
        out.set_item("centripetal_number", a.centripetal_number)?;
    }
    Ok(out.into_any().unbind())
}

/// The numbers `rodflow check` prints for a homogeneous scene.
fn check_homogeneous(py: Python<'_>, scenario: &Scenario) -> PyResult<Py<PyAny>> {
    let Problem::Homogeneous(h) = problem_of(py, scenario)? else {
        return Err(input_error(py, "not a homogeneous scene"));
    };
    let out = PyDict::new(py);
    out.set_item("geometry", "homogeneous")?;
    let l = &h.velocity_gradient;
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| l[(i, j)]).collect())
        .collect();
    out.set_item("velocity_gradient_per_s", rows)?;
    out.set_item("shape_factor", h.shape_factor)?;
    out.set_item("lambda", h.shape.lambda)?;
    out.set_item("psi", h.shape.psi)?;
    let inv = invariants(&h.initial_orientation);
    out.set_item("initial_a3", inv.nematic_order)?;
    out.set_item("initial_zeta", inv.ordering)?;
    Ok(out.into_any().unbind())
}

/// The problem of a scenario, or its `ScenarioError`.
fn problem_of(py: Python<'_>, scenario: &Scenario) -> PyResult<Problem> {
    Problem::of(scenario).map_err(|e| scenario_error(py, &e, None))
}

/// The steady result as the description of its file.
#[pyfunction]
#[pyo3(signature = (scenario, *, sensitivities = None, error_estimate = true))]
fn steady(
    py: Python<'_>,
    scenario: &PyScenario,
    sensitivities: Option<Vec<String>>,
    error_estimate: bool,
) -> PyResult<Py<PyAny>> {
    let scenario = &scenario.inner;
    let problem = problem_of(py, scenario)?;
    let request = SteadyRequest {
        error_estimate,
        sensitivities: sensitivities.unwrap_or_default(),
    };
    let result = py.detach(|| {
        solve_steady(scenario, &problem, &request).and_then(|r| {
            let file = describe_steady_file(
                &scenario.to_json(),
                &r.solved.profiles,
                Some(&r.solved.layer),
            )
            .map_err(|e| rodflow::Failure::Other(e.to_string()))?;
            Ok((file, r.warnings))
        })
    });
    // A Ctrl-C during the solve.
    py.check_signals()?;
    let (file, warnings) = result.map_err(|f| failure(py, &f))?;
    delivered(py, &file, &warnings)
}

/// A result handed to Python: its warnings issued, its description converted.
fn delivered(
    py: Python<'_>,
    file: &rodflow::hdf5::described::Described,
    warnings: &[String],
) -> PyResult<Py<PyAny>> {
    for w in warnings {
        warn(py, w)?;
    }
    described_to_python(py, file)
}

/// A run from rest kept in memory: the description of its file, and the
/// diagnosis it ended in (`(message, kind, height_m)`), if any.
#[pyfunction]
#[pyo3(signature = (scenario, *, on_step = None, error_estimate = true))]
fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    on_step: Option<Py<PyAny>>,
    error_estimate: bool,
) -> PyResult<Py<PyAny>> {
    let scenario = &scenario.inner;
    let problem = problem_of(py, scenario)?;
    let mut monitor = PyMonitor::new(on_step);
    let result = py.detach(|| {
        rodflow::history::run_in_memory(scenario, &problem, error_estimate, &mut monitor).map(|r| {
            let diagnosis = r
                .outcome
                .diagnosis
                .map(|d| (d.message, d.kind.name(), d.height_m));
            (r.history.describe(), r.outcome.warnings, diagnosis)
        })
    });
    if let Some(e) = monitor.take_error() {
        return Err(e);
    }
    py.check_signals()?;
    let (file, warnings, diagnosis) = result.map_err(|f| failure(py, &f))?;
    Ok((delivered(py, &file, &warnings)?, diagnosis)
        .into_pyobject(py)?
        .into_any()
        .unbind())
}

/// `rodflow fit`: the report (the content of `fit.json`) as a dict; with
/// `output`, the three files written there as the CLI does.
#[pyfunction]
#[pyo3(signature = (path, *, output = None, force = false))]
fn fit(py: Python<'_>, path: PathBuf, output: Option<PathBuf>, force: bool) -> PyResult<Py<PyAny>> {
    let report = py
        .detach(|| {
            rodflow::fit::calibrate(&path, output.as_deref(), force)
                .map(|c| c.fit.to_json(&c.problem, &c.scans).to_string())
        })
        .map_err(|f| failure(py, &f))?;
    json_to_python(py, &report)
}

/// The wall time (s) of each of `repeats` steady solves of `scenario` in
/// Rust alone (the problem and the library's request; with `describe`, also
/// the description of the file's layout, with its orientation measures; no
/// conversion, no GIL): the baseline of the binding's overhead in
/// `python/benches/overhead.py`.
#[pyfunction]
#[pyo3(signature = (scenario, repeats, *, error_estimate = true, describe = false))]
fn _time_steady(
    py: Python<'_>,
    scenario: &PyScenario,
    repeats: usize,
    error_estimate: bool,
    describe: bool,
) -> PyResult<Vec<f64>> {
    let scenario = &scenario.inner;
    problem_of(py, scenario)?;
    let request = SteadyRequest {
        error_estimate,
        sensitivities: Vec::new(),
    };
    py.detach(|| {
        (0..repeats)
            .map(|_| {
                let start = std::time::Instant::now();
                let problem =
                    Problem::of(scenario).map_err(|e| rodflow::Failure::Input(e.to_string()))?;
                let r = solve_steady(scenario, &problem, &request)?;
                if describe {
                    let file = describe_steady_file(
                        &scenario.to_json(),
                        &r.solved.profiles,
                        Some(&r.solved.layer),
                    )
                    .map_err(|e| rodflow::Failure::Other(e.to_string()))?;
                    std::hint::black_box(file);
                }
                Ok(start.elapsed().as_secs_f64())
            })
            .collect::<Result<Vec<f64>, _>>()
    })
    .map_err(|f| failure(py, &f))
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // RODFLOW_KERNELS, if set, must name a path (README, "Performance").
    rodflow::transient::kernel_setting().map_err(pyo3::exceptions::PyValueError::new_err)?;
    // Load NumPy's C API now: loaded lazily at the first result, a Ctrl-C
    // pending from the solve would break the import inside numpy's loader.
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    numpy::PyArray1::<i32>::zeros(m.py(), 0, false);
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(steady, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(_time_steady, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
