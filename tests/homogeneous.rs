//! The steady solver without diffusion: the homogeneous model at every height.

use orientation::{production, unit_simple_shear, Sym6, SymTensor};
use rodflow::Scenario;
use std::path::Path;

/// The fixed point of `dA/dt = P(A, i⊗j)` by classical RK4 in time from `I/3`:
/// a method independent of the solver's Newton iterations.
fn equilibrium_by_time_integration(shape: &orientation::GrainShape) -> Sym6 {
    let l = unit_simple_shear();
    let f = |a: &Sym6| production(&SymTensor(*a), &l, shape).0;
    let mut a = SymTensor::isotropic().0;
    let dt = 0.01;
    for _ in 0..20_000 {
        let k1 = f(&a);
        let k2 = f(&(a + k1 * (dt / 2.0)));
        let k3 = f(&(a + k2 * (dt / 2.0)));
        let k4 = f(&(a + k3 * dt));
        a += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    // Converged in time: the production vanishes there.
    assert!(f(&a).amax() < 1e-13);
    a
}

#[test]
fn without_diffusion_every_height_takes_the_homogeneous_equilibrium() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut scenario = Scenario::from_path(&path).expect("shipped scenario");
    scenario.orientation.as_mut().unwrap().alpha_bar = Some(0.0);
    scenario.numerics.cells = 100;
    for nu_bar in [0.0, 0.05] {
        scenario.orientation.as_mut().unwrap().nu_bar_s = Some(nu_bar);
        let problem = rodflow::problem::layer(&scenario).unwrap();
        let reference = equilibrium_by_time_integration(&problem.orientation.shape);
        let s = steady::solve(&problem, &Default::default()).expect("flows");
        // No boundary layer: the bed takes the bulk state too, whatever ν̄.
        for ai in &s.orientation {
            assert!(
                (ai.0 - reference).amax() < 1e-10,
                "{:?} vs {reference:?}",
                ai.0
            );
        }
    }
}
