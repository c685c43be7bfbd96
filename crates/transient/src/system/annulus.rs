//! The annular cell's metric in the transient system (docs/model.md Secs.
//! 13.5 and 13.7): the face kinematics `v'_s = r_f (ω_{f+1} − ω_f)/Δ_f`
//! with `ω = v/r`, and the momentum balance (13.6) integrated with the
//! weight `r²`, `ρ M_i dv_i/dt = r²_{i+1/2} σ_{i+1/2} − r²_{i−1/2} σ_{i−1/2}`,
//! `M_i = ∫ r² dr` over the control volume. A plane grid has none of this.
//!
//! Summed over the nodes inside a face, the balances give at steady state
//! `r_f² σ_f = R_i² τ_i`: the steady solver's face stress (13.7).

use orientation::Grid;

/// The weights of an annular grid.
#[derive(Clone, Debug)]
pub(super) struct Annulus {
    /// `∂v'_f/∂v_{f+1} = r_f/(r_{f+1} Δ_f)` (1/m).
    pub upper: Vec<f64>,
    /// `−∂v'_f/∂v_f = r_f/(r_f,node Δ_f)` (1/m).
    pub lower: Vec<f64>,
    /// `r_f²` of every face (m²).
    pub face_weight: Vec<f64>,
    /// `R_o²` (m²): the weight of the outer wall's slip traction.
    pub bed_weight: f64,
    /// `R_i²` (m²): the weight of the inner wall's stress.
    pub top_weight: f64,
    /// `1/(ρ M_i)` of every node (1/(kg m)).
    pub inverse_mass: Vec<f64>,
    /// `1/V_i`, `V_i = ∫ r dr` (1/m²): the orientation balance's volumes.
    pub inverse_volumes: Vec<f64>,
}

impl Annulus {
    /// The weights of `grid`, if it is annular, for the bulk density `rho`.
    pub(super) fn of(grid: &Grid, rho: f64) -> Option<Self> {
        let c = grid.cylinder()?;
        let (radii, faces) = (c.node_radii(), c.face_radii());
        let n = grid.cells();
        let widths = grid.widths();
        let upper = (0..n)
            .map(|f| faces[f] / (radii[f + 1] * widths[f]))
            .collect();
        let lower = (0..n).map(|f| faces[f] / (radii[f] * widths[f])).collect();
        // M_i = ∫ r² dr between the control volume's edges (the walls at the ends).
        let edge = |k: usize| {
            if k == 0 {
                radii[0]
            } else if k > n {
                radii[n]
            } else {
                faces[k - 1]
            }
        };
        let inverse_mass = (0..=n)
            .map(|i| {
                let (outer, inner) = (edge(i), edge(i + 1));
                3.0 / (rho * (outer.powi(3) - inner.powi(3)))
            })
            .collect();
        Some(Self {
            upper,
            lower,
            face_weight: faces.iter().map(|r| r * r).collect(),
            bed_weight: radii[0] * radii[0],
            top_weight: radii[n] * radii[n],
            inverse_mass,
            inverse_volumes: c.inverse_volumes().to_vec(),
        })
    }

    /// The face shear `v'_s` of face `f` between the node velocities `v0`, `v1`.
    #[inline]
    pub(super) fn shear(&self, f: usize, v0: f64, v1: f64) -> f64 {
        self.upper[f] * v1 - self.lower[f] * v0
    }

    /// The inner wall's stress `τ_i` (Pa) whose steady face stresses are the
    /// given ones: the mean of `r_f² σ_f / R_i²`.
    pub(super) fn wall_stress(&self, stresses: &[f64]) -> f64 {
        let sum: f64 = stresses
            .iter()
            .zip(&self.face_weight)
            .map(|(s, w)| s * w)
            .sum();
        sum / (stresses.len() as f64 * self.top_weight)
    }
}
