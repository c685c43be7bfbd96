//! The nine cases of the paper's sweep (docs/model.md Sec. 8), as shipped in
//! `scenarios/paper/` (bulk density as printed, 0.1 kg/m³) and
//! `scenarios/paper-dense/` (1500 kg/m³): invariants and the paper's claims 1–7.
//!
//! With the printed density the bed shear rate is below 0.1 1/s, so the
//! strength of the jump `ν̄ D'(0) ∂A/∂ȳ` is small and the effects of `ν̄` are
//! real but small (docs/model.md Sec. 8); claims about `ν̄` are asserted on both
//! variants where the printed one shows them, and on the dense one alone
//! where the printed effect is below 1e-3 of the quantity.

// The sweep is a 3×3 table indexed by (ᾱ, ν̄); index loops read as the table does.
#![allow(clippy::needless_range_loop)]

use orientation::SymTensor;
use rodflow_acceptance::{paper_scenario, solve, Solved, ALPHA_BARS, NU_BARS};
use std::sync::OnceLock;

/// `cases(variant)[a][n]` for `ALPHA_BARS[a]`, `NU_BARS[n]`, solved once.
fn cases(variant: &str) -> &'static [[Solved; 3]; 3] {
    static PRINTED: OnceLock<[[Solved; 3]; 3]> = OnceLock::new();
    static DENSE: OnceLock<[[Solved; 3]; 3]> = OnceLock::new();
    let cell = if variant == "paper" { &PRINTED } else { &DENSE };
    cell.get_or_init(|| ALPHA_BARS.map(|a| NU_BARS.map(|n| solve(&paper_scenario(variant, a, n)))))
}

const VARIANTS: [&str; 2] = ["paper", "paper-dense"];

fn strictly_increasing(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] > w[0])
}

fn strictly_decreasing(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] < w[0])
}

#[test]
fn trace_is_one_eigenvalues_non_negative_and_out_of_plane_parts_zero() {
    for variant in VARIANTS {
        for (row, a) in cases(variant).iter().zip(ALPHA_BARS) {
            for (case, n) in row.iter().zip(NU_BARS) {
                for (ai, inv) in case.solution.orientation.iter().zip(&case.invariants) {
                    assert!(
                        (ai.trace() - 1.0).abs() <= 1e-12,
                        "{variant} {a} {n}: trace {}",
                        ai.trace()
                    );
                    assert!(
                        inv.eigenvalues[0] >= -1e-12,
                        "{variant} {a} {n}: eigenvalue {}",
                        inv.eigenvalues[0]
                    );
                    // The flow and the bed have no xz/yz parts, so neither does A (docs/model.md Sec. 1).
                    assert!(ai.0[4].abs() <= 1e-15 && ai.0[5].abs() <= 1e-15);
                }
            }
        }
    }
}

/// Claim 1: larger ᾱ widens the boundary layer.
#[test]
fn claim_1_larger_alpha_widens_the_boundary_layer() {
    for variant in VARIANTS {
        for n in 0..3 {
            let widths: Vec<f64> = (0..3)
                .map(|a| cases(variant)[a][n].layer_thickness())
                .collect();
            assert!(
                strictly_increasing(&widths),
                "{variant} ν̄ = {}: {widths:?}",
                NU_BARS[n]
            );
        }
    }
}

/// Claim 2: θ rises from the bed to a maximum and falls to the bulk value;
/// ᾱ sets where the maximum is; a larger ν̄ weakens it.
#[test]
fn claim_2_theta_has_an_interior_maximum_placed_by_alpha_and_weakened_by_nu() {
    for variant in VARIANTS {
        for row in cases(variant) {
            for case in row {
                let (at, max) = case.theta_max();
                let bulk = case.bulk().theta;
                let near_bed = case
                    .invariants
                    .iter()
                    .find(|i| !i.theta.is_nan())
                    .unwrap()
                    .theta;
                assert!(
                    at > 0.0 && at < 1.0 && max > bulk && max > near_bed,
                    "{variant}: max {max} at {at}"
                );
            }
        }
        for n in 0..3 {
            let at: Vec<f64> = (0..3).map(|a| cases(variant)[a][n].theta_max().0).collect();
            assert!(
                strictly_increasing(&at),
                "{variant}: θ max positions {at:?}"
            );
        }
    }
    // The height of the maximum above the bulk falls with ν̄. With the printed
    // density the change is below 1e-3 of the excess (see the module note).
    for a in 0..3 {
        let excess: Vec<f64> = (0..3)
            .map(|n| {
                let c = &cases("paper-dense")[a][n];
                c.theta_max().1 - c.bulk().theta
            })
            .collect();
        assert!(
            strictly_decreasing(&excess),
            "dense ᾱ = {}: {excess:?}",
            ALPHA_BARS[a]
        );
    }
}

/// Claim 3: a_3 is smallest at the bed and rises to the bulk value.
#[test]
fn claim_3_nematic_order_is_smallest_at_the_bed_and_rises_to_the_bulk() {
    for variant in VARIANTS {
        for row in cases(variant) {
            for case in row {
                let a3: Vec<f64> = case.invariants.iter().map(|i| i.nematic_order).collect();
                assert!(
                    a3.windows(2).all(|w| w[1] >= w[0] - 1e-12),
                    "{variant}: a_3 not rising"
                );
                assert!(a3[0] < *a3.last().unwrap());
            }
        }
    }
}

/// Claim 4: ζ has a minimum near the bed; the dip fades as ν̄ grows.
#[test]
fn claim_4_ordering_dips_near_the_bed_and_the_dip_fades_with_nu() {
    for variant in VARIANTS {
        for a in 0..3 {
            let no_jump = &cases(variant)[a][0];
            let (i, min) = no_jump.ordering_min();
            assert!(
                i > 0 && no_jump.y_bar()[i] < 0.2,
                "{variant}: ζ minimum at ȳ = {}",
                no_jump.y_bar()[i]
            );
            assert!(min < no_jump.invariants[0].ordering && min < no_jump.bulk().ordering);
            // Depth of the dip below the bed value.
            let dips: Vec<f64> = (0..3)
                .map(|n| {
                    let c = &cases(variant)[a][n];
                    c.invariants[0].ordering - c.ordering_min().1
                })
                .collect();
            // Fades: each larger ν̄ gives a shallower dip, until there is none.
            let fades = dips
                .windows(2)
                .all(|w| w[1] < w[0] || (w[0] == 0.0 && w[1] == 0.0));
            assert!(
                dips[0] > 0.0 && fades,
                "{variant} ᾱ = {}: dips {dips:?}",
                ALPHA_BARS[a]
            );
        }
    }
}

/// Claim 5: with ν̄ = 0 the bed grains take A_s exactly; with larger ν̄ they
/// move toward the bulk state.
#[test]
fn claim_5_bed_takes_the_wall_tensor_without_jump_and_moves_to_the_bulk_with_it() {
    let flat = SymTensor::flat_bed();
    for variant in VARIANTS {
        for row in cases(variant) {
            assert_eq!(row[0].bed_distance(&flat), 0.0);
            let to_bulk: Vec<f64> = row
                .iter()
                .map(|c| c.bed_distance(c.solution.orientation.last().unwrap()))
                .collect();
            assert!(
                strictly_decreasing(&to_bulk),
                "{variant}: bed distance to the bulk {to_bulk:?}"
            );
        }
    }
}

/// Claim 6: the velocity falls as ᾱ grows and rises as ν̄ grows.
#[test]
fn claim_6_velocity_falls_with_alpha_and_rises_with_nu() {
    for variant in VARIANTS {
        let c = cases(variant);
        for n in 0..3 {
            let v: Vec<f64> = (0..3).map(|a| c[a][n].surface_velocity()).collect();
            assert!(strictly_decreasing(&v), "{variant}: {v:?}");
        }
        for row in c {
            let v: Vec<f64> = row.iter().map(Solved::surface_velocity).collect();
            assert!(strictly_increasing(&v), "{variant}: {v:?}");
        }
    }
}

/// Claim 7: the pressure departs from a straight line, more for smaller ᾱ
/// (the paper's Fig. 5a, at ν̄ = 0), less for larger ν̄ (Fig. 5b, ᾱ = 0.01).
///
/// Both trends hold at every case of the printed variant. In the dense
/// variant the ᾱ trend holds at ν̄ = 0 but reverses at ν̄ > 0 (the strong jump
/// makes the bed orientation nearly bulk, and a wider layer then carries more
/// of the remaining inhomogeneity), so there it is asserted where the paper
/// states it.
#[test]
fn claim_7_pressure_departs_from_linear_more_for_small_alpha_less_for_large_nu() {
    for variant in VARIANTS {
        let c = cases(variant);
        let nus = if variant == "paper" { 0..3 } else { 0..1 };
        for n in nus {
            let d: Vec<f64> = (0..3).map(|a| c[a][n].pressure_departure()).collect();
            assert!(
                d.iter().all(|x| *x > 1e-2),
                "{variant}: visibly non-linear {d:?}"
            );
            assert!(
                strictly_decreasing(&d),
                "{variant} ν̄ = {}: {d:?}",
                NU_BARS[n]
            );
        }
        for row in c {
            let d: Vec<f64> = row.iter().map(Solved::pressure_departure).collect();
            assert!(strictly_decreasing(&d), "{variant}: {d:?}");
        }
    }
}
