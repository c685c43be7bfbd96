//! The steady solver without diffusion: the homogeneous model at every height.

mod common;

use common::Case;
use orientation::{
    homogeneous_equilibrium, production, unit_simple_shear, GrainShape, Sym6, SymTensor,
};

fn solve(case: &Case) -> steady::SteadySolution {
    steady::solve(&case.build(), &Default::default()).expect("steady flow exists")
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
