//! A block-tridiagonal LU solver for diffsol's sparse matrices.
//!
//! The unknowns of node `i` couple only to those of nodes `i−1..=i+1`, so
//! with the state interleaved per node (see [`crate::system::Layout`]) the
//! iteration matrix `I − hγJ` is block tridiagonal with blocks of at most
//! seven rows (`v` and six components of `A`). Block LU (the block Thomas
//! algorithm, partial pivoting inside each diagonal block) costs a few small
//! dense block products per node and creates no fill outside the blocks,
//! where a general sparse LU spends most of its time on ordering, pivot
//! search and indirect addressing for a matrix this regular.
//!
//! The block partition is inferred from the sparsity pattern alone (see
//! [`BlockTridiagonalLu::set_sparsity`]), so the solver works for any matrix
//! that is block tridiagonal in its given ordering; it does not pivot across
//! blocks, which is safe for `I − hγJ` here: for small `hγ` it is close to the
//! identity, for large `hγ` its velocity part is a diffusion operator
//! (diagonally dominant) and the orientation blocks are coupled by a
//! diffusion that is diagonal.

use diffsol::{
    FaerContext, FaerSparseMat, FaerVec, LaError, LaLinearOp as LinearOp, Matrix, MatrixCommon,
    Vector,
};
use diffsol_la::LinearSolver;
use std::cell::RefCell;
use std::rc::Rc;

type Mat = FaerSparseMat<f64>;

/// A padded block, column-major: `m[c][r]` is row `r`, column `c`. Blocks
/// are stored as `P` columns (zero columns beyond the block's own size,
/// identity on the padded diagonal), so that every block operation has fixed
/// trip counts the compiler unrolls; a column holds `R ≥ P` rows, `P` rounded
/// up to the SIMD width of four, the rows beyond `P` zero throughout.
type Block<const P: usize, const R: usize> = [[f64; R]; P];
/// A padded block of a vector (entries beyond `P` are zero).
type Part<const R: usize> = [f64; R];

/// The block-tridiagonal LU for blocks of up to seven unknowns (one node of
/// the full model: `v` and six components of `A`).
pub type BlockTridiagonalLu = BlockLu<7, 8>;
/// The block-tridiagonal LU for blocks of up to four unknowns (one node of
/// the reduced model: `v`, `A_xx`, `A_yy`, `A_xy`), one SIMD register a column.
pub type BlockTridiagonalLu4 = BlockLu<4, 4>;

/// `y += m x`.
#[inline(always)]
fn mul_add<const P: usize, const R: usize>(m: &Block<P, R>, x: &Part<R>, y: &mut Part<R>) {
    for c in 0..P {
        let xc = x[c];
        for r in 0..R {
            y[r] += m[c][r] * xc;
        }
    }
}

/// `y −= m x`, the columns summed in two interleaved halves (a solve is a
/// chain of these, and two partial sums halve the chain of dependent adds).
#[inline(always)]
fn mul_sub<const P: usize, const R: usize>(m: &Block<P, R>, x: &Part<R>, y: &mut Part<R>) {
    let mut even = [0.0; R];
    let mut odd = [0.0; R];
    for c in (0..P).step_by(2) {
        let xc = x[c];
        for r in 0..R {
            even[r] += m[c][r] * xc;
        }
    }
    for c in (1..P).step_by(2) {
        let xc = x[c];
        for r in 0..R {
            odd[r] += m[c][r] * xc;
        }
    }
    for r in 0..R {
        y[r] -= even[r] + odd[r];
    }
}

/// `y −= mᵀ x`.
#[inline(always)]
fn mul_sub_transpose<const P: usize, const R: usize>(
    m: &Block<P, R>,
    x: &Part<R>,
    y: &mut Part<R>,
) {
    for c in 0..P {
        let mut s = 0.0;
        for r in 0..R {
            s += m[c][r] * x[r];
        }
        y[c] -= s;
    }
}

/// `d −= a b` (`b` dense: the columns of `a` are combined whole, vectorised).
#[inline(always)]
fn mul_sub_assign<const P: usize, const R: usize>(
    a: &Block<P, R>,
    b: &Block<P, R>,
    d: &mut Block<P, R>,
) {
    for c in 0..P {
        let mut lw = [0.0; R];
        for j in 0..P {
            let x = b[c][j];
            for r in 0..R {
                lw[r] += a[j][r] * x;
            }
        }
        for r in 0..R {
            d[c][r] -= lw[r];
        }
    }
}

/// `a b`, skipping the zero entries of `b` (the off-diagonal blocks of
/// the matrix are mostly zero: a node's orientation couples to its
/// neighbours' through one diffusion entry per component).
#[inline(always)]
fn mat_mul<const P: usize, const R: usize>(a: &Block<P, R>, b: &Block<P, R>) -> Block<P, R> {
    let mut out = [[0.0; R]; P];
    for c in 0..P {
        for j in 0..P {
            let x = b[c][j];
            if x != 0.0 {
                for r in 0..R {
                    out[c][r] += a[j][r] * x;
                }
            }
        }
    }
    out
}

/// Invert `a` in place: a block of four by its cofactors where that is
/// accurate (see [`invert4_by_cofactors`]), else with partial pivoting
/// ([`invert_pivoted`]).
#[inline(always)]
fn invert_in_place<const P: usize, const R: usize>(a: &mut Block<P, R>) {
    if !(P == 4 && invert4_by_cofactors(a)) {
        invert_pivoted(a);
    }
}

/// The smallest `|det A| / Π_i |row_i|` (Hadamard's ratio, 1 for orthogonal
/// rows, 0 for singular blocks) that [`invert4_by_cofactors`] accepts.
const COFACTOR_HADAMARD_RATIO: f64 = 1e-6;

/// Invert the leading 4×4 of `a` (the whole block when `P = 4`) by its
/// cofactors, unless the block is near singular by Hadamard's ratio
/// ([`COFACTOR_HADAMARD_RATIO`]); then leave `a` as it was and return
/// `false`.
///
/// Why: the factorisation is a chain, each block's Schur complement waiting
/// on the previous block's inverse, so the inverse's latency is the
/// factorisation's. Gauss–Jordan is four dependent pivot steps, each a
/// division and an elimination; the cofactor form computes its twelve 2×2
/// minors at once and divides once. It loses digits to cancellation where
/// the block is ill-conditioned; those go to pivoting. (The inverse forms a
/// Newton iteration matrix: a relative error far below the Jacobian's own
/// staleness does not matter.)
#[inline(always)]
fn invert4_by_cofactors<const P: usize, const R: usize>(a: &mut Block<P, R>) -> bool {
    // m(i, j): row i, column j (blocks are stored by columns).
    let m = |i: usize, j: usize| a[j][i];
    let s0 = m(0, 0) * m(1, 1) - m(1, 0) * m(0, 1);
    let s1 = m(0, 0) * m(1, 2) - m(1, 0) * m(0, 2);
    let s2 = m(0, 0) * m(1, 3) - m(1, 0) * m(0, 3);
    let s3 = m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2);
    let s4 = m(0, 1) * m(1, 3) - m(1, 1) * m(0, 3);
    let s5 = m(0, 2) * m(1, 3) - m(1, 2) * m(0, 3);
    let c5 = m(2, 2) * m(3, 3) - m(3, 2) * m(2, 3);
    let c4 = m(2, 1) * m(3, 3) - m(3, 1) * m(2, 3);
    let c3 = m(2, 1) * m(3, 2) - m(3, 1) * m(2, 2);
    let c2 = m(2, 0) * m(3, 3) - m(3, 0) * m(2, 3);
    let c1 = m(2, 0) * m(3, 2) - m(3, 0) * m(2, 2);
    let c0 = m(2, 0) * m(3, 1) - m(3, 0) * m(2, 1);
    let det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    let d = 1.0 / det;
    // inv[i][j]: row i, column j of the inverse.
    let inv = [
        [
            (m(1, 1) * c5 - m(1, 2) * c4 + m(1, 3) * c3) * d,
            (-m(0, 1) * c5 + m(0, 2) * c4 - m(0, 3) * c3) * d,
            (m(3, 1) * s5 - m(3, 2) * s4 + m(3, 3) * s3) * d,
            (-m(2, 1) * s5 + m(2, 2) * s4 - m(2, 3) * s3) * d,
        ],
        [
            (-m(1, 0) * c5 + m(1, 2) * c2 - m(1, 3) * c1) * d,
            (m(0, 0) * c5 - m(0, 2) * c2 + m(0, 3) * c1) * d,
            (-m(3, 0) * s5 + m(3, 2) * s2 - m(3, 3) * s1) * d,
            (m(2, 0) * s5 - m(2, 2) * s2 + m(2, 3) * s1) * d,
        ],
        [
            (m(1, 0) * c4 - m(1, 1) * c2 + m(1, 3) * c0) * d,
            (-m(0, 0) * c4 + m(0, 1) * c2 - m(0, 3) * c0) * d,
            (m(3, 0) * s4 - m(3, 1) * s2 + m(3, 3) * s0) * d,
            (-m(2, 0) * s4 + m(2, 1) * s2 - m(2, 3) * s0) * d,
        ],
        [
            (-m(1, 0) * c3 + m(1, 1) * c1 - m(1, 2) * c0) * d,
            (m(0, 0) * c3 - m(0, 1) * c1 + m(0, 2) * c0) * d,
            (-m(3, 0) * s3 + m(3, 1) * s1 - m(3, 2) * s0) * d,
            (m(2, 0) * s3 - m(2, 1) * s1 + m(2, 2) * s0) * d,
        ],
    ];
    // Hadamard: |det| ≤ Π |row_i|, with equality for orthogonal rows (a NaN
    // fails the test too).
    let mut rows = 1.0;
    for i in 0..4 {
        rows *= m(i, 0) * m(i, 0) + m(i, 1) * m(i, 1) + m(i, 2) * m(i, 2) + m(i, 3) * m(i, 3);
    }
    let accepted = det * det >= COFACTOR_HADAMARD_RATIO * COFACTOR_HADAMARD_RATIO * rows;
    if !accepted {
        return false;
    }
    for (j, column) in a.iter_mut().enumerate().take(4) {
        for (i, x) in column.iter_mut().enumerate().take(4) {
            *x = inv[i][j];
        }
    }
    true
}

/// Invert `a` in place by Gauss–Jordan elimination with partial pivoting.
///
/// The elimination runs on the transpose `aᵀ` (the stored columns of `a`
/// are its rows, so that every row operation is a whole vectorised column;
/// pivoting rows of `aᵀ` is pivoting columns of `a`, as stable), in place:
/// the inverse of the row-permuted `aᵀ` is built over it and the permutation
/// undone by swapping its columns back in reverse order. The result,
/// `(aᵀ)⁻¹` row by row, is `a⁻¹` column by column. A singular block gives
/// non-finite entries, so the Newton iteration that uses it fails and the
/// step is retried smaller.
fn invert_pivoted<const P: usize, const R: usize>(a: &mut Block<P, R>) {
    let mut perm = [0usize; P];
    for j in 0..P {
        let mut p = j;
        let mut big = a[j][j].abs();
        for (i, row) in a.iter().enumerate().skip(j + 1) {
            if row[j].abs() > big {
                big = row[j].abs();
                p = i;
            }
        }
        perm[j] = p;
        a.swap(j, p);
        let d = 1.0 / a[j][j];
        a[j][j] = 1.0;
        for x in a[j].iter_mut() {
            *x *= d;
        }
        let pivot = a[j];
        for (i, row) in a.iter_mut().enumerate() {
            if i != j {
                let f = row[j];
                row[j] = 0.0;
                for (x, p) in row.iter_mut().zip(&pivot) {
                    *x -= f * p;
                }
            }
        }
    }
    for j in (0..P).rev() {
        let p = perm[j];
        if p != j {
            for row in a.iter_mut() {
                row.swap(j, p);
            }
        }
    }
}

/// The entry `(row, column)` of the BDF matrix that carries the step factor
/// `c` when the Jacobian is handed over directly (see [`SharedJacobian`]).
pub(crate) const MARKER: (usize, usize) = (0, 1);

/// The Jacobian `J` of the right-hand side, handed from the equations to the
/// solver directly instead of through diffsol's matrix `I − cJ`.
///
/// diffsol's BDF forms its iteration matrix `I − cJ` (`c = hγ`) with a general
/// sparse `scale_add` every time it refactorises (whenever the step or the
/// order changes), and the solver then copies it into its blocks. With a
/// shared Jacobian the equations declare to diffsol a Jacobian with the single
/// entry [`MARKER`] of value −1, so that diffsol's matrix is the identity plus
/// `c` at the marker (formed in `O(n)`), while the true `J` (pattern and
/// values in CSC order) is written here at every Jacobian evaluation; the
/// solver reads `c` off the marker and writes `I − cJ` straight into its
/// blocks. The values are those diffsol's matrix would hold, to round-off.
#[derive(Debug, Default)]
pub(crate) struct SharedJacobian {
    /// Column pointers of the CSC pattern of `J`.
    pub(crate) col_ptr: Vec<usize>,
    /// Row indices of the CSC pattern of `J`.
    pub(crate) row_idx: Vec<usize>,
    /// The values of `J` in CSC order, from the last Jacobian evaluation.
    pub(crate) values: RefCell<Vec<f64>>,
}

/// Block-tridiagonal LU factorisation of a [`FaerSparseMat`], a
/// [`LinearSolver`] for diffsol's BDF.
///
/// With `M = L̃ Ũ`, `L̃` block lower bidiagonal (diagonal `D'_k`,
/// sub-diagonal `L_k`) and `Ũ` unit block upper bidiagonal (`W_k`), the
/// Schur complements are `D'_k = D_k − L_k W_{k−1}` and
/// `W_k = D'_k⁻¹ U_k`. The inverses `D'_k⁻¹` are kept explicitly (a pivoted
/// Gauss–Jordan inversion of each block): a solve is then three small
/// matrix–vector products per block.
///
/// Generic over the padded block size `P` (rows `R`); see
/// [`BlockTridiagonalLu`] and [`BlockTridiagonalLu4`].
pub struct BlockLu<const P: usize, const R: usize> {
    /// Block `k` holds the unknowns `starts[k]..starts[k + 1]`.
    starts: Vec<usize>,
    /// The matrix: the diagonal blocks `D_k` (identity on the padding), then
    /// the sub-diagonal blocks `L_k` (`L_0` is zero), then the
    /// super-diagonal blocks `U_k` (the last is zero); see [`Self::diag`].
    matrix: Vec<Block<P, R>>,
    /// `D'_k⁻¹`.
    dinv: Vec<Block<P, R>>,
    /// `W_k = D'_k⁻¹ U_k`.
    w: Vec<Block<P, R>>,
    /// `G_k = D'_k⁻¹ L_k`, so that the forward sweep of a solve has one
    /// block product on its chain of dependences instead of two.
    g: Vec<Block<P, R>>,
    /// Where each stored entry of the CSC matrix goes in `matrix`, as an
    /// index into its entries (so the scatter is one store per entry).
    map: Vec<usize>,
    /// Padded work vector of a solve.
    work: RefCell<Vec<Part<R>>>,
    /// The matrix diffsol evaluates the operator into.
    a: Option<Mat>,
    /// The Jacobian handed over directly, if any (see [`SharedJacobian`]).
    shared: Option<Rc<SharedJacobian>>,
    /// With a shared Jacobian: the index of [`MARKER`] in the values of `a`.
    marker: usize,
    /// With a shared Jacobian: where each diagonal entry goes in `matrix`.
    diag_places: Vec<usize>,
}

impl<const P: usize, const R: usize> Default for BlockLu<P, R> {
    fn default() -> Self {
        Self {
            starts: Vec::new(),
            matrix: Vec::new(),
            dinv: Vec::new(),
            w: Vec::new(),
            g: Vec::new(),
            map: Vec::new(),
            work: RefCell::new(Vec::new()),
            a: None,
            shared: None,
            marker: 0,
            diag_places: Vec::new(),
        }
    }
}

impl<const P: usize, const R: usize> BlockLu<P, R> {
    /// A solver that takes `J` from `shared` and only `c` from diffsol's
    /// matrix (see [`SharedJacobian`]).
    pub(crate) fn with_shared_jacobian(shared: Rc<SharedJacobian>) -> Self {
        Self {
            shared: Some(shared),
            ..Default::default()
        }
    }

    /// The inferred block partition: block `k` is `starts[k]..starts[k + 1]`
    /// (feature `testing`).
    #[cfg(feature = "testing")]
    pub fn block_starts(&self) -> &[usize] {
        &self.starts
    }

    fn blocks(&self) -> usize {
        self.starts.len() - 1
    }

    /// `D_k`.
    fn diag(&self, k: usize) -> &Block<P, R> {
        &self.matrix[k]
    }

    /// `L_k`.
    fn lower(&self, k: usize) -> &Block<P, R> {
        &self.matrix[self.blocks() + k]
    }

    /// `U_k`.
    fn upper(&self, k: usize) -> &Block<P, R> {
        &self.matrix[2 * self.blocks() + k]
    }

    /// The block-tridiagonal partition of an `n × n` pattern (given by its
    /// CSC arrays) with the fewest blocks of at most `P` unknowns
    /// (every padded block costs the same), `None` if there is none.
    ///
    /// With `hi(r)` the largest index coupled to `r` (by row or by column),
    /// blocks `…, [s_k, s_{k+1}), …` make the matrix block tridiagonal iff
    /// `hi(r) < s_{k+2}` for every `r` in block `k` (the lower side follows
    /// by symmetry of the coupling). A dynamic programme over (end, size of
    /// the last block) finds the partition: appending a block of size `b'`
    /// after a last block `[e − b, e)` is allowed iff
    /// `max hi([e − b, e)) < e + b'`.
    fn partition(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Option<Vec<usize>> {
        if n == 0 {
            return Some(vec![0]);
        }
        let mut hi: Vec<usize> = (0..n).collect();
        for c in 0..n {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                hi[r] = hi[r].max(c);
                hi[c] = hi[c].max(r);
            }
        }
        const NONE: usize = usize::MAX;
        // count[e][b]: fewest blocks covering 0..e with a last block of size b.
        let mut count = vec![vec![NONE; P + 1]; n + 1];
        let mut back = vec![vec![0u8; P + 1]; n + 1];
        for (b, row) in count.iter_mut().enumerate().take(P.min(n) + 1).skip(1) {
            row[b] = 1;
        }
        for e in 1..n {
            for b in 1..=P.min(e) {
                if count[e][b] == NONE {
                    continue;
                }
                let reach = hi[e - b..e].iter().max().expect("non-empty block") + 1;
                for next in 1..=P.min(n - e) {
                    if reach <= e + next && count[e][b] + 1 < count[e + next][next] {
                        count[e + next][next] = count[e][b] + 1;
                        back[e + next][next] = b as u8;
                    }
                }
            }
        }
        let mut b = (1..=P.min(n))
            .filter(|&b| count[n][b] != NONE)
            .min_by_key(|&b| count[n][b])?;
        let mut starts = vec![n];
        let mut e = n;
        while e > 0 {
            let prev = back[e][b] as usize;
            e -= b;
            starts.push(e);
            b = prev;
        }
        starts.reverse();
        Some(starts)
    }

    crate::kernels::dispatch! {
        /// Factor: `D'_k⁻¹` and `W_k` from the blocks (which are left as they
        /// are, so that the entries outside the pattern stay zero without
        /// clearing them for every factorisation).
        fn factor / factor_avx2 = factor_kernel(&mut self)
    }

    /// The body of [`Self::factor`].
    #[inline(always)]
    fn factor_kernel(&mut self) {
        let nb = self.blocks();
        for k in 0..nb {
            let mut d = *self.diag(k);
            if k > 0 {
                mul_sub_assign(self.lower(k), &self.w[k - 1], &mut d);
            }
            invert_in_place(&mut d);
            self.dinv[k] = d;
            if k > 0 {
                self.g[k] = mat_mul(&self.dinv[k], self.lower(k));
            }
            if k + 1 < nb {
                self.w[k] = mat_mul(&self.dinv[k], self.upper(k));
            }
        }
    }

    /// Copy `x` into the padded work vector.
    ///
    /// A full block (`P` unknowns, all but the odd wall node) is copied with
    /// a length known at compile time, which the compiler inlines; a loop
    /// over a length known only at run time, as for the others, becomes a
    /// library `memcpy` call, which costs more than the copy of a block.
    #[inline(always)]
    fn load(&self, x: &[f64], work: &mut [Part<R>]) {
        for (k, part) in work.iter_mut().enumerate() {
            let (s, e) = (self.starts[k], self.starts[k + 1]);
            *part = [0.0; R];
            if e - s == P {
                part[..P].copy_from_slice(&x[s..s + P]);
            } else {
                for (p, &v) in part.iter_mut().zip(&x[s..e]) {
                    *p = v;
                }
            }
        }
    }

    /// Copy the padded work vector back into `x` (full blocks as in
    /// [`Self::load`]).
    #[inline(always)]
    fn store(&self, work: &[Part<R>], x: &mut [f64]) {
        for (k, part) in work.iter().enumerate() {
            let (s, e) = (self.starts[k], self.starts[k + 1]);
            if e - s == P {
                x[s..s + P].copy_from_slice(&part[..P]);
            } else {
                for (v, &p) in x[s..e].iter_mut().zip(part) {
                    *v = p;
                }
            }
        }
    }

    crate::kernels::dispatch! {
        /// Solve `M x = r` in place: `y_k = D'_k⁻¹ r_k − G_k y_{k−1}`, then
        /// `x_k = y_k − W_k x_{k+1}`.
        fn solve / solve_avx2 = solve_kernel(&self, x: &mut [f64])
    }

    /// The body of [`Self::solve`].
    #[inline(always)]
    fn solve_kernel(&self, x: &mut [f64]) {
        let nb = self.blocks();
        let mut work = self.work.borrow_mut();
        let w = &mut work[..];
        self.load(x, w);
        let mut prev: Part<R> = [0.0; R];
        for (k, part) in w.iter_mut().enumerate() {
            // D'_k⁻¹ r_k does not wait for y_{k−1}.
            let mut y = [0.0; R];
            mul_add(&self.dinv[k], part, &mut y);
            if k > 0 {
                mul_sub(&self.g[k], &prev, &mut y);
            }
            *part = y;
            prev = y;
        }
        for k in (0..nb.saturating_sub(1)).rev() {
            let next = w[k + 1];
            mul_sub(&self.w[k], &next, &mut w[k]);
        }
        self.store(w, x);
    }

    /// Solve `Mᵀ x = r` in place: `Mᵀ = Ũᵀ L̃ᵀ`, so first
    /// `z_k = r_k − W_{k−1}ᵀ z_{k−1}`, then
    /// `x_k = D'_k⁻ᵀ (z_k − L_{k+1}ᵀ x_{k+1})`.
    fn solve_transpose(&self, x: &mut [f64]) {
        let nb = self.blocks();
        let mut work = self.work.borrow_mut();
        let w = &mut work[..];
        self.load(x, w);
        for k in 1..nb {
            let prev = w[k - 1];
            mul_sub_transpose(&self.w[k - 1], &prev, &mut w[k]);
        }
        for k in (0..nb).rev() {
            let mut t = w[k];
            if k + 1 < nb {
                mul_sub_transpose(self.lower(k + 1), &w[k + 1], &mut t);
            }
            let mut y = [0.0; R];
            mul_sub_transpose(&self.dinv[k], &t, &mut y);
            w[k] = y.map(|v| -v);
        }
        self.store(w, x);
    }
}

impl<const P: usize, const R: usize> LinearSolver<Mat> for BlockLu<P, R> {
    /// Infer the block partition from the pattern and map the entries of the
    /// CSC matrix onto the blocks.
    ///
    /// # Panics
    ///
    /// If the pattern is not block tridiagonal with blocks of at most `P`
    /// unknowns.
    fn set_sparsity<C: LinearOp<V = FaerVec<f64>, T = f64, M = Mat, C = FaerContext>>(
        &mut self,
        op: &C,
    ) {
        let n = op.nrows();
        let a = Mat::new_from_sparsity(n, op.ncols(), op.sparsity(), *op.context());
        let shared = self.shared.clone();
        let own;
        let (col_ptr, row_idx) = match &shared {
            Some(s) => (&s.col_ptr[..], &s.row_idx[..]),
            None => {
                own = a.inner()[0]
                    .symbolic()
                    .to_owned()
                    .expect("copy of the pattern");
                (own.col_ptr(), own.row_idx())
            }
        };
        self.starts = Self::partition(n, col_ptr, row_idx).unwrap_or_else(|| {
            panic!(
                "block-tridiagonal LU: the matrix is not block tridiagonal with blocks of at most {P} unknowns; use faer's sparse LU"
            )
        });
        let nb = self.blocks();
        let mut block_of = vec![0; n];
        for k in 0..nb {
            block_of[self.starts[k]..self.starts[k + 1]].fill(k);
        }
        self.map.clear();
        for c in 0..n {
            let kc = block_of[c];
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let kr = block_of[r];
                let (i, j) = (r - self.starts[kr], c - self.starts[kc]);
                let block = match kc as isize - kr as isize {
                    0 => kr,
                    -1 => nb + kr,
                    1 => 2 * nb + kr,
                    _ => unreachable!("the partition is block tridiagonal"),
                };
                self.map.push((block * P + j) * R + i);
            }
        }
        self.matrix = vec![[[0.0; R]; P]; 3 * nb];
        for k in 0..nb {
            // Identity on the padding, so that D'_k stays invertible there.
            let b = self.starts[k + 1] - self.starts[k];
            for r in b..P {
                self.matrix[k][r][r] = 1.0;
            }
        }
        if shared.is_some() {
            let pattern = a.inner()[0].symbolic();
            let (m_row, m_col) = MARKER;
            let column = pattern.col_ptr()[m_col]..pattern.col_ptr()[m_col + 1];
            self.marker = column
                .clone()
                .find(|&k| pattern.row_idx()[k] == m_row)
                .expect("the BDF matrix holds the marker entry");
            // I − cJ is written as −cJ on the pattern of J, then 1 added on the
            // diagonal: every diagonal entry must be in the pattern (else the
            // additions would pile up over the factorisations).
            self.diag_places = (0..n)
                .map(|r| {
                    assert!(
                        row_idx[col_ptr[r]..col_ptr[r + 1]].contains(&r),
                        "block-tridiagonal LU: the shared Jacobian pattern lacks the diagonal entry {r}"
                    );
                    let k = block_of[r];
                    let j = r - self.starts[k];
                    (k * P + j) * R + j
                })
                .collect();
        }
        self.dinv = vec![[[0.0; R]; P]; nb];
        self.w = vec![[[0.0; R]; P]; nb];
        self.g = vec![[[0.0; R]; P]; nb];
        self.work = RefCell::new(vec![[0.0; R]; nb]);
        self.a = Some(a);
    }

    fn set_linearisation<C: LinearOp<V = FaerVec<f64>, T = f64, M = Mat, C = FaerContext>>(
        &mut self,
        op: &C,
    ) {
        let a = self
            .a
            .as_mut()
            .expect("set_sparsity before set_linearisation");
        op.matrix_inplace(a);
        let values = a.inner()[0].val();
        let flat = self.matrix.as_flattened_mut().as_flattened_mut();
        match &self.shared {
            None => {
                for (&place, &v) in self.map.iter().zip(values) {
                    flat[place] = v;
                }
            }
            Some(shared) => {
                // diffsol's matrix is I + c e_r e_cᵀ at the marker: M = I − cJ.
                let c = values[self.marker];
                let jac = shared.values.borrow();
                for (&place, &v) in self.map.iter().zip(jac.iter()) {
                    flat[place] = -c * v;
                }
                for &place in &self.diag_places {
                    flat[place] += 1.0;
                }
            }
        }
        self.factor();
    }

    fn solve_in_place(&self, b: &mut FaerVec<f64>) -> Result<(), LaError> {
        b.for_each_batch_host([], |x, [], _| self.solve(x));
        Ok(())
    }

    fn solve_transpose_in_place(&self, b: &mut FaerVec<f64>) -> Result<(), LaError> {
        b.for_each_batch_host([], |x, [], _| self.solve_transpose(x));
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // i, j, c, k index rows and columns of blocks
mod tests {
    use super::*;

    /// A block-tridiagonal matrix of `nb` blocks of `P` unknowns (the last
    /// of `P − 1`, as at a wall node), diagonally dominant, with
    /// pseudo-random entries from `seed`, ready to factor.
    fn random_lu<const P: usize, const R: usize>(nb: usize, seed: u64) -> BlockLu<P, R> {
        let mut state = seed;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut starts: Vec<usize> = (0..nb).map(|k| P * k).collect();
        starts.push(P * nb - 1);
        let size = |k: usize| starts[k + 1] - starts[k];
        let mut matrix = vec![[[0.0; R]; P]; 3 * nb];
        for k in 0..nb {
            for c in 0..P {
                for r in 0..P {
                    let inside = r < size(k) && c < size(k);
                    matrix[k][c][r] = match (inside, r == c) {
                        (true, true) => 4.0 * P as f64 + uniform(),
                        (true, false) => uniform(),
                        // The padding: identity on the diagonal.
                        (false, true) => 1.0,
                        (false, false) => 0.0,
                    };
                    if k > 0 && r < size(k) && c < size(k - 1) {
                        matrix[nb + k][c][r] = uniform();
                    }
                    if k + 1 < nb && r < size(k) && c < size(k + 1) {
                        matrix[2 * nb + k][c][r] = uniform();
                    }
                }
            }
        }
        BlockLu {
            matrix,
            dinv: vec![[[0.0; R]; P]; nb],
            w: vec![[[0.0; R]; P]; nb],
            g: vec![[[0.0; R]; P]; nb],
            work: RefCell::new(vec![[0.0; R]; nb]),
            starts,
            ..Default::default()
        }
    }

    /// Factor and solve a random matrix on the baseline path, check that it
    /// solves the system, and, where the CPU has AVX2, that the AVX2 path
    /// gives the same bits (blocks of four invert by their cofactors,
    /// larger ones with pivoting).
    fn both_paths_alike<const P: usize, const R: usize>() {
        let nb = 50;
        let mut lu = random_lu::<P, R>(nb, 7);
        lu.factor_kernel();
        let n = lu.starts[nb];
        let rhs: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 - 5.0) / 3.0).collect();
        let mut x = rhs.clone();
        lu.solve_kernel(&mut x);
        let mut worst: f64 = 0.0;
        for k in 0..nb {
            for r in 0..lu.starts[k + 1] - lu.starts[k] {
                let mut mx = 0.0;
                for (block, kc) in [(k, k), (nb + k, k.wrapping_sub(1)), (2 * nb + k, k + 1)] {
                    if kc < nb {
                        for c in 0..lu.starts[kc + 1] - lu.starts[kc] {
                            mx += lu.matrix[block][c][r] * x[lu.starts[kc] + c];
                        }
                    }
                }
                worst = worst.max((mx - rhs[lu.starts[k] + r]).abs());
            }
        }
        assert!(worst < 1e-13, "blocks of {P}: residual {worst}");
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::detected() {
            let mut wide = random_lu::<P, R>(nb, 7);
            // SAFETY: the CPU has AVX2 and FMA.
            unsafe { wide.factor_avx2() };
            let bits = |b: &[Block<P, R>]| -> Vec<u64> {
                b.as_flattened()
                    .as_flattened()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect()
            };
            assert_eq!(bits(&wide.dinv), bits(&lu.dinv), "blocks of {P}");
            assert_eq!(bits(&wide.w), bits(&lu.w), "blocks of {P}");
            assert_eq!(bits(&wide.g), bits(&lu.g), "blocks of {P}");
            let mut y = rhs.clone();
            // SAFETY: as above.
            unsafe { wide.solve_avx2(&mut y) };
            let bits = |v: &[f64]| -> Vec<u64> { v.iter().map(|v| v.to_bits()).collect() };
            assert_eq!(bits(&y), bits(&x), "blocks of {P}");
            return;
        }
        eprintln!("no AVX2 on this CPU: only the baseline path is checked");
    }

    #[test]
    fn both_compilations_of_the_kernels_factor_and_solve_alike() {
        both_paths_alike::<4, 4>();
        both_paths_alike::<7, 8>();
    }

    /// `max |A B − I|` for blocks of four.
    fn residual(a: &Block<4, 4>, inv: &Block<4, 4>) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                let e: f64 = (0..4).map(|k| a[k][i] * inv[j][k]).sum();
                worst = worst.max((e - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        worst
    }

    #[test]
    fn blocks_of_four_invert_by_cofactors_or_by_pivoting() {
        // Well conditioned, with a zero diagonal entry that elimination
        // without exchanges could not take as a pivot.
        let a: Block<4, 4> = [
            [0.0, 2.0, 0.5, -1.0],
            [1.0, 0.0, 0.3, 0.2],
            [0.4, -0.7, 3.0, 0.1],
            [0.2, 0.1, -0.5, 1.5],
        ];
        let mut inv = a;
        assert!(invert4_by_cofactors(&mut inv));
        assert!(residual(&a, &inv) < 1e-15, "{:e}", residual(&a, &inv));
        // Rows parallel to 1e-9 (κ ≈ 3e11): Hadamard's ratio sends it to
        // pivoting, which leaves `I − A A⁻¹` at LAPACK's level (numpy's
        // `inv` gives 7.6e-6 here), below κ ε ≈ 6e-5.
        let mut near: Block<4, 4> = a;
        for c in 0..4 {
            near[c][3] = near[c][1] * (1.0 + 1e-9) + if c == 0 { 1e-9 } else { 0.0 };
        }
        let mut inv = near;
        assert!(!invert4_by_cofactors(&mut inv));
        assert_eq!(inv, near, "a refused block is left as it was");
        invert_in_place(&mut inv);
        assert!(residual(&near, &inv) < 2e-5, "{:e}", residual(&near, &inv));
        // A singular block gives non-finite entries (the Newton iteration
        // that uses them fails and the step is retried smaller).
        let mut singular = a;
        singular[2] = singular[1];
        invert_in_place(&mut singular);
        assert!(singular.iter().flatten().any(|x| !x.is_finite()));
    }
}
