//! Where a run's history goes: the [`History`] a recorder writes to, a
//! growing file ([`super::TransientFile`]) or memory
//! ([`super::TransientMemory`]), through the same calls in the same order.

use super::records::{RunStatistics, RunStatus, SnapshotFields, StepRecord};
use crate::steady::SteadyProfiles;
use crate::OutputError;
use model::admissibility::Admissibility;
use model::measures::BoundaryLayer;
use std::path::Path;

/// The recipient of a run's history.
pub trait History {
    /// Append a snapshot of the node fields.
    fn append_snapshot(&mut self, s: &SnapshotFields) -> Result<(), OutputError>;
    /// Record a step's diagnostics.
    fn push_step(&mut self, record: StepRecord) -> Result<(), OutputError>;
    /// Set how the run stands or ended.
    fn set_status(&mut self, status: &RunStatus) -> Result<(), OutputError>;
    /// Record the driver's work counters.
    fn write_statistics(&mut self, stats: &RunStatistics) -> Result<(), OutputError>;
    /// Record the final state's boundary layer and its resolution.
    fn write_resolution(&mut self, layer: &BoundaryLayer) -> Result<(), OutputError>;
    /// Record the steady solver's result beside the history.
    fn write_steady(&mut self, profiles: &SteadyProfiles) -> Result<(), OutputError>;
    /// Record the worst values of the admissibility check over the run.
    fn write_admissibility(
        &mut self,
        worst: &Admissibility,
        tolerance: f64,
    ) -> Result<(), OutputError>;
    /// The worst values recorded by an earlier session of this run, if any.
    fn stored_admissibility(&self) -> Option<Admissibility>;
    /// The file the history goes to; `None` in memory.
    fn path(&self) -> Option<&Path>;
    /// Wait until the history can be written to, and say if it cannot: a
    /// file made on a thread of its own
    /// ([`super::TransientFile::create_in_background`]) that could not be
    /// made. Memory is always ready.
    fn ready(&mut self) -> Result<(), OutputError> {
        Ok(())
    }
}
