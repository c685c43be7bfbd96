//! The monitor of a run from Python: the per-step callback, and Ctrl-C.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rodflow::history::Monitor;
use rodflow::transient::StepInfo;

/// Steps between two checks for Ctrl-C when there is no callback.
const SIGNAL_EVERY: usize = 10;

/// Calls the Python callback after every step with the GIL held, checks
/// for signals (KeyboardInterrupt), and stops the run when the callback
/// returns `False`, raises, or a signal arrived.
pub struct PyMonitor {
    callback: Option<Py<PyAny>>,
    error: Option<PyErr>,
    stopped: bool,
}

impl PyMonitor {
    /// A monitor calling `callback` (if any) after every step.
    pub fn new(callback: Option<Py<PyAny>>) -> Self {
        Self {
            callback,
            error: None,
            stopped: false,
        }
    }

    /// The exception that stopped the run (the callback's, or
    /// KeyboardInterrupt), to raise.
    pub fn take_error(&mut self) -> Option<PyErr> {
        self.error.take()
    }

    fn step_with_gil(&mut self, py: Python<'_>, info: &StepInfo) -> PyResult<()> {
        py.check_signals()?;
        if let Some(callback) = &self.callback {
            let step = PyDict::new(py);
            step.set_item("time_s", info.time)?;
            step.set_item("step", info.steps)?;
            step.set_item("step_size_s", info.step_size)?;
            step.set_item("residual", info.residual)?;
            step.set_item("surface_velocity_m_s", info.surface_velocity)?;
            let answer = callback.call1(py, (step,))?;
            // A false answer (False, numpy.False_, 0) stops the run; None
            // (no answer) and true ones go on.
            let answer = answer.bind(py);
            if !answer.is_none() && !answer.is_truthy()? {
                self.stopped = true;
            }
        }
        Ok(())
    }
}

impl Monitor for PyMonitor {
    fn step(&mut self, info: &StepInfo) {
        if self.error.is_some() || self.stopped {
            return;
        }
        // Without a callback, only Ctrl-C to watch for: take the GIL every
        // few steps, not at each (cases in a thread pool would contend).
        if self.callback.is_none() && !info.steps.is_multiple_of(SIGNAL_EVERY) {
            return;
        }
        if let Err(e) = Python::attach(|py| self.step_with_gil(py, info)) {
            self.error = Some(e);
        }
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some() || self.stopped
    }
}
