//! The time history of a transient run: the `/transient` group, written
//! while the run goes (layout: `docs/output.md`).
//!
//! A steady file appears only when complete; a transient file is created
//! under its final name and grows instead. Snapshots (one chunk each) and
//! per-step diagnostics are queued and appended to extendable datasets in
//! blocks, one every [`WRITE_INTERVAL`] of wall time and whenever the status
//! changes, each block flushed. A run that is killed leaves a readable file
//! holding every block so far (the root `status` then still says
//! `running`), from which [`TransientFile::resume`] continues.
//!
//! The writer knows nothing of the solver: the caller hands it node fields
//! and step data in the plain structs of this module.
//!
//! # Modules
//!
//! - `records`: the plain records written and read back.
//! - `layout`: the datasets of `/transient`: created, appended, read back.
//! - `history`: the [`History`] trait a run records into.
//! - `disk`: the file on disk: allocating its disk space.
//! - `file`: [`TransientFile`], the growing file and its disk-space reserve.
//! - `create`: making a [`TransientFile`]: its layout under the staging
//!   name, then its final name, on a thread of its own for a run.
//! - `memory`: [`TransientMemory`], the same history in memory, described
//!   as the file's layout.
//! - `resume`: reopening a file to continue its run, and [`ResumeError`].
//!
//! Each uses only those before it, never one after:
//!
//! ```text
//! records ← layout ← history ← file, memory ← resume
//! layout ← disk ← file ← create
//! ```
//!
//! `resume` adds [`TransientFile::resume`] to the type `file` defines, so
//! the file's writing never depends on how a file is reopened.

mod create;
mod disk;
mod file;
mod history;
mod layout;
mod memory;
mod records;
mod resume;

pub use disk::END_RESERVE_BYTES;
pub use file::{TransientFile, BLOCK_BYTES, WRITE_INTERVAL};
pub use history::History;
pub use layout::{STEPS_GROUP, TRANSIENT_GROUP};
pub use memory::TransientMemory;
pub use records::{Fields, RunStatistics, RunStatus, SnapshotFields, StepRecord, StoredSnapshot};
pub use resume::ResumeError;
