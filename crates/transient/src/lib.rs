//! Transient driver: the incline problem from rest to steady state with the
//! BDF integrator of diffsol (docs/model.md Sec. 6).
//!
//! The discretisation is the steady solver's (vertex-centred
//! [`orientation::Grid`], face rates, flux-form momentum; see [`system`]), so
//! that at steady state the face stress is `σ_xy = ρ g sin γ (h − y_f)`
//! exactly and the end state differs from the `steady` crate's only by the
//! regularisation `ε` (`O(ε²)`) and the integration tolerances.
//!
//! # Regularisation (docs/model.md Sec. 6)
//!
//! At `v' = 0` the direction `D̄` is undefined and the μ(I) law has a yield
//! stress. The driver uses `|D|_ε = sqrt(v'^2/2 + ε^2)` and
//! `D̄_xy = (v'/2)/|D|_ε` with `ε` = [`TransientOptions::regularisation`]
//! (1/s, `> 0`). The regularised `|D|_ε` is used in the inertia number `I`
//! and as the face rate `D'` of the orientation law.
//!
//! # Integrator
//!
//! diffsol 0.19: the system is given to [`diffsol::OdeBuilder::build_from_eqn`]
//! as its own [`diffsol::OdeEquations`] (module `equations`) with matrix type
//! [`diffsol::FaerSparseMat<f64>`]: the sparsity pattern is declared from the
//! analytic structure ([`system::System::pattern`]) and the Jacobian written
//! directly into the CSC values ([`system::System::jacobian_values`]), instead
//! of letting diffsol detect the pattern by pushing NaN through the
//! Jacobian-vector product and assemble each Jacobian from one product per
//! colour (the tests check that the declared pattern is the detected one and
//! that the assembled Jacobian is the product's and matches finite
//! differences). Since a Jacobian then costs about one right-hand side, it is
//! re-evaluated every [`JACOBIAN_EVERY`] steps, and at every step for
//! [`FRESH_JACOBIAN_AFTER_FAILURE`] steps after a Newton failure. The
//! [`diffsol::Bdf`] solver factorises `I − hγJ` with
//! [`TransientOptions::linear_solver`] (by default the block-tridiagonal LU
//! of [`block`]) and is stepped one step at a time so that the steady state
//! is checked after every step ([`run`]). Snapshots are
//! taken by the BDF interpolant, not by forcing steps onto the snapshot times,
//! and go to an [`Observer`].
//!
//! # The homogeneous scene
//!
//! [`homogeneous::run_homogeneous`] integrates the orientation law alone, no
//! space, Eq. (2.2) `dA/dt = P(A, L)` for a constant velocity gradient
//! ([`orientation::HomogeneousFlow`]), with the same options, observer,
//! snapshots, endings and counters.
//!
//! # Tests
//!
//! The feature `testing` adds hooks for tests (`detected_pattern`,
//! `detected_pattern_with`, `BlockLu::block_starts`, `System::face_stress`);
//! the crate's own integration tests turn it on through a dev-dependency on
//! the crate itself.

#![warn(missing_docs)]

// A block-tridiagonal LU for diffsol's BDF, the default linear solver.
pub mod block;
// The layer's driver: `run`, the step loop, the steady and runaway checks.
mod driver;
// The hot loops compiled for the baseline CPU and for AVX2, chosen at run time.
mod kernels;
// The layer's system as diffsol `OdeEquations`.
mod equations;
// The snapshot schedule and the delivery of snapshots, shared by both drivers.
mod feed;
// The homogeneous scene: the orientation law alone, no space.
pub mod homogeneous;
// The observer of a run and what it receives.
mod observer;
// The settings of a run.
mod options;
// What a run gives back: ending, counters, errors.
mod outcome;
// The steady state next to the run's state, for the steady test.
mod settle;
// The semi-discrete system `dy/dt = F(y)`: layout, right-hand side, Jacobian.
pub mod system;
// Hooks for tests (feature `testing`).
#[cfg(feature = "testing")]
mod testing;

pub use driver::{
    rest_state, run, FRESH_JACOBIAN_AFTER_FAILURE, JACOBIAN_EVERY, JACOBIAN_EVERY_DRIVEN,
    MONITOR_EVERY, NEWTON_FAILURES_PER_STEP,
};
pub use feed::default_snapshot_times;
pub use kernels::{kernel_path, kernel_setting, KERNELS_VAR, KERNEL_PATHS};
pub use observer::{Observer, Snapshot, StepInfo, StepState};
pub use options::{LinearSolverKind, TransientOptions, DEFAULT_REGULARISATION};
pub use outcome::{Ending, RunStats, TransientError};
#[cfg(feature = "testing")]
pub use testing::{detected_pattern, detected_pattern_with};
