//! The pieces of a steady solution's sensitivity to a parameter
//! (docs/model.md Sec. 11.5): the residual of the orientation balance at a
//! given orientation, a solve with its exact Jacobian, and the fields that
//! follow from an orientation. With them the implicit function theorem
//! gives `dA/dθ = −J⁻¹ ∂R/∂θ` from one linear solve with the Jacobian
//! Newton converged with; the caller differentiates `R` and the fields in
//! the parameter.
//!
//! For scenes that solve the orientation and the momentum balance at a top
//! shear stress `τ` (an incline: `τ = 0`; a Couette cell: its wall's).

use super::block::Factored;
use super::{finish, rates_at_stress, Assembly, SteadyError, SteadySolution};
use model::Layer;
use orientation::{Sym6, SymTensor};

/// The residual `R(A)` of the steady orientation balance at the top shear
/// stress `tau`, as Newton assembles it: the flux-form balance at free
/// nodes, `A_i − A_fixed` at Dirichlet nodes.
pub fn residual(problem: &Layer, a: &[SymTensor], tau: f64) -> Result<Vec<Sym6>, SteadyError> {
    let mut system = Assembly::new(problem, rates_at_stress(problem, tau)?);
    system
        .assemble(problem, a)
        .map_err(SteadyError::Diagnosis)?;
    Ok(system.residual)
}

/// The exact block-tridiagonal Jacobian `J = ∂R/∂A` at an orientation
/// (with the chain rule through the face rates), factorised once: one
/// solve per parameter after that.
pub struct Jacobian {
    factors: Factored,
}

impl Jacobian {
    /// The factorised Jacobian at `a` and the top shear stress `tau`.
    pub fn at(problem: &Layer, a: &[SymTensor], tau: f64) -> Result<Self, SteadyError> {
        let mut system = Assembly::new(problem, rates_at_stress(problem, tau)?);
        system
            .assemble(problem, a)
            .map_err(SteadyError::Diagnosis)?;
        Ok(Self {
            factors: system.matrix.factor(),
        })
    }

    /// `x` with `J x = rhs`.
    pub fn solve(&self, rhs: Vec<Sym6>) -> Vec<Sym6> {
        self.factors.solve(rhs)
    }
}

/// The steady fields (velocity, pressure, face rates) that follow from the
/// orientation `a` at the top shear stress `tau`, without solving.
pub fn fields(problem: &Layer, a: &[SymTensor], tau: f64) -> Result<SteadySolution, SteadyError> {
    finish(problem, a.to_vec(), tau, 0, 0.0)
}
