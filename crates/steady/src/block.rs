//! Block-tridiagonal linear solve with 6×6 blocks (block Thomas algorithm,
//! partial pivoting inside each diagonal block).

use nalgebra::{Const, LU};
use orientation::{Jac6, Sym6};

/// The factors of a [`BlockTridiagonal`]: the LU of each eliminated
/// diagonal block `D̃_i` and `C_i = D̃_i⁻¹ U_i`, for many right-hand sides.
pub(crate) struct Factored {
    lower: Vec<Jac6>,
    lu: Vec<LU<f64, Const<6>, Const<6>>>,
    c: Vec<Jac6>,
}

impl Factored {
    /// Solve `M x = rhs` with the factors. A singular pivot block gives
    /// non-finite entries, which the caller's convergence test rejects.
    pub(crate) fn solve(&self, mut rhs: Vec<Sym6>) -> Vec<Sym6> {
        let n = self.lu.len();
        // Forward: d_i = D̃_i⁻¹ (r_i − L_i d_{i−1}).
        for i in 0..n {
            let mut r = rhs[i];
            if i > 0 {
                r -= self.lower[i] * rhs[i - 1];
            }
            rhs[i] = self.lu[i]
                .solve(&r)
                .unwrap_or_else(|| Sym6::from_element(f64::NAN));
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let next = rhs[i + 1];
            rhs[i] -= self.c[i] * next;
        }
        rhs
    }
}

/// A block-tridiagonal matrix with one block row per grid node.
pub(crate) struct BlockTridiagonal {
    lower: Vec<Jac6>,
    diag: Vec<Jac6>,
    upper: Vec<Jac6>,
}

impl BlockTridiagonal {
    pub(crate) fn new(rows: usize) -> Self {
        Self {
            lower: vec![Jac6::zeros(); rows],
            diag: vec![Jac6::zeros(); rows],
            upper: vec![Jac6::zeros(); rows],
        }
    }

    pub(crate) fn set_row(&mut self, i: usize, lower: Jac6, diag: Jac6, upper: Jac6) {
        self.lower[i] = lower;
        self.diag[i] = diag;
        self.upper[i] = upper;
    }

    /// Solve `M x = rhs` ([`Self::factor`], then [`Factored::solve`]).
    pub(crate) fn solve(&self, rhs: Vec<Sym6>) -> Vec<Sym6> {
        self.factor().solve(rhs)
    }

    /// Block Thomas elimination: `D̃_i = D_i − L_i C_{i−1}` factorised and
    /// `C_i = D̃_i⁻¹ U_i`.
    pub(crate) fn factor(&self) -> Factored {
        let n = self.diag.len();
        let mut c = vec![Jac6::zeros(); n];
        let mut lu = Vec::with_capacity(n);
        for i in 0..n {
            let mut d = self.diag[i];
            if i > 0 {
                d -= self.lower[i] * c[i - 1];
            }
            let factors = d.lu();
            c[i] = factors
                .solve(&self.upper[i])
                .unwrap_or_else(|| Jac6::from_element(f64::NAN));
            lu.push(factors);
        }
        Factored {
            lower: self.lower.clone(),
            lu,
            c,
        }
    }
}
