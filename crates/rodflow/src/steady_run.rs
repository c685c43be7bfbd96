//! `rodflow steady`: solve the steady incline problem and write `/steady`.

use crate::{load, Failure};
use model::{Geometry, Layer, LocatedDiagnosis};
use orientation::{invariants, SymTensor};
use rheology::ShearDiagnosis;
use rodflow_io::scenario::{HomogeneousScene, Numerics, Scene};
use rodflow_io::{boundary_layer, write_steady_checked, BoundaryLayer, OutputError};
use rodflow_io::{Scenario, SteadyProfiles};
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
    let scene = scenario
        .scene()
        .map_err(|e| Failure::Input(format!("{}: {e}", scenario_path.display())))?;
    let out = output_path(scenario_path, output, &scenario);
    if !force && out.exists() {
        // Fail before the solve, not after it.
        return Err(Failure::Other(OutputError::Exists(out).to_string()));
    }
    let solved = match &scene {
        Scene::Layer(problem) => solve(problem, &scenario.numerics)?,
        Scene::Homogeneous(h) => solve_homogeneous(h, &scenario)?,
    };
    write(&out, &scenario, &solved, force)?;
    if let Some(warning) = solved.layer.warning() {
        eprintln!("rodflow: warning: {warning}");
    }
    if !quiet {
        println!("{}", summary_line(&solved.summary, &out));
    }
    Ok(())
}

/// A solved steady problem: the profiles as written to `/steady` and the
/// numbers derived from them.
#[derive(Clone, Debug)]
pub struct Solved {
    /// The solution in plain arrays.
    pub profiles: SteadyProfiles,
    /// Summary numbers.
    pub summary: Summary,
    /// The boundary layer and its resolution (root attributes of the file).
    pub layer: BoundaryLayer,
}

/// The numbers a steady run reports (in its summary line and in a sweep index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Velocity at the free surface (m/s).
    pub surface_velocity_m_s: f64,
    /// θ of the homogeneous (bulk) equilibrium (degree).
    pub bulk_theta_deg: f64,
    /// a_3 of the bulk equilibrium.
    pub bulk_a3: f64,
    /// ζ of the bulk equilibrium.
    pub bulk_zeta: f64,
    /// Largest height where a_3 differs from its free-surface value by more
    /// than 1 % (m); 0 if nowhere.
    pub boundary_layer_thickness_m: f64,
    /// Largest θ of the profile (degree; NaN if θ is undefined everywhere).
    pub theta_max_deg: f64,
    /// Height of the largest θ (m; NaN with it).
    pub theta_max_height_m: f64,
    /// Newton iterations taken.
    pub newton_iterations: usize,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
}

/// Solve the steady problem: the profiles and summary numbers, or the
/// failure (`Failure::Diagnosis` when no steady flow exists).
pub fn solve(problem: &Layer, numerics: &Numerics) -> Result<Solved, Failure> {
    let options = NewtonOptions {
        tolerance: numerics.newton_tolerance,
        max_iterations: numerics.max_newton_iterations,
    };
    let start = Instant::now();
    let solution = steady::solve(problem, &options).map_err(|e| explain(&e, problem, numerics))?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let profiles = profiles(problem, &solution);
    let summary = summarise(problem, &profiles, solve_ms)?;
    let layer = bed_layer(problem, &profiles.orientation);
    Ok(Solved {
        profiles,
        summary,
        layer,
    })
}

/// The bed's boundary layer of an orientation profile: on an incline
/// against the free-surface value; in a Couette cell over the lower half,
/// against the mid-gap value (the top wall has its own layer).
pub fn bed_layer(problem: &Layer, orientation: &[SymTensor]) -> BoundaryLayer {
    let nodes = problem.grid().nodes();
    if orientation.is_empty() {
        return boundary_layer(&[], &[]);
    }
    let end = match problem.geometry {
        Geometry::Incline { .. } => nodes.len(),
        Geometry::Couette { .. } => nodes.len() / 2 + 1,
    };
    boundary_layer(&nodes[..end], &orientation[..end])
}

/// The equilibrium of a homogeneous scene, `P(A, L) = 0` with `tr A = 1`:
/// the end of its time integration from the initial orientation (Newton on
/// `P = 0` alone may land on an inadmissible root in extension).
pub fn solve_homogeneous(scene: &HomogeneousScene, scenario: &Scenario) -> Result<Solved, Failure> {
    let start = Instant::now();
    let flow = orientation::HomogeneousFlow::new(scene.velocity_gradient, scene.shape)
        .map_err(Failure::Input)?;
    let options = crate::run::options(scenario);
    let mut quiet =
        |_: &transient::Snapshot, _: &transient::StepInfo| std::ops::ControlFlow::Continue(());
    let (fin, ending, _) = transient::homogeneous::run_homogeneous(
        &flow,
        Some((0.0, scene.initial_orientation)),
        &options,
        &mut quiet,
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    if ending != transient::Ending::Steady {
        return Err(Failure::Diagnosis(format!(
            "no steady orientation by t_end = {} s: the homogeneous law does not settle in this \
             velocity gradient (a rotation-dominated flow with psi = 0 tumbles for ever); \
             `rodflow run` follows it in time",
            options.t_end
        )));
    }
    let a = fin.orientation[0];
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let inv = invariants(&a);
    let profiles = SteadyProfiles {
        geometry: "homogeneous".to_owned(),
        heights_m: vec![0.0],
        velocity_m_s: Vec::new(),
        pressure_pa: Vec::new(),
        orientation: vec![a],
        face_heights_m: Vec::new(),
        shear_rate_per_s: Vec::new(),
        inertia_number: Vec::new(),
        top_shear_stress_pa: None,
        iterations: 0,
        last_update: 0.0,
    };
    let layer = boundary_layer(&profiles.heights_m, &profiles.orientation);
    Ok(Solved {
        profiles,
        summary: Summary {
            surface_velocity_m_s: f64::NAN,
            bulk_theta_deg: inv.theta.to_degrees(),
            bulk_a3: inv.nematic_order,
            bulk_zeta: inv.ordering,
            boundary_layer_thickness_m: f64::NAN,
            theta_max_deg: inv.theta.to_degrees(),
            theta_max_height_m: f64::NAN,
            newton_iterations: 0,
            solve_ms,
        },
        layer,
    })
}

/// Write a solved problem of `scenario` to `out` (see `docs/output.md`).
pub fn write(out: &Path, scenario: &Scenario, solved: &Solved, force: bool) -> Result<(), Failure> {
    write_steady_checked(
        out,
        &scenario.to_json(),
        &solved.profiles,
        &solved.layer,
        force,
    )
    .map_err(|e| Failure::Other(e.to_string()))
}

/// `-o`, else the scenario's `output.path`, else `<scenario stem>.h5` in the
/// working directory.
pub(crate) fn output_path(
    scenario_path: &Path,
    output: Option<PathBuf>,
    scenario: &Scenario,
) -> PathBuf {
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
fn explain(error: &SteadyError, problem: &Layer, numerics: &Numerics) -> Failure {
    match error {
        SteadyError::Diagnosis(located) => Failure::Diagnosis(diagnosis_sentence(located, problem)),
        SteadyError::NoShear { .. } => {
            Failure::Diagnosis(format!("no steady orientation: {error}"))
        }
        SteadyError::NotConverged { .. } => Failure::Other(format!(
            "steady solve failed: {error}; raising numerics.max_newton_iterations \
             (now {}) or numerics.cells (now {}) may help",
            numerics.max_newton_iterations, numerics.cells
        )),
        other => Failure::Other(format!("steady solve failed: {other}")),
    }
}

/// "no steady flow: at y = … m (y/h = …) <reason>. <hint>"
pub fn diagnosis_sentence(located: &LocatedDiagnosis, problem: &Layer) -> String {
    let h = problem.height();
    let couette = matches!(problem.geometry, Geometry::Couette { .. });
    let hint = match (located.diagnosis, couette) {
        (ShearDiagnosis::Static { .. }, false) => {
            "The slope is too gentle for this material to flow; \
             `rodflow check` prints the range of slopes that flow."
        }
        (ShearDiagnosis::Runaway { .. }, false) => {
            "The slope is too steep for a steady flow; \
             `rodflow check` prints the range of slopes that flow."
        }
        (ShearDiagnosis::Static { .. }, true) => {
            "The wall's shear stress is too small for the normal stress: the cell does not shear."
        }
        (ShearDiagnosis::Runaway { .. }, true) => {
            "The wall's shear stress is too large for the normal stress: no steady shear carries it."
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
pub(crate) fn significant(x: f64) -> String {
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
fn profiles(problem: &Layer, s: &SteadySolution) -> SteadyProfiles {
    SteadyProfiles {
        geometry: match problem.geometry {
            Geometry::Incline { .. } => "incline",
            Geometry::Couette { .. } => "couette",
        }
        .to_owned(),
        top_shear_stress_pa: s.top_shear_stress,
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

/// The summary numbers of a solution.
fn summarise(problem: &Layer, p: &SteadyProfiles, solve_ms: f64) -> Result<Summary, Failure> {
    let inv = if problem.physics.orientation {
        let bulk = steady::bulk_orientation(problem).map_err(|e| Failure::Other(e.to_string()))?;
        invariants(&bulk)
    } else {
        orientation::Invariants {
            theta: f64::NAN,
            nematic_order: f64::NAN,
            ordering: f64::NAN,
            eigenvalues: [f64::NAN; 3],
        }
    };
    let nodes: Vec<_> = p.orientation.iter().map(invariants).collect();
    let a3: Vec<f64> = nodes.iter().map(|i| i.nematic_order).collect();
    let (theta_max_deg, theta_max_height_m) = nodes
        .iter()
        .zip(&p.heights_m)
        .filter(|(i, _)| i.theta.is_finite())
        .map(|(i, &y)| (i.theta.to_degrees(), y))
        .fold((f64::NAN, f64::NAN), |best, (t, y)| {
            if best.0.is_nan() || t > best.0 {
                (t, y)
            } else {
                best
            }
        });
    Ok(Summary {
        surface_velocity_m_s: p.velocity_m_s.last().copied().unwrap_or(f64::NAN),
        bulk_theta_deg: inv.theta.to_degrees(),
        bulk_a3: inv.nematic_order,
        bulk_zeta: inv.ordering,
        boundary_layer_thickness_m: boundary_layer_thickness(&p.heights_m, &a3),
        theta_max_deg,
        theta_max_height_m,
        newton_iterations: p.iterations,
        solve_ms,
    })
}

/// The largest height where the nematic order `a3` differs from its
/// free-surface (last) value by more than 1 %; 0 if nowhere.
pub fn boundary_layer_thickness(heights_m: &[f64], a3: &[f64]) -> f64 {
    let Some(&surface) = a3.last() else {
        return f64::NAN;
    };
    heights_m
        .iter()
        .zip(a3)
        .filter(|(_, &a)| (a - surface).abs() > 0.01 * surface.abs())
        .map(|(&y, _)| y)
        .fold(0.0, f64::max)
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
