//! The grains and how they flow: the `grains` section (size and shape) and
//! the `rheology` section (the anisotropic μ(I) law and its friction law),
//! with their checks.

use super::validate::{
    at_most, finite, greater_than, in_closed, invalid, non_negative, positive, Check,
};
use super::{GeometryKind, ScenarioError};
use orientation::{shape_factor, GrainShape};
use rheology::{Anisotropy, Friction, JopLaw, PowerLaw, ShearRheology};
use serde::{Deserialize, Serialize};

/// `grains`: size, and shape either as a length or as `λ, ψ` directly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grains {
    /// Grain diameter `d` (m); needed by every scene with space, and with `length_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Grain length `l` (m): `λ, ψ` then follow from Eq. (2.3) with
    /// `r_g = (l − d)/(l + d)`; `l < d` (discs) is allowed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// Alignment coefficient `λ` (with `psi`, instead of `length_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    /// Randomisation coefficient `ψ` (with `lambda`, instead of `length_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi: Option<f64>,
}

/// `rheology`: the anisotropic μ(I) law, Eq. (3.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RheologySpec {
    /// The friction law `μ(I)`.
    pub friction: FrictionSpec,
    /// Friction scale `φ` (> 0).
    pub phi: f64,
    /// Anisotropy `η` (0 is isotropic).
    pub eta: f64,
    /// Solid density `ρ_s` (kg/m³) in the inertia number.
    pub solid_density_kg_m3: f64,
    /// Bulk density `ρ` (kg/m³) in the momentum balance.
    pub bulk_density_kg_m3: f64,
}

/// `rheology.friction`: a friction law, tagged by `law`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "lowercase", deny_unknown_fields)]
pub enum FrictionSpec {
    /// `μ = μ_s + μ_1 I^β` (the paper's law).
    Power {
        /// Static friction `μ_s` (>= 0).
        mu_s: f64,
        /// Coefficient `μ_1` (> 0).
        mu_1: f64,
        /// Exponent `β` (> 0).
        beta: f64,
    },
    /// `μ = μ_s + (μ_2 − μ_s)/(1 + I_0/I)` (Jop, Forterre & Pouliquen 2006).
    Jop {
        /// Static friction `μ_s` (>= 0).
        mu_s: f64,
        /// Limiting friction `μ_2` (> μ_s).
        mu_2: f64,
        /// Inertia number scale `I_0` (> 0).
        i_0: f64,
    },
}

impl Grains {
    /// The grain diameter `d` (m), which a layer of kind `kind` needs.
    pub(super) fn diameter(&self, kind: GeometryKind) -> Check<f64> {
        match self.diameter_m {
            Some(d) => positive("grains.diameter_m", d),
            None => Err(invalid(
                "grains.diameter_m",
                "missing",
                format!("geometry.kind = {} needs the grain diameter", kind.name()),
            )),
        }
    }

    /// `(r_g if a length was given, (λ, ψ))` for grains of diameter `diameter`
    /// (NaN when none is given: then a length is refused).
    pub(super) fn shape(&self, diameter: f64) -> Check<(Option<f64>, GrainShape)> {
        match (self.length_m, self.lambda, self.psi) {
            (Some(_), None, None) if diameter.is_nan() => Err(invalid(
                "grains.diameter_m",
                "missing",
                "grains.length_m is given: the shape factor (l − d)/(l + d) needs the diameter",
            )),
            (Some(l), None, None) => {
                let r_g = shape_factor(positive("grains.length_m", l)?, diameter);
                Ok((Some(r_g), GrainShape::from_shape_factor(r_g)))
            }
            (None, Some(lambda), Some(psi)) => Ok((
                None,
                GrainShape {
                    lambda: in_closed("grains.lambda", lambda, -1.0, 1.0)?,
                    psi: non_negative("grains.psi", psi)?,
                },
            )),
            (Some(l), _, _) => Err(invalid(
                "grains.length_m",
                l,
                "grains.lambda/psi are also given: give either length_m or both lambda and psi",
            )),
            (None, Some(_), None) => {
                Err(invalid("grains.psi", "missing", "give both lambda and psi"))
            }
            (None, None, Some(_)) => Err(invalid(
                "grains.lambda",
                "missing",
                "give both lambda and psi",
            )),
            (None, None, None) => Err(invalid(
                "grains.length_m",
                "missing",
                "give either length_m or both lambda and psi",
            )),
        }
    }
}

impl RheologySpec {
    /// The rheology in simple shear for grains of diameter `diameter` (m):
    /// with the scenario's `η` for the anisotropic stress (`anisotropic`),
    /// otherwise with `η = 0` (then `η` is only checked to be finite).
    pub(super) fn shear_rheology(&self, diameter: f64, anisotropic: bool) -> Check<ShearRheology> {
        let eta = finite("rheology.eta", self.eta)?;
        Ok(ShearRheology {
            friction: self.friction.friction()?,
            anisotropy: Anisotropy {
                phi: positive("rheology.phi", self.phi).map_err(|e| {
                    e.because(
                        "the shear stress σ_xy = p μ φ D̄_xy [1 + η (A_xx + A_yy)] of \
                         Eq. (3.2) must resist the shear",
                    )
                })?,
                eta: if anisotropic { anisotropy(eta)? } else { 0.0 },
            },
            diameter,
            solid_density: positive("rheology.solid_density_kg_m3", self.solid_density_kg_m3)?,
        })
    }

    /// The bulk density `ρ` (kg/m³): positive, and at most the solid density.
    pub(super) fn bulk_density(&self) -> Check<f64> {
        let rho = positive("rheology.bulk_density_kg_m3", self.bulk_density_kg_m3)?;
        at_most(
            "rheology.bulk_density_kg_m3",
            rho,
            self.solid_density_kg_m3,
            &format!(
                "rheology.solid_density_kg_m3 = {}",
                self.solid_density_kg_m3
            ),
        )
        .map_err(|e| e.because("the packing fraction ρ/ρ_s cannot exceed 1"))
    }
}

/// The anisotropy `η` of the anisotropic stress: `η > −1` (docs/scenarios.md).
///
/// In the layer's shear `σ_xy = p μ S(A)` with `S = φ D̄_xy [1 + η (A_xx +
/// A_yy)]`. For an admissible `A` (trace 1, positive semi-definite)
/// `A_xx + A_yy = 1 − A_zz` takes every value in `[0, 1]` (`A_zz = 1` to
/// `A_zz = 0`), so `1 + η (A_xx + A_yy) > 0` for every admissible `A` exactly
/// when `1 + η > 0`. At or below `η = −1` the grains aligned in the shear
/// plane carry no shear stress, or one that drives the shear.
fn anisotropy(eta: f64) -> Check<f64> {
    greater_than("rheology.eta", eta, -1.0, "-1").map_err(|e| {
        e.because(
            "with the anisotropic stress the shear factor 1 + η (A_xx + A_yy) of \
             Eq. (3.2) must be positive for every admissible orientation, and \
             A_xx + A_yy = 1 − A_zz reaches 1 (grains in the shear plane), where it is 1 + η; \
             use physics.stress = \"isotropic\" to ignore η",
        )
    })
}

impl FrictionSpec {
    /// The friction law, checked.
    pub fn friction(&self) -> Result<Friction, ScenarioError> {
        match *self {
            FrictionSpec::Power { mu_s, mu_1, beta } => Ok(Friction::Power(PowerLaw {
                mu_s: non_negative("rheology.friction.mu_s", mu_s)?,
                mu_1: positive("rheology.friction.mu_1", mu_1).map_err(|e| {
                    e.because(
                        "with a rate-independent friction (mu_1 = 0) the steady shear rate \
                         is not unique, so there is no steady state to compute",
                    )
                })?,
                beta: positive("rheology.friction.beta", beta)?,
            })),
            FrictionSpec::Jop { mu_s, mu_2, i_0 } => {
                let mu_s = non_negative("rheology.friction.mu_s", mu_s)?;
                Ok(Friction::Jop(JopLaw {
                    mu_s,
                    mu_2: greater_than(
                        "rheology.friction.mu_2",
                        mu_2,
                        mu_s,
                        &format!("rheology.friction.mu_s = {mu_s}"),
                    )?,
                    i_0: positive("rheology.friction.i_0", i_0)?,
                }))
            }
        }
    }
}
