//! Calibration: weighted least squares of steady profiles against measured
//! ones (docs/calibration.md), by Levenberg–Marquardt with the exact
//! sensitivities of [`crate::sensitivity`] as the Jacobian.
//!
//! - The bounds are kept by a logistic transform,
//!   `θ = min + (max − min)/(1 + e^{−u})`, and LM steps in `u`.
//! - A trial step with no steady flow (a diagnosis) is a rejected step:
//!   the damping grows and the step shrinks, as for a worse χ².
//! - The covariance is `(JᵀWJ)⁻¹` in the parameters themselves (`W` the
//!   inverse variances of the data), optionally scaled by the reduced χ².
//!   A singular covariance, a correlation above [`CORRELATION_LIMIT`] or a
//!   σ at least the value itself is `not_identifiable`: the data cannot
//!   tell the parameters apart, or cannot fix one's magnitude, and no
//!   precise number is claimed.
//!
//! The LM iteration is rodflow's own (about sixty lines) rather than a
//! crate's: it must treat a diagnosis as a rejected step and count solves,
//! and the normal equations of a few parameters need nothing more.

pub mod input;
pub mod profile;
mod report;

pub use report::{calibrate, output_files, refuse_existing, write, Calibration};

use crate::problem::layer;
use crate::sensitivity::sensitivities;
use crate::solution::solve;
use crate::Failure;
use input::{DataSpec, FitFile, Height, Point, QUANTITIES};
use nalgebra::{DMatrix, DVector};
use orientation::invariants;
use rodflow_hdf5::{SensitivityProfiles, SteadyProfiles};
use rodflow_scenario::Scenario;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A correlation above this makes the fit `not_identifiable`.
pub const CORRELATION_LIMIT: f64 = 0.99;

/// Most LM iterations.
pub const MAX_ITERATIONS: usize = 100;

/// A data set ready to fit: its scenario (the base with its overrides) and
/// its points.
#[derive(Clone, Debug)]
pub struct DataSet {
    /// The data file.
    pub file: PathBuf,
    /// The base scenario with the data set's overrides.
    pub scenario: Scenario,
    /// The points.
    pub points: Vec<Point>,
}

/// A fit problem: the base scenario, the parameters and the data.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The base scenario.
    pub base: Scenario,
    /// The parameters (dotted paths) and their bounds, in order.
    pub parameters: Vec<(String, input::Bounds)>,
    /// The data sets.
    pub data: Vec<DataSet>,
    /// Scale σ by the reduced χ².
    pub scale_sigma: bool,
}

impl Problem {
    /// Read a fit file and everything it names (relative paths are
    /// relative to the fit file).
    pub fn read(path: &Path) -> Result<Problem, Failure> {
        let file = FitFile::read(path).map_err(Failure::Input)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let base = crate::load(&dir.join(&file.scenario))?;
        let data = file
            .data
            .iter()
            .enumerate()
            .map(|(k, spec)| data_set(&base, dir, k, spec))
            .collect::<Result<_, _>>()?;
        let problem = Problem {
            base,
            parameters: file.parameters.into_iter().collect(),
            data,
            scale_sigma: file.scale_sigma_by_reduced_chi2,
        };
        for (name, b) in &problem.parameters {
            problem.base.with_number(name, b.initial).map_err(|e| {
                Failure::Input(format!("{}: parameters.{name}: {e}", path.display()))
            })?;
        }
        Ok(problem)
    }

    /// The base scenario with the parameters `theta`.
    pub fn scenario_at(&self, theta: &[f64]) -> Result<Scenario, Failure> {
        with_parameters(&self.base, &self.parameters, theta)
    }
}

fn data_set(base: &Scenario, dir: &Path, k: usize, spec: &DataSpec) -> Result<DataSet, Failure> {
    let mut scenario = base.clone();
    for (key, value) in &spec.overrides {
        scenario = scenario
            .with_number(key, *value)
            .map_err(|e| Failure::Input(format!("data[{k}].overrides.{key}: {e}")))?;
    }
    let file = dir.join(&spec.file);
    let points = input::read_points(&file).map_err(Failure::Input)?;
    Ok(DataSet {
        file,
        scenario,
        points,
    })
}

fn with_parameters(
    s: &Scenario,
    parameters: &[(String, input::Bounds)],
    theta: &[f64],
) -> Result<Scenario, Failure> {
    let mut s = s.clone();
    for ((name, _), &value) in parameters.iter().zip(theta) {
        s = s
            .with_number(name, value)
            .map_err(|e| Failure::Input(e.to_string()))?;
    }
    Ok(s)
}

/// How a fit ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// χ² stopped decreasing at an interior minimum with a regular covariance.
    Converged,
    /// A parameter ended at (within 1e-6 of the range of) one of its bounds.
    Bound,
    /// The covariance is singular, a correlation exceeds
    /// [`CORRELATION_LIMIT`], or a parameter's σ is at least its value.
    NotIdentifiable,
    /// [`MAX_ITERATIONS`] without convergence.
    MaxIterations,
}

impl Status {
    /// The name written to `fit.json`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::Bound => "bound",
            Status::NotIdentifiable => "not_identifiable",
            Status::MaxIterations => "max_iterations",
        }
    }
}

/// The result of a fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// How it ended.
    pub status: Status,
    /// The parameters' names.
    pub names: Vec<String>,
    /// The fitted values.
    pub values: Vec<f64>,
    /// Their standard uncertainties (NaN where not identifiable).
    pub sigmas: Vec<f64>,
    /// The correlation matrix (row-major, NaN where not identifiable).
    pub correlation: Vec<Vec<f64>>,
    /// χ² at the fitted values.
    pub chi2: f64,
    /// Data points minus parameters.
    pub dof: usize,
    /// LM iterations.
    pub iterations: usize,
    /// Steady solves (each with its sensitivities).
    pub solves: usize,
    /// Trial steps rejected because no steady flow exists there.
    pub no_flow_steps: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// The fitted base scenario.
    pub best: Scenario,
    /// Per data set, the model at its points and the weighted residuals.
    pub residuals: Vec<Vec<(f64, f64)>>,
    /// Per data set, its points' heights (m).
    pub heights: Vec<Vec<f64>>,
    /// Per data set, the fitted steady profiles.
    pub profiles: Vec<SteadyProfiles>,
}

/// The weighted residuals `(model − value)/σ` of every point and their
/// Jacobian in the parameters, at `theta`; a diagnosis is `Err`.
struct Evaluation {
    residual: DVector<f64>,
    jacobian: DMatrix<f64>,
    model: Vec<Vec<f64>>,
    /// Per data set, the points' heights (m) and the solved profiles.
    heights: Vec<Vec<f64>>,
    profiles: Vec<SteadyProfiles>,
}

/// A quantity's node profile and its derivative in each parameter.
type FieldAndDerivatives = (Vec<f64>, Vec<Vec<f64>>);

fn evaluate(problem: &Problem, theta: &[f64]) -> Result<Evaluation, Failure> {
    let names: Vec<String> = problem.parameters.iter().map(|(n, _)| n.clone()).collect();
    let total: usize = problem.data.iter().map(|d| d.points.len()).sum();
    let mut residual = DVector::zeros(total);
    let mut jacobian = DMatrix::zeros(total, names.len());
    let mut model = Vec::with_capacity(problem.data.len());
    let mut heights = Vec::with_capacity(problem.data.len());
    let mut profiles = Vec::with_capacity(problem.data.len());
    let mut row = 0;
    for set in &problem.data {
        let scenario = with_parameters(&set.scenario, &problem.parameters, theta)?;
        let layer = layer(&scenario).map_err(|e| Failure::Input(e.to_string()))?;
        let solved = solve(&layer, &scenario)?;
        let p = &solved.profiles;
        let tau = p.top_shear_stress_pa.unwrap_or(0.0);
        let sens = sensitivities(&scenario, &p.orientation, tau, &names)?;
        let h = *p.heights_m.last().expect("nodes");
        // Each quantity's node profile (and its derivatives) once per data
        // set, not once per point.
        let mut fields: Vec<Option<FieldAndDerivatives>> = vec![None; QUANTITIES.len()];
        let mut values = Vec::with_capacity(set.points.len());
        let mut ys = Vec::with_capacity(set.points.len());
        for point in &set.points {
            let y = match point.height {
                Height::Metres(y) => y,
                Height::Fraction(f) => f * h,
            };
            ys.push(y);
            if y > h * (1.0 + 1e-12) {
                return Err(Failure::Input(format!(
                    "{}: a point at y = {y} m lies above the layer (h = {h} m)",
                    set.file.display()
                )));
            }
            let q = QUANTITIES[point.quantity];
            let (field, derivatives) = fields[point.quantity].get_or_insert_with(|| {
                let derivatives = sens.iter().map(|s| sensitivity_field(s, q)).collect();
                (steady_field(p, q), derivatives)
            });
            let m = interpolate(&p.heights_m, field, y);
            values.push(m);
            residual[row] = (m - point.value) / point.sigma;
            for (j, d) in derivatives.iter().enumerate() {
                jacobian[(row, j)] = interpolate(&p.heights_m, d, y) / point.sigma;
            }
            row += 1;
        }
        model.push(values);
        heights.push(ys);
        profiles.push(solved.profiles);
    }
    if residual
        .iter()
        .chain(jacobian.iter())
        .any(|x| !x.is_finite())
    {
        return Err(Failure::Input(
            "a data point's quantity is undefined in the model there (θ is NaN where the \
             principal direction is not determined, e.g. at a flat Dirichlet bed)"
                .to_owned(),
        ));
    }
    Ok(Evaluation {
        residual,
        jacobian,
        model,
        heights,
        profiles,
    })
}

/// A node field of the steady profiles by its data-file name.
fn steady_field(p: &SteadyProfiles, q: &str) -> Vec<f64> {
    let component = |k: usize| p.orientation.iter().map(|a| a.0[k]).collect();
    match q {
        "v" => p.velocity_m_s.clone(),
        "p" => p.pressure_pa.clone(),
        "theta" => p
            .orientation
            .iter()
            .map(|a| invariants(a).theta.to_degrees())
            .collect(),
        "nematic_order" => p
            .orientation
            .iter()
            .map(|a| invariants(a).nematic_order)
            .collect(),
        "ordering" => p
            .orientation
            .iter()
            .map(|a| invariants(a).ordering)
            .collect(),
        "A_xx" => component(0),
        "A_yy" => component(1),
        "A_zz" => component(2),
        "A_xy" => component(3),
        _ => unreachable!("checked against QUANTITIES"),
    }
}

/// The derivative of the same field.
fn sensitivity_field(s: &SensitivityProfiles, q: &str) -> Vec<f64> {
    let component = |k: usize| s.orientation.iter().map(|a| a.0[k]).collect();
    match q {
        "v" => s.velocity.clone(),
        "p" => s.pressure.clone(),
        "theta" => s.theta_deg.clone(),
        "nematic_order" => s.nematic_order.clone(),
        "ordering" => s.ordering.clone(),
        "A_xx" => component(0),
        "A_yy" => component(1),
        "A_zz" => component(2),
        "A_xy" => component(3),
        _ => unreachable!("checked against QUANTITIES"),
    }
}

/// Linear interpolation of node values at `y` (heights ascending).
fn interpolate(heights: &[f64], values: &[f64], y: f64) -> f64 {
    let j = heights
        .partition_point(|&h| h <= y)
        .clamp(1, heights.len() - 1);
    let (y0, y1) = (heights[j - 1], heights[j]);
    let w = ((y - y0) / (y1 - y0)).clamp(0.0, 1.0);
    values[j - 1] * (1.0 - w) + values[j] * w
}

/// `θ(u)` of the logistic transform and `dθ/du`.
fn from_free(u: f64, b: &input::Bounds) -> (f64, f64) {
    let s = 1.0 / (1.0 + (-u).exp());
    let theta = b.min + (b.max - b.min) * s;
    (theta, (b.max - b.min) * s * (1.0 - s))
}

fn to_free(theta: f64, b: &input::Bounds) -> f64 {
    let s = (theta - b.min) / (b.max - b.min);
    (s / (1.0 - s)).ln()
}

/// Fit `problem` by Levenberg–Marquardt from the initial values.
pub fn fit(problem: &Problem) -> Result<Fit, Failure> {
    let start = Instant::now();
    let bounds: Vec<input::Bounds> = problem.parameters.iter().map(|(_, b)| *b).collect();
    let thetas = |u: &DVector<f64>| -> (Vec<f64>, Vec<f64>) {
        u.iter().zip(&bounds).map(|(&u, b)| from_free(u, b)).unzip()
    };
    let mut u = DVector::from_iterator(bounds.len(), bounds.iter().map(|b| to_free(b.initial, b)));
    let mut solves = problem.data.len();
    let (theta0, _) = thetas(&u);
    let mut current = evaluate(problem, &theta0).map_err(|e| match e {
        Failure::Diagnosis(d) => Failure::Diagnosis(d.reworded(|m| {
            format!(
                "no steady flow at the initial parameters, so the fit cannot start: {m}; \
                 choose other initial values"
            )
        })),
        other => other,
    })?;
    let mut chi2 = current.residual.norm_squared();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut no_flow_steps = 0;
    let mut converged = false;
    while iterations < MAX_ITERATIONS && !converged {
        iterations += 1;
        let (_, dtheta) = thetas(&u);
        let j = &current.jacobian * DMatrix::from_diagonal(&DVector::from_vec(dtheta));
        let jtj = j.transpose() * &j;
        let gradient = j.transpose() * &current.residual;
        let scale: Vec<f64> = (0..jtj.nrows()).map(|k| jtj[(k, k)].max(1e-300)).collect();
        loop {
            let mut a = jtj.clone();
            for k in 0..a.nrows() {
                a[(k, k)] += lambda * scale[k];
            }
            let Some(step) = a.lu().solve(&(-&gradient)) else {
                lambda *= 10.0;
                continue;
            };
            let trial_u = &u + &step;
            let (trial, _) = thetas(&trial_u);
            solves += problem.data.len();
            match evaluate(problem, &trial) {
                Ok(next) if next.residual.norm_squared() <= chi2 => {
                    let new_chi2 = next.residual.norm_squared();
                    let small_step = step.amax() < 1e-9;
                    converged = small_step || chi2 - new_chi2 <= 1e-12 * chi2.max(1e-300);
                    u = trial_u;
                    current = next;
                    chi2 = new_chi2;
                    lambda = (lambda / 3.0).max(1e-12);
                    break;
                }
                // A worse χ², or no steady flow there: a rejected step.
                rejected @ (Ok(_) | Err(Failure::Diagnosis(_))) => {
                    if rejected.is_err() {
                        no_flow_steps += 1;
                    }
                    lambda *= 4.0;
                    if lambda > 1e16 {
                        converged = true;
                        break;
                    }
                }
                Err(other) => return Err(other),
            }
        }
    }
    let (values, _) = thetas(&u);
    let points = current.residual.len();
    let dof = points.saturating_sub(values.len());
    // Covariance in the parameters themselves.
    let jtj = current.jacobian.transpose() * &current.jacobian;
    let scale = if problem.scale_sigma && dof > 0 {
        chi2 / dof as f64
    } else {
        1.0
    };
    let covariance = jtj
        .clone()
        .try_inverse()
        .filter(|c| c.iter().all(|x| x.is_finite()) && (0..c.nrows()).all(|k| c[(k, k)] > 0.0));
    let conditioning = {
        let eig = jtj.clone().symmetric_eigen().eigenvalues;
        let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &e| {
            (l.min(e), h.max(e.abs()))
        });
        lo / hi
    };
    let n = values.len();
    let (sigmas, correlation, regular) = match covariance.filter(|_| conditioning > 1e-14) {
        Some(c) => {
            let sigmas: Vec<f64> = (0..n).map(|k| (c[(k, k)] * scale).sqrt()).collect();
            let corr: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|k| c[(i, k)] / (c[(i, i)] * c[(k, k)]).sqrt())
                        .collect()
                })
                .collect();
            let high =
                (0..n).any(|i| (0..n).any(|k| i != k && corr[i][k].abs() > CORRELATION_LIMIT));
            // A σ above the value: not even the magnitude is determined.
            let loose = sigmas.iter().zip(&values).any(|(s, v)| *s >= v.abs());
            (sigmas, corr, !high && !loose)
        }
        None => (vec![f64::NAN; n], vec![vec![f64::NAN; n]; n], false),
    };
    let at_bound = values
        .iter()
        .zip(&bounds)
        .any(|(&v, b)| (v - b.min).min(b.max - v) <= 1e-6 * (b.max - b.min));
    let status = if !regular {
        Status::NotIdentifiable
    } else if at_bound {
        Status::Bound
    } else if !converged {
        Status::MaxIterations
    } else {
        Status::Converged
    };
    let mut residuals = Vec::with_capacity(problem.data.len());
    let mut row = 0;
    for model in &current.model {
        residuals.push(
            model
                .iter()
                .map(|&m| {
                    let r = current.residual[row];
                    row += 1;
                    (m, r)
                })
                .collect::<Vec<_>>(),
        );
    }
    Ok(Fit {
        status,
        names: problem.parameters.iter().map(|(n, _)| n.clone()).collect(),
        best: problem.scenario_at(&values)?,
        values,
        sigmas,
        correlation,
        chi2,
        dof,
        iterations,
        solves,
        no_flow_steps,
        wall_time_s: start.elapsed().as_secs_f64(),
        residuals,
        heights: current.heights,
        profiles: current.profiles,
    })
}
