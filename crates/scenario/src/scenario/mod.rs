//! Scenario files: the JSON schema of a run, its validation, and the
//! scenario's numbers in SI units: [`Derived`] for a layer (an incline or a
//! plane Couette cell) or [`HomogeneousScene`] (no space). Building the grid
//! and the problem on it is the library's (`rodflow::problem`).
//!
//! The `physics` section names the effects the scene simulates
//! ([`PhysicsSpec`]); combinations that do not fit together are refused with
//! the reason.
//!
//! Every number carries its unit in its name (`height_m`, `slope_deg`,
//! `nu_bar_s`, ...); dimensionless numbers have none. Unknown fields are
//! rejected. `docs/scenarios.md` is the reference for users.
//!
//! # Layout
//!
//! This file holds the [`Scenario`] itself: reading, validating and writing
//! it. The rest is split by concept, and every public item is re-exported
//! here, so its path is `rodflow_scenario::scenario::X` whichever file
//! defines it:
//!
//! - the schema of each section, with the checks of that section beside it:
//!   `geometry` (what shears the grains), `physics` (the effects, the
//!   prescribed velocity and the bed's slip), `material` (grains, rheology,
//!   friction), `orientation_spec` (diffusion, wall coefficients and wall
//!   tensors) and `numerics` (the steady solver, the transient driver, the
//!   output);
//! - the resolution to SI numbers, which runs those checks in a fixed
//!   order: `effects` ([`Effects`], the `physics` section with its defaults
//!   resolved), `derived` ([`Derived`], a layer) and `homogeneous`
//!   ([`HomogeneousScene`]);
//! - `validate`: [`ScenarioError`] and the small checks every section uses.
//!
//! Dependencies run one way: the resolution uses the sections' checks, the
//! checks use the schema and `validate`; no section depends on a resolution.

mod derived;
mod effects;
mod geometry;
mod homogeneous;
mod material;
mod numerics;
mod orientation_spec;
mod physics;
mod validate;

use serde::{Deserialize, Serialize};
use std::path::Path;

pub use derived::Derived;
pub use effects::Effects;
pub use geometry::{Geometry, GeometryKind, NamedFlowSpec};
pub use homogeneous::HomogeneousScene;
pub use material::{FrictionSpec, Grains, RheologySpec};
pub use numerics::{Numerics, OutputSpec, TransientSpec, MAX_CELLS};
pub use orientation_spec::{
    Bed, BedKind, BedTensor, OrientationSpec, WallSpec, BED_EIGENVALUE_TOL, BED_TRACE_TOL,
};
pub use physics::{PhysicsSpec, StressSpec, VelocitySource, VelocitySpec, WallConditionSpec};
pub use validate::ScenarioError;

/// A complete scenario (incline, Couette cell or homogeneous flow), as read
/// from JSON (defaults filled in).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name for the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// What shears the grains: an incline, a Couette cell or a homogeneous flow.
    pub geometry: Geometry,
    /// The effects simulated (default: all of them, coupled).
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Gravitational acceleration `g` (m/s²); default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// Grain size and shape.
    pub grains: Grains,
    /// The anisotropic μ(I) rheology (incline and Couette; not for a
    /// homogeneous scene).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rheology: Option<RheologySpec>,
    /// Orientational diffusion and the wall conditions for `A` (incline and
    /// Couette with the orientation on; not for a homogeneous scene).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationSpec>,
    /// Velocity boundary condition at the bed.
    #[serde(default)]
    pub velocity: VelocitySpec,
    /// Steady-solver settings.
    #[serde(default)]
    pub numerics: Numerics,
    /// Transient-driver settings.
    #[serde(default)]
    pub transient: TransientSpec,
    /// Where results go.
    #[serde(default)]
    pub output: OutputSpec,
}

/// `gravity_m_s2` when absent: standard gravity.
fn default_gravity() -> f64 {
    model::STANDARD_GRAVITY
}

impl Scenario {
    /// Read, parse and validate a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_json_str(&text)
    }

    /// Parse and validate a scenario from JSON text.
    pub fn from_json_str(text: &str) -> Result<Scenario, ScenarioError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let scenario: Scenario =
            serde_path_to_error::deserialize(&mut de).map_err(ScenarioError::from_serde)?;
        de.end().map_err(|e| ScenarioError::from_json(".", e))?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Check every field (also after a program changed the public fields).
    /// What only a grid can tell (a prescribed Bagnold profile that has no
    /// steady flow) is checked when the problem is built.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        match self.geometry.kind {
            GeometryKind::Homogeneous => self.homogeneous().map(|_| ()),
            _ => self.derived().map(|_| ()),
        }
    }

    /// Canonical pretty JSON of the scenario with all defaults filled in; it
    /// parses back to the same scenario.
    pub fn to_json(&self) -> String {
        // Plain structs with string keys always serialise; non-finite numbers
        // cannot occur in a validated scenario (serde_json would write null).
        serde_json::to_string_pretty(self).expect("scenario types serialise infallibly")
    }

    /// The number at the dotted field path `key` (e.g.
    /// `orientation.alpha_bar`) of the canonical scenario; `None` where
    /// the scenario does not set that field to a number (e.g. `grains.lambda`
    /// of a scenario that gives the grain length instead).
    pub fn number_at(&self, key: &str) -> Option<f64> {
        let value: serde_json::Value =
            serde_json::to_value(self).expect("scenario types serialise infallibly");
        crate::field_path::get_field(&value, key).and_then(serde_json::Value::as_f64)
    }

    /// This scenario with the number at `key` set to `value`, validated
    /// like a file (an error names the field and its allowed range).
    pub fn with_number(&self, key: &str, value: f64) -> Result<Scenario, ScenarioError> {
        let number = serde_json::Number::from_f64(value).ok_or_else(|| ScenarioError::Invalid {
            field: key.to_owned(),
            value: value.to_string(),
            rule: "must be a finite number".to_owned(),
        })?;
        self.with_value(key, serde_json::Value::Number(number))
    }

    /// This scenario with the field at the dotted path `key` set to `value`
    /// (any JSON value: a number, a string such as `"flat"`, an object),
    /// validated like a file.
    pub fn with_value(
        &self,
        key: &str,
        value: serde_json::Value,
    ) -> Result<Scenario, ScenarioError> {
        self.with_values(&[(key.to_owned(), value)])
    }

    /// This scenario with every field of `values` (dotted path, JSON value;
    /// `null` removes an optional field) set, then validated once like a
    /// file: changes that are valid only together (a wall condition and the
    /// parameters it needs) are made in one call.
    pub fn with_values(
        &self,
        values: &[(String, serde_json::Value)],
    ) -> Result<Scenario, ScenarioError> {
        let mut json: serde_json::Value =
            serde_json::to_value(self).expect("scenario types serialise infallibly");
        for (key, value) in values {
            let invalid = |rule: String| ScenarioError::Invalid {
                field: key.clone(),
                value: value.to_string(),
                rule,
            };
            crate::field_path::check_field_path(key).map_err(invalid)?;
            crate::field_path::set_field(&mut json, key, value.clone()).map_err(invalid)?;
        }
        Scenario::from_json_str(&json.to_string())
    }
}
