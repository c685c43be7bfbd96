//! The orientation tensor `A` of axisymmetric grains and its evolution law,
//! Eqs. (2.1)–(2.18) of the paper: the production term for any velocity
//! gradient, the grain shape functions, a non-uniform 1D grid with the
//! orientational diffusion in flux form and the jump condition at walls, the
//! invariants (`θ`, nematic order, ordering) for output, and the
//! homogeneous scene without space ([`flows`]: Eq. (2.2) for a constant `L`).
//!
//! This crate evolves tensor components, never eigenvectors; eigen-data is
//! computed only for output ([`invariants`]), NaN where it is undefined.

pub mod balance;
pub mod cylinder;
pub mod flows;
pub mod grid;
pub mod invariants;
pub mod production;
pub mod tensor;

pub use balance::{NodeJacobian, OrientationBalance, WallCondition};
pub use cylinder::{curvature_matrix, curvature_source, Cylinder};
pub use flows::{HomogeneousFlow, NamedFlow};
pub use grid::{Grid, GridError};
pub use invariants::{
    eigenvalues, general_invariants, in_plane_invariants, invariants, is_tame,
    nematic_order_and_theta_key, ordering, theta_key, Invariants,
};
pub use production::{
    deviatoric_magnitude, flow_production, flow_production_jacobian, homogeneous_equilibrium,
    production, production_jacobian, randomisation, randomisation_jacobian, shape_factor,
    simple_shear_production, unit_simple_shear, FlowProduction, GrainShape,
};
pub use tensor::{reflect_y, Jac6, Sym6, SymTensor, COMPONENT_NAMES, NCOMP};
