//! The annular metric of a grid: the layer's 1D grid read as the gap between
//! two coaxial cylinders (docs/model.md Sec. 13).
//!
//! The grid coordinate runs inward from the outer wall, `y = R_o − r`, and the
//! orientation's local components `(e_r, e_θ, e_z)` sit in the layer's slots
//! with `x = e_θ`, `y = −e_r`, `z = e_z` (Sec. 13.1). The orientation balance
//! integrated over an annular control volume weights every flux by its face
//! radius and every node term by `∫ r dr`, and the diffusion of a tensor in
//! cylindrical coordinates acquires the curvature sources (13.4).
//!
//! A plane grid has no [`Cylinder`]: face weights 1, no sources.

use crate::tensor::{Jac6, Sym6, SymTensor};

/// Radii and annular volumes of a grid's nodes and faces (m, m²).
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    outer_radius: f64,
    node_radii: Vec<f64>,
    face_radii: Vec<f64>,
    volumes: Vec<f64>,
    inverse_volumes: Vec<f64>,
    curvature: Vec<f64>,
}

impl Cylinder {
    /// The metric of nodes `y_i` (m, from 0 to the gap `h`) between the outer
    /// radius `R_o` and the inner one `R_o − h`, which must be positive.
    pub(crate) fn new(nodes: &[f64], outer_radius: f64) -> Option<Self> {
        let n = nodes.len() - 1;
        let gap = nodes[n];
        if !(outer_radius.is_finite() && outer_radius > gap) {
            return None;
        }
        let node_radii: Vec<f64> = nodes.iter().map(|y| outer_radius - y).collect();
        let face_radii: Vec<f64> = nodes
            .windows(2)
            .map(|w| outer_radius - 0.5 * (w[0] + w[1]))
            .collect();
        // V_i = ∫ r dr over the control volume: its width times the radius of
        // its midpoint (r is linear in y), half cells at the walls.
        let volumes: Vec<f64> = (0..=n)
            .map(|i| {
                let lo = if i > 0 {
                    0.5 * (nodes[i - 1] + nodes[i])
                } else {
                    nodes[0]
                };
                let hi = if i < n {
                    0.5 * (nodes[i] + nodes[i + 1])
                } else {
                    nodes[n]
                };
                (hi - lo) * (outer_radius - 0.5 * (lo + hi))
            })
            .collect();
        let inverse_volumes = volumes.iter().map(|v| 1.0 / v).collect();
        let curvature = volumes
            .iter()
            .zip(&node_radii)
            .map(|(v, r)| v / (r * r))
            .collect();
        Some(Self {
            outer_radius,
            node_radii,
            face_radii,
            volumes,
            inverse_volumes,
            curvature,
        })
    }

    /// Outer radius `R_o` (m), at `y = 0`.
    pub fn outer_radius(&self) -> f64 {
        self.outer_radius
    }

    /// Inner radius `R_i = R_o − h` (m), at `y = h`.
    pub fn inner_radius(&self) -> f64 {
        *self.node_radii.last().expect("nodes")
    }

    /// Node radii `r_i = R_o − y_i` (m).
    pub fn node_radii(&self) -> &[f64] {
        &self.node_radii
    }

    /// Face radii `r_{i+1/2}` (m): the weights of the face fluxes.
    pub fn face_radii(&self) -> &[f64] {
        &self.face_radii
    }

    /// Annular control volumes per radian and unit height, `V_i = ∫ r dr` (m²).
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }

    /// `1/V_i` (1/m²).
    pub fn inverse_volumes(&self) -> &[f64] {
        &self.inverse_volumes
    }

    /// `V_i / r_i²` (1): the weight of node `i`'s curvature sources.
    pub fn curvature_weights(&self) -> &[f64] {
        &self.curvature
    }
}

/// The curvature sources (13.4) of `div(κ grad A)` at unit `κ/r²`, in the
/// layer's slots: `S_xx = −2(A_xx − A_yy)`, `S_yy = −S_xx`, `S_zz = 0`,
/// `S_xy = −4 A_xy`, `S_xz = −A_xz`, `S_yz = −A_yz`. Traceless for every `A`.
pub fn curvature_source(a: &SymTensor) -> Sym6 {
    curvature_matrix() * a.0
}

/// The linear map of [`curvature_source`] (its Jacobian).
pub fn curvature_matrix() -> Jac6 {
    let mut m = Jac6::zeros();
    m[(0, 0)] = -2.0;
    m[(0, 1)] = 2.0;
    m[(1, 0)] = 2.0;
    m[(1, 1)] = -2.0;
    m[(3, 3)] = -4.0;
    m[(4, 4)] = -1.0;
    m[(5, 5)] = -1.0;
    m
}
