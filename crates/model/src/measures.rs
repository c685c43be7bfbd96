//! Measures of a profile: the bed's boundary layer and the `θ` peak
//! (docs/model.md Sec. 7). One definition for the result files, the summary
//! lines, the study and the tests.
//!
//! The boundary-layer thickness `δ` is the largest node height at which
//! `a_3` differs from a reference value by more than
//! [`BOUNDARY_LAYER_DEVIATION`] of it; the reference is the value at the free
//! surface of an incline, or at mid-gap of a Couette cell (whose top wall has
//! a layer of its own). Below [`MIN_LAYER_CELLS`] cells inside `δ` the discrete
//! solution is not in its second-order regime (docs/hard-cases.md).

use crate::{Geometry, Layer};
use orientation::{invariants, Invariants, SymTensor};

/// A node belongs to the boundary layer where its `a_3` differs from the
/// reference value by more than this fraction of it.
pub const BOUNDARY_LAYER_DEVIATION: f64 = 0.01;

/// Fewest cells below `δ` for which the solution is in its second-order
/// regime: chosen from the ladder at `ᾱ = 1e-5` (docs/hard-cases.md,
/// `tests/hard_cases.rs`, `resolution_threshold_is_where_the_order_reaches_two`).
pub const MIN_LAYER_CELLS: usize = 8;

/// The boundary layer of a profile and whether the grid resolves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLayer {
    /// `δ` (m): the largest node height where `a_3` departs from the
    /// reference by more than [`BOUNDARY_LAYER_DEVIATION`]; 0 if only the bed
    /// node does, or none.
    pub thickness_m: f64,
    /// Grid cells below `δ` (cells whose lower node lies below `δ`).
    pub cells: usize,
    /// Whether any node departs at all (no layer: nothing to resolve).
    pub present: bool,
}

impl BoundaryLayer {
    /// A layer that exists but holds fewer than [`MIN_LAYER_CELLS`] cells.
    pub fn under_resolved(&self) -> bool {
        self.present && self.cells < MIN_LAYER_CELLS
    }
}

/// Measures of an orientation profile recorded with every transient step
/// and in every summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileMeasures {
    /// `δ` (m) against the last node's `a_3` (see [`boundary_layer_thickness`]).
    pub boundary_layer_thickness_m: f64,
    /// Height of the largest `θ` (m); NaN where `θ` is undefined everywhere.
    pub theta_max_height_m: f64,
    /// The largest `θ` (degree); NaN with the height.
    pub theta_max_deg: f64,
}

/// The largest height (m) at which `a_3` differs from its value at the last
/// node by more than [`BOUNDARY_LAYER_DEVIATION`] of it; 0 if nowhere, NaN
/// for an empty profile.
pub fn boundary_layer_thickness(heights_m: &[f64], nodes: &[Invariants]) -> f64 {
    let Some(reference) = nodes.last().map(|i| i.nematic_order) else {
        return f64::NAN;
    };
    departing(heights_m, nodes, reference).fold(0.0, f64::max)
}

/// Heights of the nodes whose `a_3` departs from `reference`.
fn departing<'a>(
    heights_m: &'a [f64],
    nodes: &'a [Invariants],
    reference: f64,
) -> impl Iterator<Item = f64> + 'a {
    heights_m
        .iter()
        .zip(nodes)
        .filter(move |(_, i)| {
            (i.nematic_order - reference).abs() > BOUNDARY_LAYER_DEVIATION * reference.abs()
        })
        .map(|(&y, _)| y)
}

/// The largest `θ` of a profile and its height: `(height_m, theta_deg)`, the
/// highest node on a tie; NaN where `θ` is undefined at every node.
pub fn theta_peak(heights_m: &[f64], nodes: &[Invariants]) -> (f64, f64) {
    heights_m
        .iter()
        .zip(nodes)
        .filter(|(_, i)| i.theta.is_finite())
        .map(|(&y, i)| (y, i.theta.to_degrees()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((f64::NAN, f64::NAN))
}

/// The `θ` peak between the nodes (degree): the vertex of the parabola
/// through the largest nodal `θ` ([`theta_peak`]) and its two neighbours,
/// the nodal value where the peak is at an end of the profile or a
/// neighbour's `θ` is undefined. Smooth in the grid, unlike the nodal
/// maximum, whose node jumps as the grid changes: the `θ` peak of the
/// error estimate (docs/accuracy.md).
pub fn theta_peak_between_nodes(heights_m: &[f64], nodes: &[Invariants]) -> f64 {
    let (y_max, theta_max) = theta_peak(heights_m, nodes);
    let Some(k) = heights_m.iter().position(|&y| y == y_max) else {
        return theta_max;
    };
    if k == 0 || k + 1 >= nodes.len() {
        return theta_max;
    }
    let (y0, y1, y2) = (heights_m[k - 1], heights_m[k], heights_m[k + 1]);
    let (t0, t1, t2) = (
        nodes[k - 1].theta.to_degrees(),
        theta_max,
        nodes[k + 1].theta.to_degrees(),
    );
    if !(t0.is_finite() && t2.is_finite()) {
        return theta_max;
    }
    // Divided differences of the parabola t(y) through the three points.
    let d01 = (t1 - t0) / (y1 - y0);
    let d12 = (t2 - t1) / (y2 - y1);
    let curvature = (d12 - d01) / (y2 - y0);
    if curvature >= 0.0 {
        return theta_max;
    }
    // t(y) = t1 + b (y − y1) + c (y − y1)² with b the slope at y1.
    let b = d01 + curvature * (y1 - y0);
    t1 - b * b / (4.0 * curvature)
}

/// The [`ProfileMeasures`] of invariants at the node heights (bed first).
pub fn profile_measures(heights_m: &[f64], nodes: &[Invariants]) -> ProfileMeasures {
    let (theta_max_height_m, theta_max_deg) = theta_peak(heights_m, nodes);
    ProfileMeasures {
        boundary_layer_thickness_m: match nodes.is_empty() {
            true => 0.0,
            false => boundary_layer_thickness(heights_m, nodes),
        },
        theta_max_height_m,
        theta_max_deg,
    }
}

/// The boundary layer of invariants at the node heights `heights_m` (bed
/// first), against the last node, with its cells.
pub fn boundary_layer(heights_m: &[f64], nodes: &[Invariants]) -> BoundaryLayer {
    let Some(reference) = nodes.last().map(|i| i.nematic_order) else {
        return BoundaryLayer {
            thickness_m: 0.0,
            cells: 0,
            present: false,
        };
    };
    let mut present = false;
    let thickness_m = departing(heights_m, nodes, reference)
        .inspect(|_| present = true)
        .fold(0.0, f64::max);
    let cells = heights_m
        .iter()
        .take(heights_m.len().saturating_sub(1))
        .filter(|&&y| y < thickness_m)
        .count();
    BoundaryLayer {
        thickness_m,
        cells,
        present,
    }
}

impl Layer {
    /// The bed's boundary layer of an orientation profile on this layer's
    /// grid: on an incline against the free-surface value; in a Couette cell
    /// and a chute over the lower half, against the mid-gap value.
    pub fn bed_layer(&self, orientation: &[SymTensor]) -> BoundaryLayer {
        let nodes = self.grid().nodes();
        let end = match self.geometry {
            Geometry::Incline { .. } => nodes.len(),
            Geometry::Couette { .. } | Geometry::Chute { .. } | Geometry::Annular { .. } => {
                nodes.len() / 2 + 1
            }
        }
        .min(orientation.len());
        let inv: Vec<Invariants> = orientation[..end].iter().map(invariants).collect();
        boundary_layer(&nodes[..end], &inv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniaxial(s: f64) -> SymTensor {
        // Eigenvalues (1 + 2s)/3 along x, (1 − s)/3 across.
        SymTensor::from_components([
            (1.0 + 2.0 * s) / 3.0,
            (1.0 - s) / 3.0,
            (1.0 - s) / 3.0,
            0.0,
            0.0,
            0.0,
        ])
    }

    fn of(a: &[SymTensor]) -> Vec<Invariants> {
        a.iter().map(invariants).collect()
    }

    #[test]
    fn cells_below_the_thickness() {
        let y: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
        let mut a = vec![uniaxial(0.5); 11];
        a[0] = uniaxial(0.9);
        a[1] = uniaxial(0.8);
        a[2] = uniaxial(0.7);
        let layer = boundary_layer(&y, &of(&a));
        assert!((layer.thickness_m - 0.2).abs() < 1e-15);
        assert_eq!(layer.cells, 2);
        assert!(layer.present && layer.under_resolved());
        // Only the bed node departs: a layer thinner than the first cell.
        a[1] = uniaxial(0.5);
        a[2] = uniaxial(0.5);
        let layer = boundary_layer(&y, &of(&a));
        assert_eq!((layer.thickness_m, layer.cells), (0.0, 0));
        assert!(layer.under_resolved());
        // No layer at all: nothing to resolve.
        let layer = boundary_layer(&y, &of(&[uniaxial(0.5); 11]));
        assert!(!layer.present && !layer.under_resolved());
    }

    #[test]
    fn boundary_layer_and_theta_peak() {
        let y = [0.0, 0.1, 0.2, 0.3];
        let aligned = |a: f64| SymTensor::from_components([a, 1.0 - a - 0.2, 0.2, 0.1, 0.0, 0.0]);
        let orientation = [aligned(0.4), aligned(0.6), aligned(0.7), aligned(0.7)];
        let m = profile_measures(&y, &of(&orientation));
        // The node at 0.1 differs from the surface by more than 1%, 0.2 does not.
        assert_eq!(m.boundary_layer_thickness_m, 0.1);
        assert!(m.theta_max_deg.is_finite());
        let uniform = of(&[aligned(0.7); 4]);
        assert_eq!(
            profile_measures(&y, &uniform).boundary_layer_thickness_m,
            0.0
        );
        // A tie goes to the highest node.
        assert_eq!(theta_peak(&y, &uniform).0, 0.3);
        // Between the nodes: a parabola in y is recovered exactly.
        let y = [0.0, 0.1, 0.25, 0.3, 0.5];
        let theta = |y: f64| 20.0 - 300.0 * (y - 0.21) * (y - 0.21);
        let tilted = |deg: f64| {
            // Uniaxial along (cos θ, sin θ, 0) with eigenvalues 0.7, 0.2, 0.1.
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            SymTensor::from_components([
                0.2 + 0.5 * c * c,
                0.2 + 0.5 * s * s,
                0.1,
                0.5 * c * s,
                0.0,
                0.0,
            ])
        };
        let a: Vec<SymTensor> = y.iter().map(|&y| tilted(theta(y))).collect();
        let peak = theta_peak_between_nodes(&y, &of(&a));
        assert!((peak - 20.0).abs() < 1e-9, "{peak}");
        assert!(theta_peak(&y, &of(&a)).1 < 20.0);
        let flat = of(&[SymTensor::flat_bed(); 4]);
        let m = profile_measures(&y, &flat);
        assert!(m.theta_max_deg.is_nan() && m.theta_max_height_m.is_nan());
    }
}
