//! The settings of a run ([`TransientOptions`]) with their defaults and
//! their check, and the choice of linear solver ([`LinearSolverKind`]).

use crate::system::Components;
use crate::TransientError;

/// The default regularisation `ε` (1/s) of `|D|_ε = sqrt(D:D + ε²)`: the end
/// state moves by `O(ε²/D'²)`, below the run tolerance, while a sharper kink
/// stalls the start from rest on fine grids (docs/hard-cases.md).
pub const DEFAULT_REGULARISATION: f64 = 1e-5;

/// Settings of a transient run. The defaults are those of a scenario file
/// (docs/scenarios.md).
#[derive(Clone, Debug, PartialEq)]
pub struct TransientOptions {
    /// Relative tolerance of the BDF error control (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of the BDF error control, in the units of each
    /// unknown: m/s for velocities, 1 for orientation components (default
    /// 1e-9).
    pub atol: f64,
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, `> 0`; default
    /// [`DEFAULT_REGULARISATION`]), docs/model.md Sec. 6.
    pub regularisation: f64,
    /// Time at which to stop if no steady state was found before (s; default
    /// 2000).
    pub t_end: f64,
    /// Threshold of the scaled time derivative below which the state counts
    /// as steady (see [`crate::run`]; default 1e-6).
    pub steady_tolerance: f64,
    /// Times (s) at which the observer receives a snapshot; empty (default)
    /// for [`crate::default_snapshot_times`]. Times at or before the start
    /// are skipped.
    pub snapshot_times: Vec<f64>,
    /// Largest face inertia number before the runaway check (see
    /// [`crate::run`]; default 1, beyond the dense regime of μ(I)).
    pub runaway_inertia: f64,
    /// Cap on the number of BDF steps (default 1_000_000; diffsol's 5000 is far
    /// too small for a run to steady state).
    pub max_steps: usize,
    /// The linear solver of the Newton iteration (default
    /// [`LinearSolverKind::BlockTridiagonalLu`]).
    pub linear_solver: LinearSolverKind,
    /// Which orientation components are unknowns; `None` (default): the
    /// in-plane set wherever it is exact (see [`Components`]).
    pub components: Option<Components>,
}

/// Which linear solver factorises the BDF iteration matrix `I − hγJ`.
///
/// Both solve exactly (to round-off) and give the same end state; the
/// default is several times faster because the matrix is block tridiagonal
/// (see [`crate::block`]), where faer's general sparse LU pays for a
/// fill-reducing ordering, a dynamic pivot search and indirect addressing on
/// a matrix that needs none of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolverKind {
    /// faer's general sparse LU ([`diffsol::FaerSparseLU`]).
    FaerSparseLu,
    /// The block-tridiagonal LU of [`crate::block::BlockLu`] (blocks of one
    /// node's unknowns, partial pivoting within a block).
    #[default]
    BlockTridiagonalLu,
}

impl Default for TransientOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            regularisation: DEFAULT_REGULARISATION,
            t_end: 2000.0,
            steady_tolerance: 1e-6,
            snapshot_times: Vec::new(),
            runaway_inertia: 1.0,
            max_steps: 1_000_000,
            linear_solver: LinearSolverKind::default(),
            components: None,
        }
    }
}

impl TransientOptions {
    /// Check the options: `rtol`, `atol`, `regularisation`, `t_end`,
    /// `steady_tolerance` and `runaway_inertia` finite and `> 0`. The error
    /// ([`TransientError::BadOption`]) names the first field that is not.
    pub fn validate(&self) -> Result<(), TransientError> {
        let positive = [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("regularisation", self.regularisation),
            ("t_end", self.t_end),
            ("steady_tolerance", self.steady_tolerance),
            ("runaway_inertia", self.runaway_inertia),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(TransientError::BadOption(format!(
                    "{name} must be finite and > 0, got {value}"
                )));
            }
        }
        Ok(())
    }

    /// Check that `t_end` is after the start `t0` (s).
    pub(crate) fn check_end_after(&self, t0: f64) -> Result<(), TransientError> {
        if self.t_end <= t0 {
            return Err(TransientError::BadOption(format!(
                "t_end = {} s is not after the start {t0} s",
                self.t_end
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_field_out_of_range() {
        assert_eq!(TransientOptions::default().validate(), Ok(()));
        let bad = TransientOptions {
            steady_tolerance: 0.0,
            ..Default::default()
        };
        match bad.validate() {
            Err(TransientError::BadOption(m)) => assert!(m.starts_with("steady_tolerance "), "{m}"),
            r => panic!("{r:?}"),
        }
    }
}
