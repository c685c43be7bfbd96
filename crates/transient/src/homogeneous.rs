//! The homogeneous scene (no space): the orientation law alone, Eq. (2.2)
//! (Eq. (2.6) without diffusion), `dA/dt = P(A, L)` for a constant velocity
//! gradient `L` ([`orientation::HomogeneousFlow`]), the model of Nadler,
//! Guillard & Einav (2018). See `docs/homogeneous.md`.
//!
//! The six components of `A` are integrated with diffsol's BDF like the
//! incline ([`crate::run`]), here with a dense [`diffsol::FaerMat`] and
//! [`diffsol::FaerLU`] and the analytic Jacobian
//! [`orientation::HomogeneousFlow::jacobian`] written directly into the
//! matrix (module-private `OdeEquations`).

use crate::equations::slice_of;
use crate::feed::SnapshotFeed;
use crate::{
    Ending, Observer, RunStats, Snapshot, StepInfo, StepState, TransientError, TransientOptions,
    JACOBIAN_EVERY,
};
use diffsol::{
    op::OpStatistics, ConstantOp, FaerContext, FaerLU, FaerMat, FaerVec, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverMethod,
    OdeSolverStopReason, Op, ParameterisedOp, UnitCallable, Vector,
};
use model::schedule::{integration_stops, Piece, TimeTable};
use orientation::{invariants, HomogeneousFlow, Sym6, SymTensor, NCOMP};
use std::cell::Cell;
use std::cell::RefCell;
use std::time::Instant;

/// How far an initial tensor may be from admissible (`tr A = 1`, smallest
/// eigenvalue `≥ 0`, Sec. 2.2) before [`run_homogeneous`] refuses it.
pub const ADMISSIBILITY_TOL: f64 = 1e-9;

/// Integrate Eq. (2.2), `dA/dt = P(A, L)`, for the constant gradient of
/// `flow` from `initial = (t0, A0)` (default `(0, I/3)`) until the steady
/// state, `t_end` or an interrupt by the observer.
///
/// - Steady ([`Ending::Steady`]): after every step the exact right-hand side
///   is evaluated at the new state, and the run ends when
///   [`HomogeneousFlow::scaled_production`], `max_k |dA_k/dt| /`
///   [`HomogeneousFlow::relaxation_rate`] (the change of `A` per unit
///   strain), is below [`TransientOptions::steady_tolerance`]. A flow that
///   does not relax ([`HomogeneousFlow::relaxes`] false: a pure rotation, or
///   spheres without randomisation) only turns `A` rigidly; it is never
///   steady, even from a state that does not move (`I/3`), and runs to
///   `t_end` ([`Ending::TEnd`]).
/// - Snapshots: at [`TransientOptions::snapshot_times`] (default
///   [`crate::default_snapshot_times`]) within `(t0, t_end]`, by the BDF
///   interpolant, and the final state exactly once, last (the contract of
///   [`Observer`]); a Break stops the run ([`Ending::Interrupted`]). A
///   [`Snapshot`] here has empty `velocity` and `pressure` and an
///   `orientation` of length 1; [`StepInfo::surface_velocity`] is NaN.
///   An observer that [`Observer::wants_steps`] gets every step too.
/// - Options are checked as [`crate::run`] checks them
///   ([`TransientOptions::validate`], and `t_end` after `t0`). `regularisation`,
///   `runaway_inertia` and `linear_solver` are unused: there is no velocity
///   field to regularise or to run away, and the 6×6 system is factorised by
///   a dense LU. `max_steps` caps diffsol's steps.
/// - Bad input is an error, never a panic: a flow that fails
///   [`HomogeneousFlow::check`] gives [`TransientError::BadOption`], a
///   non-finite `t0` or an initial tensor that is not finite or not
///   admissible (within [`ADMISSIBILITY_TOL`]) [`TransientError::BadInitialState`].
///
/// [`RunStats`]: `steps`, Newton counters, `rhs_evaluations` (diffsol's),
/// `monitor_evaluations` (the steady check, one per step),
/// `jacobian_evaluations` (direct assemblies), `jacobian_products` (none),
/// `factorisations` (LU setups), `unknowns = 6`, the wall time.
pub fn run_homogeneous(
    flow: &HomogeneousFlow,
    initial: Option<(f64, SymTensor)>,
    options: &TransientOptions,
    observer: &mut dyn Observer,
) -> Result<(Snapshot, Ending, RunStats), TransientError> {
    run_homogeneous_driven(flow, None, initial, options, observer)
}

/// [`run_homogeneous`] with the velocity gradient scaled in time,
/// `L(t) = s(t) L` (docs/model.md Sec. 6.1): a shear start-up, stop
/// (`s = 0`) or reversal (`s = −1`).
///
/// The integrator stops at every time of the table; where the value jumps
/// it restarts at first order from the state there, with the derivative
/// after the jump, so that no step spans a change of the law. The run is
/// steady only after the table's last time.
pub fn run_homogeneous_driven(
    flow: &HomogeneousFlow,
    rate_scale: Option<&TimeTable>,
    initial: Option<(f64, SymTensor)>,
    options: &TransientOptions,
    observer: &mut dyn Observer,
) -> Result<(Snapshot, Ending, RunStats), TransientError> {
    let wall = Instant::now();
    options.validate()?;
    flow.check()
        .map_err(|m| TransientError::BadOption(format!("homogeneous flow: {m}")))?;
    let (t0, a0) = initial.unwrap_or((0.0, SymTensor::isotropic()));
    check_initial(t0, &a0)?;
    options.check_end_after(t0)?;

    let mut ode = OdeBuilder::<FaerMat<f64>>::new()
        .t0(t0)
        .rtol(options.rtol)
        .atol([options.atol])
        .build_from_eqn(Equations::new(
            flow,
            rate_scale.map(|table| table.piece_after(t0)),
            a0.0,
        ))
        .map_err(|e| TransientError::solver(t0, e))?;
    ode.ode_options.max_number_timesteps = options.max_steps;
    ode.ode_options.update_jacobian_after_steps = JACOBIAN_EVERY;
    ode.ode_options.update_rhs_jacobian_after_steps = JACOBIAN_EVERY;
    let mut solver = ode
        .bdf::<FaerLU<f64>>()
        .map_err(|e| TransientError::solver(t0, e))?;
    // The table's times after the start, then t_end: where the law changes.
    let stops = integration_stops(rate_scale, t0, options.t_end);
    let mut next_stop = 0;
    solver
        .set_stop_time(stops[0])
        .map_err(|e| TransientError::solver(t0, e))?;
    let steady_after = rate_scale.map_or(t0, |table| table.last_change());

    let mut feed = SnapshotFeed::new(options, t0);
    let mut monitor_evaluations = 0;
    let wants_steps = observer.wants_steps();
    let relaxes = flow.relaxes();

    let (ending, info, a) = loop {
        let reason = solver
            .step()
            .map_err(|e| TransientError::solver(solver.state().t, e))?;
        let state = solver.state();
        let (t, h) = (state.t, state.h);
        let y = slice_of(state.y);
        let a = tensor_of(y);
        monitor_evaluations += 1;
        let here = scaled(flow, ode.eqn.piece.get(), t);
        let info = StepInfo {
            time: t,
            step_size: h,
            residual: here.scaled_production(&a),
            surface_velocity: f64::NAN,
            steps: solver.get_statistics().number_of_steps,
        };
        let delivery = feed.deliver(&solver, y, &info, observer, |time, y| {
            snapshot_of(time, tensor_of(y))
        })?;
        if delivery.is_break() {
            break (Ending::Interrupted, info, a);
        }
        if wants_steps {
            let step = StepState {
                time: t,
                velocity: &[],
                orientation: std::slice::from_ref(&a),
            };
            if observer.step(&step, &info).is_break() {
                break (Ending::Interrupted, info, a);
            }
        }
        // Steady only once the law no longer changes: past the table's last
        // time, and restarted there (at that time the law before it holds).
        let settled = t >= steady_after && next_stop + 1 == stops.len();
        if relaxes && settled && info.residual < options.steady_tolerance {
            break (Ending::Steady, info, a);
        }
        if reason == OdeSolverStopReason::TstopReached {
            next_stop += 1;
            if next_stop == stops.len() {
                break (Ending::TEnd, info, a);
            }
            // A change of the law: restart at first order from here, with
            // the derivative of the law that holds from now on.
            ode.eqn
                .piece
                .set(rate_scale.map(|table| table.piece_after(t)));
            let restart = scaled(flow, ode.eqn.piece.get(), t).rhs(&a);
            let state = solver.state_mut();
            state.dy.copy_from(&FaerVec::from_slice(
                restart.as_slice(),
                FaerContext::default(),
            ));
            solver
                .set_stop_time(stops[next_stop])
                .map_err(|e| TransientError::solver(t, e))?;
        }
    };
    let stats = RunStats::of(&solver, &ode, monitor_evaluations, NCOMP, false, wall);
    let fin = snapshot_of(info.time, a);
    feed.finish(&fin, &info, observer);
    Ok((fin, ending, stats))
}

/// `t0` finite; `A0` finite and admissible: `|tr A − 1|` and the negative
/// part of the smallest eigenvalue within [`ADMISSIBILITY_TOL`].
fn check_initial(t0: f64, a: &SymTensor) -> Result<(), TransientError> {
    let bad = |m: String| Err(TransientError::BadInitialState(m));
    if !t0.is_finite() {
        return bad(format!("the start time {t0} s is not finite"));
    }
    if a.0.iter().any(|c| !c.is_finite()) {
        return bad(format!("the initial tensor {:?} is not finite", a.0));
    }
    if (a.trace() - 1.0).abs() > ADMISSIBILITY_TOL {
        return bad(format!("the initial tensor has trace {} ≠ 1", a.trace()));
    }
    let smallest = invariants(a).eigenvalues[0];
    if smallest < -ADMISSIBILITY_TOL {
        return bad(format!(
            "the initial tensor has a negative eigenvalue {smallest}"
        ));
    }
    Ok(())
}

fn tensor_of(y: &[f64]) -> SymTensor {
    SymTensor(Sym6::from_column_slice(y))
}

fn snapshot_of(time: f64, a: SymTensor) -> Snapshot {
    Snapshot {
        time,
        velocity: Vec::new(),
        pressure: Vec::new(),
        orientation: vec![a],
    }
}

/// The matrix type of the integrator: dense, 6×6.
type Mat = FaerMat<f64>;

/// The flow of `flow` at time `t`: its gradient scaled by the rate scale's
/// piece in force.
fn scaled(flow: &HomogeneousFlow, piece: Option<Piece>, t: f64) -> HomogeneousFlow {
    match piece {
        None => *flow,
        Some(piece) => HomogeneousFlow {
            gradient: flow.gradient * piece.at(t),
            shape: flow.shape,
        },
    }
}

/// The equations `dA/dt = P(A, s(t) L)`, `A(t0) = A0` as diffsol [`OdeEquations`].
struct Equations<'f> {
    flow: &'f HomogeneousFlow,
    /// The piece of the rate scale's table in force (docs/model.md Sec. 6.1).
    piece: Cell<Option<Piece>>,
    a0: Sym6,
    ctx: FaerContext,
    stats: RefCell<OpStatistics>,
}

impl<'f> Equations<'f> {
    fn new(flow: &'f HomogeneousFlow, piece: Option<Piece>, a0: Sym6) -> Self {
        Self {
            flow,
            piece: Cell::new(piece),
            a0,
            ctx: FaerContext::default(),
            stats: RefCell::new(OpStatistics::default()),
        }
    }
}

/// The right-hand side `P(A, L)` with its Jacobian.
struct Rhs<'a, 'f> {
    eqn: &'a Equations<'f>,
}

/// The initial state.
struct Init<'a, 'f> {
    eqn: &'a Equations<'f>,
}

macro_rules! impl_op {
    ($name:ty, $eqn:ident => $get:expr) => {
        impl Op for $name {
            type T = f64;
            type V = FaerVec<f64>;
            type M = Mat;
            type C = FaerContext;
            fn nstates(&self) -> usize {
                NCOMP
            }
            fn nout(&self) -> usize {
                NCOMP
            }
            fn nparams(&self) -> usize {
                0
            }
            fn context(&self) -> &FaerContext {
                let $eqn = self;
                &$get.ctx
            }
            fn statistics(&self) -> OpStatistics {
                let $eqn = self;
                $get.stats.borrow().clone()
            }
        }
    };
}
impl_op!(Equations<'_>, s => s);
impl_op!(Rhs<'_, '_>, s => s.eqn);
impl_op!(Init<'_, '_>, s => s.eqn);

impl NonLinearOp for Rhs<'_, '_> {
    fn call_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut FaerVec<f64>) {
        self.eqn.stats.borrow_mut().increment_call();
        let flow = scaled(self.eqn.flow, self.eqn.piece.get(), t);
        y.for_each_batch_host([x], |y, [x], _| {
            y.copy_from_slice(flow.rhs(&tensor_of(x)).as_slice());
        });
    }
}

impl NonLinearOpJacobian for Rhs<'_, '_> {
    fn jac_mul_inplace(&self, x: &FaerVec<f64>, t: f64, v: &FaerVec<f64>, y: &mut FaerVec<f64>) {
        self.eqn.stats.borrow_mut().increment_jac_mul();
        let flow = scaled(self.eqn.flow, self.eqn.piece.get(), t);
        y.for_each_batch_host([x, v], |y, [x, v], _| {
            let jv = flow.jacobian(&tensor_of(x)) * Sym6::from_column_slice(v);
            y.copy_from_slice(jv.as_slice());
        });
    }

    /// The analytic `∂P/∂A` written into the dense matrix (one batch lane:
    /// the driver's context has one).
    fn jacobian_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut Mat) {
        self.eqn.stats.borrow_mut().increment_matrix();
        let flow = scaled(self.eqn.flow, self.eqn.piece.get(), t);
        let jac = flow.jacobian(&tensor_of(slice_of(x)));
        let m = y.inner_mut();
        for j in 0..NCOMP {
            for i in 0..NCOMP {
                m[(i, j)] = jac[(i, j)];
            }
        }
    }
}

impl ConstantOp for Init<'_, '_> {
    fn call_inplace(&self, _t: f64, y: &mut FaerVec<f64>) {
        y.for_each_batch_host([], |y, [], _| y.copy_from_slice(self.eqn.a0.as_slice()));
    }
}

type Unit<'a> = ParameterisedOp<'a, UnitCallable<Mat>>;

impl<'a, 'f> OdeEquationsRef<'a> for Equations<'f> {
    type Mass = Unit<'a>;
    type Rhs = Rhs<'a, 'f>;
    type Root = Unit<'a>;
    type Init = Init<'a, 'f>;
    type Out = Unit<'a>;
    type Reset = Unit<'a>;
}

impl OdeEquations for Equations<'_> {
    fn rhs(&self) -> <Self as OdeEquationsRef<'_>>::Rhs {
        Rhs { eqn: self }
    }
    fn mass(&self) -> Option<<Self as OdeEquationsRef<'_>>::Mass> {
        None
    }
    fn init(&self) -> <Self as OdeEquationsRef<'_>>::Init {
        Init { eqn: self }
    }
    fn set_params(&mut self, _p: &FaerVec<f64>) {
        // The equations have no parameters.
    }
    fn get_params(&self, _p: &mut FaerVec<f64>) {
        // The equations have no parameters.
    }
}
