//! rodflow as a library: the one path from a scenario to its results, shared
//! by the command line, the study, the benchmarks and the tests.
//!
//! scenario ([`load`]) → problem ([`Problem::of`]) → settings ([`settings`])
//! → solve ([`solution::solve`], [`history::run`]) → result (summary numbers
//! and HDF5 files).
//!
//! ```no_run
//! let path = std::path::Path::new("scenarios/paper/alpha-0.01_nu-0.05.json");
//! let scenario = rodflow::load(path)?;
//! let layer = rodflow::problem::layer(&scenario)?;
//! let solved = rodflow::solution::solve(&layer, &scenario)?;
//! println!("surface velocity {} m/s", solved.summary.surface_velocity_m_s);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The physics crates are re-exported, so that one dependency on `rodflow`
//! reaches every type its functions take.
//!
//! Three runnable programs in `crates/rodflow/examples/` use the library:
//! `steady` (a scenario file to its steady summary), `transient_observer` (a
//! run from rest watched by an observer) and `homogeneous` (a scenario built
//! in code, the orientation law to its equilibrium). Run one with
//! `cargo run --release -p rodflow --example steady`.

pub mod accuracy;
pub mod check;
mod failure;
pub mod fit;
pub mod history;
pub mod problem;
pub mod sensitivity;
pub mod settings;
pub mod solution;
pub mod solve;
pub mod sweep;

pub use failure::{diagnosis_sentence, significant, Diagnosis, DiagnosisKind, Failure};
pub use problem::Problem;

pub use model;
pub use orientation;
pub use rheology;
pub use rodflow_hdf5 as hdf5;
pub use rodflow_scenario as scenario;
pub use steady as steady_solver;
pub use transient;

pub use rodflow_scenario::Scenario;
pub use steady::bulk_orientation;

/// Read and validate a scenario file; errors are invalid input and name the
/// file and the field.
///
/// ```
/// use std::path::Path;
/// # std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))?;
/// // From the workspace root:
/// let scenario = rodflow::load(Path::new("scenarios/paper/alpha-0.01_nu-0.05.json"))?;
/// assert_eq!(scenario.numerics.cells, 400); // the default grid
///
/// // A missing file, bad JSON or a field out of range is invalid input.
/// let missing = rodflow::load(Path::new("scenarios/no-such-file.json"));
/// assert!(matches!(missing, Err(rodflow::Failure::Input(_))));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load(path: &std::path::Path) -> Result<Scenario, Failure> {
    Scenario::from_path(path).map_err(|e| Failure::scenario(path, e))
}
