//! Helpers for the acceptance tests: load a shipped scenario, solve it, and
//! reduce the profiles to the measures the paper's claims speak of.

use model::Layer;
use orientation::{invariants, Invariants, SymTensor};
use rodflow::scenario::scenario::FrictionSpec;
use rodflow::Scenario;
use std::path::PathBuf;

/// ᾱ values of the paper's sweep (docs/model.md Sec. 8).
pub const ALPHA_BARS: [f64; 3] = [0.001, 0.005, 0.01];
/// ν̄ values of the paper's sweep (s).
pub const NU_BARS: [f64; 3] = [0.0, 0.02, 0.05];

/// Path of a file under `scenarios/`.
pub fn scenario_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(relative)
}

/// The shipped scenario of the paper sweep, `variant` = `paper` or `paper-dense`.
pub fn paper_scenario(variant: &str, alpha_bar: f64, nu_bar: f64) -> Scenario {
    load(&format!("{variant}/alpha-{alpha_bar}_nu-{nu_bar}.json"))
}

/// Load and validate a shipped scenario.
pub fn load(relative: &str) -> Scenario {
    let path = scenario_path(relative);
    Scenario::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A solved case with its derived measures.
pub struct Solved {
    /// The problem.
    pub problem: Layer,
    /// The steady solution.
    pub solution: steady::SteadySolution,
    /// Invariants at the nodes.
    pub invariants: Vec<Invariants>,
}

pub use rodflow::settings::{newton_options, transient_options};

/// Friction laws other than the paper's, for the hard cases of both solvers:
/// `β = 1.5`, `β = 0.5` (Newton pressure closure) and the saturating Jop law.
pub const OTHER_FRICTION_LAWS: [FrictionSpec; 3] = [
    FrictionSpec::Power {
        mu_s: 0.1,
        mu_1: 100.0,
        beta: 1.5,
    },
    FrictionSpec::Power {
        mu_s: 0.1,
        mu_1: 1.0,
        beta: 0.5,
    },
    FrictionSpec::Jop {
        mu_s: 0.1,
        mu_2: 5.0,
        i_0: 0.3,
    },
];

/// Solve a scenario on its own grid with its Newton settings.
pub fn try_solve(scenario: &Scenario) -> Result<Solved, steady::SteadyError> {
    let problem = rodflow::problem::layer(scenario).expect("valid scenario");
    let solution = steady::solve(&problem, &newton_options(scenario))?;
    let invariants = solution.orientation.iter().map(invariants).collect();
    Ok(Solved {
        problem,
        solution,
        invariants,
    })
}

/// Solve a scenario that has a steady flow.
pub fn solve(scenario: &Scenario) -> Solved {
    try_solve(scenario).expect("steady flow exists")
}

impl Solved {
    /// Normalised heights `ȳ = y/h`.
    pub fn y_bar(&self) -> Vec<f64> {
        let h = self.problem.height();
        self.problem.grid().nodes().iter().map(|y| y / h).collect()
    }

    /// The bulk (free-surface) invariants.
    pub fn bulk(&self) -> Invariants {
        *self.invariants.last().expect("nodes")
    }

    /// Boundary-layer thickness `ȳ`: the largest height where `a_3` differs
    /// from its bulk value by more than
    /// [`model::measures::BOUNDARY_LAYER_DEVIATION`].
    pub fn layer_thickness(&self) -> f64 {
        model::measures::boundary_layer_thickness(&self.y_bar(), &self.invariants)
    }

    /// Position `ȳ` and value (rad) of the maximum of `θ` (NaN entries skipped).
    pub fn theta_max(&self) -> (f64, f64) {
        let (y_bar, theta_deg) = model::measures::theta_peak(&self.y_bar(), &self.invariants);
        (y_bar, theta_deg.to_radians())
    }

    /// Index and value of the minimum of the ordering `ζ`.
    pub fn ordering_min(&self) -> (usize, f64) {
        self.invariants
            .iter()
            .map(|i| i.ordering)
            .enumerate()
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    }

    /// Largest departure of the pressure from the straight line through its
    /// bed value and zero at the surface, relative to the bed value.
    pub fn pressure_departure(&self) -> f64 {
        let p = &self.solution.pressure;
        self.y_bar()
            .iter()
            .zip(p)
            .map(|(y, pi)| (pi - p[0] * (1.0 - y)).abs())
            .fold(0.0, f64::max)
            / p[0]
    }

    /// Surface velocity (m/s).
    pub fn surface_velocity(&self) -> f64 {
        *self.solution.velocity.last().expect("nodes")
    }

    /// Max-norm distance of the bed tensor from a given tensor.
    pub fn bed_distance(&self, to: &SymTensor) -> f64 {
        (self.solution.orientation[0].0 - to.0).amax()
    }
}

/// The largest magnitude of `x` (0 for none).
pub fn max_abs(x: impl IntoIterator<Item = f64>) -> f64 {
    x.into_iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The observed orders of `errors` on grids each twice as fine as the one
/// before: `log2(e_k / e_{k+1})`.
pub fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}
