//! The layer's driver: [`run`] from rest (or a snapshot) to the steady
//! state, `t_end`, a diagnosis or an interrupt, stepping diffsol's BDF one
//! step at a time so that the steady state is checked after every step.

use crate::block::BlockLu;
use crate::equations::{slice_of, Equations};
use crate::feed::SnapshotFeed;
use crate::settle;
use crate::system::{Components, Layout, Monitor, System};
use crate::{
    Ending, LinearSolverKind, Observer, RunStats, Snapshot, StepInfo, StepState, TransientError,
    TransientOptions,
};
use diffsol::{
    FaerContext, FaerSparseLU, FaerSparseMat, FaerVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use model::schedule::integration_stops;
use model::Layer;
use orientation::SymTensor;
use std::time::Instant;

/// The exact right-hand side (and the runaway check) is evaluated at least
/// every this many steps; see [`run`].
pub const MONITOR_EVERY: usize = 10;

/// The Jacobian `∂F/∂y` is re-evaluated (and `I − hγJ` refactorised) at
/// least every this many steps: it costs about one right-hand side, and a
/// fresher `J` saves Newton iterations (paper case: 577 instead of 925 at
/// diffsol's defaults of 50 and 20 steps).
pub const JACOBIAN_EVERY: usize = 10;

/// [`JACOBIAN_EVERY`] for a layer whose drive changes in time: a reversal
/// or a stop sends zones at the regularisation's kink (`|v'| ~ ε`, where the
/// face stress changes by `μ P` over a change `ε` of the rate) through the
/// layer, and Newton there needs the Jacobian of the step's own start.
/// Measured on the Couette reversal (400 cells, to 1 s after a step):
/// 33,000 steps with a Jacobian every step, 129,000 every second step,
/// 144,000 every tenth; a 2 s ramp on 100 cells stalls (10⁶ steps at
/// t = 20.19 s) unless it is every step (docs/hard-cases.md).
pub const JACOBIAN_EVERY_DRIVEN: usize = 1;

/// After a step whose Newton iteration failed to converge, the Jacobian is
/// re-evaluated at each of this many steps (then again every
/// [`JACOBIAN_EVERY`]). A failure marks faces crossing the kink of `|D|_ε`,
/// where `∂F/∂y` changes within a step, and they cross in bursts: the
/// moving wall's start of a Couette cell and its fixed wall's boundary
/// layer yielding face by face. Measured from rest (docs/hard-cases.md):
/// `scenes/couette-two-walls` takes 996 steps at 400 cells and 1,848 at
/// 4000 (1.86×), against 1,439 and 2,960 (2.06×) without; 10 such steps
/// give 1.84×, but the paper case at 200 cells then spends 6 % more
/// instructions on its extra Jacobians, against 1.2 % with 2.
pub const FRESH_JACOBIAN_AFTER_FAILURE: usize = 2;

/// Newton convergence failures allowed within one BDF step before the
/// integrator gives up (diffsol's default is 10): on fine grids the yield
/// front of the start from rest needs more retries (docs/hard-cases.md).
pub const NEWTON_FAILURES_PER_STEP: usize = 100;

/// The rest state of docs/model.md Sec. 6: `v = 0`, `A = I/3` (fixed nodes at
/// their wall tensor), at time 0; pressures are not filled in. A velocity
/// that is not an unknown (a prescribed profile, a moving top wall) has its
/// given value from the start.
pub fn rest_state(problem: &Layer) -> Snapshot {
    let n = problem.grid().cells();
    Snapshot {
        time: 0.0,
        velocity: Layout::new(problem).fixed_velocity,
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

/// Integrate from `initial` (or from rest, [`rest_state`]) until the steady
/// state, `t_end`, a diagnosis or an interrupt by the observer.
///
/// The observer receives the snapshot at each snapshot time passed (see
/// [`TransientOptions::snapshot_times`]), the node fields after every step if
/// it wants them, and the final state (see [`Observer`]); a Break from either
/// stops the run ([`Ending::Interrupted`]). The final state is returned with
/// the ending and the work counters.
///
/// # Steady state
///
/// After every step the *scaled* time derivative is formed (first from the
/// BDF's derivative estimate; once that is below ten times the tolerance, and
/// every [`MONITOR_EVERY`] steps, from the right-hand side `F(y)` evaluated
/// at the new state, which alone decides the steady end):
/// `r = max( max_i |dv_i/dt| / a, max_i max_k |dA_i,k/dt| / D'_i )`
/// with `D'_i ≥ ε` the node rate. `1/D'` is the local relaxation time of the
/// orientation (its production, randomisation and diffusion are all
/// proportional to `D'`), so the second term is the change of `A` per unit of
/// local strain; `a` = [`model::Layer::acceleration_scale`] is `g sin γ` on
/// an incline (the acceleration of the layer at rest, the natural scale of
/// `dv/dt`) and `P/(ρ h)` in a Couette cell. The run ends with
/// [`Ending::Steady`] when `r < steady_tolerance`. At a steady end the
/// orientation is checked with the steady solver's diagnosis
/// ([`model::Layer::steady_face_shear`]): a layer that only creeps at the
/// regularisation's rates (the slope does not beat the static friction) ends
/// with [`Ending::Diagnosis`].
///
/// # Runaway
///
/// If no steady flowing state exists the layer accelerates without bound. The
/// driver watches the largest face inertia number: once it exceeds
/// [`TransientOptions::runaway_inertia`] (default 1, beyond the dense regime
/// of μ(I) and above every steady state of the paper's parameters) it applies
/// the steady diagnosis to the current orientation and ends with
/// [`Ending::Diagnosis`] if that finds no steady state. A failure of the
/// pressure closure itself (no positive pressure carries the overburden) that
/// makes the integrator give up ends the same way, with that diagnosis. At
/// `t_end`, a layer whose orientation the steady diagnosis finds static ends
/// with that diagnosis too: it only creeps at the regularisation's rates.
pub fn run(
    problem: &Layer,
    initial: Option<Snapshot>,
    options: &TransientOptions,
    observer: &mut dyn Observer,
) -> Result<(Snapshot, Ending, RunStats), TransientError> {
    let wall = Instant::now();
    options.validate()?;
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
    options.check_end_after(initial.time)?;
    let widest = Components::for_problem(problem, &initial.orientation);
    let components = match options.components {
        // The in-plane set only where it is exact.
        Some(Components::InPlane) if widest == Components::Full => {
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
    sys.start_piece(initial.time);
    let y0 = sys.layout().pack(&initial.velocity, &initial.orientation);
    let t0 = initial.time;
    let atol = sys.absolute_tolerances(options.atol);

    let mut ode = OdeBuilder::<FaerSparseMat<f64>>::new()
        .t0(t0)
        .h0(1e-6)
        .rtol(options.rtol)
        .atol(atol.clone())
        .build_from_eqn(Equations::new(
            &sys,
            y0,
            options.linear_solver == LinearSolverKind::BlockTridiagonalLu,
        ))
        .map_err(|e| TransientError::solver(t0, e))?;
    ode.ode_options.max_number_timesteps = options.max_steps;
    let every = if problem.drive.is_some() {
        JACOBIAN_EVERY_DRIVEN
    } else {
        JACOBIAN_EVERY
    };
    ode.ode_options.update_jacobian_after_steps = every;
    ode.ode_options.update_rhs_jacobian_after_steps = every;
    ode.ode_options.max_nonlinear_solver_failures = NEWTON_FAILURES_PER_STEP;
    let driver = Driver {
        problem,
        options,
        sys: &sys,
        atol,
        wall,
    };
    match options.linear_solver {
        // Blocks of one node's unknowns: four in-plane (v, A_xx, A_yy, A_xy),
        // seven with every component.
        LinearSolverKind::BlockTridiagonalLu if sys.layout().node_unknowns() <= 4 => {
            drive_block_lu::<4, 4>(&driver, &ode, observer, t0)
        }
        LinearSolverKind::BlockTridiagonalLu => drive_block_lu::<7, 8>(&driver, &ode, observer, t0),
        LinearSolverKind::FaerSparseLu => driver.drive(
            ode.bdf::<FaerSparseLU<f64>>()
                .map_err(|e| TransientError::solver(t0, e))?,
            &ode,
            observer,
        ),
    }
}

/// The step loop with the block-tridiagonal LU of blocks of at most `P` unknowns.
fn drive_block_lu<const P: usize, const R: usize>(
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
        .map_err(|e| TransientError::solver(t0, e))?;
    driver.drive(
        diffsol::Bdf::<_, _>::new(ode, state, lu).map_err(|e| TransientError::solver(t0, e))?,
        ode,
        observer,
    )
}

/// What the step loop needs besides the solver.
struct Driver<'r, 's, 'p> {
    problem: &'p Layer,
    options: &'r TransientOptions,
    sys: &'s System<'p>,
    /// The integrator's absolute tolerance of each unknown.
    atol: Vec<f64>,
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
        // The drive's times after the start, then t_end: where the loads
        // change their law (docs/model.md Sec. 6.1).
        let stops = integration_stops(problem.drive.as_ref().map(|d| &d.table), t0, options.t_end);
        let mut next_stop = 0;
        solver
            .set_stop_time(stops[0])
            .map_err(|e| TransientError::solver(t0, e))?;
        // A run is steady only once its loads no longer change.
        let steady_after = problem.drive.as_ref().map_or(t0, |d| d.table.last_change());

        let mut feed = SnapshotFeed::new(options, t0);
        let mut scratch = vec![0.0; nstates];
        let mut y = vec![0.0; nstates];
        let mut monitor_evaluations = 0;
        // Steps in a row whose derivative estimate passed the steady test
        // and whose F(y) did not.
        let mut stalled = 0;
        // Step-state buffers, filled only for an observer that wants steps.
        let wants_steps = observer.wants_steps();
        let mut step_v = vec![0.0; n + 1];
        let mut step_a = vec![SymTensor::isotropic(); n + 1];
        let mut info = StepInfo {
            time: t0,
            step_size: 0.0,
            residual: f64::NAN,
            surface_velocity: f64::NAN,
            steps: 0,
        };

        // Steps left with a Jacobian of their own after a Newton failure,
        // and the failures counted so far; none where the Jacobian is
        // fresh at every step anyway (a drive's run).
        let mut fresh_for = 0;
        let mut failures_seen = 0;
        let fresh_after_failure = if ode.ode_options.update_jacobian_after_steps > 1 {
            FRESH_JACOBIAN_AFTER_FAILURE
        } else {
            0
        };
        let mut settled = false;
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
                        None => return Err(TransientError::solver(t, e)),
                    }
                }
            };
            // Failures of rejected trial states do not matter once a step is accepted.
            sys.clear_failure();
            let failures = solver.get_statistics().number_of_nonlinear_solver_fails;
            if failures > failures_seen {
                fresh_for = fresh_after_failure;
                failures_seen = failures;
            }
            if fresh_for > 0 {
                // diffsol re-evaluates the Jacobian (and refactorises) at a
                // checkpoint, without touching the step's history.
                fresh_for -= 1;
                let _ = solver.checkpoint();
            }
            let state = solver.state();
            let (t, h) = (state.t, state.h);
            y.copy_from_slice(slice_of(state.y));
            sys.set_time(t);
            let steps = solver.get_statistics().number_of_steps;
            // Cheap screen with the BDF's own derivative estimate; the exact
            // F(y) (which also gives the inertia numbers for the runaway
            // check) only near the steady end and every MONITOR_EVERY steps.
            let estimate = sys.scaled_rate(&y, slice_of(state.dy));
            let mut monitor =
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
            // The integrator's derivative has passed the steady test for
            // settle::STALLED_STEPS steps and F(y) has not: F is held at the
            // round-off of its evaluation, and the run is steady if y is
            // within the integrator's tolerance of a steady state of its
            // equations (module `settle`). Not at a time of the drive, whose
            // new loads start a new piece.
            if estimate < options.steady_tolerance && monitor.residual >= options.steady_tolerance {
                stalled += 1;
            } else {
                stalled = 0;
            }
            let drive_stop =
                reason == OdeSolverStopReason::TstopReached && next_stop + 1 < stops.len();
            if stalled >= settle::STALLED_STEPS && t >= steady_after && !drive_stop {
                let near = settle::steady_state_near(
                    sys,
                    &y,
                    &self.atol,
                    options.rtol,
                    &mut monitor_evaluations,
                );
                // A failure of the pressure closure at a Newton iterate is
                // not the run's.
                sys.clear_failure();
                if let Some(steady) = near {
                    monitor_evaluations += 1;
                    if let Some(m) = sys.rhs(&steady, &mut scratch) {
                        y.copy_from_slice(&steady);
                        monitor = m;
                        settled = true;
                    }
                }
            }
            info = StepInfo {
                time: t,
                step_size: h,
                residual: monitor.residual,
                surface_velocity: monitor.surface_velocity,
                steps,
            };
            let delivery = feed.deliver(&solver, &y, &info, observer, |time, y| {
                self.snapshot_of(time, y)
            })?;
            if delivery.is_break() {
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
            if drive_stop {
                // A time of the drive: restart at first order from here, with
                // the derivative of the law that holds from now on.
                next_stop += 1;
                sys.start_piece(t);
                if sys.rhs(&y, &mut scratch).is_none() {
                    match sys.failure() {
                        Some(d) => break (Ending::Diagnosis(d), t),
                        None => {
                            return Err(TransientError::BadOption(format!(
                                "the drive's new loads at t = {t} s cannot be evaluated"
                            )))
                        }
                    }
                }
                solver
                    .state_mut()
                    .dy
                    .copy_from(&FaerVec::from_slice(&scratch, FaerContext::default()));
                solver
                    .set_stop_time(stops[next_stop])
                    .map_err(|e| TransientError::solver(t, e))?;
                continue;
            }
            if (settled || monitor.residual < options.steady_tolerance) && t >= steady_after {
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
        let stats = RunStats::of(
            &solver,
            ode,
            monitor_evaluations,
            nstates,
            settled,
            self.wall,
        );
        let fin = self.snapshot_of(t, &y);
        feed.finish(&fin, &info, observer);
        Ok((fin, ending, stats))
    }
}
