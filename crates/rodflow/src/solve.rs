//! A steady request as the front ends make it: the solve, its error
//! estimate and the sensitivities asked for, composed once for the CLI's
//! `rodflow steady` and for Python's `rodflow.steady`.

use crate::accuracy::estimate_error;
use crate::sensitivity::sensitivities;
use crate::solution::{resolution_warning, solve_scenario, Solved};
use crate::{Failure, Problem};
use rodflow_scenario::Scenario;

/// What a steady request computes beyond the solve.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SteadyRequest {
    /// Estimate the discretisation error (a second solve on half the
    /// cells, docs/model.md Sec. 7.2).
    pub error_estimate: bool,
    /// Parameters (dotted paths) to compute the sensitivities to
    /// (docs/model.md Sec. 11.5).
    pub sensitivities: Vec<String>,
}

/// A steady result and the warnings for its user (an error estimate that
/// failed, a boundary layer the grid does not resolve).
#[derive(Clone, Debug)]
pub struct SteadyResult {
    /// The solution, with its error estimate and sensitivities.
    pub solved: Solved,
    /// Warnings, without the `rodflow: warning:` prefix.
    pub warnings: Vec<String>,
}

/// Solve `scenario` (whose problem is `problem`, [`Problem::of`]) for its
/// steady state as `request` says.
pub fn steady(
    scenario: &Scenario,
    problem: &Problem,
    request: &SteadyRequest,
) -> Result<SteadyResult, Failure> {
    let mut solved = solve_scenario(problem, scenario)?;
    let mut warnings = Vec::new();
    if request.error_estimate {
        warnings.extend(estimate(scenario, &mut solved));
    }
    if !request.sensitivities.is_empty() {
        let tau = solved.profiles.top_shear_stress_pa.unwrap_or(0.0);
        solved.profiles.sensitivities = sensitivities(
            scenario,
            &solved.profiles.orientation,
            tau,
            &request.sensitivities,
        )?;
    }
    warnings.extend(resolution_warning(&solved.layer));
    Ok(SteadyResult { solved, warnings })
}

/// Add the error estimate to `solved` ([`estimate_error`]); the warning if
/// it could not be made (the result stands without it).
pub fn estimate(scenario: &Scenario, solved: &mut Solved) -> Option<String> {
    estimate_error(scenario, solved)
        .err()
        .map(|e| format!("no error estimate: {e}"))
}
