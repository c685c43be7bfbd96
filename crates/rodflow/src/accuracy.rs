//! How accurate a steady result is: the Richardson estimate of the
//! discretisation error of its headline numbers from a second solve on
//! half the cells (docs/accuracy.md, `model::accuracy`).
//!
//! The headlines are the drive's response (the surface velocity of an
//! incline, the top wall's shear stress of a Couette cell driven at a
//! speed, the wall's speed of one driven by a stress, a chute's plug
//! velocity), the bed's `a_3` and
//! the `θ` peak between the nodes
//! ([`model::measures::theta_peak_between_nodes`]). The clustered grids of `N` and `N/2` cells nest (every
//! other node), so the coarse solve sees the same geometry; it costs about
//! half the fine one.

use crate::problem::Problem;
use crate::solution::{solve, Solved};
use crate::Failure;
use model::accuracy::{
    ErrorEstimate, Headline, BED_A3, PLUG_VELOCITY, SURFACE_VELOCITY, THETA_MAX, TOP_SHEAR_STRESS,
    TOP_WALL_VELOCITY,
};
use model::measures::theta_peak_between_nodes;
use model::{CouetteDrive, Geometry, Layer};
use orientation::{invariants, Invariants};
use rodflow_hdf5::SteadyProfiles;
use rodflow_scenario::Scenario;

/// Fewest cells of the coarse grid: below it the coarse solution is not in
/// its asymptotic regime and the estimate means nothing.
pub const MIN_COARSE_CELLS: usize = 10;

/// The headline numbers of a steady layer result.
pub fn headlines(layer: &Layer, p: &SteadyProfiles) -> Vec<Headline> {
    let mut out = Vec::with_capacity(3);
    let drive = match layer.geometry {
        Geometry::Couette {
            drive: CouetteDrive::Speed(_),
            ..
        }
        | Geometry::Annular {
            drive: CouetteDrive::Speed(_),
            ..
        } => p.top_shear_stress_pa.map(|tau| Headline {
            name: TOP_SHEAR_STRESS,
            units: "Pa",
            value: tau,
        }),
        Geometry::Couette { .. } | Geometry::Annular { .. } => {
            p.velocity_m_s.last().map(|&v| Headline {
                name: TOP_WALL_VELOCITY,
                units: "m/s",
                value: v,
            })
        }
        Geometry::Chute { .. } => {
            p.velocity_m_s
                .iter()
                .copied()
                .reduce(f64::max)
                .map(|v| Headline {
                    name: PLUG_VELOCITY,
                    units: "m/s",
                    value: v,
                })
        }
        Geometry::Incline { .. } => p.velocity_m_s.last().map(|&v| Headline {
            name: SURFACE_VELOCITY,
            units: "m/s",
            value: v,
        }),
    };
    out.extend(drive);
    if layer.physics.orientation && !p.orientation.is_empty() {
        let nodes: Vec<Invariants> = p.orientation.iter().map(invariants).collect();
        out.push(Headline {
            name: BED_A3,
            units: "1",
            value: nodes[0].nematic_order,
        });
        let theta_max_deg = theta_peak_between_nodes(&p.heights_m, &nodes);
        if theta_max_deg.is_finite() {
            out.push(Headline {
                name: THETA_MAX,
                units: "degree",
                value: theta_max_deg,
            });
        }
    }
    out
}

/// Solve `scenario` once more on half its cells and attach the estimate
/// of the error of `solved`'s headlines to `solved.profiles` (written into
/// `/steady`). `Ok(false)` where no estimate is made: a homogeneous scene
/// (no grid), or a coarse grid of fewer than [`MIN_COARSE_CELLS`]. A
/// failure of the coarse solve is returned as it is.
pub fn estimate_error(scenario: &Scenario, solved: &mut Solved) -> Result<bool, Failure> {
    let cells = scenario.numerics.cells;
    let coarse_cells = cells / 2;
    if coarse_cells < MIN_COARSE_CELLS {
        return Ok(false);
    }
    let mut coarse = scenario.clone();
    coarse.numerics.cells = coarse_cells;
    let (Problem::Layer(fine_layer), Problem::Layer(coarse_layer)) = (
        Problem::of(scenario).map_err(|e| Failure::Input(e.to_string()))?,
        Problem::of(&coarse).map_err(|e| Failure::Input(e.to_string()))?,
    ) else {
        return Ok(false);
    };
    // A drive's steady state is that of its loads after the table's last
    // time (docs/model.md Sec. 6.1): both grids are solved there.
    let end_loads = |layer: Box<Layer>| match &layer.drive {
        Some(d) => layer.at_time(d.table.last_change()),
        None => *layer,
    };
    let (fine_layer, coarse_layer) = (end_loads(fine_layer), end_loads(coarse_layer));
    let on_coarse = solve(&coarse_layer, &coarse).map_err(|e| match e {
        Failure::Diagnosis(d) => Failure::Other(format!(
            "the error estimate's solve on {coarse_cells} cells failed: {}",
            d.message
        )),
        other => other,
    })?;
    solved.profiles.error_estimate = Some(ErrorEstimate::of(
        cells,
        &headlines(&fine_layer, &solved.profiles),
        coarse_cells,
        &headlines(&coarse_layer, &on_coarse.profiles),
    ));
    Ok(true)
}

/// `value unit ± error` for a summary line: the error with one significant
/// digit, nothing after the value where there is no estimate.
pub fn with_error(value: f64, units: &str, error: Option<f64>) -> String {
    match error {
        Some(e) => format!("{value:.4e} {units} ± {:.0e}", e.abs()),
        None => format!("{value:.4e} {units}"),
    }
}
