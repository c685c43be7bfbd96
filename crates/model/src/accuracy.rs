//! The discretisation error of a result's headline numbers, estimated by
//! Richardson extrapolation from the grid of the result and a coarser one
//! (docs/accuracy.md): for a scheme of order `p` on grids of `N` and `M < N`
//! cells (`r = N/M`), `Q_N = Q + C/N^p` and `Q_M = Q + C r^p/N^p` give the
//! error of the fine value, `Q_N − Q ≈ (Q_M − Q_N)/(r^p − 1)`.

/// Order of the spatial scheme (docs/model.md Sec. 11; measured 1.997 and
/// 1.999 in docs/accuracy.md).
pub const SCHEME_ORDER: f64 = 2.0;

/// Headline name of an incline's surface velocity (m/s).
pub const SURFACE_VELOCITY: &str = "surface_velocity_m_s";
/// Headline name of the top wall's speed of a Couette cell driven by a
/// stress (m/s).
pub const TOP_WALL_VELOCITY: &str = "top_wall_velocity_m_s";
/// Headline name of a chute's fastest velocity, its plug's (m/s).
pub const PLUG_VELOCITY: &str = "plug_velocity_m_s";
/// Headline name of the top wall's shear stress of a Couette cell driven
/// at a speed (Pa).
pub const TOP_SHEAR_STRESS: &str = "top_shear_stress_pa";
/// Headline name of `a_3` at the bed.
pub const BED_A3: &str = "bed_a3";
/// Headline name of the `θ` peak (degree).
pub const THETA_MAX: &str = "theta_max_deg";

/// One headline number of a result: a name (its HDF5 attribute), units and
/// the value on the result's grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Headline {
    /// Attribute name, e.g. `surface_velocity_m_s`.
    pub name: &'static str,
    /// Units (UDUNITS spelling, `"1"` dimensionless, `"degree"`).
    pub units: &'static str,
    /// The value.
    pub value: f64,
}

/// A headline number with its estimated discretisation error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimated {
    /// The number on the result's grid.
    pub headline: Headline,
    /// Estimated error `Q_N − Q` of the value (same units); NaN where the
    /// coarse grid has no value.
    pub error: f64,
}

/// The error estimate of a result: the coarse grid and each headline.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorEstimate {
    /// Cells of the result's grid.
    pub cells: usize,
    /// Cells of the coarse grid.
    pub coarse_cells: usize,
    /// The headline numbers and their errors.
    pub quantities: Vec<Estimated>,
}

/// `(coarse − fine)/(r^p − 1)`: the Richardson estimate of the error
/// `Q_fine − Q` of `fine`, computed on a grid `r` times finer than
/// `coarse`, for a scheme of order `p`.
pub fn richardson_error(fine: f64, coarse: f64, ratio: f64, order: f64) -> f64 {
    (coarse - fine) / (ratio.powf(order) - 1.0)
}

impl ErrorEstimate {
    /// The estimate from the headlines of the same result on `cells` and on
    /// `coarse_cells` (matched by name), for a scheme of [`SCHEME_ORDER`].
    pub fn of(
        cells: usize,
        fine: &[Headline],
        coarse_cells: usize,
        coarse: &[Headline],
    ) -> ErrorEstimate {
        let ratio = cells as f64 / coarse_cells as f64;
        let quantities = fine
            .iter()
            .map(|h| {
                let coarse = coarse.iter().find(|c| c.name == h.name);
                Estimated {
                    headline: *h,
                    error: coarse.map_or(f64::NAN, |c| {
                        richardson_error(h.value, c.value, ratio, SCHEME_ORDER)
                    }),
                }
            })
            .collect();
        ErrorEstimate {
            cells,
            coarse_cells,
            quantities,
        }
    }

    /// The estimated error of the velocity at the top of the layer (m/s):
    /// an incline's surface or a stress-driven wall, if estimated.
    pub fn top_velocity_error(&self) -> Option<f64> {
        self.error_of(SURFACE_VELOCITY)
            .or_else(|| self.error_of(TOP_WALL_VELOCITY))
    }

    /// The estimated error of the headline `name`, if estimated.
    pub fn error_of(&self, name: &str) -> Option<f64> {
        self.quantities
            .iter()
            .find(|q| q.headline.name == name)
            .map(|q| q.error)
            .filter(|e| e.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Q_N = Q + C/N²` exactly: the estimate recovers `C/N²` exactly.
    #[test]
    fn a_second_order_sequence_is_extrapolated_exactly() {
        let exact = 2.0;
        let q = |n: f64| exact + 3.0 / (n * n);
        for (n, m) in [(400usize, 200usize), (401, 200), (1000, 333)] {
            let headline = |cells: usize| Headline {
                name: "surface_velocity_m_s",
                units: "m/s",
                value: q(cells as f64),
            };
            let e = ErrorEstimate::of(n, &[headline(n)], m, &[headline(m)]);
            let error = e.error_of("surface_velocity_m_s").unwrap();
            let truth = q(n as f64) - exact;
            // Round-off: Q ≈ 2 carries ~4e-16 absolute, the error ~1e-5.
            assert!(
                (error - truth).abs() < 1e-9 * truth,
                "{n}/{m}: {error} vs {truth}"
            );
        }
    }

    #[test]
    fn a_headline_missing_on_the_coarse_grid_has_no_error() {
        let h = Headline {
            name: "theta_max_deg",
            units: "degree",
            value: 10.0,
        };
        let e = ErrorEstimate::of(100, &[h], 50, &[]);
        assert!(e.quantities[0].error.is_nan());
        assert_eq!(e.error_of("theta_max_deg"), None);
    }
}
