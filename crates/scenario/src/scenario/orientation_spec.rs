//! The `orientation` section: orientational diffusion, the jump
//! coefficients and the wall tensors `A_s` (named or explicit), with the
//! check of a tensor. Which of these fields a scene needs depends on its
//! effects, so the wall conditions are resolved in `derived`.
//!
//! (Named `orientation_spec`, not `orientation`, so that it is never
//! confused with the `orientation` crate.)

use super::validate::{finite, invalid, Check};
use super::ScenarioError;
use orientation::SymTensor;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

/// Tolerance on `tr A_s = 1` for an explicit bed tensor.
pub const BED_TRACE_TOL: f64 = 1e-9;

/// Smallest eigenvalue allowed for an explicit bed tensor (positive
/// semi-definite up to round-off).
pub const BED_EIGENVALUE_TOL: f64 = -1e-12;

/// `orientation`: diffusion coefficient, jump coefficient and bed tensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// `ᾱ = α/h²` (dimensionless); exactly one of this and `alpha_m2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_bar: Option<f64>,
    /// Orientational diffusion coefficient `α` (m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_m2: Option<f64>,
    /// `ν̄ = ν/h` (s); exactly one of this and `nu_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu_bar_s: Option<f64>,
    /// Jump coefficient `ν` of Eq. (2.18) (m·s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu_m_s: Option<f64>,
    /// The bed's orientation tensor `A_s` (not with `wall_condition: zero_flux`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed: Option<Bed>,
    /// Couette: the top wall's `ν` and `A_s` (the bed's are `nu_*` and `bed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_wall: Option<WallSpec>,
}

/// `orientation.top_wall`: a Couette cell's top wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// `ν̄ = ν/h` (s); exactly one of this and `nu_m_s` (with the jump condition).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu_bar_s: Option<f64>,
    /// Jump coefficient `ν` of Eq. (2.18) (m·s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu_m_s: Option<f64>,
    /// The wall's orientation tensor `A_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tensor: Option<Bed>,
}

/// The bed orientation `A_s`: `"flat"`, `"isotropic"`, or a tensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Bed {
    /// A named bed tensor.
    Named(BedKind),
    /// Explicit components.
    Tensor(BedTensor),
}

/// Named bed tensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BedKind {
    /// A flat bed, `(i⊗i + k⊗k)/2`, Eq. (4.11).
    Flat,
    /// A rough bed, `I/3`.
    Isotropic,
}

/// An explicit symmetric bed tensor; off-diagonal components default to 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedTensor {
    /// `A_s,xx`.
    pub xx: f64,
    /// `A_s,yy`.
    pub yy: f64,
    /// `A_s,zz`.
    pub zz: f64,
    /// `A_s,xy`.
    #[serde(default)]
    pub xy: f64,
    /// `A_s,xz`.
    #[serde(default)]
    pub xz: f64,
    /// `A_s,yz`.
    #[serde(default)]
    pub yz: f64,
}

impl<'de> Deserialize<'de> for Bed {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct BedVisitor;
        impl<'de> Visitor<'de> for BedVisitor {
            type Value = Bed;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    r#""flat", "isotropic" or a tensor {"xx", "yy", "zz", "xy", "xz", "yz"}"#,
                )
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Bed, E> {
                BedKind::deserialize(de::value::StrDeserializer::<E>::new(s)).map(Bed::Named)
            }
            fn visit_map<M: MapAccess<'de>>(self, map: M) -> Result<Bed, M::Error> {
                BedTensor::deserialize(de::value::MapAccessDeserializer::new(map)).map(Bed::Tensor)
            }
        }
        deserializer.deserialize_any(BedVisitor)
    }
}

impl Bed {
    /// The bed tensor `A_s`, checked: symmetric (by construction), unit
    /// trace within [`BED_TRACE_TOL`], eigenvalues `>=` [`BED_EIGENVALUE_TOL`].
    pub fn tensor(&self) -> Result<SymTensor, ScenarioError> {
        self.checked_at("orientation.bed")
    }

    /// [`Bed::tensor`] with errors naming the field `field`.
    pub fn checked_at(&self, field: &str) -> Result<SymTensor, ScenarioError> {
        match self {
            Bed::Named(BedKind::Flat) => Ok(SymTensor::flat_bed()),
            Bed::Named(BedKind::Isotropic) => Ok(SymTensor::isotropic()),
            Bed::Tensor(t) => t.checked(field),
        }
    }
}

impl BedTensor {
    /// The tensor, checked, with errors naming the field `field`.
    fn checked(&self, field: &str) -> Check<SymTensor> {
        let c = [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz];
        for (name, v) in orientation::COMPONENT_NAMES.iter().zip(c) {
            finite(&format!("{field}.{name}"), v)?;
        }
        let a = SymTensor::from_components(c);
        let shown = format!("{c:?} ([xx, yy, zz, xy, xz, yz])");
        if (a.trace() - 1.0).abs() > BED_TRACE_TOL {
            return Err(invalid(
                field,
                shown,
                format!(
                    "the trace xx + yy + zz = {} must be 1 (within {BED_TRACE_TOL})",
                    a.trace()
                ),
            ));
        }
        let smallest = nalgebra::SymmetricEigen::new(a.to_matrix())
            .eigenvalues
            .min();
        if smallest < BED_EIGENVALUE_TOL {
            return Err(invalid(
                field,
                shown,
                format!(
                    "must be positive semi-definite (an orientation tensor), \
                     but its smallest eigenvalue is {smallest:.3e}"
                ),
            ));
        }
        Ok(a)
    }
}
