//! Block-tridiagonal linear solve with 6×6 blocks (block Thomas algorithm,
//! partial pivoting inside each diagonal block).

use orientation::{Jac6, Sym6};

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

    /// Solve `M x = rhs`. A singular pivot block gives non-finite entries,
    /// which the caller's convergence test rejects.
    pub(crate) fn solve(&self, mut rhs: Vec<Sym6>) -> Vec<Sym6> {
        let n = self.diag.len();
        // Forward elimination: C_i = D̃_i⁻¹ U_i, d_i = D̃_i⁻¹ (r_i − L_i d_{i−1}).
        let mut c = vec![Jac6::zeros(); n];
        for i in 0..n {
            let (mut d, mut r) = (self.diag[i], rhs[i]);
            if i > 0 {
                d -= self.lower[i] * c[i - 1];
                r -= self.lower[i] * rhs[i - 1];
            }
            let lu = d.lu();
            c[i] = lu
                .solve(&self.upper[i])
                .unwrap_or_else(|| Jac6::from_element(f64::NAN));
            rhs[i] = lu.solve(&r).unwrap_or_else(|| Sym6::from_element(f64::NAN));
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let next = rhs[i + 1];
            rhs[i] -= c[i] * next;
        }
        rhs
    }
}
