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
use orientation::{
    in_plane_invariants, invariants, is_tame, nematic_order_and_theta_key, Invariants, SymTensor,
};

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
    departing(heights_m, nodes.iter().map(|i| i.nematic_order), reference).fold(0.0, f64::max)
}

/// Heights of the nodes whose `a_3` departs from `reference`.
fn departing<'a>(
    heights_m: &'a [f64],
    orders: impl Iterator<Item = f64> + 'a,
    reference: f64,
) -> impl Iterator<Item = f64> + 'a {
    heights_m
        .iter()
        .zip(orders)
        .filter(move |&(_, a3)| departs(a3, reference))
        .map(|(&y, _)| y)
}

/// Whether `a3` departs from `reference` by more than
/// [`BOUNDARY_LAYER_DEVIATION`] of it.
#[inline]
fn departs(a3: f64, reference: f64) -> bool {
    (a3 - reference).abs() > BOUNDARY_LAYER_DEVIATION * reference.abs()
}

/// The largest `θ` of a profile and its height: `(height_m, theta_deg)`, the
/// highest node on a tie; NaN where `θ` is undefined at every node.
pub fn theta_peak(heights_m: &[f64], nodes: &[Invariants]) -> (f64, f64) {
    peak(heights_m.iter().copied().zip(nodes.iter().map(|i| i.theta)))
}

/// [`theta_peak`] of `(height_m, θ in radians)` pairs, bed first.
fn peak(nodes: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    nodes
        .filter(|(_, theta)| theta.is_finite())
        .map(|(y, theta)| (y, theta.to_degrees()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((f64::NAN, f64::NAN))
}

/// Keys ([`orientation::theta_key`]) within this of the largest mark the
/// nodes that can hold the `θ` peak. It is far above the keys' and the
/// arctangent's rounding (about 1e-16); a node inside it that does not hold
/// the peak costs only its arctangent.
const THETA_KEY_MARGIN: f64 = 1e-9;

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

/// [`profile_measures`] of the tensors at the nodes, equal to it value for
/// value, at a fraction of the cost: the nematic order in closed form, and
/// `θ` (an arctangent) only at the nodes whose [`orientation::theta_key`] is within
/// [`THETA_KEY_MARGIN`] of the largest, the only ones that can hold the
/// peak. The measures of every step of a transient run. A profile with
/// out-of-plane parts, or with a component that is not finite or beyond
/// 1e150 ([`orientation::is_tame`]), takes [`profile_measures`] itself.
pub fn profile_measures_of(heights_m: &[f64], orientation: &[SymTensor]) -> ProfileMeasures {
    // Out-of-plane parts, or components where the key does not follow θ.
    let special = orientation.iter().any(|a| !a.is_in_plane() || !is_tame(a));
    if special || orientation.is_empty() {
        let nodes: Vec<Invariants> = orientation.iter().map(invariants).collect();
        return profile_measures(heights_m, &nodes);
    }
    // One pass for the boundary layer (as `boundary_layer_thickness` folds
    // it, against the last node) and the keys with their largest.
    let reference = nematic_order_and_theta_key(&orientation[orientation.len() - 1]).0;
    let mut boundary_layer_thickness_m = 0.0f64;
    let mut largest = f64::NEG_INFINITY;
    let mut keys = Vec::with_capacity(orientation.len());
    for (&y, a) in heights_m.iter().zip(orientation) {
        let (order, key) = nematic_order_and_theta_key(a);
        if departs(order, reference) {
            boundary_layer_thickness_m = boundary_layer_thickness_m.max(y);
        }
        if key.is_finite() {
            largest = largest.max(key);
        }
        keys.push(key);
    }
    let candidates = heights_m
        .iter()
        .zip(orientation)
        .zip(&keys)
        .filter(|(_, &k)| k >= largest - THETA_KEY_MARGIN)
        .map(|((&y, a), _)| (y, in_plane_invariants(a).theta));
    let (theta_max_height_m, theta_max_deg) = peak(candidates);
    ProfileMeasures {
        boundary_layer_thickness_m,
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
    let thickness_m = departing(heights_m, nodes.iter().map(|i| i.nematic_order), reference)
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

    /// The bits of the measures, NaN included.
    fn bits(m: &ProfileMeasures) -> [u64; 3] {
        [
            m.boundary_layer_thickness_m.to_bits(),
            m.theta_max_height_m.to_bits(),
            m.theta_max_deg.to_bits(),
        ]
    }

    /// The step measures equal the measures of the invariants bit for bit:
    /// on random in-plane profiles (smooth, rough, with repeated nodes, with
    /// angles within rounding of each other, with nodes where θ is undefined,
    /// and near θ = ±90°), on uniform ones (every
    /// node ties), and on a profile with out-of-plane parts.
    #[test]
    fn profile_measures_of_tensors_equal_those_of_their_invariants() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let tilted = |deg: f64, a3: f64| {
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let low = (1.0 - a3) / 2.0;
            SymTensor::from_components([
                low + (a3 - low) * c * c,
                low + (a3 - low) * s * s,
                low,
                (a3 - low) * c * s,
                0.0,
                0.0,
            ])
        };
        let n = 41;
        let y: Vec<f64> = (0..n).map(|i| i as f64 * 0.025).collect();
        let mut checked = 0;
        for case in 0..3000 {
            let centre = -90.0 + 180.0 * uniform();
            let a: Vec<SymTensor> = (0..n)
                .map(|i| {
                    let s = i as f64 / (n - 1) as f64;
                    match case % 5 {
                        // Smooth: a peak somewhere in the profile.
                        0 => tilted(centre - 200.0 * (s - uniform()).powi(2), 0.4 + 0.3 * s),
                        // Rough: any angle at any node.
                        1 => tilted(-90.0 + 180.0 * uniform(), 0.34 + 0.6 * uniform()),
                        // Plateaus: few distinct nodes, so ties.
                        2 => tilted((10.0 * (s * 4.0).floor()).min(centre.abs()), 0.6),
                        // Undefined θ at some nodes.
                        3 if i % 3 == 0 => SymTensor::isotropic(),
                        3 => tilted(centre + s, 0.5),
                        // Angles within rounding of each other, where the
                        // key's order and θ's may differ.
                        4 if case % 2 == 0 => tilted(centre + 1e-13 * uniform(), 0.6),
                        // Next to ±90°, where θ wraps: from ∓1e-7 degree to
                        // where atan2 rounds to −180° and θ is taken as 90°.
                        _ => match i % 3 {
                            0 => tilted(90.0 - 1e-7 * (2.0 * s - 1.0), 0.7),
                            1 => SymTensor::from_components([
                                0.2,
                                0.6,
                                0.2,
                                -1e-17 * uniform(),
                                0.0,
                                0.0,
                            ]),
                            _ => SymTensor::from_components([0.2, 0.6, 0.2, -1e-12, 0.0, 0.0]),
                        },
                    }
                })
                .collect();
            let expected = profile_measures(&y, &of(&a));
            assert_eq!(
                bits(&profile_measures_of(&y, &a)),
                bits(&expected),
                "case {case}"
            );
            checked += usize::from(expected.theta_max_deg.is_finite());
        }
        assert!(checked > 2500, "{checked}");
        for a in [
            SymTensor::flat_bed(),
            SymTensor::isotropic(),
            tilted(30.0, 0.6),
        ] {
            let a = vec![a; n];
            assert_eq!(
                bits(&profile_measures_of(&y, &a)),
                bits(&profile_measures(&y, &of(&a)))
            );
        }
        let mut a = vec![tilted(30.0, 0.6); n];
        a[3].0[4] = 0.01;
        assert_eq!(
            bits(&profile_measures_of(&y, &a)),
            bits(&profile_measures(&y, &of(&a)))
        );
        assert_eq!(
            bits(&profile_measures_of(&[], &[])),
            bits(&profile_measures(&[], &[]))
        );
        // Components that are not finite or overflow the closed form (no
        // state of a run, but no reason for the two to differ).
        for bad in [
            [f64::NAN, 0.6, 0.2, 0.0],
            [-0.0, 0.0, f64::NAN, -0.0],
            [0.3, f64::INFINITY, 0.1, 0.1],
            [-1e308, 1e308, 0.1, 0.1],
            [0.5, 0.3, 0.1, 1e308],
        ] {
            let mut a = vec![tilted(30.0, 0.6), tilted(-16.0, 0.6), tilted(10.0, 0.5)];
            a[1] = SymTensor::from_components([bad[0], bad[1], bad[2], bad[3], 0.0, 0.0]);
            let y = [0.0, 0.1, 0.2];
            let expected = profile_measures(&y, &of(&a));
            assert_eq!(
                bits(&profile_measures_of(&y, &a)),
                bits(&expected),
                "{bad:?}"
            );
        }
        // Fewer heights than tensors: both measure the nodes with a height
        // (against the last tensor's a_3).
        let a = vec![tilted(5.0, 0.6), tilted(10.0, 0.62), tilted(20.0, 0.65)];
        let y = [0.0, 0.1];
        assert_eq!(
            bits(&profile_measures_of(&y, &a)),
            bits(&profile_measures(&y, &of(&a)))
        );
    }
}
