//! `rodflow steady`: solve a scenario for its steady state and write `/steady`.

use rodflow::solution::{output_path, resolution_warning, solve_scenario, write, Summary};
use rodflow::{load, Failure, Problem};
use std::path::{Path, PathBuf};

/// Run the steady solve of `scenario_path`.
pub fn run(
    scenario_path: &Path,
    output: Option<PathBuf>,
    force: bool,
    quiet: bool,
) -> Result<(), Failure> {
    let scenario = load(scenario_path)?;
    let problem = Problem::of(&scenario).map_err(|e| Failure::scenario(scenario_path, e))?;
    let out = output_path(scenario_path, output, &scenario);
    if !force && out.exists() {
        // Fail before the solve, not after it.
        return Err(Failure::Other(
            rodflow::hdf5::OutputError::Exists(out).to_string(),
        ));
    }
    let solved = solve_scenario(&problem, &scenario)?;
    write(&out, &scenario, &solved, force)?;
    if let Some(warning) = resolution_warning(&solved.layer) {
        eprintln!("rodflow: warning: {warning}");
    }
    if !quiet {
        println!("{}", summary_line(&solved.summary, &out));
    }
    Ok(())
}

/// The one-line summary printed on success.
fn summary_line(s: &Summary, out: &Path) -> String {
    let surface = if s.surface_velocity_m_s.is_nan() {
        String::new()
    } else {
        format!("surface velocity {:.4e} m/s, ", s.surface_velocity_m_s)
    };
    format!(
        "steady: {surface}bulk theta {:.3} deg, bulk a_3 {:.4}, \
         zeta {:.4}, {} Newton iterations, {:.1} ms, wrote {}",
        s.bulk_theta_deg,
        s.bulk_a3,
        s.bulk_zeta,
        s.newton_iterations,
        s.solve_ms,
        out.display()
    )
}
