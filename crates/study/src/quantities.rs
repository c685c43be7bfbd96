//! The scalar quantities a user reads off a profile, measured so that they
//! converge at the order of the scheme.
//!
//! [`rodflow::model::measures::profile_measures`] gives the node of
//! the `θ` maximum and the last node of the boundary layer; on their own these
//! move in jumps of one cell as the grid is refined (first order at best). The
//! study refines both on the same profile: the `θ` maximum is the vertex of
//! the parabola through the peak node and its two neighbours, and the
//! boundary-layer edge is the linear interpolate of the height at which the
//! deviation of `a_3` from its free-surface value crosses
//! [`BOUNDARY_LAYER_DEVIATION`] of it. Both are then second-order accurate in
//! the cell size.

use orientation::{invariants, Invariants, SymTensor};
use rodflow::model::measures::{profile_measures, BOUNDARY_LAYER_DEVIATION};

/// Number of quantities in [`Quantities`].
pub const COUNT: usize = 5;

/// Names of the quantities, in the order of [`Quantities::values`] (also the
/// column values of the study's tables).
pub const NAMES: [&str; COUNT] = [
    "surface_velocity",
    "bed_a3",
    "theta_max",
    "theta_max_height",
    "boundary_layer_thickness",
];

/// Units of the quantities, in the order of [`NAMES`].
pub const UNITS: [&str; COUNT] = ["m/s", "1", "degree", "m", "m"];

/// The measured quantities of one profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantities {
    /// Velocity of the free surface (m/s).
    pub surface_velocity: f64,
    /// Largest eigenvalue `a_3` of `A` at the bed.
    pub bed_a3: f64,
    /// Largest `θ` (degree), refined by a parabola through three nodes; NaN
    /// if `θ` is defined nowhere.
    pub theta_max: f64,
    /// Height of that maximum (m); NaN if `θ` is defined nowhere.
    pub theta_max_height: f64,
    /// Height (m) at which `|a_3 − a_3(h)|` falls to
    /// [`BOUNDARY_LAYER_DEVIATION`]` · a_3(h)`, interpolated linearly between
    /// the last node above the threshold and the next one; 0 if no node is
    /// above it.
    pub boundary_layer_thickness: f64,
}

impl Quantities {
    /// Measure a profile (`heights`, `velocity` and `orientation` at the same
    /// nodes, bed first).
    pub fn of(heights: &[f64], velocity: &[f64], orientation: &[SymTensor]) -> Self {
        let inv: Vec<Invariants> = orientation.iter().map(invariants).collect();
        let nodal = profile_measures(heights, &inv);
        let (theta_max, theta_max_height) = refined_peak(heights, &inv, nodal.theta_max_height_m);
        Quantities {
            surface_velocity: velocity.last().copied().unwrap_or(f64::NAN),
            bed_a3: inv.first().map_or(f64::NAN, |i| i.nematic_order),
            theta_max,
            theta_max_height,
            boundary_layer_thickness: refined_edge(heights, &inv, nodal.boundary_layer_thickness_m),
        }
    }

    /// The values in the order of [`NAMES`].
    pub fn values(&self) -> [f64; COUNT] {
        [
            self.surface_velocity,
            self.bed_a3,
            self.theta_max,
            self.theta_max_height,
            self.boundary_layer_thickness,
        ]
    }
}

/// Vertex of the parabola through the nodal maximum of `θ` at `peak_height`
/// and its two neighbours (degree, m); the nodal values where a neighbour has
/// no `θ` or the peak is at an end.
fn refined_peak(heights: &[f64], inv: &[Invariants], peak_height: f64) -> (f64, f64) {
    let Some(k) = heights.iter().position(|&y| y == peak_height) else {
        return (f64::NAN, f64::NAN);
    };
    let theta = |i: usize| inv[i].theta.to_degrees();
    if k == 0 || k + 1 >= heights.len() || !theta(k - 1).is_finite() || !theta(k + 1).is_finite() {
        return (theta(k), heights[k]);
    }
    let (x0, x1, x2) = (heights[k - 1], heights[k], heights[k + 1]);
    let (f0, f1, f2) = (theta(k - 1), theta(k), theta(k + 1));
    // Newton form: f = f0 + d01 (x − x0) + c (x − x0)(x − x1).
    let d01 = (f1 - f0) / (x1 - x0);
    let d12 = (f2 - f1) / (x2 - x1);
    let c = (d12 - d01) / (x2 - x0);
    if c >= 0.0 {
        return (f1, x1);
    }
    // f'(x) = d01 + c (2x − x0 − x1) = 0.
    let x = 0.5 * (x0 + x1) - d01 / (2.0 * c);
    let f = f0 + d01 * (x - x0) + c * (x - x0) * (x - x1);
    (f, x)
}

/// The height at which the deviation of `a_3` from its surface value crosses
/// the threshold, between the node at `edge` (the last one above it) and the
/// next node.
fn refined_edge(heights: &[f64], inv: &[Invariants], edge: f64) -> f64 {
    let Some(surface) = inv.last().map(|i| i.nematic_order) else {
        return 0.0;
    };
    let Some(k) = heights.iter().position(|&y| y == edge) else {
        return edge;
    };
    if k + 1 >= heights.len() || (edge == 0.0 && excess(&inv[0], surface) <= 0.0) {
        return edge;
    }
    let (e0, e1) = (excess(&inv[k], surface), excess(&inv[k + 1], surface));
    let s = e0 / (e0 - e1);
    heights[k] + s * (heights[k + 1] - heights[k])
}

/// `|a_3 − a_3(h)| − BOUNDARY_LAYER_DEVIATION · |a_3(h)|`.
fn excess(i: &Invariants, surface: f64) -> f64 {
    (i.nematic_order - surface).abs() - BOUNDARY_LAYER_DEVIATION * surface.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_theta(deg: f64) -> Invariants {
        Invariants {
            eigenvalues: [0.2, 0.3, 0.5],
            theta: deg.to_radians(),
            nematic_order: 0.5,
            ordering: 0.0,
        }
    }

    #[test]
    fn the_peak_of_a_parabola_is_found_between_nodes() {
        let y = [0.0, 0.1, 0.25, 0.45, 0.7];
        let f = |y: f64| 10.0 - 40.0 * (y - 0.21f64).powi(2);
        let inv: Vec<Invariants> = y.iter().map(|&y| with_theta(f(y))).collect();
        let (value, height) = refined_peak(&y, &inv, 0.25);
        assert!((height - 0.21).abs() < 1e-12, "{height}");
        assert!((value - 10.0).abs() < 1e-10, "{value}");
    }

    #[test]
    fn the_edge_is_interpolated_where_the_deviation_crosses_the_threshold() {
        let y = [0.0, 0.5, 1.0];
        let a3 = [0.40, 0.55, 0.60];
        let inv: Vec<Invariants> = a3
            .iter()
            .map(|&a| Invariants {
                nematic_order: a,
                ..with_theta(1.0)
            })
            .collect();
        // Excess 0.2 − 0.006 at y = 0 and 0.05 − 0.006 at y = 0.5: the last
        // node above the threshold is y = 0.5, crossing at 1.0.
        let edge = refined_edge(&y, &inv, 0.5);
        let (e0, e1) = (0.05 - 0.006, -0.006);
        assert!(
            (edge - (0.5 + 0.5 * e0 / (e0 - e1))).abs() < 1e-12,
            "{edge}"
        );
    }
}
