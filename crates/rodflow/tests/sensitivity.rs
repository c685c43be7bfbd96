//! Sensitivities of the steady solution (`rodflow::sensitivity`) against
//! central differences of the solver itself.
//!
//! The solver is differenced with the relative step `H = 1e-4` of the
//! parameter, with Newton converged to 1e-13 in the update. The
//! difference's truncation error is `O(H²) ≈ 1e-8` of the derivative, and
//! its convergence error about `1e-13/H = 1e-9` of the field. The implicit
//! function theorem's derivative must agree with it to [`AGREEMENT`] in each
//! field's largest derivative (fields whose derivative is below 1e-9 of the
//! field's size are exactly zero or tiny, and are compared absolutely).

use orientation::invariants;
use rodflow::problem::layer;
use rodflow::sensitivity::sensitivities;
use rodflow::solution::solve;
use rodflow::Scenario;

const AGREEMENT: f64 = 1e-6;
const H: f64 = 1e-4;

fn shipped(name: &str, cells: usize) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let mut s = rodflow::load(&path).expect("shipped scenario");
    s.numerics.cells = cells;
    s.numerics.newton_tolerance = 1e-13;
    s
}

/// Node fields of a steady solve: v, p, the six A components, a_3.
fn fields(s: &Scenario) -> Vec<Vec<f64>> {
    let solved = solve(&layer(s).unwrap(), s).unwrap();
    let p = &solved.profiles;
    let mut out = vec![p.velocity_m_s.clone(), p.pressure_pa.clone()];
    for k in 0..6 {
        out.push(p.orientation.iter().map(|a| a.0[k]).collect());
    }
    out.push(
        p.orientation
            .iter()
            .map(|a| invariants(a).nematic_order)
            .collect(),
    );
    out
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn check(name: &str, scenario: &Scenario, parameter: &str) {
    let solved = solve(&layer(scenario).unwrap(), scenario).unwrap();
    let tau = solved.profiles.top_shear_stress_pa.unwrap_or(0.0);
    let s = &sensitivities(
        scenario,
        &solved.profiles.orientation,
        tau,
        &[parameter.to_owned()],
    )
    .unwrap_or_else(|e| panic!("{name} {parameter}: {e}"))[0];
    let value = scenario.number_at(parameter).unwrap();
    let h = H * value.abs();
    let plus = fields(&scenario.with_number(parameter, value + h).unwrap());
    let minus = fields(&scenario.with_number(parameter, value - h).unwrap());
    let base = fields(scenario);
    let mut exact = vec![s.velocity.clone(), s.pressure.clone()];
    for k in 0..6 {
        exact.push(s.orientation.iter().map(|a| a.0[k]).collect());
    }
    exact.push(s.nematic_order.clone());
    let labels = [
        "v", "p", "A_xx", "A_yy", "A_zz", "A_xy", "A_xz", "A_yz", "a_3",
    ];
    for (k, label) in labels.iter().enumerate() {
        let fd: Vec<f64> = plus[k]
            .iter()
            .zip(&minus[k])
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect();
        let worst = exact[k]
            .iter()
            .zip(&fd)
            .map(|(e, f)| (e - f).abs())
            .fold(0.0, f64::max);
        let scale = max_abs(&fd);
        let size = max_abs(&base[k]).max(1e-300);
        if scale * value.abs() < 1e-9 * size {
            // No derivative to speak of (e.g. A_xz, A_yz ≡ 0).
            assert!(
                worst * value.abs() < 1e-8 * size.max(1.0),
                "{name} {parameter} {label}: {worst:e}"
            );
            continue;
        }
        println!(
            "{name}: d{label}/d({parameter}) max {scale:.3e}, relative difference {:.1e}",
            worst / scale
        );
        assert!(
            worst <= AGREEMENT * scale,
            "{name} {parameter} {label}: IFT and solver differences differ by {:e} of {scale:e}",
            worst / scale
        );
    }
}

#[test]
fn incline_sensitivities_equal_differences_of_the_solver() {
    let scenario = shipped("paper/alpha-0.01_nu-0.05.json", 100);
    for parameter in [
        "orientation.alpha_bar",
        "orientation.nu_bar_s",
        "grains.lambda",
        "grains.psi",
        "rheology.eta",
        "rheology.friction.mu_s",
        "rheology.friction.mu_1",
        "geometry.slope_deg",
    ] {
        check("paper", &scenario, parameter);
    }
}

#[test]
fn couette_sensitivities_include_the_wall_stress() {
    // Driven at a speed: the wall stress is an unknown that moves with
    // every parameter; the drive itself (and the normal stress) are
    // parameters too.
    let scenario = shipped("scenes/couette-two-walls.json", 100);
    for parameter in [
        "geometry.top_wall_speed_m_s",
        "geometry.normal_stress_pa",
        "orientation.alpha_bar",
        "orientation.nu_bar_s",
        "grains.lambda",
        "grains.psi",
        "rheology.eta",
        "rheology.friction.mu_s",
        "rheology.friction.mu_1",
    ] {
        check("couette", &scenario, parameter);
    }
}

#[test]
fn annular_sensitivities_include_the_radius_and_the_wall_stress() {
    // Driven at a speed, like the Couette cell; the inner radius moves the
    // grid's radii, the wall stress's r⁻² and the curvature terms.
    let scenario = shipped("scenes/annular.json", 100);
    for parameter in [
        "geometry.inner_wall_speed_m_s",
        "geometry.inner_radius_m",
        "geometry.normal_stress_pa",
        "orientation.alpha_bar",
        "orientation.nu_bar_s",
        "rheology.eta",
        "rheology.friction.mu_1",
    ] {
        check("annular", &scenario, parameter);
    }
}

#[test]
fn parameters_without_a_derivative_are_refused_by_name() {
    let scenario = shipped("paper/alpha-0.01_nu-0.json", 50);
    let solved = solve(&layer(&scenario).unwrap(), &scenario).unwrap();
    let a = &solved.profiles.orientation;
    let refused = |p: &str| match sensitivities(&scenario, a, 0.0, &[p.to_owned()]) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{p} accepted"),
    };
    // ν̄ = 0 is the Dirichlet wall, at the edge of the allowed range.
    assert!(refused("orientation.nu_bar_s").contains("cannot be varied around 0"));
    assert!(refused("numerics.cells").contains("is not one of"));
    assert!(refused("geometry.top_wall_speed_m_s").contains("does not set"));
}

#[test]
fn a_partly_static_annular_cell_is_refused() {
    // The scene at 0.003 m/s with η = 0: its gap is static outside r_c ≈
    // 0.148 m < R_o = 0.157 m (crates/cli/tests/scenes.rs), and r_c moves
    // with every parameter: no derivative is taken.
    let scenario = shipped("scenes/annular.json", 100)
        .with_number("rheology.eta", 0.0)
        .and_then(|s| s.with_number("geometry.inner_wall_speed_m_s", 0.003))
        .unwrap();
    let solved = solve(&layer(&scenario).unwrap(), &scenario).unwrap();
    assert!(solved.summary.yield_radius_m < 0.157);
    let tau = solved.profiles.top_shear_stress_pa.unwrap();
    match sensitivities(
        &scenario,
        &solved.profiles.orientation,
        tau,
        &["rheology.friction.mu_1".to_owned()],
    ) {
        Err(e) => assert!(e.to_string().contains("static zone"), "{e}"),
        Ok(_) => panic!("a partly static cell accepted"),
    }
}
