//! The settings of a run ([`TransientOptions`]) with their defaults and
//! their check, and the choice of linear solver ([`LinearSolverKind`]).

use crate::system::Components;
use crate::TransientError;

/// The default regularisation `ε` (1/s) of `|D|_ε = sqrt(D:D + ε²)`.
///
/// The end state differs from the unregularised steady state by `O(ε²/D'²)`,
/// below the integration tolerance for the paper's flows at both 1e-6 and
/// 1e-5 (measured: `|Δv|/v_max` 5.5e-8 and 7.0e-8, `|ΔA|` 7.5e-8 and 9.4e-8
/// at 200 cells, rtol 1e-6). But the start from rest sends a yield front
/// through the layer, every face crossing the kink at `|v'| ~ ε` in turn, and
/// the sharper the kink the more the Newton iteration fails there on fine
/// grids: the paper case at 1600 cells takes 962 steps at ε = 1e-6 and 412
/// at 1e-5; at 4000 cells 417 steps at 1e-5, while at 1e-6 the start stalls
/// (over 57,000 steps by t = 5e-9 s); nine of ten paper and dense cases at
/// 1600 cells are cheaper at 1e-5.
pub const DEFAULT_REGULARISATION: f64 = 1e-5;

/// Settings of a transient run.
#[derive(Clone, Debug, PartialEq)]
pub struct TransientOptions {
    /// Relative tolerance of the BDF error control.
    pub rtol: f64,
    /// Absolute tolerance of the BDF error control, in the units of each
    /// unknown: m/s for velocities, 1 for orientation components.
    pub atol: f64,
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, `> 0`), MODEL.md Sec. 6.
    pub regularisation: f64,
    /// Time at which to stop if no steady state was found before (s).
    pub t_end: f64,
    /// Threshold of the scaled time derivative below which the state counts
    /// as steady (see the crate documentation).
    pub steady_tolerance: f64,
    /// Times (s) at which the observer receives a snapshot; empty for the default
    /// [`crate::default_snapshot_times`]. Times at or before the start are skipped.
    pub snapshot_times: Vec<f64>,
    /// Largest face inertia number before the runaway check (see [`crate::run`]).
    pub runaway_inertia: f64,
    /// Cap on the number of BDF steps (diffsol's default of 5000 is far too
    /// small for a run to steady state).
    pub max_steps: usize,
    /// The linear solver of the Newton iteration.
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
            t_end: 1e5,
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
