//! The steady solution of a run's `/steady`, solved beside the integration.
//!
//! After a steady ending a run writes the steady solver's solution (and
//! its error estimate) beside its history. For a layer whose loads do not
//! change in time that solution depends on the scenario alone, so it is
//! solved on a thread of its own while the run integrates, and a run that
//! ends steady finds it done. A run that ends otherwise leaves the thread
//! to finish on its own and drops its result.

use crate::solution::{self, Solved};
use crate::Failure;
use model::Layer;
use rodflow_scenario::Scenario;
use std::thread::JoinHandle;

/// The steady solution for `/steady` and the warning of its error
/// estimate, if the estimate could not be made.
pub(super) type SteadySolve = (Result<Solved, Failure>, Option<String>);

/// Solve the steady problem of `end_loads` (a layer without a drive) as
/// `/steady` records it, with the error estimate if `error_estimate`.
pub(super) fn solve_steady(
    end_loads: &Layer,
    scenario: &Scenario,
    error_estimate: bool,
) -> SteadySolve {
    match solution::solve(end_loads, scenario) {
        Ok(mut solved) => {
            let warning = error_estimate
                .then(|| crate::solve::estimate(scenario, &mut solved))
                .flatten();
            (Ok(solved), warning)
        }
        Err(e) => (Err(e), None),
    }
}

/// A steady solve started beside the integration.
pub(super) struct SteadyAhead(JoinHandle<SteadySolve>);

impl SteadyAhead {
    /// Start [`solve_steady`] for `layer` on a thread of its own, if its
    /// loads do not change in time (else the end loads are known only at
    /// the end). `None` where no thread can be started: the solve is then
    /// made after the run, as before.
    pub(super) fn start(layer: &Layer, scenario: &Scenario, error_estimate: bool) -> Option<Self> {
        if layer.drive.is_some() {
            return None;
        }
        let (layer, scenario) = (layer.clone(), scenario.clone());
        std::thread::Builder::new()
            .name("rodflow-steady".to_owned())
            .spawn(move || solve_steady(&layer, &scenario, error_estimate))
            .ok()
            .map(SteadyAhead)
    }

    /// The solve's result, once it is done; `None` if its thread panicked.
    pub(super) fn finish(self) -> Option<SteadySolve> {
        self.0.join().ok()
    }
}
