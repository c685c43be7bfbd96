//! rodflow's result files in HDF5 (layout: docs/output.md). The writer knows
//! nothing of the solvers: callers hand it plain profiles and records.

pub mod attributes;
pub mod described;
pub mod dimensions;
mod error;
pub mod fit;
pub mod in_use;
mod publish;
pub mod render;
pub mod steady;
pub mod transient;

pub use error::OutputError;
pub use fit::{write_fit, FitRecord};
pub use in_use::refuse_if_in_use;
pub use steady::{write_steady, SensitivityProfiles, SteadyProfiles};
pub use transient::{
    Fields, History, ResumeError, RunStatistics, RunStatus, SnapshotFields, StepRecord,
    StoredSnapshot, TransientFile, TransientMemory, BLOCK_BYTES, WRITE_INTERVAL,
};
