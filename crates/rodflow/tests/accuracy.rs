//! The error estimate of a steady result (`rodflow::accuracy`) against the
//! true discretisation error, measured against a 6400-cell solution.
//!
//! On the shipped paper cases at their 400 cells the reference's own error
//! is `(400/6400)² = 1/256` of the estimated one (second order), so
//! `Q_400 − Q_6400` is the true error to 0.4%. The estimate must lie within
//! a factor 2 of it, with the same sign: the claim of docs/accuracy.md,
//! whose table covers every shipped case (`scripts/error_estimates.py`).

use rodflow::accuracy::{estimate_error, headlines};
use rodflow::problem::layer;
use rodflow::solution::solve;
use rodflow::Scenario;

const REFERENCE_CELLS: usize = 6400;

fn shipped(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    rodflow::load(&path).expect("shipped scenario")
}

#[test]
fn estimates_are_within_a_factor_two_of_the_true_errors() {
    for name in [
        "paper/alpha-0.01_nu-0.05.json",
        "paper/alpha-0.001_nu-0.02.json",
        "paper-dense/alpha-0.005_nu-0.02.json",
        "scenes/couette-two-walls.json",
    ] {
        let scenario = shipped(name);
        let fine_layer = layer(&scenario).unwrap();
        let mut solved = solve(&fine_layer, &scenario).unwrap();
        assert!(estimate_error(&scenario, &mut solved).unwrap());
        let estimate = solved.profiles.error_estimate.clone().unwrap();
        assert_eq!(
            (estimate.cells, estimate.coarse_cells),
            (scenario.numerics.cells, scenario.numerics.cells / 2)
        );

        let mut reference = scenario.clone();
        reference.numerics.cells = REFERENCE_CELLS;
        let reference_layer = layer(&reference).unwrap();
        let on_reference = solve(&reference_layer, &reference).unwrap();
        let truth = headlines(&reference_layer, &on_reference.profiles);
        assert_eq!(
            estimate.quantities.len(),
            3,
            "{name}: drive, bed a_3, θ peak"
        );
        for q in &estimate.quantities {
            let exact = truth.iter().find(|t| t.name == q.headline.name).unwrap();
            let true_error = q.headline.value - exact.value;
            let ratio = q.error / true_error;
            println!(
                "{name}: {} = {:.6e} {}, estimated error {:.2e}, true {:.2e}, ratio {ratio:.2}",
                q.headline.name, q.headline.value, q.headline.units, q.error, true_error
            );
            if true_error == 0.0 {
                // Nothing to estimate: the estimate must say so exactly.
                assert_eq!(q.error, 0.0, "{name}: {}", q.headline.name);
                continue;
            }
            assert!(
                (0.5..=2.0).contains(&ratio),
                "{name}: {}: estimated {:e}, true {true_error:e}",
                q.headline.name,
                q.error
            );
        }
    }
}

/// A homogeneous scene has no grid, and a grid whose half would hold fewer
/// than `MIN_COARSE_CELLS` gives no estimate rather than a meaningless one.
#[test]
fn no_estimate_without_a_grid_to_halve() {
    let mut scenario = shipped("paper/alpha-0.01_nu-0.05.json");
    scenario.numerics.cells = 2 * rodflow::accuracy::MIN_COARSE_CELLS - 1;
    let mut solved = solve(&layer(&scenario).unwrap(), &scenario).unwrap();
    assert!(!estimate_error(&scenario, &mut solved).unwrap());
    assert!(solved.profiles.error_estimate.is_none());

    let scene = shipped("scenes/homogeneous-simple-shear.json");
    let problem = rodflow::Problem::of(&scene).unwrap();
    let mut solved = rodflow::solution::solve_scenario(&problem, &scene).unwrap();
    assert!(!estimate_error(&scene, &mut solved).unwrap());
}
