//! Hooks for tests (feature `testing`): what diffsol itself would make of
//! the system, to check the driver's declared structure against.

use crate::rest_state;
use crate::system::{Components, Layout, System};
use diffsol::{FaerSparseMat, OdeBuilder, OdeEquations, Vector};
use model::Layer;

/// The structural Jacobian pattern diffsol detects for `problem` (by pushing
/// NaN through the Jacobian-vector product at the rest state), as (row,
/// column) pairs sorted by column then row; compare with
/// [`System::pattern`].
pub fn detected_pattern(problem: &Layer, regularisation: f64) -> Vec<(usize, usize)> {
    let rest = Layout::new(problem).components;
    detected_pattern_with(problem, regularisation, rest)
}

/// [`detected_pattern`] for the orientation unknowns `components`.
pub fn detected_pattern_with(
    problem: &Layer,
    regularisation: f64,
    components: Components,
) -> Vec<(usize, usize)> {
    let sys = System::with_components(problem, regularisation, components);
    let y0 = sys.layout().pack(
        &rest_state(problem).velocity,
        &rest_state(problem).orientation,
    );
    let ctx = diffsol::FaerContext::default();
    let x = diffsol::FaerVec::from_slice(&y0, ctx);
    let ode = OdeBuilder::<FaerSparseMat<f64>>::new()
        .rhs_implicit(
            |x, _p, _t, y| {
                sys.rhs(x, y);
            },
            |x, _p, _t, v, y| sys.jac_mul(x, v, y),
        )
        .init(|_p, _t, y| y.copy_from_slice(&y0), y0.len())
        .build()
        .expect("problem builds");
    let rhs = ode.eqn.rhs();
    let mut nz = diffsol::find_jacobian_non_zeros(&rhs, &x, 0.0);
    nz.sort_by_key(|&(r, c)| (c, r));
    nz
}
