//! Transient driver: the incline problem from rest to steady state with the
//! BDF integrator of diffsol (MODEL.md Sec. 6).
//!
//! The discretisation is the steady solver's (vertex-centred
//! [`orientation::Grid`], face rates, flux-form momentum; see [`system`]), so
//! that at steady state the face stress is `σ_xy = ρ g sin γ (h − y_f)`
//! exactly and the end state differs from the `steady` crate's only by the
//! regularisation `ε` (`O(ε²)`) and the integration tolerances.
//!
//! # Regularisation (MODEL.md Sec. 6)
//!
//! At `v' = 0` the direction `D̄` is undefined and the μ(I) law has a yield
//! stress. The driver uses `|D|_ε = sqrt(v'^2/2 + ε^2)` and
//! `D̄_xy = (v'/2)/|D|_ε` with `ε` = [`TransientOptions::regularisation`]
//! (1/s, `> 0`). The regularised `|D|_ε` is used in the inertia number `I`
//! and as the face rate `D'` of the orientation law.
//!
//! # Integrator
//!
//! diffsol 0.19: the system is given to [`diffsol::OdeBuilder::build_from_eqn`]
//! as its own [`diffsol::OdeEquations`] (module `equations`) with matrix type
//! [`diffsol::FaerSparseMat<f64>`]: the sparsity pattern is declared from the
//! analytic structure ([`system::System::pattern`]) and the Jacobian written
//! directly into the CSC values ([`system::System::jacobian_values`]), instead
//! of letting diffsol detect the pattern by pushing NaN through the
//! Jacobian-vector product and assemble each Jacobian from one product per
//! colour (the tests check that the declared pattern is the detected one and
//! that the assembled Jacobian is the product's and matches finite
//! differences). Since a Jacobian then costs about one right-hand side, it is
//! re-evaluated every [`JACOBIAN_EVERY`] steps. The [`diffsol::Bdf`] solver
//! factorises `I − hγJ` with [`TransientOptions::linear_solver`] (by default
//! the block-tridiagonal LU of [`block`]) and is stepped one step at a time so
//! that the steady state is checked after every step. Snapshots are taken by
//! the BDF interpolant, not by forcing steps onto the snapshot times.
//!
//! # Observing a run
//!
//! [`run`] reports to an [`Observer`]: the snapshots at the requested times,
//! optionally the node fields after every step ([`Observer::step`], only for
//! an observer whose [`Observer::wants_steps`] is true), and the final state,
//! always, as the last snapshot.
//!
//! # Steady state
//!
//! After every step the *scaled* time derivative is formed (first from the
//! BDF's derivative estimate; once that is below ten times the tolerance, and
//! every [`MONITOR_EVERY`] steps, from the right-hand side `F(y)` evaluated
//! at the new state, which alone decides the steady end):
//! `r = max( max_i |dv_i/dt| / a, max_i max_k |dA_i,k/dt| / D'_i )`
//! with `D'_i ≥ ε` the node rate. `1/D'` is the local relaxation time of the
//! orientation (its production, randomisation and diffusion are all
//! proportional to `D'`), so the second term is the change of `A` per unit of
//! local strain; `a` = [`model::Layer::acceleration_scale`] is `g sin γ` on
//! an incline (the acceleration of the layer at rest, the natural scale of
//! `dv/dt`) and `P/(ρ h)` in a Couette cell. The run ends with [`Ending::Steady`] when
//! `r < steady_tolerance`. At a steady end the orientation is checked with the
//! steady solver's diagnosis ([`model::Layer::steady_face_shear`]): a layer
//! that only creeps at the regularisation's rates (the slope does not beat the
//! static friction) ends with [`Ending::Diagnosis`].
//!
//! # Runaway
//!
//! If no steady flowing state exists the layer accelerates without bound. The
//! driver watches the largest face inertia number: once it exceeds
//! [`TransientOptions::runaway_inertia`] (default 1, beyond the dense regime
//! of μ(I) and above every steady state of the paper's parameters) it applies
//! the steady diagnosis to the current orientation and ends with
//! [`Ending::Diagnosis`] if that finds no steady state. A failure of the
//! pressure closure itself (no positive pressure carries the overburden) that
//! makes the integrator give up ends the same way, with that diagnosis. At
//! `t_end`, a layer whose orientation the steady diagnosis finds static ends
//! with that diagnosis too: it only creeps at the regularisation's rates.
//!
//! # The homogeneous scene
//!
//! [`homogeneous::run_homogeneous`] integrates the orientation law alone, no
//! space, Eq. (2.2) `dA/dt = P(A, L)` for a constant velocity gradient
//! ([`orientation::HomogeneousFlow`]), with the same options, observer,
//! snapshots, endings and counters.

pub mod block;
mod equations;
pub mod homogeneous;
pub mod system;

use block::BlockLu;
use diffsol::{
    FaerSparseLU, FaerSparseMat, OdeBuilder, OdeEquations, OdeSolverMethod, OdeSolverStopReason,
    Op, Vector, VectorCommon,
};
use equations::Equations;
use model::{Layer, LocatedDiagnosis};
use orientation::SymTensor;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};
use system::{Monitor, System};

/// The exact right-hand side (and the runaway check) is evaluated at least
/// every this many steps; see [`run`].
pub const MONITOR_EVERY: usize = 10;

/// The Jacobian `∂F/∂y` is re-evaluated (and `I − hγJ` refactorised) at
/// least every this many steps. diffsol's defaults (50 steps for `J`, 20 for
/// the factorisation) suit Jacobians that are expensive to form; this one is
/// assembled analytically for about the cost of a right-hand side, and a
/// fresher `J` through the yield transient and the slow orientation drift
/// saves more Newton iterations (and failed ones) than it costs: for the
/// paper case 577 instead of 925 iterations, 381 instead of 446 steps.
pub const JACOBIAN_EVERY: usize = 10;

/// The default regularisation `ε` (1/s) of `|D|_ε = sqrt(D:D + ε²)`.
///
/// The end state differs from the unregularised steady state by `O(ε²/D'²)`,
/// below the integration tolerance for the paper's flows at both 1e-6 and
/// 1e-5 (measured: `|Δv|/v_max` 5.5e-8 and 7.0e-8, `|ΔA|` 7.5e-8 and 9.4e-8
/// at 200 cells, rtol 1e-6). But the start from rest sends a yield front
/// through the layer, every face crossing the kink at `|v'| ~ ε` in turn, and
/// the sharper the kink the more the Newton iteration fails there on fine
/// grids: the paper case at 1600 cells takes 962 steps at ε = 1e-6 and 412
/// at 1e-5; at 4000 cells 417 steps at 1e-5, while at 1e-6 the start stalls
/// (over 57,000 steps by t = 5e-9 s); nine of ten paper and dense cases at
/// 1600 cells are cheaper at 1e-5.
pub const DEFAULT_REGULARISATION: f64 = 1e-5;

/// Newton convergence failures allowed within one BDF step (diffsol's
/// default is 10) before the integrator gives up; after each failure the
/// step is retried smaller with a fresh Jacobian. The start from rest sends
/// a yield front through the layer: every face in turn crosses the
/// regularisation's kink at `|v'| ~ ε`, where the stress changes by twice the
/// yield stress over `Δv' ~ ε`, and on fine grids a step may need more than
/// ten retries there (measured: `scenarios/bagnold.json` and the dense
/// `ᾱ = 0.001, ν̄ = 0` case at 1600 cells stopped with "too many nonlinear
/// solver failures" under diffsol's default and reach the steady state with
/// 30 or more).
pub const NEWTON_FAILURES_PER_STEP: usize = 100;

/// Settings of a transient run.
#[derive(Clone, Debug, PartialEq)]
pub struct TransientOptions {
    /// Relative tolerance of the BDF error control.
    pub rtol: f64,
    /// Absolute tolerance of the BDF error control, in the units of each
    /// unknown: m/s for velocities, 1 for orientation components.
    pub atol: f64,
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, `> 0`), MODEL.md Sec. 6.
    pub regularisation: f64,
    /// Time at which to stop if no steady state was found before (s).
    pub t_end: f64,
    /// Threshold of the scaled time derivative below which the state counts
    /// as steady (see the crate documentation).
    pub steady_tolerance: f64,
    /// Times (s) at which the observer receives a snapshot; empty for the default
    /// [`default_snapshot_times`]. Times at or before the start are skipped.
    pub snapshot_times: Vec<f64>,
    /// Largest face inertia number before the runaway check (see the crate
    /// documentation).
    pub runaway_inertia: f64,
    /// Cap on the number of BDF steps (diffsol's default of 5000 is far too
    /// small for a run to steady state).
    pub max_steps: usize,
    /// The linear solver of the Newton iteration.
    pub linear_solver: LinearSolverKind,
    /// Which orientation components are unknowns; `None` (default): the
    /// in-plane set wherever it is exact (see [`system::Components`]).
    pub components: Option<system::Components>,
}

/// Which linear solver factorises the BDF iteration matrix `I − hγJ`.
///
/// Both solve exactly (to round-off) and give the same end state; the
/// default [`LinearSolverKind::Banded`] is several times faster because the
/// matrix is block tridiagonal (see [`block`]), where faer's general sparse
/// LU pays for a fill-reducing ordering, a dynamic pivot search and indirect
/// addressing on a matrix that needs none of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolverKind {
    /// faer's general sparse LU ([`diffsol::FaerSparseLU`]).
    FaerSparseLu,
    /// The block-tridiagonal LU of [`block::BlockTridiagonalLu`] (blocks of
    /// one node's unknowns, partial pivoting within a block).
    #[default]
    Banded,
}

impl Default for TransientOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            regularisation: DEFAULT_REGULARISATION,
            t_end: 1e5,
            steady_tolerance: 1e-6,
            snapshot_times: Vec::new(),
            runaway_inertia: 1.0,
            max_steps: 1_000_000,
            linear_solver: LinearSolverKind::default(),
            components: None,
        }
    }
}

/// Log-spaced times from `1e-4` s to `t_end`, ten per decade, ending at `t_end`.
pub fn default_snapshot_times(t_end: f64) -> Vec<f64> {
    let mut times = Vec::new();
    let mut k = 0;
    loop {
        let t = 1e-4 * 10f64.powf(k as f64 / 10.0);
        if t >= t_end * (1.0 - 1e-12) {
            break;
        }
        times.push(t);
        k += 1;
    }
    times.push(t_end);
    times
}

/// The snapshot times of a run that starts at `t0`:
/// [`TransientOptions::snapshot_times`] (or [`default_snapshot_times`]) within
/// `(t0, t_end]`, ascending.
fn snapshot_schedule(options: &TransientOptions, t0: f64) -> Vec<f64> {
    let mut times = if options.snapshot_times.is_empty() {
        default_snapshot_times(options.t_end)
    } else {
        options.snapshot_times.clone()
    };
    times.retain(|&t| t > t0 && t <= options.t_end);
    times.sort_by(f64::total_cmp);
    times
}

/// The state at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Velocity at the nodes (m/s), bed included.
    pub velocity: Vec<f64>,
    /// Pressure at the nodes (Pa), from the closure with the node rate (see
    /// [`system::System::node_pressure`]); ignored when resuming.
    pub pressure: Vec<f64>,
    /// Orientation at the nodes.
    pub orientation: Vec<SymTensor>,
}

/// Progress information passed to the observer with each snapshot and step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Time of the last accepted step (s); the snapshot may be interpolated
    /// to an earlier time within that step.
    pub time: f64,
    /// Size of the next step (s).
    pub step_size: f64,
    /// Scaled time derivative at the last step (see the crate documentation):
    /// from `F(y)` where that was evaluated, else from the BDF's derivative
    /// estimate.
    pub residual: f64,
    /// Velocity of the free surface at the last step (m/s).
    pub surface_velocity: f64,
    /// Steps taken so far.
    pub steps: usize,
}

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
    /// Right-hand side evaluations by the driver (the steady check after each step).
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
    /// Wall time of the run.
    pub wall_time: Duration,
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

/// The rest state of MODEL.md Sec. 6: `v = 0`, `A = I/3` (fixed nodes at
/// their wall tensor), at time 0; pressures are not filled in. A velocity
/// that is not an unknown (a prescribed profile, a moving top wall) has its
/// given value from the start.
pub fn rest_state(problem: &Layer) -> Snapshot {
    let n = problem.grid().cells();
    Snapshot {
        time: 0.0,
        velocity: system::Layout::new(problem).fixed_velocity,
        pressure: vec![0.0; n + 1],
        orientation: (0..=n)
            .map(|i| {
                problem
                    .orientation
                    .fixed_value(i)
                    .unwrap_or_else(SymTensor::isotropic)
            })
            .collect(),
    }
}

fn check_options(options: &TransientOptions) -> Result<(), TransientError> {
    let positive = [
        ("rtol", options.rtol),
        ("atol", options.atol),
        ("regularisation", options.regularisation),
        ("t_end", options.t_end),
        ("steady_tolerance", options.steady_tolerance),
        ("runaway_inertia", options.runaway_inertia),
    ];
    for (name, value) in positive {
        if !(value.is_finite() && value > 0.0) {
            return Err(TransientError::BadOption(format!(
                "{name} must be finite and > 0, got {value}"
            )));
        }
    }
    Ok(())
}

/// What the driver reports while it runs.
///
/// Any closure `FnMut(&Snapshot, &StepInfo) -> ControlFlow<()>` is an
/// observer of the snapshots only.
pub trait Observer {
    /// At each requested snapshot time (and the final state). Break stops the
    /// run ([`Ending::Interrupted`]).
    ///
    /// The final state of every run (steady, `t_end`, interrupted or
    /// diagnosis) is delivered here exactly once, last, so that a writer that
    /// appends snapshots ends with the end state; when the last requested
    /// snapshot time is the final time itself (e.g. `t_end`) that snapshot is
    /// the final one and is not repeated. The return value of the final call
    /// is ignored (the run is over).
    fn snapshot(&mut self, snapshot: &Snapshot, info: &StepInfo) -> ControlFlow<()>;

    /// After every accepted step, with the node fields at the step's end.
    /// Break stops the run ([`Ending::Interrupted`]).
    ///
    /// Called only when [`Observer::wants_steps`] returns true: an observer
    /// that implements `step` must also implement `wants_steps`.
    fn step(&mut self, _state: &StepState<'_>, _info: &StepInfo) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    /// Whether [`Observer::step`] is to be called. The default (false) keeps
    /// the per-step cost of observing nil: the node fields of a step are only
    /// unpacked from the state vector for an observer that wants them.
    fn wants_steps(&self) -> bool {
        false
    }
}

impl<F: FnMut(&Snapshot, &StepInfo) -> ControlFlow<()>> Observer for F {
    fn snapshot(&mut self, snapshot: &Snapshot, info: &StepInfo) -> ControlFlow<()> {
        self(snapshot, info)
    }
}

/// Node fields at the end of a step, borrowed from the driver's buffers (no
/// allocation per step).
#[derive(Clone, Copy, Debug)]
pub struct StepState<'a> {
    /// Time at the end of the step (s).
    pub time: f64,
    /// Velocity at the nodes (m/s), bed included.
    pub velocity: &'a [f64],
    /// Orientation at the nodes.
    pub orientation: &'a [SymTensor],
}

/// Integrate from `initial` (or from rest, [`rest_state`]) until the steady
/// state, `t_end`, a diagnosis or an interrupt by the observer.
///
/// The observer receives the snapshot at each snapshot time passed (see
/// [`TransientOptions::snapshot_times`]), the node fields after every step if
/// it wants them, and the final state (see [`Observer`]); a Break from either
/// stops the run ([`Ending::Interrupted`]). The final state is returned with
/// the ending and the work counters.
pub fn run(
    problem: &Layer,
    initial: Option<Snapshot>,
    options: &TransientOptions,
    observer: &mut dyn Observer,
) -> Result<(Snapshot, Ending, RunStats), TransientError> {
    let wall = Instant::now();
    check_options(options)?;
    let n = problem.grid().cells();
    let initial = initial.unwrap_or_else(|| rest_state(problem));
    if initial.velocity.len() != n + 1 || initial.orientation.len() != n + 1 {
        return Err(TransientError::BadInitialState(format!(
            "{} velocities and {} tensors for {} nodes",
            initial.velocity.len(),
            initial.orientation.len(),
            n + 1
        )));
    }
    if options.t_end <= initial.time {
        return Err(TransientError::BadOption(format!(
            "t_end = {} s is not after the start {} s",
            options.t_end, initial.time
        )));
    }
    let widest = system::Components::for_problem(problem, &initial.orientation);
    let components = match options.components {
        // The in-plane set only where it is exact.
        Some(system::Components::InPlane) if widest == system::Components::Full => {
            return Err(TransientError::BadOption(
                "components = InPlane, but a wall or the start has out-of-plane (xz, yz) \
                 components"
                    .to_owned(),
            ))
        }
        Some(c) => c,
        None => widest,
    };
    let sys = System::with_components(problem, options.regularisation, components);
    let y0 = sys.layout().pack(&initial.velocity, &initial.orientation);
    let t0 = initial.time;

    let mut ode = OdeBuilder::<FaerSparseMat<f64>>::new()
        .t0(t0)
        .h0(1e-6)
        .rtol(options.rtol)
        .atol([options.atol])
        .build_from_eqn(Equations::new(
            &sys,
            y0,
            options.linear_solver == LinearSolverKind::Banded,
        ))
        .map_err(|e| solver_error(t0, e))?;
    ode.ode_options.max_number_timesteps = options.max_steps;
    ode.ode_options.update_jacobian_after_steps = JACOBIAN_EVERY;
    ode.ode_options.update_rhs_jacobian_after_steps = JACOBIAN_EVERY;
    ode.ode_options.max_nonlinear_solver_failures = NEWTON_FAILURES_PER_STEP;
    let driver = Driver {
        problem,
        options,
        sys: &sys,
        wall,
    };
    match options.linear_solver {
        // Blocks of one node's unknowns: four in-plane (v, A_xx, A_yy, A_xy),
        // seven with every component.
        LinearSolverKind::Banded if sys.layout().node_unknowns() <= 4 => {
            drive_banded::<4, 4>(&driver, &ode, observer, t0)
        }
        LinearSolverKind::Banded => drive_banded::<7, 8>(&driver, &ode, observer, t0),
        LinearSolverKind::FaerSparseLu => driver.drive(
            ode.bdf::<FaerSparseLU<f64>>()
                .map_err(|e| solver_error(t0, e))?,
            &ode,
            observer,
        ),
    }
}

/// The step loop with the block-tridiagonal LU of blocks of at most `P` unknowns.
fn drive_banded<const P: usize, const R: usize>(
    driver: &Driver<'_, '_, '_>,
    ode: &diffsol::OdeSolverProblem<Equations<'_, '_>>,
    observer: &mut dyn Observer,
    t0: f64,
) -> Result<(Snapshot, Ending, RunStats), TransientError> {
    let lu = match ode.eqn.shared_jacobian() {
        Some(shared) => BlockLu::<P, R>::with_shared_jacobian(shared),
        None => BlockLu::<P, R>::default(),
    };
    let state = ode
        .bdf_state::<BlockLu<P, R>>()
        .map_err(|e| solver_error(t0, e))?;
    driver.drive(
        diffsol::Bdf::<_, _>::new(ode, state, lu).map_err(|e| solver_error(t0, e))?,
        ode,
        observer,
    )
}

fn solver_error(time: f64, e: diffsol::DiffsolError) -> TransientError {
    TransientError::Solver {
        time,
        message: e.to_string(),
    }
}

/// The slice of a (single-batch) diffsol vector.
fn slice_of(v: &diffsol::FaerVec<f64>) -> &[f64] {
    v.inner()
        .col(0)
        .try_as_col_major()
        .expect("a vector is contiguous")
        .as_slice()
}

/// What the step loop needs besides the solver.
struct Driver<'r, 's, 'p> {
    problem: &'p Layer,
    options: &'r TransientOptions,
    sys: &'s System<'p>,
    wall: Instant,
}

impl Driver<'_, '_, '_> {
    fn snapshot_of(&self, time: f64, y: &[f64]) -> Snapshot {
        let n = self.problem.grid().cells();
        let mut velocity = vec![0.0; n + 1];
        let mut orientation = vec![SymTensor::isotropic(); n + 1];
        self.sys.layout().unpack(y, &mut velocity, &mut orientation);
        let pressure = self
            .sys
            .node_pressure(y)
            .unwrap_or_else(|_| vec![f64::NAN; n + 1]);
        Snapshot {
            time,
            velocity,
            pressure,
            orientation,
        }
    }

    /// The step loop: see [`run`].
    fn drive<'a, Eqn, S>(
        &self,
        mut solver: S,
        ode: &'a diffsol::OdeSolverProblem<Eqn>,
        observer: &mut dyn Observer,
    ) -> Result<(Snapshot, Ending, RunStats), TransientError>
    where
        Eqn: OdeEquations<V = diffsol::FaerVec<f64>, T = f64> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let (problem, options, sys) = (self.problem, self.options, self.sys);
        let n = problem.grid().cells();
        let nstates = sys.len();
        let t0 = solver.state().t;
        solver
            .set_stop_time(options.t_end)
            .map_err(|e| solver_error(t0, e))?;

        let times = snapshot_schedule(options, t0);
        let mut next_snapshot = 0;

        let mut scratch = vec![0.0; nstates];
        let mut y = vec![0.0; nstates];
        let mut monitor_evaluations = 0;
        // Step-state buffers, filled only for an observer that wants steps.
        let wants_steps = observer.wants_steps();
        let mut step_v = vec![0.0; n + 1];
        let mut step_a = vec![SymTensor::isotropic(); n + 1];
        // Time of the last snapshot delivered, so the final state is not repeated.
        let mut delivered: Option<f64> = None;
        let mut info = StepInfo {
            time: t0,
            step_size: 0.0,
            residual: f64::NAN,
            surface_velocity: f64::NAN,
            steps: 0,
        };

        let (ending, t) = loop {
            let reason = match solver.step() {
                Ok(r) => r,
                Err(e) => {
                    let t = solver.state().t;
                    y.copy_from_slice(slice_of(solver.state().y));
                    // The integrator gave up: a physical reason is either a
                    // failure of the pressure closure it ran into, or the
                    // absence of a steady flowing state for the current
                    // orientation (a static layer creeps in the regularised
                    // band |v'| ~ ε, whose kink the Newton iteration may not
                    // get through).
                    let diagnosis = sys.failure().or_else(|| sys.steady_diagnosis(&y));
                    match diagnosis {
                        Some(d) => break (Ending::Diagnosis(d), t),
                        None => return Err(solver_error(t, e)),
                    }
                }
            };
            // Failures of rejected trial states do not matter once a step is accepted.
            sys.clear_failure();
            let state = solver.state();
            let (t, h) = (state.t, state.h);
            y.copy_from_slice(slice_of(state.y));
            let steps = solver.get_statistics().number_of_steps;
            // Cheap screen with the BDF's own derivative estimate; the exact
            // F(y) (which also gives the inertia numbers for the runaway
            // check) only near the steady end and every MONITOR_EVERY steps.
            let estimate = sys.scaled_rate(&y, slice_of(state.dy));
            let monitor =
                if estimate < 10.0 * options.steady_tolerance || steps % MONITOR_EVERY == 0 {
                    monitor_evaluations += 1;
                    sys.rhs(&y, &mut scratch).unwrap_or(Monitor {
                        residual: f64::INFINITY,
                        surface_velocity: f64::NAN,
                        max_inertia: f64::INFINITY,
                    })
                } else {
                    Monitor {
                        residual: estimate,
                        surface_velocity: sys.layout().velocity_of(n, &y),
                        max_inertia: 0.0,
                    }
                };
            info = StepInfo {
                time: t,
                step_size: h,
                residual: monitor.residual,
                surface_velocity: monitor.surface_velocity,
                steps,
            };
            let mut interrupted = false;
            while next_snapshot < times.len() && times[next_snapshot] <= t {
                let ts = times[next_snapshot];
                next_snapshot += 1;
                let snapshot = if ts == t {
                    self.snapshot_of(ts, &y)
                } else {
                    let ys = solver.interpolate(ts).map_err(|e| solver_error(t, e))?;
                    self.snapshot_of(ts, slice_of(&ys))
                };
                delivered = Some(ts);
                if observer.snapshot(&snapshot, &info).is_break() {
                    interrupted = true;
                    break;
                }
            }
            if interrupted {
                break (Ending::Interrupted, t);
            }
            if wants_steps {
                sys.layout().unpack(&y, &mut step_v, &mut step_a);
                let state = StepState {
                    time: t,
                    velocity: &step_v,
                    orientation: &step_a,
                };
                if observer.step(&state, &info).is_break() {
                    break (Ending::Interrupted, t);
                }
            }
            if monitor.residual < options.steady_tolerance {
                break match sys.steady_diagnosis(&y) {
                    None => (Ending::Steady, t),
                    Some(d) => (Ending::Diagnosis(d), t),
                };
            }
            if monitor.max_inertia > options.runaway_inertia {
                if let Some(d) = sys.steady_diagnosis(&y) {
                    break (Ending::Diagnosis(d), t);
                }
            }
            if reason == OdeSolverStopReason::TstopReached {
                // A static layer creeps at the regularisation's rates and
                // relaxes on the time 1/ε, far past a usual t_end: a layer the
                // steady diagnosis finds static is reported as that diagnosis,
                // not as a result.
                break match sys.steady_diagnosis(&y) {
                    Some(d) if matches!(d.diagnosis, rheology::ShearDiagnosis::Static { .. }) => {
                        (Ending::Diagnosis(d), t)
                    }
                    _ => (Ending::TEnd, t),
                };
            }
        };
        let stats = stats_of(&solver, ode, monitor_evaluations, nstates, self.wall);
        let fin = self.snapshot_of(t, &y);
        if delivered != Some(t) {
            // The run is over: a Break here changes nothing.
            let _ = observer.snapshot(&fin, &info);
        }
        Ok((fin, ending, stats))
    }
}

fn stats_of<'a, Eqn, S>(
    solver: &S,
    ode: &'a diffsol::OdeSolverProblem<Eqn>,
    monitor_evaluations: usize,
    unknowns: usize,
    wall: Instant,
) -> RunStats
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
        wall_time: wall.elapsed(),
    }
}

/// The structural Jacobian pattern diffsol detects for `problem` (by pushing
/// NaN through the Jacobian-vector product at the rest state), as (row,
/// column) pairs sorted by column then row; compare with
/// [`system::System::pattern`].
pub fn detected_pattern(problem: &Layer, regularisation: f64) -> Vec<(usize, usize)> {
    let rest = system::Layout::new(problem).components;
    detected_pattern_with(problem, regularisation, rest)
}

/// [`detected_pattern`] for the orientation unknowns `components`.
pub fn detected_pattern_with(
    problem: &Layer,
    regularisation: f64,
    components: system::Components,
) -> Vec<(usize, usize)> {
    let sys = System::with_components(problem, regularisation, components);
    let y0 = sys.layout().pack(
        &rest_state(problem).velocity,
        &rest_state(problem).orientation,
    );
    let ctx = diffsol::FaerContext::default();
    let x = diffsol::FaerVec::from_slice(&y0, ctx);
    let ode = OdeBuilder::<FaerSparseMat<f64>>::new()
        .rhs_implicit(
            |x, _p, _t, y| {
                sys.rhs(x, y);
            },
            |x, _p, _t, v, y| sys.jac_mul(x, v, y),
        )
        .init(|_p, _t, y| y.copy_from_slice(&y0), y0.len())
        .build()
        .expect("problem builds");
    let rhs = ode.eqn.rhs();
    let mut nz = diffsol::find_jacobian_non_zeros(&rhs, &x, 0.0);
    nz.sort_by_key(|&(r, c)| (c, r));
    nz
}
