//! rodflow's input files: scenario files (the JSON schema of a run, its
//! validation, and its numbers in SI units) and sweep files (a base scenario
//! and the values to vary), with the sweep's index. Nothing here knows of
//! grids, solvers or HDF5.

pub mod field_path;
pub mod scenario;
pub mod sweep;

pub use scenario::{Scenario, ScenarioError};
