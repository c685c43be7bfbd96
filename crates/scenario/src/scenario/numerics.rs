//! The run's settings: the `numerics` section (grid and Newton of the
//! steady solver), the `transient` section (the BDF driver) and the
//! `output` section, with their checks.

use super::validate::{count_in, in_closed, in_open, invalid, positive, snapshot_times, Check};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Largest number of grid cells a scenario may ask for.
pub const MAX_CELLS: usize = 1_000_000;

/// `numerics`: grid and Newton settings of the steady solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Number of grid cells (default 400).
    pub cells: usize,
    /// Clustering of the grid toward bed and surface, `[0, 1]` (default 0.9).
    pub clustering: f64,
    /// Newton converges when the largest update is below this (default 1e-10).
    pub newton_tolerance: f64,
    /// Newton iteration cap (default 60).
    pub max_newton_iterations: usize,
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            cells: 400,
            clustering: 0.9,
            newton_tolerance: 1e-10,
            max_newton_iterations: 60,
        }
    }
}

/// `transient`: settings of the transient driver (BDF from rest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransientSpec {
    /// Relative tolerance of the time integrator (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of the time integrator (default 1e-9).
    pub atol: f64,
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, default 1e-5, see `transient::DEFAULT_REGULARISATION`).
    pub regularisation_per_s: f64,
    /// End time (s, default 2000).
    pub t_end_s: f64,
    /// The run is steady once the scaled time derivative (the change of `v`
    /// per `g sin γ` and of `A` per unit of local strain) is below this
    /// (default 1e-6).
    pub steady_tolerance: f64,
    /// Times (s) at which the state is recorded: strictly increasing,
    /// positive, at most `t_end_s`. Default (absent): log-spaced from 1e-4 s
    /// to `t_end_s`, ten per decade. The final state is always recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshot_times_s: Option<Vec<f64>>,
}

impl Default for TransientSpec {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            regularisation_per_s: 1e-5,
            t_end_s: 2000.0,
            steady_tolerance: 1e-6,
            snapshot_times_s: None,
        }
    }
}

/// `output`: where results are written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output file (relative paths are relative to the working directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
}

impl Numerics {
    /// Check the grid size, the clustering and Newton's settings.
    pub(super) fn check(&self) -> Check<()> {
        count_in("numerics.cells", self.cells, 2, MAX_CELLS)?;
        in_closed("numerics.clustering", self.clustering, 0.0, 1.0)?;
        positive("numerics.newton_tolerance", self.newton_tolerance)?;
        count_in(
            "numerics.max_newton_iterations",
            self.max_newton_iterations,
            1,
            100_000,
        )?;
        Ok(())
    }
}

impl TransientSpec {
    /// Check the tolerances, the regularisation, the end time and the
    /// snapshot times.
    pub(super) fn check(&self) -> Check<()> {
        in_open("transient.rtol", self.rtol, 0.0, 1.0)?;
        positive("transient.atol", self.atol)?;
        positive("transient.regularisation_per_s", self.regularisation_per_s)?;
        let t_end = positive("transient.t_end_s", self.t_end_s)?;
        positive("transient.steady_tolerance", self.steady_tolerance)?;
        if let Some(times) = &self.snapshot_times_s {
            snapshot_times("transient.snapshot_times_s", times, t_end)?;
        }
        Ok(())
    }
}

impl OutputSpec {
    /// Check the output path: absent, or not empty.
    pub(super) fn check(&self) -> Check<()> {
        if let Some(path) = &self.path {
            if path.as_os_str().is_empty() {
                return Err(invalid("output.path", "\"\"", "must not be empty"));
            }
        }
        Ok(())
    }
}
