//! The steady state next to the run's state, for the steady test
//! (docs/model.md Sec. 11.4, "The steady test").
//!
//! The steady test measures `F(y)`, and `F(y)` cannot fall below the
//! round-off of its own evaluation. In a plug (or wherever the grains creep
//! at `|v'| ≲ ε`) the stress answers to the shear rate with the viscosity
//! `μ_s P/ε`, and the shear rate is a difference of two velocities of a cell
//! width `Δ` apart: the round-off of `v` alone gives `dv/dt` a floor of
//! about `μ_s P ulp(v)/(ε ρ Δ²)`, grid-dependent and, on a fine grid, above
//! the test's tolerance while the state no longer moves (the chute on 4000
//! cells: `dv/dt` of 6e-5 m/s², changed by 1.4e-4 m/s² by a relative
//! perturbation of `v` of 4e-16).
//!
//! Once the integrator's own derivative passes the test and `F(y)` does
//! not, the driver asks instead whether `y` is within the integrator's
//! tolerance of a steady state of the same equations: a Newton iteration on
//! `F = 0` from `y`, with `J(y)`, that converges while no unknown moves by
//! more than its tolerance `atol_i + rtol |y_i|`. That state is a steady
//! state the integration cannot tell from `y`, whatever the round-off of `F`.

use crate::system::System;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

/// Steps in a row whose derivative estimate passes the steady test while
/// `F(y)` does not, before the steady state next to `y` is tried. A run
/// that converges has `F(y)` pass within one step of its estimate (the
/// shipped layer scenarios at 400 and 4000 cells); a floor of round-off
/// does not move.
pub(crate) const STALLED_STEPS: usize = 3;

/// Newton iterations allowed to converge.
const ITERATIONS: usize = 10;

/// An update below this fraction of the tolerance of every unknown ends the
/// iteration (the integrator's own Newton iteration stops at a fraction of
/// about 0.1–0.2 in its root mean square).
const CONVERGED: f64 = 1e-3;

/// The steady state of `F = 0` next to `y`: the limit of the (simplified)
/// Newton iteration `y_{k+1} = y_k − J(y)⁻¹ F(y_k)` from `y_0 = y`, if it
/// converges within [`ITERATIONS`] with every unknown `k` kept within
/// `atol[k] + rtol |y_k|` of `y`; `None` otherwise (`J` cannot be evaluated
/// or factorised, a value is not finite, the iteration leaves the tolerance
/// or does not converge). Each evaluation of `F` adds one to `evaluations`.
pub(crate) fn steady_state_near(
    sys: &System<'_>,
    y: &[f64],
    atol: &[f64],
    rtol: f64,
    evaluations: &mut usize,
) -> Option<Vec<f64>> {
    let n = y.len();
    let (col_ptr, row_idx) = sys.csc_pattern();
    let mut values = vec![0.0; row_idx.len()];
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    if !sys.jacobian_values(y, &mut values) {
        return None;
    }
    let lu = factorize_symbolic_lu(symbolic.as_ref(), Default::default()).ok()?;
    let mut numeric = NumericLu::new();
    let mut scratch = MemBuffer::new(
        lu.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
            .or(lu.solve_in_place_scratch::<f64>(1, Par::Seq)),
    );
    lu.factorize_numeric_lu(
        &mut numeric,
        SparseColMatRef::new(symbolic.as_ref(), &values),
        Par::Seq,
        MemStack::new(&mut scratch),
        Default::default(),
    )
    .ok()?;
    let lu = LuRef::new_unchecked(&lu, &numeric);
    let tolerance: Vec<f64> = y
        .iter()
        .zip(atol)
        .map(|(y, a)| a + rtol * y.abs())
        .collect();
    let mut state = y.to_vec();
    let mut delta = vec![0.0; n];
    for _ in 0..ITERATIONS {
        *evaluations += 1;
        if !sys.rhs_values(&state, &mut delta) {
            return None;
        }
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut delta, n, 1),
            Par::Seq,
            MemStack::new(&mut scratch),
        );
        let mut update: f64 = 0.0;
        for k in 0..n {
            state[k] -= delta[k];
            update = update.max(delta[k].abs() / tolerance[k]);
            let moved = (state[k] - y[k]).abs();
            if moved.is_nan() || moved > tolerance[k] {
                return None;
            }
        }
        if update <= CONVERGED {
            return Some(state);
        }
    }
    None
}
