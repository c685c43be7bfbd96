//! What a run gives back: why it ended ([`Ending`]) and its work counters
//! ([`RunStats`]), or why it could not be carried out ([`TransientError`]).

use diffsol::{OdeEquations, OdeSolverMethod, Op};
use model::LocatedDiagnosis;
use std::time::{Duration, Instant};

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ending {
    /// The scaled time derivative fell below the steady tolerance.
    Steady,
    /// `t_end` was reached first.
    TEnd,
    /// The observer asked to stop.
    Interrupted,
    /// No steady flowing state exists (the steady solver's diagnosis).
    Diagnosis(LocatedDiagnosis),
}

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Accepted BDF steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub error_test_failures: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Newton convergence failures.
    pub newton_failures: usize,
    /// Right-hand side evaluations by diffsol.
    pub rhs_evaluations: usize,
    /// Right-hand side evaluations by the driver: the steady check after
    /// each step, and the Newton iteration of the steady state next to the
    /// end where `F` is held at its round-off (docs/model.md Sec. 11.4; its
    /// one Jacobian and LU are not in the counts below, which are the
    /// integrator's).
    pub monitor_evaluations: usize,
    /// Jacobian-vector products asked for by diffsol (none: the Jacobian is
    /// assembled directly).
    pub jacobian_products: usize,
    /// Jacobian evaluations (direct assemblies of the sparse matrix).
    pub jacobian_evaluations: usize,
    /// Linear solver setups: factorisations of `I − hγJ` by the sparse LU.
    pub factorisations: usize,
    /// Number of unknowns.
    pub unknowns: usize,
    /// Whether the end state is the steady state next to the integrator's
    /// state, taken because `F(y)` stalled above the steady tolerance at its
    /// round-off (docs/model.md Sec. 11.4, "The steady test"), rather than
    /// the integrator's state passing the scaled-rate test itself.
    pub settled: bool,
    /// Wall time of the run.
    pub wall_time: Duration,
}

impl RunStats {
    /// The counters of a finished run: those of `solver` and of the
    /// right-hand side of `ode`, the driver's `monitor_evaluations`, the
    /// number of `unknowns`, whether the end was `settled` and the wall time
    /// since `wall`.
    pub(crate) fn of<'a, Eqn, S>(
        solver: &S,
        ode: &'a diffsol::OdeSolverProblem<Eqn>,
        monitor_evaluations: usize,
        unknowns: usize,
        settled: bool,
        wall: Instant,
    ) -> Self
    where
        Eqn: OdeEquations + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let s = solver.get_statistics();
        let op = ode.eqn.rhs().statistics();
        RunStats {
            steps: s.number_of_steps,
            error_test_failures: s.number_of_error_test_failures,
            newton_iterations: s.number_of_nonlinear_solver_iterations,
            newton_failures: s.number_of_nonlinear_solver_fails,
            rhs_evaluations: op.number_of_calls,
            monitor_evaluations,
            jacobian_products: op.number_of_jac_muls,
            jacobian_evaluations: op.number_of_matrix_evals,
            factorisations: s.number_of_linear_solver_setups,
            unknowns,
            settled,
            wall_time: wall.elapsed(),
        }
    }
}

/// Why a run could not be carried out.
#[derive(Clone, Debug, PartialEq)]
pub enum TransientError {
    /// An option is out of range.
    BadOption(String),
    /// The initial snapshot does not fit the grid.
    BadInitialState(String),
    /// The integrator failed (not because of a physical diagnosis).
    Solver {
        /// Time reached (s).
        time: f64,
        /// diffsol's message.
        message: String,
    },
}

impl TransientError {
    /// The integrator's failure `e` at `time` (s).
    pub(crate) fn solver(time: f64, e: diffsol::DiffsolError) -> Self {
        TransientError::Solver {
            time,
            message: e.to_string(),
        }
    }
}

impl std::fmt::Display for TransientError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TransientError::BadOption(m) => write!(f, "bad transient option: {m}"),
            TransientError::BadInitialState(m) => write!(f, "bad initial state: {m}"),
            TransientError::Solver { time, message } => {
                write!(
                    f,
                    "the BDF integrator failed at t = {time:.6e} s: {message}"
                )
            }
        }
    }
}

impl std::error::Error for TransientError {}
