//! What a run reports while it runs: the [`Observer`] and what it receives,
//! [`Snapshot`]s, [`StepState`]s and [`StepInfo`].
//!
//! An observer receives the snapshots at the requested times (by the BDF
//! interpolant, not by forcing steps onto those times), optionally the node
//! fields after every step ([`Observer::step`], only for an observer whose
//! [`Observer::wants_steps`] is true), and the final state, always, as the
//! last snapshot.

use orientation::SymTensor;
use std::ops::ControlFlow;

/// The state at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Velocity at the nodes (m/s), bed included.
    pub velocity: Vec<f64>,
    /// Pressure at the nodes (Pa), from the closure with the node rate (see
    /// [`crate::system::System::node_pressure`]); ignored when resuming.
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
    /// Scaled time derivative at the last step (see [`crate::run`]): from
    /// `F(y)` where that was evaluated, else from the BDF's derivative
    /// estimate.
    pub residual: f64,
    /// Velocity of the free surface at the last step (m/s).
    pub surface_velocity: f64,
    /// Steps taken so far.
    pub steps: usize,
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

/// What the driver reports while it runs.
///
/// Any closure `FnMut(&Snapshot, &StepInfo) -> ControlFlow<()>` is an
/// observer of the snapshots only.
pub trait Observer {
    /// At each requested snapshot time (and the final state). Break stops the
    /// run ([`crate::Ending::Interrupted`]).
    ///
    /// The final state of every run (steady, `t_end`, interrupted or
    /// diagnosis) is delivered here exactly once, last, so that a writer that
    /// appends snapshots ends with the end state; when the last requested
    /// snapshot time is the final time itself (e.g. `t_end`) that snapshot is
    /// the final one and is not repeated. The return value of the final call
    /// is ignored (the run is over).
    fn snapshot(&mut self, snapshot: &Snapshot, info: &StepInfo) -> ControlFlow<()>;

    /// After every accepted step, with the node fields at the step's end.
    /// Break stops the run ([`crate::Ending::Interrupted`]).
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
