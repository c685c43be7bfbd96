//! Scenario → solver settings: the one mapping of the `numerics` and
//! `transient` sections onto the solvers' options.

use rodflow_scenario::scenario::BED_TRACE_TOL;
use rodflow_scenario::Scenario;
use steady::NewtonOptions;
use transient::TransientOptions;

/// The steady solver's Newton settings from the scenario's `numerics`.
///
/// ```
/// let scenario = rodflow::Scenario::from_json_str(r#"{
///     "geometry":    { "height_diameters": 100, "slope_deg": 30 },
///     "grains":      { "diameter_m": 0.0019, "lambda": 0.8, "psi": 0.25 },
///     "rheology":    { "friction": { "law": "power", "mu_s": 0.1, "mu_1": 100, "beta": 1 },
///                      "phi": 1, "eta": -0.9,
///                      "solid_density_kg_m3": 2500, "bulk_density_kg_m3": 0.1 },
///     "orientation": { "alpha_bar": 0.01, "nu_bar_s": 0.05, "bed": "flat" },
///     "numerics":    { "newton_tolerance": 1e-8 }
/// }"#)?;
/// let options = rodflow::settings::newton_options(&scenario);
/// assert_eq!(options.tolerance, 1e-8);
/// assert_eq!(options.max_iterations, 60); // the default
///
/// // Straight to the solver, without the summary of `solution::solve`:
/// let layer = rodflow::problem::layer(&scenario)?;
/// let solution = rodflow::steady_solver::solve(&layer, &options)?;
/// assert!(solution.iterations <= options.max_iterations);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn newton_options(scenario: &Scenario) -> NewtonOptions {
    NewtonOptions {
        tolerance: scenario.numerics.newton_tolerance,
        max_iterations: scenario.numerics.max_newton_iterations,
    }
}

/// The transient driver's settings from the scenario's `transient` section
/// (the driver's defaults for what a scenario cannot set).
pub fn transient_options(scenario: &Scenario) -> TransientOptions {
    let t = &scenario.transient;
    TransientOptions {
        rtol: t.rtol,
        atol: t.atol,
        regularisation: t.regularisation_per_s,
        t_end: t.t_end_s,
        steady_tolerance: t.steady_tolerance,
        snapshot_times: t.snapshot_times_s.clone().unwrap_or_default(),
        ..TransientOptions::default()
    }
}

/// How far a steady result may be from an admissible state
/// (`model::admissibility`, docs/model.md Sec. 7.1): ten times the Newton
/// tolerance on the update of `A`, and never below
/// [`BED_TRACE_TOL`], the trace error a wall tensor may have.
pub fn steady_admissibility_tolerance(scenario: &Scenario) -> f64 {
    (10.0 * scenario.numerics.newton_tolerance).max(BED_TRACE_TOL)
}

/// How far a snapshot of a run may be from an admissible state: ten times
/// the integrator's error scale `atol + rtol` of an `A` component (at most
/// 1 in size), and never below [`BED_TRACE_TOL`].
pub fn transient_admissibility_tolerance(scenario: &Scenario) -> f64 {
    let t = &scenario.transient;
    (10.0 * (t.atol + t.rtol)).max(BED_TRACE_TOL)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scenario without `numerics` and `transient` sections runs with
    /// exactly the solvers' defaults: the scenario's documented defaults and
    /// the solvers' are one set of numbers.
    #[test]
    fn absent_sections_give_the_solvers_defaults() {
        let text = r#"{
            "geometry": {"height_diameters": 100, "slope_deg": 30},
            "grains": {"diameter_m": 0.0019, "lambda": 0.8, "psi": 0.25},
            "rheology": {"friction": {"law": "power", "mu_s": 0.1, "mu_1": 100, "beta": 1},
                         "phi": 1, "eta": -0.9, "solid_density_kg_m3": 2500,
                         "bulk_density_kg_m3": 0.1},
            "orientation": {"alpha_bar": 0.01, "nu_bar_s": 0.05, "bed": "flat"}
        }"#;
        let scenario = Scenario::from_json_str(text).expect("valid scenario");
        assert_eq!(newton_options(&scenario), NewtonOptions::default());
        assert_eq!(transient_options(&scenario), TransientOptions::default());
    }
}
