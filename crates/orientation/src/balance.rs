//! The orientation balance (2.6) on a 1D grid in conservative flux form,
//! with the jump condition (2.18) at the walls.
//!
//! For a shear `v = v(y) i` the law is `∂A/∂t = P(A, v') + ∂/∂y(α D' ∂A/∂y)`.
//! Integrated over the control volume of node `i`:
//!
//! `vol_i dA_i/dt = vol_i [v'_i F(A_i) − D'_i ψ (A_i − I/3)] + G_{i+1/2} − G_{i−1/2}`,
//!
//! with `F` the flow part of the production at unit shear, node rates the
//! volume-weighted averages of the face rates, and face fluxes
//! `G_{i+1/2} = α D'_{i+1/2} (A_{i+1} − A_i)/Δ_{i+1/2}`. Every term is linear
//! in `A` per component except the alignment term, so the trace is conserved
//! to round-off.
//!
//! At a wall, the jump condition (2.18), `A − A_s = −ν D' ∂A/∂n`, turns the
//! wall flux into `α (A_w − A_s)/ν` leaving the layer: `D'` cancels, so the
//! bed flux needs no shear rate at the wall itself.
//!
//! On an annular grid ([`Grid::cylinder`], docs/model.md Sec. 13.7) the
//! volumes are `∫ r dr`, every flux (the wall fluxes too) is weighted by its
//! radius, and the curvature sources (13.4) join the node terms at the node
//! rate. A plane grid takes none of these, and its numbers are unchanged.

use crate::cylinder::curvature_matrix;
use crate::grid::Grid;
use crate::production::{simple_shear_production, unit_simple_shear, FlowProduction, GrainShape};
use crate::tensor::{Jac6, Sym6, SymTensor};

/// Orientation condition at a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallCondition {
    /// `ν = 0`: the grains at the wall take the wall tensor `A_s` (Dirichlet).
    Fixed(SymTensor),
    /// The jump condition (2.18) with `ν > 0` (m·s) and wall tensor `A_s`.
    Jump {
        /// Jump coefficient `ν` (m·s), `> 0`.
        nu: f64,
        /// Wall orientation `A_s`.
        wall: SymTensor,
    },
    /// No orientational flux through the wall, `∂A/∂n = 0` (a free surface, Eq. 4.6).
    ZeroFlux,
}

impl WallCondition {
    /// The condition's name, as a scenario's `physics.wall_condition`
    /// spells it: `dirichlet`, `jump` or `zero_flux`.
    pub fn name(&self) -> &'static str {
        match self {
            WallCondition::Fixed(_) => "dirichlet",
            WallCondition::Jump { .. } => "jump",
            WallCondition::ZeroFlux => "zero_flux",
        }
    }

    /// The jump condition (2.18) with coefficient `ν ≥ 0` (m·s): `ν = 0` is
    /// [`WallCondition::Fixed`], `ν = ∞` is [`WallCondition::ZeroFlux`].
    pub fn jump_condition(nu: f64, wall: SymTensor) -> Self {
        if nu == 0.0 {
            WallCondition::Fixed(wall)
        } else if nu == f64::INFINITY {
            WallCondition::ZeroFlux
        } else {
            WallCondition::Jump { nu, wall }
        }
    }
}

/// Derivatives of the integrated balance of one node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeJacobian {
    /// `∂R_i/∂A_i`.
    pub diag: Jac6,
    /// `∂R_i/∂A_{i−1}` (a multiple of the identity).
    pub lower: f64,
    /// `∂R_i/∂A_{i+1}` (a multiple of the identity).
    pub upper: f64,
    /// `∂R_i/∂v'` at the faces left and right of the node.
    pub d_shear: [Sym6; 2],
    /// `∂R_i/∂D'` at the faces left and right of the node.
    pub d_rate: [Sym6; 2],
}

impl Default for NodeJacobian {
    fn default() -> Self {
        Self {
            diag: Jac6::zeros(),
            lower: 0.0,
            upper: 0.0,
            d_shear: [Sym6::zeros(); 2],
            d_rate: [Sym6::zeros(); 2],
        }
    }
}

/// The discrete orientation balance on a grid.
#[derive(Clone, Debug)]
pub struct OrientationBalance {
    /// The grid.
    pub grid: Grid,
    /// Grain shape coefficients of the production.
    pub shape: GrainShape,
    /// Orientational diffusion coefficient `α` (m²), Eq. (2.5); `0` switches
    /// diffusion and the wall conditions off (the homogeneous model at every node).
    pub alpha: f64,
    /// Condition at the bed `y = 0`.
    pub bed: WallCondition,
    /// Condition at the top `y = h`.
    pub top: WallCondition,
}

impl OrientationBalance {
    /// The prescribed value of node `i`, if a fixed wall condition applies there.
    pub fn fixed_value(&self, i: usize) -> Option<SymTensor> {
        if self.alpha == 0.0 {
            return None;
        }
        let wall = if i == 0 {
            &self.bed
        } else if i == self.grid.cells() {
            &self.top
        } else {
            return None;
        };
        match wall {
            WallCondition::Fixed(a) => Some(*a),
            _ => None,
        }
    }

    /// Integrated balance `R_i = vol_i dA_i/dt` (units of `A`·m/s; on an
    /// annular grid `V_i dA_i/dt` in `A`·m²/s) at every node,
    /// from node tensors `a`, face shear rates `v'` (1/s, signed) and face rates
    /// `D'` (1/s). Fixed nodes get `R = 0` and a zero Jacobian row. If `jac` is
    /// given, the derivatives are written there too.
    pub fn evaluate(
        &self,
        a: &[SymTensor],
        shear: &[f64],
        rate: &[f64],
        residual: &mut [Sym6],
        mut jac: Option<&mut [NodeJacobian]>,
    ) {
        let g = &self.grid;
        let n = g.cells();
        debug_assert_eq!(a.len(), n + 1);
        debug_assert_eq!(shear.len(), n);
        debug_assert_eq!(rate.len(), n);
        if jac.is_none() && g.cylinder().is_none() {
            self.plane_residual(a, shear, rate, residual);
            return;
        }
        // The production's Jacobian at unit shear, built once and only for a
        // Jacobian: the node value scales with v' (the residual takes the
        // closed form, `simple_shear_production`).
        let unit = jac
            .is_some()
            .then(|| FlowProduction::new(&unit_simple_shear(), self.shape.lambda));
        let psi = self.shape.psi;
        let (fixed, jumps) = self.walls();
        let cylinder = g.cylinder();
        let volumes = cylinder.map_or(g.volumes(), |c| c.volumes());
        // The flux weights: the face radii of an annulus (Sec. 13.7), else 1.
        let face_weight = |f: usize| cylinder.map_or(1.0, |c| c.face_radii()[f]);
        let wall_weight = |i: usize| cylinder.map_or(1.0, |c| c.node_radii()[i]);
        let curvature = cylinder.map(|c| (c.curvature_weights(), curvature_matrix()));
        let inverse_widths = g.inverse_widths();
        for i in 0..=n {
            if (i == 0 && fixed[0]) || (i == n && fixed[1]) {
                residual[i] = Sym6::zeros();
                if let Some(j) = jac.as_deref_mut() {
                    j[i] = NodeJacobian::default();
                }
                continue;
            }
            let vol = volumes[i];
            let (wl, wr) = g.node_weights(i);
            let (rl, rr) = face_pair(rate, i, n);
            let (node_shear, node_rate) = self.node_rates(i, shear, rate);
            let (flow, random) = self.node_terms(&a[i]);
            let mut r = (flow * node_shear + random * node_rate) * vol;
            // The Jacobian's terms only when it is asked for (a right-hand
            // side alone would pay for several 6×6 updates per node).
            let mut nj = unit.as_ref().map(|unit| NodeJacobian {
                diag: (unit.jacobian(&a[i]) * node_shear - Jac6::identity() * (psi * node_rate))
                    * vol,
                lower: 0.0,
                upper: 0.0,
                d_shear: [flow * (vol * wl), flow * (vol * wr)],
                d_rate: [random * (vol * wl), random * (vol * wr)],
            });
            if self.alpha > 0.0 {
                if i < n {
                    let c = self.alpha * inverse_widths[i] * face_weight(i);
                    let grad = a[i + 1].0 - a[i].0;
                    r += grad * (c * rr);
                    if let Some(nj) = nj.as_mut() {
                        nj.upper = c * rr;
                        nj.diag -= Jac6::identity() * (c * rr);
                        nj.d_rate[1] += grad * c;
                    }
                }
                if i > 0 {
                    let c = self.alpha * inverse_widths[i - 1] * face_weight(i - 1);
                    let grad = a[i].0 - a[i - 1].0;
                    r -= grad * (c * rl);
                    if let Some(nj) = nj.as_mut() {
                        nj.lower = c * rl;
                        nj.diag -= Jac6::identity() * (c * rl);
                        nj.d_rate[0] -= grad * c;
                    }
                }
                // The bed, then the top.
                for (at_wall, jump) in [(i == 0, &jumps[0]), (i == n, &jumps[1])] {
                    if let (true, Some((nu, wall))) = (at_wall, jump) {
                        // Eq. (2.18): the flux leaving through the wall is
                        // α (A_w − A_s)/ν, times the wall's radius on an annulus (13.5).
                        let k = self.alpha / nu * wall_weight(i);
                        r -= (a[i].0 - wall.0) * k;
                        if let Some(nj) = nj.as_mut() {
                            nj.diag -= Jac6::identity() * k;
                        }
                    }
                }
                if let Some((weights, m)) = &curvature {
                    // Eq. (13.4): the curvature sources at κ_i = α D'_i, integrated
                    // over the node's annulus, V_i κ_i / r_i² M A_i.
                    let k = self.alpha * weights[i];
                    let s = m * a[i].0;
                    r += s * (k * node_rate);
                    if let Some(nj) = nj.as_mut() {
                        nj.diag += m * (k * node_rate);
                        nj.d_rate[0] += s * (k * wl);
                        nj.d_rate[1] += s * (k * wr);
                    }
                }
            }
            residual[i] = r;
            if let (Some(j), Some(nj)) = (jac.as_deref_mut(), nj) {
                j[i] = nj;
            }
        }
    }

    /// [`OrientationBalance::evaluate`] on a plane grid without the
    /// Jacobian (the right-hand side of every step): the same operations in
    /// the same order, so the same numbers, with each face's flux
    /// `G_{i+1/2}` computed once for both of its nodes.
    fn plane_residual(&self, a: &[SymTensor], shear: &[f64], rate: &[f64], residual: &mut [Sym6]) {
        let g = &self.grid;
        let n = g.cells();
        let (fixed, jumps) = self.walls();
        let diffusion = self.alpha > 0.0;
        let volumes = g.volumes();
        let inverse_widths = g.inverse_widths();
        // G_{i−1/2}, the flux through the face left of node i.
        let mut flux_left = Sym6::zeros();
        for i in 0..=n {
            let flux_right = if diffusion && i < n {
                (a[i + 1].0 - a[i].0) * (self.alpha * inverse_widths[i] * rate[i])
            } else {
                Sym6::zeros()
            };
            if (i == 0 && fixed[0]) || (i == n && fixed[1]) {
                residual[i] = Sym6::zeros();
                flux_left = flux_right;
                continue;
            }
            let (node_shear, node_rate) = self.node_rates(i, shear, rate);
            let (flow, random) = self.node_terms(&a[i]);
            let mut r = (flow * node_shear + random * node_rate) * volumes[i];
            if diffusion {
                if i < n {
                    r += flux_right;
                }
                if i > 0 {
                    r -= flux_left;
                }
                // Eq. (2.18) at the bed, then the top.
                for (at_wall, jump) in [(i == 0, &jumps[0]), (i == n, &jumps[1])] {
                    if let (true, Some((nu, wall))) = (at_wall, jump) {
                        r -= (a[i].0 - wall.0) * (self.alpha / nu);
                    }
                }
            }
            residual[i] = r;
            flux_left = flux_right;
        }
    }

    /// Whether each wall (bed, top) holds a fixed value, and the jump
    /// condition's `(ν, A_s)` at each wall that has one: looked up once
    /// per evaluation rather than at every node.
    #[inline(always)]
    fn walls(&self) -> ([bool; 2], [Option<(f64, SymTensor)>; 2]) {
        let n = self.grid.cells();
        let jump = |wall: &WallCondition| match *wall {
            WallCondition::Jump { nu, wall } => Some((nu, wall)),
            _ => None,
        };
        (
            [self.fixed_value(0).is_some(), self.fixed_value(n).is_some()],
            [jump(&self.bed), jump(&self.top)],
        )
    }

    /// The node shear `v'_i` and rate `D'_i` of node `i`: the
    /// volume-weighted averages of its faces' values.
    #[inline(always)]
    fn node_rates(&self, i: usize, shear: &[f64], rate: &[f64]) -> (f64, f64) {
        let n = self.grid.cells();
        let (wl, wr) = self.grid.node_weights(i);
        let (sl, sr) = face_pair(shear, i, n);
        let (rl, rr) = face_pair(rate, i, n);
        (wl * sl + wr * sr, wl * rl + wr * rr)
    }

    /// The production's two parts at node tensor `a`: the flow part at unit
    /// shear `F(A)` (Eq. 2.6 for `L = i⊗j`) and the randomisation at unit
    /// rate, `−ψ (A − I/3)`.
    #[inline(always)]
    fn node_terms(&self, a: &SymTensor) -> (Sym6, Sym6) {
        let flow = simple_shear_production(a, self.shape.lambda);
        let random = (a.0 - SymTensor::isotropic().0) * (-self.shape.psi);
        (flow, random)
    }
}

/// Values of a face quantity left and right of node `i` (zero beyond the ends).
fn face_pair(face: &[f64], i: usize, n: usize) -> (f64, f64) {
    (
        if i > 0 { face[i - 1] } else { 0.0 },
        if i < n { face[i] } else { 0.0 },
    )
}
