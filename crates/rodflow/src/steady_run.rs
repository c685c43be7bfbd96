//! `rodflow steady`: solve the steady incline problem and write `/steady`.

use crate::{load, Failure};
use model::{Incline, LocatedDiagnosis};
use orientation::invariants;
use rheology::ShearDiagnosis;
use rodflow_io::scenario::Numerics;
use rodflow_io::{write_steady, OutputError, Scenario, SteadyProfiles};
use std::path::{Path, PathBuf};
use std::time::Instant;
use steady::{NewtonOptions, SteadyError, SteadySolution};

/// Run the steady solve of `scenario_path`.
pub fn run(
    scenario_path: &Path,
    output: Option<PathBuf>,
    force: bool,
    quiet: bool,
) -> Result<(), Failure> {
    let scenario = load(scenario_path)?;
    let problem = scenario
        .incline()
        .map_err(|e| Failure::Input(format!("{}: {e}", scenario_path.display())))?;
    let out = output_path(scenario_path, output, &scenario);
    if !force && out.exists() {
        // Fail before the solve, not after it.
        return Err(Failure::Other(OutputError::Exists(out).to_string()));
    }
    let options = NewtonOptions {
        tolerance: scenario.numerics.newton_tolerance,
        max_iterations: scenario.numerics.max_newton_iterations,
    };
    let start = Instant::now();
    let solution =
        steady::solve(&problem, &options).map_err(|e| explain(&e, &problem, &scenario.numerics))?;
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    let profiles = profiles(&problem, &solution);
    write_steady(&out, &scenario.to_json(), &profiles, force)
        .map_err(|e| Failure::Other(e.to_string()))?;
    if !quiet {
        println!("{}", summary(&problem, &solution, elapsed_ms, &out)?);
    }
    Ok(())
}

/// `-o`, else the scenario's `output.path`, else `<scenario stem>.h5` in the
/// working directory.
fn output_path(scenario_path: &Path, output: Option<PathBuf>, scenario: &Scenario) -> PathBuf {
    output
        .or_else(|| scenario.output.path.clone())
        .unwrap_or_else(|| {
            let stem = scenario_path
                .file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "rodflow".into());
            let mut name = stem;
            name.push(".h5");
            PathBuf::from(name)
        })
}

/// The solver's failure as a user-facing message and exit code.
fn explain(error: &SteadyError, problem: &Incline, numerics: &Numerics) -> Failure {
    match error {
        SteadyError::Diagnosis(located) => Failure::Diagnosis(diagnosis_sentence(located, problem)),
        SteadyError::NotConverged { .. } => Failure::Other(format!(
            "steady solve failed: {error}; raising numerics.max_newton_iterations \
             (now {}) or numerics.cells (now {}) may help",
            numerics.max_newton_iterations, numerics.cells
        )),
        other => Failure::Other(format!("steady solve failed: {other}")),
    }
}

/// "no steady flow: at y = … m (y/h = …) <reason>. <hint>"
pub fn diagnosis_sentence(located: &LocatedDiagnosis, problem: &Incline) -> String {
    let h = problem.height();
    let hint = match located.diagnosis {
        ShearDiagnosis::Static { .. } => {
            "The slope is too gentle for this material to flow; \
             `rodflow check` prints the range of slopes that flow."
        }
        ShearDiagnosis::Runaway { .. } => {
            "The slope is too steep for a steady flow; \
             `rodflow check` prints the range of slopes that flow."
        }
    };
    format!(
        "no steady flow: at y = {} m (y/h = {}) {}. {hint}",
        significant(located.height),
        significant(located.height / h),
        located.diagnosis
    )
}

/// A number with about four significant digits, in plain notation where
/// that reads well.
fn significant(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e4).contains(&x.abs()) {
        let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// The solution in plain arrays for the writer.
fn profiles(problem: &Incline, s: &SteadySolution) -> SteadyProfiles {
    SteadyProfiles {
        heights_m: problem.grid().nodes().to_vec(),
        velocity_m_s: s.velocity.clone(),
        pressure_pa: s.pressure.clone(),
        orientation: s.orientation.clone(),
        face_heights_m: problem.grid().faces().to_vec(),
        shear_rate_per_s: s.shear_rate.clone(),
        inertia_number: s.inertia_number.clone(),
        iterations: s.iterations,
        last_update: s.last_update,
    }
}

/// The one-line summary printed on success.
fn summary(
    problem: &Incline,
    s: &SteadySolution,
    elapsed_ms: f64,
    out: &Path,
) -> Result<String, Failure> {
    let bulk = steady::bulk_orientation(problem).map_err(|e| Failure::Other(e.to_string()))?;
    let inv = invariants(&bulk);
    let surface = s.velocity.last().copied().unwrap_or(f64::NAN);
    Ok(format!(
        "steady: surface velocity {surface:.4e} m/s, bulk theta {:.3} deg, bulk a_3 {:.4}, \
         zeta {:.4}, {} Newton iterations, {elapsed_ms:.1} ms, wrote {}",
        inv.theta.to_degrees(),
        inv.nematic_order,
        inv.ordering,
        s.iterations,
        out.display()
    ))
}
