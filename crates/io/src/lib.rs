//! File formats of rodflow: scenario files (JSON, [`scenario`]) and result
//! files (HDF5: [`output`] for steady results, [`transient_output`] for the
//! time history of a transient run).
//!
//! This crate knows the problem's parameters and the output layout, not how
//! the problem is solved: the binary converts solver results into the plain
//! structs of [`output`].

#![warn(missing_docs)]

pub mod output;
pub mod resolution;
pub mod scenario;
pub mod sweep;
pub mod transient_output;

pub use output::{
    write_steady, write_steady_checked, write_steady_group, OutputError, SteadyProfiles,
};
pub use resolution::{boundary_layer, BoundaryLayer};
pub use scenario::{Scenario, ScenarioError};
pub use transient_output::{
    Fields, ResumeError, RunStatistics, RunStatus, SnapshotFields, StepRecord, StoredSnapshot,
    TransientFile,
};
