//! Steady incline solver (MODEL.md Secs. 2–5).
//!
//! At steady state the velocity and pressure follow from the orientation
//! point by point (the steady inversion of [`rheology::ShearRheology`]), so
//! the coupled problem reduces to the orientation BVP
//! `0 = P(A, v'(A)) + ∂/∂y(α D'(A) ∂A/∂y)` with the jump condition (2.18) at
//! the bed and zero flux at the free surface. It is solved by Newton's method
//! on all six tensor components with the exact block-tridiagonal Jacobian
//! (6×6 blocks), including the dependence of the rates on `A`; then `v` is
//! integrated from the face rates and `p` evaluated at the nodes.

mod block;

use block::BlockTridiagonal;
use model::{Incline, LocatedDiagnosis};
use orientation::{
    homogeneous_equilibrium, unit_simple_shear, Jac6, NodeJacobian, Sym6, SymTensor, NCOMP,
};
use std::f64::consts::SQRT_2;

/// Newton settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when the largest update of any tensor component is below this.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 60,
        }
    }
}

/// A steady solution on the problem's grid.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadySolution {
    /// Orientation at the nodes.
    pub orientation: Vec<SymTensor>,
    /// Velocity at the nodes (m/s).
    pub velocity: Vec<f64>,
    /// Pressure at the nodes (Pa).
    pub pressure: Vec<f64>,
    /// Shear rate `v'` at the faces (1/s).
    pub shear_rate: Vec<f64>,
    /// Inertia number at the faces.
    pub inertia_number: Vec<f64>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Largest update of the last iteration.
    pub last_update: f64,
}

/// Why the steady solve did not give a solution.
#[derive(Clone, Debug, PartialEq)]
pub enum SteadyError {
    /// No steady flowing state exists (static layer or runaway), at a height.
    Diagnosis(LocatedDiagnosis),
    /// The homogeneous equilibrium of the orientation law was not found.
    NoHomogeneousEquilibrium,
    /// Newton did not converge.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Largest update of the last iteration.
        last_update: f64,
    },
}

impl std::fmt::Display for SteadyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SteadyError::Diagnosis(d) => write!(f, "no steady flow {d}"),
            SteadyError::NoHomogeneousEquilibrium => {
                write!(
                    f,
                    "the homogeneous orientation law has no equilibrium in simple shear"
                )
            }
            SteadyError::NotConverged {
                iterations,
                last_update,
            } => write!(
                f,
                "Newton did not converge in {iterations} iterations (last update {last_update:.3e})"
            ),
        }
    }
}

impl std::error::Error for SteadyError {}

/// The equilibrium of the homogeneous model in the incline's shear: the
/// steady orientation at every height when `α = 0`.
pub fn bulk_orientation(problem: &Incline) -> Result<SymTensor, SteadyError> {
    homogeneous_equilibrium(&unit_simple_shear(), &problem.orientation.shape)
        .ok_or(SteadyError::NoHomogeneousEquilibrium)
}

/// Solve the steady incline problem, starting from the homogeneous equilibrium.
pub fn solve(problem: &Incline, options: &NewtonOptions) -> Result<SteadySolution, SteadyError> {
    let bulk = bulk_orientation(problem)?;
    let n = problem.grid().cells();
    let mut a = vec![bulk; n + 1];
    for (i, ai) in a.iter_mut().enumerate() {
        if let Some(fixed) = problem.orientation.fixed_value(i) {
            *ai = fixed;
        }
    }
    solve_from(problem, a, options)
}

/// Solve the steady incline problem from a given initial orientation field.
pub fn solve_from(
    problem: &Incline,
    mut a: Vec<SymTensor>,
    options: &NewtonOptions,
) -> Result<SteadySolution, SteadyError> {
    let mut system = Assembly::new(problem);
    let mut residual_norm = system
        .assemble(problem, &a)
        .map_err(SteadyError::Diagnosis)?;
    let mut last_update = f64::INFINITY;
    for iteration in 1..=options.max_iterations {
        let step = system.newton_step();
        let full = step.iter().map(|s| s.amax()).fold(0.0, f64::max);
        if !step.iter().all(|s| s.iter().all(|x| x.is_finite())) {
            // A singular Jacobian: not a physical diagnosis.
            return Err(SteadyError::NotConverged {
                iterations: iteration,
                last_update: f64::NAN,
            });
        }
        // Backtrack while the trial state has no steady flow or a larger residual.
        let mut t = 1.0;
        let mut last_failure = None;
        loop {
            let trial: Vec<SymTensor> = a
                .iter()
                .zip(&step)
                .map(|(ai, si)| SymTensor(ai.0 + si * t))
                .collect();
            match system.assemble(problem, &trial) {
                Ok(norm)
                    if norm <= residual_norm * (1.0 - 1e-4 * t) || full * t < options.tolerance =>
                {
                    a = trial;
                    residual_norm = norm;
                    break;
                }
                Ok(_) => {}
                Err(d) => last_failure = Some(d),
            }
            t *= 0.5;
            if t < 1e-4 {
                return Err(match last_failure {
                    Some(d) => SteadyError::Diagnosis(d),
                    None => SteadyError::NotConverged {
                        iterations: iteration,
                        last_update: full,
                    },
                });
            }
        }
        last_update = full * t;
        if last_update < options.tolerance {
            return finish(problem, a, iteration, last_update);
        }
    }
    Err(SteadyError::NotConverged {
        iterations: options.max_iterations,
        last_update,
    })
}

fn finish(
    problem: &Incline,
    a: Vec<SymTensor>,
    iterations: usize,
    last_update: f64,
) -> Result<SteadySolution, SteadyError> {
    let faces = problem
        .steady_face_shear(&a)
        .map_err(SteadyError::Diagnosis)?;
    let shear_rate: Vec<f64> = faces.iter().map(|f| SQRT_2 * f.rate).collect();
    let bed_stress = problem.steady_shear_stress(0.0);
    let velocity = problem.velocity_from_shear(problem.bed_velocity(bed_stress), &shear_rate);
    let pressure = problem
        .steady_node_pressure(&a)
        .map_err(SteadyError::Diagnosis)?;
    Ok(SteadySolution {
        inertia_number: faces.iter().map(|f| f.inertia_number).collect(),
        orientation: a,
        velocity,
        pressure,
        shear_rate,
        iterations,
        last_update,
    })
}

/// Residual and Jacobian storage, reused across iterations.
struct Assembly {
    residual: Vec<Sym6>,
    node_jac: Vec<NodeJacobian>,
    shear: Vec<f64>,
    rate: Vec<f64>,
    rate_gradient: Vec<Sym6>,
    fixed: Vec<Option<SymTensor>>,
    matrix: BlockTridiagonal,
}

impl Assembly {
    fn new(problem: &Incline) -> Self {
        let n = problem.grid().cells();
        Self {
            residual: vec![Sym6::zeros(); n + 1],
            node_jac: vec![NodeJacobian::default(); n + 1],
            shear: vec![0.0; n],
            rate: vec![0.0; n],
            rate_gradient: vec![Sym6::zeros(); n],
            fixed: (0..=n)
                .map(|i| problem.orientation.fixed_value(i))
                .collect(),
            matrix: BlockTridiagonal::new(n + 1),
        }
    }

    /// Residual and Jacobian at `a`; returns the residual's max norm.
    fn assemble(&mut self, problem: &Incline, a: &[SymTensor]) -> Result<f64, LocatedDiagnosis> {
        let faces = problem.steady_face_shear(a)?;
        for (f, s) in faces.iter().enumerate() {
            self.rate[f] = s.rate;
            self.shear[f] = SQRT_2 * s.rate;
            self.rate_gradient[f] = s.rate_gradient;
        }
        problem.orientation.evaluate(
            a,
            &self.shear,
            &self.rate,
            &mut self.residual,
            Some(&mut self.node_jac),
        );
        let n = a.len() - 1;
        for (i, ai) in a.iter().enumerate() {
            if let Some(fixed) = self.fixed[i] {
                self.residual[i] = ai.0 - fixed.0;
                self.matrix
                    .set_row(i, Jac6::zeros(), Jac6::identity(), Jac6::zeros());
                continue;
            }
            let nj = &self.node_jac[i];
            let mut diag = nj.diag;
            let mut lower = Jac6::identity() * nj.lower;
            let mut upper = Jac6::identity() * nj.upper;
            // The face rates depend on A_f = (A_i + A_{i+1})/2: chain rule,
            // with v' = √2 D' at steady state.
            if i > 0 {
                let dr = nj.d_shear[0] * SQRT_2 + nj.d_rate[0];
                let outer = dr * self.rate_gradient[i - 1].transpose() * 0.5;
                lower += outer;
                diag += outer;
            }
            if i < n {
                let dr = nj.d_shear[1] * SQRT_2 + nj.d_rate[1];
                let outer = dr * self.rate_gradient[i].transpose() * 0.5;
                upper += outer;
                diag += outer;
            }
            self.matrix.set_row(i, lower, diag, upper);
        }
        Ok(self.residual_norm(problem))
    }

    /// Residual norm in units of a rate of change of `A` (1/s) per node, so
    /// that fine and coarse cells weigh alike.
    fn residual_norm(&self, problem: &Incline) -> f64 {
        let vols = problem.grid().volumes();
        self.residual
            .iter()
            .enumerate()
            .map(|(i, r)| {
                if self.fixed[i].is_some() {
                    r.amax()
                } else {
                    r.amax() / vols[i]
                }
            })
            .fold(0.0, f64::max)
    }

    /// Solve `J δ = −R` for the Newton update.
    fn newton_step(&mut self) -> Vec<Sym6> {
        let rhs: Vec<Sym6> = self.residual.iter().map(|r| -r).collect();
        self.matrix.solve(rhs)
    }
}

/// Number of unknowns per node of the steady system.
pub const UNKNOWNS_PER_NODE: usize = NCOMP;
