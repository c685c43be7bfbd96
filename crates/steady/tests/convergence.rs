//! Exact solutions and grid convergence of the steady solver.

mod common;

use common::{Case, D, H};
use orientation::{
    homogeneous_equilibrium, production, unit_simple_shear, GrainShape, Sym6, SymTensor,
};

fn solve(case: &Case) -> steady::SteadySolution {
    steady::solve(&case.build(), &Default::default()).expect("steady flow exists")
}

/// MODEL.md Sec. 5: with η = 0, φ = 1, β = 1 the friction is μ = √2 tan γ
/// everywhere, `I_0 = (√2 tan γ − μ_s)/μ_1`, `p = ρ g cos γ (h − y)` and
/// `v(y) = (2/3) √2 I_0 sqrt(ρ g cos γ/ρ_s)/d · (h^{3/2} − (h − y)^{3/2})`.
fn bagnold(y: f64, case: &Case) -> f64 {
    let g = case.slope_deg.to_radians();
    let i0 = (2f64.sqrt() * g.tan() - 0.1) / 100.0;
    let k = (case.bulk_density * 9.81 * g.cos() / 2500.0).sqrt();
    2.0 / 3.0 * 2f64.sqrt() * i0 * k / D * (H.powf(1.5) - (H - y).powf(1.5))
}

fn order(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn bagnold_profile_is_reproduced_with_a_measured_order() {
    let mut errors = Vec::new();
    for cells in [50, 100, 200] {
        let case = Case {
            eta: 0.0,
            bulk_density: 1500.0,
            ..Case::paper(0.01, 0.05, cells)
        };
        let problem = case.build();
        let s = solve(&case);
        let y = problem.grid().nodes();
        let v_surface = bagnold(H, &case);
        let err = y
            .iter()
            .zip(&s.velocity)
            .map(|(&y, v)| (v - bagnold(y, &case)).abs())
            .fold(0.0, f64::max)
            / v_surface;
        // The pressure is exactly the overburden at every node.
        for (&y, p) in y.iter().zip(&s.pressure) {
            let exact = 1500.0 * 9.81 * 30f64.to_radians().cos() * (H - y);
            assert!((p - exact).abs() <= 1e-12 * exact.max(1.0));
        }
        errors.push(err);
    }
    let orders = order(&errors);
    println!("Bagnold relative errors {errors:?}, observed orders {orders:?}");
    assert!(errors[2] < 1e-4, "error at 200 cells {}", errors[2]);
    for p in orders {
        assert!((1.8..=2.3).contains(&p), "observed order {p}");
    }
}

#[test]
fn without_diffusion_every_height_takes_the_homogeneous_equilibrium() {
    // Reference by a different method: RK4 in time from I/3 of dA/dt = P(A, i⊗j).
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let l = unit_simple_shear();
    let f = |a: &Sym6| production(&SymTensor(*a), &l, &shape).0;
    let mut a = SymTensor::isotropic().0;
    let dt = 0.01;
    for _ in 0..20_000 {
        let k1 = f(&a);
        let k2 = f(&(a + k1 * (dt / 2.0)));
        let k3 = f(&(a + k2 * (dt / 2.0)));
        let k4 = f(&(a + k3 * dt));
        a += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    for nu_bar in [0.0, 0.05] {
        let s = solve(&Case::paper(0.0, nu_bar, 100));
        for ai in &s.orientation {
            assert!((ai.0 - a).amax() < 1e-10, "{:?} vs {a:?}", ai.0);
        }
    }
    assert!((homogeneous_equilibrium(&l, &shape).unwrap().0 - a).amax() < 1e-10);
}

/// Max difference between two solutions at the nodes of the coarser one
/// (node 2i of the finer grid is node i of the coarser: same map, ξ halved).
fn difference(coarse: &steady::SteadySolution, fine: &steady::SteadySolution) -> (f64, f64) {
    let da = coarse
        .orientation
        .iter()
        .enumerate()
        .map(|(i, a)| (a.0 - fine.orientation[2 * i].0).amax())
        .fold(0.0, f64::max);
    let dv = coarse
        .velocity
        .iter()
        .enumerate()
        .map(|(i, v)| (v - fine.velocity[2 * i]).abs())
        .fold(0.0, f64::max);
    (da, dv / fine.velocity.last().unwrap())
}

fn observed_orders(case: impl Fn(usize) -> Case, cells: [usize; 3]) -> (f64, f64) {
    let s = cells.map(|n| solve(&case(n)));
    let (a1, v1) = difference(&s[0], &s[1]);
    let (a2, v2) = difference(&s[1], &s[2]);
    println!("differences A: {a1:.3e} {a2:.3e}, v: {v1:.3e} {v2:.3e}");
    ((a1 / a2).log2(), (v1 / v2).log2())
}

#[test]
fn paper_case_converges_at_second_order() {
    let (pa, pv) = observed_orders(|n| Case::paper(0.01, 0.05, n), [100, 200, 400]);
    println!("paper case observed orders: A {pa:.3}, v {pv:.3}");
    assert!((1.8..=2.2).contains(&pa), "orientation order {pa}");
    assert!((1.8..=2.2).contains(&pv), "velocity order {pv}");
}
