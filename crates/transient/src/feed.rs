//! The snapshot schedule of a run and the delivery of its snapshots to the
//! [`Observer`]: one [`SnapshotFeed`] for the layer's driver and the
//! homogeneous scene's.

use crate::equations::slice_of;
use crate::{Observer, Snapshot, StepInfo, TransientError, TransientOptions};
use diffsol::{FaerVec, OdeEquations, OdeSolverMethod};
use std::ops::ControlFlow;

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

/// The snapshots of one run: the times still to come, and the time of the
/// last one delivered (so that the final state is not repeated).
pub(crate) struct SnapshotFeed {
    /// The snapshot times, ascending.
    times: Vec<f64>,
    /// Index of the next time due in `times`.
    next: usize,
    /// Time of the last snapshot delivered.
    delivered: Option<f64>,
}

impl SnapshotFeed {
    /// The schedule of a run that starts at `t0`:
    /// [`TransientOptions::snapshot_times`] (or [`default_snapshot_times`])
    /// within `(t0, t_end]`, ascending.
    pub(crate) fn new(options: &TransientOptions, t0: f64) -> Self {
        let mut times = if options.snapshot_times.is_empty() {
            default_snapshot_times(options.t_end)
        } else {
            options.snapshot_times.clone()
        };
        times.retain(|&t| t > t0 && t <= options.t_end);
        times.sort_by(f64::total_cmp);
        Self {
            times,
            next: 0,
            delivered: None,
        }
    }

    /// Deliver the snapshots due by the step that ended at `info.time` with
    /// the state `y`: the state itself at that time, the solver's
    /// interpolant before it, each made into a [`Snapshot`] by
    /// `snapshot_of(time, state)`. Break as soon as the observer asks to stop.
    pub(crate) fn deliver<'a, Eqn, S>(
        &mut self,
        solver: &S,
        y: &[f64],
        info: &StepInfo,
        observer: &mut dyn Observer,
        snapshot_of: impl Fn(f64, &[f64]) -> Snapshot,
    ) -> Result<ControlFlow<()>, TransientError>
    where
        Eqn: OdeEquations<V = FaerVec<f64>, T = f64> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let t = info.time;
        while self.next < self.times.len() && self.times[self.next] <= t {
            let ts = self.times[self.next];
            self.next += 1;
            let snapshot = if ts == t {
                snapshot_of(ts, y)
            } else {
                let ys = solver
                    .interpolate(ts)
                    .map_err(|e| TransientError::solver(t, e))?;
                snapshot_of(ts, slice_of(&ys))
            };
            self.delivered = Some(ts);
            if observer.snapshot(&snapshot, info).is_break() {
                return Ok(ControlFlow::Break(()));
            }
        }
        Ok(ControlFlow::Continue(()))
    }

    /// Deliver the final state `fin`, unless it was the last snapshot
    /// delivered (the contract of [`Observer::snapshot`]). The observer's
    /// answer is ignored: the run is over.
    pub(crate) fn finish(&self, fin: &Snapshot, info: &StepInfo, observer: &mut dyn Observer) {
        if self.delivered != Some(fin.time) {
            let _ = observer.snapshot(fin, info);
        }
    }
}
