//! `rodflow steady`: solve a scenario for its steady state and write `/steady`.

use rodflow::accuracy::with_error;
use rodflow::model::accuracy::{PLUG_VELOCITY, TOP_SHEAR_STRESS};
use rodflow::solution::{output_path, write, Solved};
use rodflow::solve::{steady, SteadyRequest, SteadyResult};
use rodflow::{load, Failure, Problem};
use std::path::{Path, PathBuf};

/// The options of `rodflow steady`.
#[derive(Debug)]
pub struct Options {
    /// Overwrite an existing output file.
    pub force: bool,
    /// Print nothing on success.
    pub quiet: bool,
    /// Estimate the discretisation error (a second solve on half the cells).
    pub error_estimate: bool,
    /// Parameters to write the sensitivities to (dotted paths).
    pub sensitivities: Vec<String>,
}

/// Run the steady solve of `scenario_path`.
pub fn run(scenario_path: &Path, output: Option<PathBuf>, options: Options) -> Result<(), Failure> {
    let Options {
        force,
        quiet,
        error_estimate,
        sensitivities: parameters,
    } = options;
    let scenario = load(scenario_path)?;
    let problem = Problem::of(&scenario).map_err(|e| Failure::scenario(scenario_path, e))?;
    let out = output_path(scenario_path, output, &scenario);
    if !force && out.exists() {
        // Fail before the solve, not after it.
        return Err(Failure::Other(
            rodflow::hdf5::OutputError::Exists(out).to_string(),
        ));
    }
    let request = SteadyRequest {
        error_estimate,
        sensitivities: parameters,
    };
    let SteadyResult { solved, warnings } = steady(&scenario, &problem, &request)?;
    write(&out, &scenario, &solved, force)?;
    for warning in warnings {
        eprintln!("rodflow: warning: {warning}");
    }
    if !quiet {
        println!("{}", summary_line(&solved, &out));
    }
    Ok(())
}

/// The one-line summary printed on success, with the estimated errors of
/// the headline numbers where they were estimated.
fn summary_line(solved: &Solved, out: &Path) -> String {
    let s = &solved.summary;
    let estimate = solved.profiles.error_estimate.as_ref();
    let error = |name| estimate.and_then(|e| e.error_of(name));
    let mut surface = String::new();
    if !s.surface_velocity_m_s.is_nan() {
        let e = estimate.and_then(|e| e.top_velocity_error());
        surface = format!(
            "surface velocity {}, ",
            with_error(s.surface_velocity_m_s, "m/s", e)
        );
    }
    // A chute: its plug's velocity and width.
    if s.plug_velocity_m_s.is_finite() {
        surface.push_str(&format!(
            "plug velocity {}, plug width {:.4e} m, ",
            with_error(s.plug_velocity_m_s, "m/s", error(PLUG_VELOCITY)),
            s.static_zone_width_m
        ));
    }
    // An annular cell with a static zone: where it begins.
    if s.yield_radius_m.is_finite() {
        surface.push_str(&format!("yield radius r_c {:.4e} m, ", s.yield_radius_m));
    }
    // A Couette cell driven at a speed: the wall's stress is the result.
    if let (Some(tau), Some(e)) = (solved.profiles.top_shear_stress_pa, error(TOP_SHEAR_STRESS)) {
        surface.push_str(&format!(
            "top wall stress {}, ",
            with_error(tau, "Pa", Some(e))
        ));
    }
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
