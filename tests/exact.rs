//! Exact solutions and measured orders of convergence on shipped scenarios.

use rodflow_acceptance::{load, observed_orders, solve};

/// docs/model.md Sec. 5: with η = 0, φ = 1, β = 1, μ = √2 tan γ everywhere,
/// `I_0 = (√2 tan γ − μ_s)/μ_1`, `p = ρ g cos γ (h − y)` and
/// `v(y) = (2/3) √2 I_0 sqrt(ρ g cos γ/ρ_s)/d · (h^{3/2} − (h − y)^{3/2})`.
#[test]
fn bagnold_scenario_matches_the_exact_profile_with_a_measured_order() {
    let mut scenario = load("bagnold.json");
    let derived = scenario.derived().unwrap();
    let rheology::Friction::Power(law) = derived.rheology.friction else {
        panic!("bagnold.json uses the power law")
    };
    assert_eq!(
        (
            derived.rheology.anisotropy.eta,
            derived.rheology.anisotropy.phi,
            law.beta
        ),
        (0.0, 1.0, 1.0)
    );
    let (h, g) = (derived.height_m, derived.slope_rad);
    let load = derived.bulk_density_kg_m3 * derived.gravity_m_s2 * g.unwrap().cos();
    let i0 = (2f64.sqrt() * g.unwrap().tan() - law.mu_s) / law.mu_1;
    let k = (load / derived.rheology.solid_density).sqrt();
    let exact = |y: f64| {
        2.0 / 3.0 * 2f64.sqrt() * i0 * k / derived.rheology.diameter
            * (h.powf(1.5) - (h - y).powf(1.5))
    };
    let mut errors = Vec::new();
    for cells in [50, 100, 200] {
        scenario.numerics.cells = cells;
        let s = solve(&scenario);
        let y = s.problem.grid().nodes();
        let err = y
            .iter()
            .zip(&s.solution.velocity)
            .map(|(&y, v)| (v - exact(y)).abs())
            .fold(0.0, f64::max);
        errors.push(err / exact(h));
        for (&y, p) in y.iter().zip(&s.solution.pressure) {
            assert!(
                (p - load * (h - y)).abs() <= 1e-12 * load * h,
                "pressure is the overburden"
            );
        }
    }
    let orders = observed_orders(&errors);
    println!("Bagnold: relative max errors {errors:?}, observed orders {orders:?}");
    assert!(errors[2] < 1e-4);
    for p in orders {
        assert!((1.8..=2.2).contains(&p), "observed order {p}");
    }
}

/// Observed order from three grids N, 2N, 4N (node 2i of a grid is node i of
/// the next coarser one: same map, ξ halved), in the max norm over the coarse
/// nodes, for `A` and for `v` relative to the surface velocity: the
/// three-grid miniature of the work-precision study (`rodflow-study accuracy`,
/// docs/accuracy.md).
fn assert_second_order(relative: &str) {
    let mut scenario = load(relative);
    let solved: Vec<_> = [100, 200, 400]
        .into_iter()
        .map(|n| {
            scenario.numerics.cells = n;
            solve(&scenario).solution
        })
        .collect();
    let diff = |c: &steady::SteadySolution, f: &steady::SteadySolution| {
        let da = c
            .orientation
            .iter()
            .enumerate()
            .map(|(i, a)| (a.0 - f.orientation[2 * i].0).amax())
            .fold(0.0, f64::max);
        let dv = c
            .velocity
            .iter()
            .enumerate()
            .map(|(i, v)| (v - f.velocity[2 * i]).abs())
            .fold(0.0, f64::max);
        (da, dv / f.velocity.last().unwrap())
    };
    let (a1, v1) = diff(&solved[0], &solved[1]);
    let (a2, v2) = diff(&solved[1], &solved[2]);
    let (pa, pv) = ((a1 / a2).log2(), (v1 / v2).log2());
    println!("{relative}: differences A {a1:.3e} {a2:.3e}, v {v1:.3e} {v2:.3e}; orders A {pa:.3}, v {pv:.3}");
    assert!((1.8..=2.2).contains(&pa), "orientation order {pa}");
    assert!((1.8..=2.2).contains(&pv), "velocity order {pv}");
}

#[test]
fn paper_case_converges_at_second_order() {
    assert_second_order("paper/alpha-0.01_nu-0.05.json");
}

/// The thin boundary layer (ᾱ = 0.001, about a tenth of the paper case's).
#[test]
fn thin_layer_case_converges_at_second_order() {
    assert_second_order("paper/alpha-0.001_nu-0.05.json");
}
