//! The steady solution of a scenario, its summary numbers and its file.

use crate::failure::{Diagnosis, DiagnosisKind};
use crate::problem::Problem;
use crate::settings::{
    newton_options, steady_admissibility_tolerance, transient_admissibility_tolerance,
    transient_options,
};
use crate::Failure;
use model::admissibility::{Admissibility, Checked, Violation};
use model::measures::{boundary_layer_thickness, theta_peak, BoundaryLayer, MIN_LAYER_CELLS};
use model::{Geometry, Layer};
use orientation::{invariants, Invariants};
use rodflow_hdf5::{write_steady, SteadyProfiles};
use rodflow_scenario::scenario::HomogeneousScene;
use rodflow_scenario::Scenario;
use std::path::{Path, PathBuf};
use std::time::Instant;
use steady::{SteadyError, SteadySolution};

/// Solve a scenario's problem for its steady state.
pub fn solve_scenario(problem: &Problem, scenario: &Scenario) -> Result<Solved, Failure> {
    match problem {
        Problem::Layer(layer) => solve(layer, scenario),
        Problem::Homogeneous(h) => solve_homogeneous(h, scenario),
    }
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
    /// Velocity at the free surface (m/s), at the top wall of a Couette
    /// cell; NaN for a chute.
    pub surface_velocity_m_s: f64,
    /// θ of the homogeneous (bulk) equilibrium (degree).
    pub bulk_theta_deg: f64,
    /// a_3 of the bulk equilibrium.
    pub bulk_a3: f64,
    /// ζ of the bulk equilibrium.
    pub bulk_zeta: f64,
    /// Largest height where a_3 differs from its free-surface value by more
    /// than [`model::measures::BOUNDARY_LAYER_DEVIATION`] (m); 0 if nowhere.
    pub boundary_layer_thickness_m: f64,
    /// Largest θ of the profile (degree; NaN if θ is undefined everywhere).
    pub theta_max_deg: f64,
    /// Height of the largest θ (m; NaN with it).
    pub theta_max_height_m: f64,
    /// Newton iterations taken.
    pub newton_iterations: usize,
    /// Width of the static zone (m), a chute's plug; NaN where the geometry
    /// has none.
    pub static_zone_width_m: f64,
    /// Velocity of the static zone (m/s), which moves rigidly: the largest
    /// node velocity of a chute; NaN where the geometry has none (an
    /// annular cell's static zone turns rigidly with its outer wall).
    pub plug_velocity_m_s: f64,
    /// An annular cell's yield radius `r_c` (m), docs/model.md Eq. (13.9):
    /// where its static zone begins; NaN where the whole gap flows and in
    /// the other geometries.
    pub yield_radius_m: f64,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
}

/// Solve the steady layer problem with the scenario's settings: the profiles
/// and summary numbers, or the failure (`Failure::Diagnosis` when no steady
/// flow exists).
///
/// ```
/// use rodflow::{problem, solution, Failure, Scenario};
///
/// let text = r#"{
///     "geometry":    { "height_diameters": 100, "slope_deg": 30 },
///     "grains":      { "diameter_m": 0.0019, "lambda": 0.8, "psi": 0.25 },
///     "rheology":    { "friction": { "law": "power", "mu_s": 0.1, "mu_1": 100, "beta": 1 },
///                      "phi": 1, "eta": -0.9,
///                      "solid_density_kg_m3": 2500, "bulk_density_kg_m3": 0.1 },
///     "orientation": { "alpha_bar": 0.01, "nu_bar_s": 0.05, "bed": "flat" },
///     "numerics":    { "cells": 50 }
/// }"#;
/// let scenario = Scenario::from_json_str(text)?;
/// let layer = problem::layer(&scenario)?;
/// let solved = solution::solve(&layer, &scenario)?;
/// let s = &solved.summary;
/// println!("surface velocity {:.4} m/s, bulk θ {:.2}°", s.surface_velocity_m_s, s.bulk_theta_deg);
/// assert!(s.surface_velocity_m_s > 0.0);
/// assert_eq!(solved.profiles.velocity_m_s.len(), 51); // at the nodes
///
/// // At 0.5° the slope does not beat the static friction: a diagnosis.
/// let mut gentle = scenario.clone();
/// gentle.geometry.slope_deg = Some(0.5);
/// let layer = problem::layer(&gentle)?;
/// assert!(matches!(solution::solve(&layer, &gentle), Err(Failure::Diagnosis(_))));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// [`write`] puts the result in an HDF5 file:
///
/// ```no_run
/// # let scenario = rodflow::load(std::path::Path::new("scenarios/paper/alpha-0.01_nu-0.05.json"))?;
/// # let layer = rodflow::problem::layer(&scenario)?;
/// let solved = rodflow::solution::solve(&layer, &scenario)?;
/// rodflow::solution::write("out.h5".as_ref(), &scenario, &solved, false)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn solve(problem: &Layer, scenario: &Scenario) -> Result<Solved, Failure> {
    refuse_drive(problem)?;
    let start = Instant::now();
    let solution = steady::solve(problem, &newton_options(scenario))
        .map_err(|e| explain(&e, problem, scenario))?;
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut profiles = profiles(problem, &solution);
    profiles.admissibility = Some(admissible(
        &profiles,
        steady_admissibility_tolerance(scenario),
    )?);
    let summary = summarise(problem, &profiles, solve_ms)?;
    let layer = problem.bed_layer(&profiles.orientation);
    Ok(Solved {
        profiles,
        summary,
        layer,
    })
}

/// A layer whose loads change in time has no steady state of its own.
fn refuse_drive(problem: &Layer) -> Result<(), Failure> {
    let Some(drive) = &problem.drive else {
        return Ok(());
    };
    let field = match drive.target {
        model::DriveTarget::Slope => "geometry.slope_deg_schedule",
        model::DriveTarget::WallScale => "geometry.drive_scale_schedule",
    };
    Err(Failure::Input(format!(
        "{field}: a drive that changes in time has no steady state of its own; `rodflow run` \
         follows it in time (remove the schedule for the steady state of constant loads)"
    )))
}

/// The equilibrium of a homogeneous scene, `P(A, L) = 0` with `tr A = 1`:
/// the end of its time integration from the initial orientation (Newton on
/// `P = 0` alone may land on an inadmissible root in extension).
pub fn solve_homogeneous(scene: &HomogeneousScene, scenario: &Scenario) -> Result<Solved, Failure> {
    if scene.rate_scale.is_some() {
        return Err(Failure::Input(
            "geometry.rate_scale_schedule: a drive that changes in time has no steady state \
             of its own; `rodflow run` follows it in time (remove the schedule for the steady \
             orientation of a constant flow)"
                .to_owned(),
        ));
    }
    let start = Instant::now();
    let flow = orientation::HomogeneousFlow::new(scene.velocity_gradient, scene.shape)
        .map_err(Failure::Input)?;
    let options = transient_options(scenario);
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
        return Err(Failure::Diagnosis(Diagnosis::new(
            DiagnosisKind::Unsettled,
            None,
            format!(
                "no steady orientation by t_end = {} s: the homogeneous law does not settle in \
                 this velocity gradient (a rotation-dominated flow with psi = 0 tumbles for \
                 ever); `rodflow run` follows it in time",
                options.t_end
            ),
        )));
    }
    let a = fin.orientation[0];
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let inv = invariants(&a);
    let profiles = SteadyProfiles {
        geometry: "homogeneous".to_owned(),
        heights_m: vec![0.0],
        outer_radius_m: None,
        velocity_m_s: Vec::new(),
        pressure_pa: Vec::new(),
        orientation: vec![a],
        face_heights_m: Vec::new(),
        shear_rate_per_s: Vec::new(),
        inertia_number: Vec::new(),
        top_shear_stress_pa: None,
        iterations: 0,
        admissibility: None,
        error_estimate: None,
        sensitivities: Vec::new(),
        last_update: 0.0,
        static_zone: None,
    };
    let profiles = SteadyProfiles {
        // The equilibrium is the end of a time integration: checked with
        // the integrator's tolerance, as a run's snapshots are.
        admissibility: Some(admissible(
            &profiles,
            transient_admissibility_tolerance(scenario),
        )?),
        ..profiles
    };
    let layer = model::measures::boundary_layer(&profiles.heights_m, &[inv]);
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
            static_zone_width_m: f64::NAN,
            plug_velocity_m_s: f64::NAN,
            yield_radius_m: f64::NAN,
            newton_iterations: 0,
            solve_ms,
        },
        layer,
    })
}

/// Write a solved problem of `scenario` to `out` (see `docs/output.md`).
pub fn write(out: &Path, scenario: &Scenario, solved: &Solved, force: bool) -> Result<(), Failure> {
    write_steady(
        out,
        &scenario.to_json(),
        &solved.profiles,
        Some(&solved.layer),
        force,
    )
    .map_err(|e| Failure::Other(e.to_string()))
}

/// The warning for a boundary layer the grid does not resolve (fewer than
/// [`MIN_LAYER_CELLS`] cells), without the `rodflow: warning:` prefix.
pub fn resolution_warning(layer: &BoundaryLayer) -> Option<String> {
    layer.under_resolved().then(|| {
        format!(
            "the boundary layer (δ = {:.3e} m) holds only {} cell{}; at least \
             {MIN_LAYER_CELLS} are needed for second-order accuracy — raise \
             numerics.cells or numerics.clustering",
            layer.thickness_m,
            layer.cells,
            if layer.cells == 1 { "" } else { "s" }
        )
    })
}

/// `-o`, else the scenario's `output.path`, else `<scenario stem>.h5` in the
/// working directory.
pub fn output_path(scenario_path: &Path, output: Option<PathBuf>, scenario: &Scenario) -> PathBuf {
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
fn explain(error: &SteadyError, problem: &Layer, scenario: &Scenario) -> Failure {
    let numerics = &scenario.numerics;
    match error {
        SteadyError::Diagnosis(located) => {
            Failure::Diagnosis(Diagnosis::located(located, Some(problem)))
        }
        // Without randomisation (ψ = 0) rods with |λ| < 1 tumble in simple
        // shear for ever (Jeffery orbits): no steady orientation exists.
        SteadyError::NoHomogeneousEquilibrium
            if problem.orientation.shape.psi == 0.0 && problem.orientation.shape.lambda.abs() < 1.0 =>
        {
            Failure::Diagnosis(Diagnosis::new(
                DiagnosisKind::Unsettled,
                None,
                format!(
                    "no steady orientation: {error}: without randomisation (psi = 0) rods \
                     with lambda = {} < 1 tumble in shear for ever; `rodflow run` follows them in time",
                    problem.orientation.shape.lambda
                ),
            ))
        }
        SteadyError::NoShear { .. } => Failure::Diagnosis(Diagnosis::new(
            DiagnosisKind::NoShear,
            None,
            format!("no steady orientation: {error}"),
        )),
        SteadyError::NotConverged { .. } => Failure::Other(format!(
            "steady solve failed: {error}; raising numerics.max_newton_iterations \
             (now {}) or numerics.cells (now {}) may help",
            numerics.max_newton_iterations, numerics.cells
        )),
        other => Failure::Other(format!("steady solve failed: {other}")),
    }
}

/// The solution in plain arrays for the writer.
fn profiles(problem: &Layer, s: &SteadySolution) -> SteadyProfiles {
    SteadyProfiles {
        geometry: match problem.geometry {
            Geometry::Incline { .. } => "incline",
            Geometry::Couette { .. } => "couette",
            Geometry::Chute { .. } => "chute",
            Geometry::Annular { .. } => "annular",
        }
        .to_owned(),
        top_shear_stress_pa: s.top_shear_stress,
        heights_m: problem.grid().nodes().to_vec(),
        outer_radius_m: problem.grid().cylinder().map(|c| c.outer_radius()),
        velocity_m_s: s.velocity.clone(),
        pressure_pa: s.pressure.clone(),
        orientation: s.orientation.clone(),
        face_heights_m: problem.grid().faces().to_vec(),
        shear_rate_per_s: s.shear_rate.clone(),
        inertia_number: s.inertia_number.clone(),
        iterations: s.iterations,
        admissibility: None,
        error_estimate: None,
        sensitivities: Vec::new(),
        last_update: s.last_update,
        static_zone: problem.admits_static_zone().then(|| s.static_zone.clone()),
    }
}

/// The admissibility check of a steady result (docs/model.md Sec. 7.1)
/// against `tolerance`: its worst values, or the diagnosis that it is not
/// a state of the model.
fn admissible(p: &SteadyProfiles, tolerance: f64) -> Result<Checked, Failure> {
    Admissibility::of(
        &p.heights_m,
        &p.velocity_m_s,
        &p.pressure_pa,
        &p.orientation,
        f64::NAN,
    )
    .check(tolerance)
    .map_err(|v| Failure::Diagnosis(inadmissible(&v)))
}

/// The diagnosis of a result that is not a state of the model.
pub fn inadmissible(v: &Violation) -> Diagnosis {
    Diagnosis::new(
        DiagnosisKind::Inadmissible,
        Some(v.height_m),
        inadmissible_sentence(v),
    )
}

/// The diagnosis of a result that is not a state of the model.
pub fn inadmissible_sentence(v: &Violation) -> String {
    format!(
        "the result is not a state of the model: {v}; it is not written as a result \
         (docs/model.md Sec. 7.1 — a parameter set outside the model's range, or a \
         solver tolerance too loose for it)"
    )
}

/// The summary numbers of a solution.
fn summarise(problem: &Layer, p: &SteadyProfiles, solve_ms: f64) -> Result<Summary, Failure> {
    let bulk = if problem.physics.orientation {
        let bulk = steady::bulk_orientation(problem).map_err(|e| Failure::Other(e.to_string()))?;
        invariants(&bulk)
    } else {
        Invariants::undefined()
    };
    let nodes: Vec<Invariants> = p.orientation.iter().map(invariants).collect();
    let (theta_max_height_m, theta_max_deg) = theta_peak(&p.heights_m, &nodes);
    Ok(Summary {
        // A chute has no free surface: its walls are at rest, its plug moves.
        surface_velocity_m_s: match problem.geometry {
            Geometry::Chute { .. } => f64::NAN,
            _ => p.velocity_m_s.last().copied().unwrap_or(f64::NAN),
        },
        bulk_theta_deg: bulk.theta.to_degrees(),
        bulk_a3: bulk.nematic_order,
        bulk_zeta: bulk.ordering,
        boundary_layer_thickness_m: boundary_layer_thickness(&p.heights_m, &nodes),
        theta_max_deg,
        theta_max_height_m,
        newton_iterations: p.iterations,
        static_zone_width_m: p.static_zone.as_ref().map_or(f64::NAN, |z| z.width()),
        plug_velocity_m_s: match (&p.static_zone, problem.geometry) {
            (Some(_), Geometry::Chute { .. }) => {
                p.velocity_m_s.iter().copied().fold(f64::NAN, f64::max)
            }
            _ => f64::NAN,
        },
        yield_radius_m: p
            .static_zone
            .as_ref()
            .and_then(|z| problem.yield_radius(z))
            .unwrap_or(f64::NAN),
        solve_ms,
    })
}
