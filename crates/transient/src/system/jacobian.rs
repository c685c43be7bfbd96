//! The analytic Jacobian `∂F/∂y`: its structural pattern, its values in the
//! CSC order of that pattern, and the Jacobian-vector product, all from the
//! same face and node derivatives.

use super::annulus::Annulus;
use super::faces::Face;
use super::System;
use orientation::{NodeJacobian, Sym6};

/// The Jacobian data at the state it was computed for, reused by every
/// Jacobian-vector product at the same state (diffsol builds the sparse
/// Jacobian from one product per colour, all at the same state).
#[derive(Clone, Debug)]
pub(super) struct JacCache {
    /// The state `y` the data are for.
    pub(super) state: Vec<f64>,
    /// Whether the data are for `state` (false after a failed evaluation).
    pub(super) valid: bool,
    /// The faces with their stress derivatives.
    pub(super) faces: Vec<Face>,
    /// The node derivatives of the orientation balance.
    pub(super) node_jac: Vec<NodeJacobian>,
}

impl System<'_> {
    /// The number of structural non-zeros of the Jacobian.
    pub fn jacobian_nonzeros(&self) -> usize {
        let mut k = 0;
        self.visit_jacobian(None, |_, _, _| k += 1);
        k
    }

    /// Fill the Jacobian cache at `y` if it is not already for `y`.
    fn ensure_jacobian(&self, y: &[f64]) -> bool {
        let mut cache = self.cache.borrow_mut();
        if cache.valid && cache.state.as_slice() == y {
            return true;
        }
        let mut w = self.work.borrow_mut();
        let w = &mut *w;
        match self.evaluate(y, w, true) {
            Ok(()) => {
                cache.state.copy_from_slice(y);
                // Swapped, not copied (some 100 kB a Jacobian at 200 cells):
                // every evaluation writes all of the work's faces and node
                // derivatives before it reads any, or (a prescribed velocity,
                // no orientation evolving) leaves both as they are in the
                // cache too.
                std::mem::swap(&mut cache.faces, &mut w.faces);
                std::mem::swap(&mut cache.node_jac, &mut w.node_jac);
                cache.valid = true;
                true
            }
            Err(d) => {
                *self.failure.borrow_mut() = Some(d);
                cache.valid = false;
                false
            }
        }
    }

    /// The Jacobian-vector product `J(y) δ` into `out`, from the analytic
    /// derivatives. Every structural dependence enters as a product (no
    /// branch on values), so a NaN in `δ` reaches every entry of `out` that
    /// structurally depends on it: this is how diffsol detects the pattern.
    pub fn jac_mul(&self, y: &[f64], delta: &[f64], out: &mut [f64]) {
        if !self.ensure_jacobian(y) {
            out.fill(f64::NAN);
            return;
        }
        let cache = self.cache.borrow();
        let p = self.problem;
        let g = p.grid();
        let n = g.cells();
        let vols = g.volumes();
        let widths = g.widths();
        let an = self.annulus.as_ref();
        let orientation_vols = g.cylinder().map_or(vols, |c| c.volumes());
        let lay = &self.layout;
        let dv = |i: usize| lay.velocity[i].map_or(0.0, |k| delta[k]);
        let da = |i: usize| {
            lay.orientation[i].map_or(Sym6::zeros(), |k| lay.components.expand_linear(&delta[k..]))
        };
        // Face perturbations: δv'_f, δ|D|_ε,f = D̄_xy δv'_f, δσ_f.
        let mut d_shear = vec![0.0; n];
        let mut d_stress = vec![0.0; n];
        let mut dv_prev = dv(0);
        let mut da_prev = da(0);
        for f in 0..n {
            let dv_next = dv(f + 1);
            let da_next = da(f + 1);
            let face = &cache.faces[f];
            let ds = match an {
                Some(an) => an.shear(f, dv_prev, dv_next),
                None => (dv_next - dv_prev) / widths[f],
            };
            d_shear[f] = ds;
            d_stress[f] = face.dstress_dshear * ds;
            if self.feedback {
                d_stress[f] += face.dstress_da.dot(&((da_prev + da_next) * 0.5));
            }
            dv_prev = dv_next;
            da_prev = da_next;
        }
        let diffusion = p.orientation.alpha > 0.0;
        #[allow(clippy::needless_range_loop)] // i indexes nodes, faces i−1 and i, and the layout
        for i in 0..=n {
            if let Some(k) = lay.velocity[i] {
                // The top stress τ is given (no perturbation), or a chute's
                // second wall's traction −v_N/ν_t.
                let right = if i < n {
                    d_stress[i]
                } else {
                    self.top_slip.map_or(0.0, |slip| -dv(n) / slip)
                };
                let left = if i > 0 {
                    d_stress[i - 1]
                } else {
                    dv(0) / p.slip
                };
                out[k] = velocity_row(an, i, n, right, left, p.bulk_density * vols[i]);
            }
            if let Some(k) = lay.orientation[i] {
                let nj = &cache.node_jac[i];
                let mut r: Sym6 = nj.diag * da(i);
                if i > 0 {
                    let ds = d_shear[i - 1];
                    r += nj.d_shear[0] * ds + nj.d_rate[0] * (cache.faces[i - 1].dbar * ds);
                    if diffusion {
                        r += da(i - 1) * nj.lower;
                    }
                }
                if i < n {
                    let ds = d_shear[i];
                    r += nj.d_shear[1] * ds + nj.d_rate[1] * (cache.faces[i].dbar * ds);
                    if diffusion {
                        r += da(i + 1) * nj.upper;
                    }
                }
                lay.components
                    .restrict(&(r / orientation_vols[i]), &mut out[k..]);
            }
        }
    }

    /// The analytic structural pattern of the Jacobian, as (row, column)
    /// pairs sorted by column then row (the order of a CSC matrix): velocity
    /// rows couple the unknowns of nodes `i−1..=i+1` (all of `v` and `A`);
    /// orientation rows couple `v` of nodes `i−1..=i+1` (through the two
    /// adjacent face rates), all of `A_i` (dense 6×6) and, when `α > 0`, the
    /// same component of `A_{i±1}`.
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        let mut nz = Vec::new();
        self.visit_jacobian(None, |row, col, _| nz.push((row, col)));
        nz
    }

    /// [`System::pattern`] as the column pointers and row indices of a CSC
    /// matrix (the pattern comes sorted by column, then row: CSC order).
    pub(crate) fn csc_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let n = self.len();
        let pattern = self.pattern();
        let mut col_ptr = vec![0; n + 1];
        for &(_, c) in &pattern {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        (col_ptr, pattern.iter().map(|&(r, _)| r).collect())
    }

    /// The Jacobian `∂F/∂y` at `y` as the values of the CSC matrix with the
    /// pattern [`System::pattern`], in that order, assembled directly from the
    /// analytic derivatives (the same ones [`System::jac_mul`] applies). On a
    /// failure of the pressure closure the values are NaN (so the Newton
    /// iteration fails and the step is retried smaller) and `false` is
    /// returned.
    pub fn jacobian_values(&self, y: &[f64], values: &mut [f64]) -> bool {
        if !self.ensure_jacobian(y) {
            values.fill(f64::NAN);
            return false;
        }
        let cache = self.cache.borrow();
        let mut k = 0;
        self.visit_jacobian(Some(&cache), |_, _, value| {
            values[k] = value;
            k += 1;
        });
        debug_assert_eq!(k, values.len(), "the values fill the pattern");
        true
    }

    /// Visit the structural entries of the Jacobian column by column, the
    /// rows of a column ascending (CSC order), with their values from `cache`
    /// (zero without one). One routine gives both the pattern and the values,
    /// so that the two cannot disagree.
    ///
    /// The unknowns of node `j` enter the residuals of nodes `j−1..=j+1` only:
    /// `v_j` through the shear rates of faces `j−1` and `j`, which carry the
    /// stresses of those faces (velocity rows) and the production terms of
    /// the nodes on either side (orientation rows); `A_j` through the face
    /// orientations of the same faces (velocity rows), the local balance of
    /// node `j` (dense 6×6) and the diffusion of the neighbours.
    fn visit_jacobian(&self, cache: Option<&JacCache>, mut emit: impl FnMut(usize, usize, f64)) {
        let p = self.problem;
        let g = p.grid();
        let n = g.cells();
        let vols = g.volumes();
        let widths = g.widths();
        let an = self.annulus.as_ref();
        let orientation_vols = g.cylinder().map_or(vols, |c| c.volumes());
        let lay = &self.layout;
        let rows = lay.components.positions();
        let diffusion = p.orientation.alpha > 0.0;
        let rho = p.bulk_density;
        // ∂v'_f/∂v_j.
        let dshear = |f: usize, j: usize| match an {
            Some(an) if j == f + 1 => an.upper[f],
            Some(an) if j == f => -an.lower[f],
            Some(_) => 0.0,
            None if j == f + 1 => 1.0 / widths[f],
            None if j == f => -1.0 / widths[f],
            None => 0.0,
        };
        // The velocity residual of node i from the face-stress derivatives
        // `dsig(f)` (faces i−1 and i) and the bed traction's `bed`.
        let vel_row = |i: usize, dsig: &dyn Fn(usize) -> f64, bed: f64, top: f64| {
            let right = if i < n { dsig(i) } else { top };
            let left = if i > 0 { dsig(i - 1) } else { bed };
            velocity_row(an, i, n, right, left, rho * vols[i])
        };
        for j in 0..=n {
            let near = j.saturating_sub(1)..=(j + 1).min(n);
            if let Some(col) = lay.velocity[j] {
                let dsig =
                    |f: usize| cache.map_or(0.0, |c| c.faces[f].dstress_dshear * dshear(f, j));
                for i in near.clone() {
                    if let Some(row) = lay.velocity[i] {
                        // Slip law: the bed traction v_0/ν_t (v_0 is an unknown only for ν_t > 0).
                        let bed = if i == 0 && j == 0 { 1.0 / p.slip } else { 0.0 };
                        // A chute's second wall: the traction −v_N/ν_t.
                        let top = match self.top_slip {
                            Some(slip) if i == n && j == n => -1.0 / slip,
                            _ => 0.0,
                        };
                        emit(row, col, cache.map_or(0.0, |_| vel_row(i, &dsig, bed, top)));
                    }
                    if let Some(row) = lay.orientation[i] {
                        let r = cache.map_or(Sym6::zeros(), |c| {
                            let nj = &c.node_jac[i];
                            let mut r = Sym6::zeros();
                            if i > 0 {
                                r += (nj.d_shear[0] + nj.d_rate[0] * c.faces[i - 1].dbar)
                                    * dshear(i - 1, j);
                            }
                            if i < n {
                                r +=
                                    (nj.d_shear[1] + nj.d_rate[1] * c.faces[i].dbar) * dshear(i, j);
                            }
                            r / orientation_vols[i]
                        });
                        for (m, &c) in rows.iter().enumerate() {
                            emit(row + m, col, r[c]);
                        }
                    }
                }
            }
            if let Some(col0) = lay.orientation[j] {
                for m in 0..rows.len() {
                    let col = col0 + m;
                    let dir = lay.components.direction(m);
                    // The face orientation is the mean of the two nodes.
                    let dsig = |f: usize| {
                        cache.map_or(0.0, |c| {
                            if j == f || j == f + 1 {
                                0.5 * c.faces[f].dstress_da.dot(&dir)
                            } else {
                                0.0
                            }
                        })
                    };
                    for i in near.clone() {
                        if let Some(row) = lay.velocity[i].filter(|_| self.feedback) {
                            emit(row, col, cache.map_or(0.0, |_| vel_row(i, &dsig, 0.0, 0.0)));
                        }
                        if let Some(row) = lay.orientation[i] {
                            if i == j {
                                let d = cache.map_or(Sym6::zeros(), |c| {
                                    c.node_jac[i].diag * dir / orientation_vols[i]
                                });
                                for (l, &r) in rows.iter().enumerate() {
                                    emit(row + l, col, d[r]);
                                }
                            } else if diffusion {
                                let value = cache.map_or(0.0, |c| {
                                    let nj = &c.node_jac[i];
                                    (if j < i { nj.lower } else { nj.upper }) / orientation_vols[i]
                                });
                                emit(row + m, col, value);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The derivative of node `i`'s velocity residual (of `N = n`) from those of
/// the stresses on its right and left (`right`, `left`), with `mass` its
/// `ρ vol_i`. In an annulus, Eq. (13.6): the face stresses weighted by
/// `r_f²`, the bed by `R_o²`, the top stress (given) without a derivative.
fn velocity_row(an: Option<&Annulus>, i: usize, n: usize, right: f64, left: f64, mass: f64) -> f64 {
    match an {
        Some(an) => {
            let right = if i < n {
                right * an.face_weight[i]
            } else {
                0.0
            };
            let left = left
                * if i > 0 {
                    an.face_weight[i - 1]
                } else {
                    an.bed_weight
                };
            (right - left) * an.inverse_mass[i]
        }
        None => (right - left) / mass,
    }
}
