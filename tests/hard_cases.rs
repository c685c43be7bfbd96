//! Hard cases of the steady solver (issue: "hard cases stay numerically
//! stable"): each either converges with the invariants held or stops with a
//! diagnosis. Built from the shipped paper scenario with one field changed.

use orientation::SymTensor;
use rodflow::Scenario;
use rodflow_acceptance::{load, try_solve, Solved, OTHER_FRICTION_LAWS};
use steady::SteadyError;

fn paper() -> Scenario {
    load("paper/alpha-0.01_nu-0.05.json")
}

fn assert_admissible(label: &str, s: &Solved) {
    let trace = s
        .solution
        .orientation
        .iter()
        .map(|a| (a.trace() - 1.0).abs())
        .fold(0.0, f64::max);
    let lowest = s
        .invariants
        .iter()
        .map(|i| i.eigenvalues[0])
        .fold(f64::INFINITY, f64::min);
    println!(
        "{label}: {} Newton iterations, |tr A − 1| ≤ {trace:.1e}, smallest eigenvalue {lowest:.3e}",
        s.solution.iterations
    );
    for (a, inv) in s.solution.orientation.iter().zip(&s.invariants) {
        assert!(
            (a.trace() - 1.0).abs() <= 1e-12,
            "{label}: trace {}",
            a.trace()
        );
        assert!(
            inv.eigenvalues[0] >= -1e-12,
            "{label}: eigenvalue {}",
            inv.eigenvalues[0]
        );
    }
    assert!(
        s.solution
            .velocity
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0),
        "{label}: velocity"
    );
    assert!(
        s.solution
            .pressure
            .iter()
            .all(|p| p.is_finite() && *p >= 0.0),
        "{label}: pressure"
    );
}

/// Observed order from three nested grids, max norm of A over the coarse nodes.
fn observed_order(base: &Scenario, cells: [usize; 3]) -> f64 {
    let sol = cells.map(|n| {
        let mut s = base.clone();
        s.numerics.cells = n;
        try_solve(&s).expect("converges").solution.orientation
    });
    let diff = |c: &[SymTensor], f: &[SymTensor]| {
        c.iter()
            .enumerate()
            .map(|(i, a)| (a.0 - f[2 * i].0).amax())
            .fold(0.0, f64::max)
    };
    (diff(&sol[0], &sol[1]) / diff(&sol[1], &sol[2])).log2()
}

#[test]
fn thin_boundary_layers_converge_at_second_order_once_resolved() {
    for (alpha_bar, cells) in [(1e-4, [400, 800, 1600]), (1e-5, [800, 1600, 3200])] {
        let mut s = paper();
        s.orientation.as_mut().unwrap().alpha_bar = Some(alpha_bar);
        s.orientation.as_mut().unwrap().nu_bar_s = Some(0.0);
        s.numerics.cells = cells[0];
        assert_admissible("thin", &try_solve(&s).expect("converges"));
        let p = observed_order(&s, cells);
        println!("ᾱ = {alpha_bar}: observed order {p:.3} on {cells:?} cells");
        assert!(
            (1.8..=2.2).contains(&p),
            "ᾱ = {alpha_bar}: observed order {p}"
        );
    }
}

#[test]
fn nearly_zero_flux_wall_puts_the_bed_near_the_bulk() {
    // ν̄ = 10 s with the dense variant (the printed density's bed shear rate,
    // below 0.1 1/s, keeps ν̄ D'(0) small even at ν̄ = 10).
    let mut s = load("paper-dense/alpha-0.01_nu-0.05.json");
    s.orientation.as_mut().unwrap().nu_bar_s = Some(10.0);
    let solved = try_solve(&s).expect("converges");
    assert_admissible("ν̄ = 10", &solved);
    let (bed, bulk) = (
        solved.invariants[0].nematic_order,
        solved.bulk().nematic_order,
    );
    assert!(
        (bed - bulk).abs() < 1e-3 * bulk,
        "bed a_3 {bed} vs bulk {bulk}"
    );
}

#[test]
fn gentle_slopes_are_diagnosed_static_with_the_height() {
    // Isotropic rheology window: the bulk orientation flows above 1.04° (rodflow check);
    // with ν̄ = 0 the bed takes the flat tensor, which demands μ = tan γ/(0.55/√2).
    let mut s = paper();
    s.orientation.as_mut().unwrap().nu_bar_s = Some(0.0);
    for (slope, bed_only) in [(1.0, false), (1.7, true)] {
        s.geometry.slope_deg = Some(slope);
        match try_solve(&s) {
            Err(SteadyError::Diagnosis(d)) => {
                assert!(
                    matches!(d.diagnosis, rheology::ShearDiagnosis::Static { .. }),
                    "{slope}°: {d}"
                );
                assert!(
                    d.height >= 0.0 && d.height < 0.01 * s.derived().unwrap().height_m,
                    "{slope}°: {d}"
                );
            }
            other => panic!(
                "{slope}°: expected a static diagnosis, got {:?}",
                other.map(|_| ())
            ),
        }
        // Only the bed layer is static at 1.7°: the bulk orientation flows there.
        let derived = s.derived().unwrap();
        let bulk = steady::bulk_orientation(&rodflow::problem::layer(&s).unwrap()).unwrap();
        let bulk_flows = derived
            .rheology
            .steady_friction(slope.to_radians().tan(), &bulk)
            .is_ok();
        assert_eq!(bulk_flows, bed_only, "{slope}°");
    }
}

#[test]
fn steep_slopes_are_diagnosed_as_runaway() {
    let mut s = paper();
    s.geometry.slope_deg = Some(80.0);
    match try_solve(&s) {
        Err(SteadyError::Diagnosis(d)) => {
            assert!(
                matches!(d.diagnosis, rheology::ShearDiagnosis::Runaway { .. }),
                "{d}"
            )
        }
        other => panic!("expected runaway, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn spheres_stay_isotropic_in_the_bulk_with_theta_undefined_there() {
    let mut s = paper();
    s.grains.lambda = None;
    s.grains.psi = None;
    s.grains.length_m = s.grains.diameter_m; // r_g = 0: λ = 0, ψ = 0.85
                                             // A thin layer (ᾱ = 0.001), so that there is a bulk the flat bed does not
                                             // reach: the bed's anisotropy decays like exp(−y/ℓ), ℓ = sqrt(α/ψ) ≈ 0.034 h,
                                             // to ~1e-11 above ȳ = 0.8.
    s.orientation.as_mut().unwrap().alpha_bar = Some(0.001);
    let solved = try_solve(&s).expect("converges");
    assert_admissible("spheres", &solved);
    for (y, (a, inv)) in solved
        .y_bar()
        .iter()
        .zip(solved.solution.orientation.iter().zip(&solved.invariants))
    {
        if *y > 0.8 {
            assert!(
                (a.0 - SymTensor::isotropic().0).amax() < 1e-9,
                "ȳ = {y}: {a:?}"
            );
            assert!(inv.theta.is_nan(), "θ is undefined for an isotropic state");
        }
    }
}

#[test]
fn discs_and_needles_converge_with_admissible_orientation() {
    for length_over_diameter in [0.5, 0.1, 20.0, 199.0] {
        let mut s = load("paper-dense/alpha-0.01_nu-0.05.json");
        s.grains.lambda = None;
        s.grains.psi = None;
        s.grains.length_m = Some(length_over_diameter * s.grains.diameter_m.unwrap());
        let solved = try_solve(&s).unwrap_or_else(|e| panic!("l/d = {length_over_diameter}: {e}"));
        assert_admissible(&format!("l/d = {length_over_diameter}"), &solved);
    }
}

#[test]
fn other_friction_laws_and_exponents_converge() {
    for law in OTHER_FRICTION_LAWS {
        let mut s = load("paper-dense/alpha-0.01_nu-0.05.json");
        s.rheology.as_mut().unwrap().friction = law;
        let solved = try_solve(&s).unwrap_or_else(|e| panic!("{law:?}: {e}"));
        assert_admissible(&format!("{law:?}"), &solved);
    }
}

#[test]
fn fine_grids_and_the_whole_density_range_converge() {
    let mut times = Vec::new();
    for cells in [1000, 4000] {
        let mut s = paper();
        s.numerics.cells = cells;
        let start = std::time::Instant::now();
        let solved = try_solve(&s).expect("converges");
        times.push(start.elapsed().as_secs_f64());
        assert_admissible(&format!("{cells} cells"), &solved);
    }
    println!(
        "1000 → 4000 cells: {:.1} ms → {:.1} ms ({:.2}× for 4× the cells)",
        1e3 * times[0],
        1e3 * times[1],
        times[1] / times[0]
    );
    for rho in [0.1, 1.0, 10.0, 100.0, 1000.0, 2000.0] {
        let mut s = paper();
        s.rheology.as_mut().unwrap().bulk_density_kg_m3 = rho;
        let solved = try_solve(&s).unwrap_or_else(|e| panic!("ρ = {rho}: {e}"));
        assert_admissible(&format!("ρ = {rho}"), &solved);
    }
}

/// The resolution threshold of `model::measures::MIN_LAYER_CELLS`:
/// ᾱ = 1e-5 (the thinnest layer of the thin-layer test) on 8 … 400 cells,
/// with the Dirichlet bed (ν̄ = 0) and the jump condition (ν̄ = 0.05 s). For
/// each grid: the cells below δ, the observed order on the ladder
/// (n, 2n, 4n), and the errors of the surface velocity (relative) and of A
/// (max over the grid's nodes) against a 6400-cell reference.
#[test]
fn resolution_threshold_is_where_the_order_reaches_two() {
    use model::measures::MIN_LAYER_CELLS;
    let mut needed = 0;
    for nu_bar in [0.0, 0.05] {
        let mut s = paper();
        s.orientation.as_mut().unwrap().alpha_bar = Some(1e-5);
        s.orientation.as_mut().unwrap().nu_bar_s = Some(nu_bar);
        let solve_on = |n: usize| {
            let mut s = s.clone();
            s.numerics.cells = n;
            try_solve(&s).expect("converges")
        };
        // max |A_c − A_f| over the coarse nodes of nested grids.
        let diff = |c: &Solved, f: &Solved| {
            let stride = (f.solution.orientation.len() - 1) / (c.solution.orientation.len() - 1);
            c.solution
                .orientation
                .iter()
                .enumerate()
                .map(|(i, a)| (a.0 - f.solution.orientation[stride * i].0).amax())
                .fold(0.0, f64::max)
        };
        let reference = solve_on(6400);
        println!(
            "ᾱ = 1e-5, ν̄ = {nu_bar}: cells | δ (m) | cells in layer | order (n,2n,4n) \
             | surface-velocity error | max |ΔA|"
        );
        for n in [8, 10, 16, 20, 25, 32, 40, 50, 64, 80, 100, 200, 400] {
            let ladder = [solve_on(n), solve_on(2 * n), solve_on(4 * n)];
            let layer = ladder[0].problem.bed_layer(&ladder[0].solution.orientation);
            let order = (diff(&ladder[0], &ladder[1]) / diff(&ladder[1], &ladder[2])).log2();
            let err_a = diff(&ladder[0], &reference);
            let err_v = (ladder[0].surface_velocity() - reference.surface_velocity()).abs()
                / reference.surface_velocity();
            println!(
                "{n:5} | {:.3e} | {:3} | {order:.3} | {err_v:.2e} | {err_a:.2e}",
                layer.thickness_m, layer.cells
            );
            let good = order >= 1.8 && err_v <= 1e-3 && err_a <= 1e-3;
            if !good {
                needed = needed.max(layer.cells + 1);
            }
            if layer.cells >= MIN_LAYER_CELLS {
                assert!(
                    good,
                    "{n} cells, {layer:?}: order {order}, errors {err_v} {err_a}"
                );
            }
        }
    }
    println!(
        "every grid with at least {needed} cells in the layer has order >= 1.8 and both \
         errors <= 1e-3; MIN_LAYER_CELLS = {MIN_LAYER_CELLS}"
    );
    assert!(needed <= MIN_LAYER_CELLS && MIN_LAYER_CELLS <= needed + 2);
}
