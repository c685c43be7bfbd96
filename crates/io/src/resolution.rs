//! Is the bed's boundary layer resolved by the grid?
//!
//! The boundary-layer thickness `δ` is the largest node height at which
//! `a_3` differs from its free-surface value by more than
//! [`BOUNDARY_LAYER_DEVIATION`] of it (the measure recorded per step in
//! `/transient/steps`), and the layer's cells are the grid cells below `δ`.
//! Below [`MIN_LAYER_CELLS`] cells the discrete solution is not in its
//! second-order regime (measured in `docs/hard-cases.md`): the binary then
//! warns, and every result file records the root attributes
//! `boundary_layer_thickness_m`, `boundary_layer_cells` and `under_resolved`
//! (0/1).
//!
//! A pure function of the node heights and tensors: it knows nothing of how
//! they were computed.

use crate::transient_output::BOUNDARY_LAYER_DEVIATION;
use orientation::{invariants, SymTensor};

/// Fewest cells below `δ` for which the solution is in its second-order
/// regime: chosen from the ladder at `ᾱ = 1e-5` in `docs/hard-cases.md`
/// (`tests/hard_cases.rs`, `resolution_threshold_is_where_the_order_reaches_two`).
pub const MIN_LAYER_CELLS: usize = 8;

/// The boundary layer of a profile and whether the grid resolves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLayer {
    /// `δ` (m): the largest node height where `a_3` departs from its
    /// free-surface value by more than [`BOUNDARY_LAYER_DEVIATION`]; 0 if
    /// only the bed node does, or none.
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

    /// The warning line for an under-resolved layer (without the
    /// `rodflow: warning:` prefix), else `None`.
    pub fn warning(&self) -> Option<String> {
        self.under_resolved().then(|| {
            format!(
                "the boundary layer (δ = {:.3e} m) holds only {} cell{}; at least \
                 {MIN_LAYER_CELLS} are needed for second-order accuracy — raise \
                 numerics.cells or numerics.clustering",
                self.thickness_m,
                self.cells,
                if self.cells == 1 { "" } else { "s" }
            )
        })
    }
}

/// The boundary layer of the profile `orientation` at the node heights
/// `heights_m` (bed first, free surface last).
pub fn boundary_layer(heights_m: &[f64], orientation: &[SymTensor]) -> BoundaryLayer {
    let a3: Vec<f64> = orientation
        .iter()
        .map(|a| invariants(a).nematic_order)
        .collect();
    let Some(&surface) = a3.last() else {
        return BoundaryLayer {
            thickness_m: 0.0,
            cells: 0,
            present: false,
        };
    };
    let departing: Vec<f64> = heights_m
        .iter()
        .zip(&a3)
        .filter(|(_, &a)| (a - surface).abs() > BOUNDARY_LAYER_DEVIATION * surface.abs())
        .map(|(&y, _)| y)
        .collect();
    let thickness_m = departing.iter().copied().fold(0.0, f64::max);
    let cells = heights_m
        .iter()
        .take(heights_m.len().saturating_sub(1))
        .filter(|&&y| y < thickness_m)
        .count();
    BoundaryLayer {
        thickness_m,
        cells,
        present: !departing.is_empty(),
    }
}

/// Write the root attributes `boundary_layer_thickness_m`,
/// `boundary_layer_cells` and `under_resolved` (0/1), replacing earlier ones.
pub fn write_attributes(file: &hdf5::File, layer: &BoundaryLayer) -> hdf5::Result<()> {
    let existing = file.attr_names()?;
    for name in ATTRIBUTES {
        if existing.iter().any(|a| a == name) {
            file.delete_attr(name)?;
        }
    }
    crate::output::number_attr(file, ATTRIBUTES[0], layer.thickness_m)?;
    crate::output::number_attr(file, ATTRIBUTES[1], layer.cells as u64)?;
    crate::output::number_attr(file, ATTRIBUTES[2], u8::from(layer.under_resolved()))
}

/// Names of the root attributes written by [`write_attributes`].
pub const ATTRIBUTES: [&str; 3] = [
    "boundary_layer_thickness_m",
    "boundary_layer_cells",
    "under_resolved",
];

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

    #[test]
    fn cells_below_the_thickness() {
        let y: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
        let mut a = vec![uniaxial(0.5); 11];
        a[0] = uniaxial(0.9);
        a[1] = uniaxial(0.8);
        a[2] = uniaxial(0.7);
        let layer = boundary_layer(&y, &a);
        assert!((layer.thickness_m - 0.2).abs() < 1e-15);
        assert_eq!(layer.cells, 2);
        assert!(layer.present && layer.under_resolved());
        assert!(layer.warning().unwrap().contains("only 2 cells"));
        // Only the bed node departs: a layer thinner than the first cell.
        a[1] = uniaxial(0.5);
        a[2] = uniaxial(0.5);
        let layer = boundary_layer(&y, &a);
        assert_eq!((layer.thickness_m, layer.cells), (0.0, 0));
        assert!(layer.under_resolved());
        // No layer at all: nothing to resolve.
        let layer = boundary_layer(&y, &vec![uniaxial(0.5); 11]);
        assert!(!layer.present && !layer.under_resolved() && layer.warning().is_none());
    }
}
