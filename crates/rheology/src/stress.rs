//! The anisotropic stress of Eq. (3.2) for a general rate of deformation.

use nalgebra::Matrix3;
use orientation::SymTensor;

/// Anisotropy coefficients of Eq. (3.2), functions of the grain shape only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anisotropy {
    /// Friction scale `φ` (dimensionless, > 0).
    pub phi: f64,
    /// Anisotropy `η` (dimensionless); `0` is the isotropic rheology.
    pub eta: f64,
}

/// Magnitude `|D| = sqrt(D:D)` of a rate of deformation (1/s); note this is
/// not the engineering shear rate (`|D| = |v'|/√2` in simple shear).
pub fn rate_magnitude(d: &Matrix3<f64>) -> f64 {
    d.component_mul(d).sum().sqrt()
}

/// Inertia number `I = |D| d / sqrt(p/ρ_s)` (Sec. 3), from `|D|` (1/s),
/// grain diameter `d` (m), pressure `p` (Pa) and solid density `ρ_s` (kg/m³).
pub fn inertia_number(rate: f64, diameter: f64, pressure: f64, solid_density: f64) -> f64 {
    rate * diameter / (pressure / solid_density).sqrt()
}

/// Cauchy stress of Eq. (3.2):
/// `σ = −p I + p μ φ [D̄ + η (A D̄ + D̄ A − (2/3)(D̄:A) I)]`, `D̄ = D/|D|`,
/// for pressure `p` (Pa), friction `μ`, rate of deformation `D` (1/s, `|D| > 0`)
/// and orientation `A`.
pub fn stress(
    pressure: f64,
    friction: f64,
    anisotropy: &Anisotropy,
    d: &Matrix3<f64>,
    a: &SymTensor,
) -> Matrix3<f64> {
    let dbar = d / rate_magnitude(d);
    let am = a.to_matrix();
    let dbar_a = a.contract(&SymTensor::from_matrix(&dbar));
    let id = Matrix3::identity();
    let structure = dbar + (am * dbar + dbar * am - id * (2.0 / 3.0 * dbar_a)) * anisotropy.eta;
    -id * pressure + structure * (pressure * friction * anisotropy.phi)
}
