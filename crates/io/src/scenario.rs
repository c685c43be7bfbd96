//! Scenario files: the JSON schema of a run, its validation, and the
//! resolution of the given numbers to the SI problem: a [`model::Layer`]
//! (an incline or a plane Couette cell) or a [`HomogeneousScene`] (no space).
//!
//! The `physics` section names the effects the scene simulates
//! ([`PhysicsSpec`]); combinations that do not fit together are refused with
//! the reason.
//!
//! Every number carries its unit in its name (`height_m`, `slope_deg`,
//! `nu_bar_s`, ...); dimensionless numbers have none. Unknown fields are
//! rejected. `docs/scenarios.md` is the reference for users.

mod validate;

use model::{CouetteDrive, Layer, Material, Physics, VelocityField};
use nalgebra::Matrix3;
use orientation::{shape_factor, GrainShape, Grid, OrientationBalance, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, JopLaw, PowerLaw, ShearRheology};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use validate::{
    at_most, count_in, exactly_one, finite, greater_than, in_closed, in_open, invalid,
    non_negative, positive, snapshot_times, Check, Either,
};

pub use validate::ScenarioError;

/// Largest number of grid cells a scenario may ask for.
pub const MAX_CELLS: usize = 1_000_000;

/// Tolerance on `tr A_s = 1` for an explicit bed tensor.
pub const BED_TRACE_TOL: f64 = 1e-9;

/// Smallest eigenvalue allowed for an explicit bed tensor (positive
/// semi-definite up to round-off).
pub const BED_EIGENVALUE_TOL: f64 = -1e-12;

/// A complete incline scenario, as read from JSON (defaults filled in).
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

/// `geometry`: what shears the grains. The fields that apply depend on `kind`;
/// the others must be absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// `incline` (default), `couette` or `homogeneous`.
    #[serde(default)]
    pub kind: GeometryKind,
    /// Layer height `h` (m): an incline's depth, a Couette cell's gap (alias
    /// `gap_m`); exactly one of this and `height_diameters`.
    #[serde(default, alias = "gap_m", skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Layer height in grain diameters, `h/d` (alias `gap_diameters`).
    #[serde(
        default,
        alias = "gap_diameters",
        skip_serializing_if = "Option::is_none"
    )]
    pub height_diameters: Option<f64>,
    /// Incline: slope angle `γ` (degrees), `0 < γ < 90`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_deg: Option<f64>,
    /// Couette: normal stress `P` on the top wall (Pa), `> 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stress_pa: Option<f64>,
    /// Couette: speed of the top wall `U` (m/s), `> 0`; exactly one of this
    /// and `top_wall_shear_stress_pa`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_wall_speed_m_s: Option<f64>,
    /// Couette: shear stress on the top wall `τ` (Pa), `> 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_wall_shear_stress_pa: Option<f64>,
    /// Homogeneous: a named flow (with `rate_per_s`); exactly one of this and
    /// `velocity_gradient_per_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<NamedFlowSpec>,
    /// Homogeneous: the rate of the named flow (1/s), `> 0`: `L_xy` of the
    /// simple shear, the stretching rate `∂v_x/∂x` of the extensions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_per_s: Option<f64>,
    /// Homogeneous: the velocity gradient `L_ij = ∂v_i/∂x_j` (1/s), rows `i`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_gradient_per_s: Option<[[f64; 3]; 3]>,
    /// Homogeneous: the orientation at `t = 0` (default `"isotropic"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_orientation: Option<Bed>,
}

/// `geometry.kind`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeometryKind {
    /// Gravity down a slope, a free surface on top (Sec. 4 of the paper).
    #[default]
    Incline,
    /// Plane shear between a fixed bottom wall and a moving top wall, gravity off.
    Couette,
    /// No space: the orientation law alone in a constant velocity gradient.
    Homogeneous,
}

impl GeometryKind {
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            GeometryKind::Incline => "incline",
            GeometryKind::Couette => "couette",
            GeometryKind::Homogeneous => "homogeneous",
        }
    }
}

/// `geometry.flow`: a named homogeneous flow (stretching along `x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedFlowSpec {
    /// `L = γ̇ i⊗j` (`v = γ̇ y i`).
    SimpleShear,
    /// `L = ε̇ diag(1, −1, 0)`.
    PlanarExtension,
    /// `L = ε̇ diag(1, −1/2, −1/2)`.
    UniaxialExtension,
}

impl NamedFlowSpec {
    /// The velocity gradient at `rate` (1/s).
    pub fn velocity_gradient(self, rate: f64) -> Matrix3<f64> {
        match self {
            NamedFlowSpec::SimpleShear => orientation::unit_simple_shear() * rate,
            NamedFlowSpec::PlanarExtension => Matrix3::from_diagonal(&[rate, -rate, 0.0].into()),
            NamedFlowSpec::UniaxialExtension => {
                Matrix3::from_diagonal(&[rate, -0.5 * rate, -0.5 * rate].into())
            }
        }
    }
}

/// `physics`: the effects a scene simulates. Every field has a default that
/// follows from the others, so an absent section is the fully coupled model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// Whether the orientation `A` evolves (default true). Off: the rheology
    /// is isotropic and only the velocity is solved.
    #[serde(default = "default_true")]
    pub orientation: bool,
    /// Orientational diffusion `∂/∂y(α D' ∂A/∂y)` (default: on with the
    /// orientation). Off: every node follows the homogeneous law, and there
    /// are no wall conditions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffusion: Option<bool>,
    /// The orientation condition at the walls (default `jump`, only with diffusion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_condition: Option<WallConditionSpec>,
    /// The stress: `anisotropic` (Eq. 3.2, feels `A`; default with the
    /// orientation on) or `isotropic` (`η = 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress: Option<StressSpec>,
    /// Where the velocity comes from (default: solved from momentum).
    #[serde(default)]
    pub velocity: VelocitySource,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        Self {
            orientation: true,
            diffusion: None,
            wall_condition: None,
            stress: None,
            velocity: VelocitySource::Momentum,
        }
    }
}

fn default_true() -> bool {
    true
}

/// `physics.wall_condition`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallConditionSpec {
    /// The jump condition (2.18) with the wall's `ν` and `A_s` (`ν = 0` is Dirichlet).
    Jump,
    /// `A = A_s` at the wall (a Dirichlet condition; no `ν`).
    Dirichlet,
    /// No orientational flux through the wall (no `ν`, no `A_s`).
    ZeroFlux,
}

/// `physics.stress`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressSpec {
    /// Eq. (3.2) with the scenario's `η`.
    Anisotropic,
    /// `η = 0`: the stress does not depend on `A`.
    Isotropic,
}

/// `physics.velocity`: solved, or prescribed (tagged by `from`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "from", rename_all = "snake_case", deny_unknown_fields)]
pub enum VelocitySource {
    /// Solved from the momentum balance.
    #[default]
    Momentum,
    /// `v = γ̇ y`.
    UniformShear {
        /// `γ̇ = v'` (1/s), `> 0`.
        shear_rate_per_s: f64,
    },
    /// The steady velocity of the isotropic rheology (`η = 0`) for the
    /// scene's loads: Bagnold's profile on an incline with the power law, `β = 1`.
    Bagnold,
    /// A table `v(y)`, linear between the points, covering `[0, h]`.
    Table {
        /// Heights (m), strictly increasing.
        y_m: Vec<f64>,
        /// Velocities (m/s).
        v_m_s: Vec<f64>,
    },
}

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

/// `velocity`: the bed's slip law `v(0) = ν_t σ_xy(0)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocitySpec {
    /// Slip coefficient `ν_t` (m/(Pa·s)); 0 is no slip (default).
    #[serde(default)]
    pub slip_m_per_pa_s: f64,
}

impl Default for VelocitySpec {
    fn default() -> Self {
        Self {
            slip_m_per_pa_s: 0.0,
        }
    }
}

/// `numerics`: grid and Newton settings of the steady solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Number of grid cells (default 400).
    pub cells: usize,
    /// Clustering of the grid toward bed and surface, `[0, 1]` (default 0.9).
    pub clustering: f64,
    /// Newton converges when the largest update is below this (default 1e-10).
    pub newton_tolerance: f64,
    /// Newton iteration cap (default 60).
    pub max_newton_iterations: usize,
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            cells: 400,
            clustering: 0.9,
            newton_tolerance: 1e-10,
            max_newton_iterations: 60,
        }
    }
}

/// `transient`: settings of the transient driver (BDF from rest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransientSpec {
    /// Relative tolerance of the time integrator (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of the time integrator (default 1e-9).
    pub atol: f64,
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, default 1e-5, see `transient::DEFAULT_REGULARISATION`).
    pub regularisation_per_s: f64,
    /// End time (s, default 2000).
    pub t_end_s: f64,
    /// The run is steady once the scaled time derivative (the change of `v`
    /// per `g sin γ` and of `A` per unit of local strain) is below this
    /// (default 1e-6).
    pub steady_tolerance: f64,
    /// Times (s) at which the state is recorded: strictly increasing,
    /// positive, at most `t_end_s`. Default (absent): log-spaced from 1e-4 s
    /// to `t_end_s`, ten per decade. The final state is always recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshot_times_s: Option<Vec<f64>>,
}

impl Default for TransientSpec {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            regularisation_per_s: 1e-5,
            t_end_s: 2000.0,
            steady_tolerance: 1e-6,
            snapshot_times_s: None,
        }
    }
}

/// `output`: where results are written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output file (relative paths are relative to the working directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
}

fn default_gravity() -> f64 {
    model::STANDARD_GRAVITY
}

/// The scenario's numbers resolved to SI units and checked (a scene with
/// space: incline or Couette).
#[derive(Clone, Debug, PartialEq)]
pub struct Derived {
    /// The geometry.
    pub kind: GeometryKind,
    /// Layer height `h` (m): depth or gap.
    pub height_m: f64,
    /// Grain diameter `d` (m).
    pub diameter_m: f64,
    /// Slope angle `γ` (rad), incline only.
    pub slope_rad: Option<f64>,
    /// Gravitational acceleration `g` (m/s²).
    pub gravity_m_s2: f64,
    /// Shape factor `r_g = (l − d)/(l + d)`, if a grain length was given.
    pub shape_factor: Option<f64>,
    /// Shape parameters `λ, ψ`.
    pub shape: GrainShape,
    /// Orientational diffusion coefficient `α` (m²); 0 with diffusion off.
    pub alpha_m2: f64,
    /// Orientation condition at the bed.
    pub bed: WallCondition,
    /// Orientation condition at the top: zero flux at an incline's free surface.
    pub top: WallCondition,
    /// The rheology in simple shear (`η = 0` for the isotropic stress).
    pub rheology: ShearRheology,
    /// Bulk density `ρ` (kg/m³).
    pub bulk_density_kg_m3: f64,
    /// Slip coefficient `ν_t` (m/(Pa·s)).
    pub slip_m_per_pa_s: f64,
    /// The effects, resolved.
    pub effects: Effects,
}

/// The `physics` section with every default resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Effects {
    /// The orientation evolves.
    pub orientation: bool,
    /// Orientational diffusion is on.
    pub diffusion: bool,
    /// The wall condition, with diffusion.
    pub wall_condition: Option<WallConditionSpec>,
    /// The stress (`None` with a prescribed velocity: not used).
    pub stress: Option<StressSpec>,
    /// The velocity is prescribed.
    pub prescribed_velocity: bool,
}

/// A homogeneous scene: the orientation law alone in a constant velocity gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct HomogeneousScene {
    /// Velocity gradient `L_ij = ∂v_i/∂x_j` (1/s).
    pub velocity_gradient: Matrix3<f64>,
    /// Shape parameters `λ, ψ`.
    pub shape: GrainShape,
    /// Shape factor `r_g`, if a grain length was given.
    pub shape_factor: Option<f64>,
    /// Orientation at `t = 0`.
    pub initial_orientation: SymTensor,
}

/// The problem a scenario describes.
#[derive(Clone, Debug)]
pub enum Scene {
    /// An incline or a Couette cell on a grid (boxed: it holds the grid).
    Layer(Box<Layer>),
    /// The orientation law at one material point.
    Homogeneous(HomogeneousScene),
}

/// Refuse a field that does not apply (`Some`) with the reason.
fn absent<T: std::fmt::Debug>(field: &str, value: &Option<T>, reason: &str) -> Check<()> {
    match value {
        None => Ok(()),
        Some(v) => Err(invalid(
            field,
            format!("{v:?}"),
            format!("not used: {reason}"),
        )),
    }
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
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.scene().map(|_| ())
    }

    /// Canonical pretty JSON of the scenario with all defaults filled in; it
    /// parses back to the same scenario.
    pub fn to_json(&self) -> String {
        // Plain structs with string keys always serialise; non-finite numbers
        // cannot occur in a validated scenario (serde_json would write null).
        serde_json::to_string_pretty(self).expect("scenario types serialise infallibly")
    }

    /// The problem of the scenario, validated.
    pub fn scene(&self) -> Result<Scene, ScenarioError> {
        match self.geometry.kind {
            GeometryKind::Homogeneous => self.homogeneous().map(Scene::Homogeneous),
            _ => self.layer().map(|l| Scene::Layer(Box::new(l))),
        }
    }

    /// The effects of the `physics` section with the defaults resolved, checked
    /// for combinations that do not fit together.
    pub fn effects(&self) -> Result<Effects, ScenarioError> {
        let ph = &self.physics;
        let prescribed = ph.velocity != VelocitySource::Momentum;
        if self.geometry.kind == GeometryKind::Homogeneous {
            let why = "a homogeneous scene is the orientation law alone in the velocity gradient of geometry";
            if !ph.orientation {
                return Err(invalid("physics.orientation", false, why));
            }
            absent("physics.diffusion", &ph.diffusion, why)?;
            absent("physics.wall_condition", &ph.wall_condition, why)?;
            absent("physics.stress", &ph.stress, why)?;
            if prescribed {
                return Err(invalid(
                    "physics.velocity",
                    format!("{:?}", ph.velocity),
                    why,
                ));
            }
            return Ok(Effects {
                orientation: true,
                diffusion: false,
                wall_condition: None,
                stress: None,
                prescribed_velocity: false,
            });
        }
        if !ph.orientation {
            let why = "physics.orientation is false";
            if ph.diffusion == Some(true) {
                return Err(invalid(
                    "physics.diffusion",
                    true,
                    "orientational diffusion needs the orientation (physics.orientation is false)",
                ));
            }
            absent("physics.wall_condition", &ph.wall_condition, why)?;
            if ph.stress == Some(StressSpec::Anisotropic) {
                return Err(invalid(
                    "physics.stress",
                    "\"anisotropic\"",
                    "the anisotropic stress feels the orientation, which is off \
                     (physics.orientation is false): use \"isotropic\"",
                ));
            }
            if prescribed {
                return Err(invalid(
                    "physics.velocity",
                    format!("{:?}", ph.velocity),
                    "with the orientation off and the velocity prescribed there is nothing to solve",
                ));
            }
        }
        let diffusion = ph.diffusion.unwrap_or(ph.orientation);
        if !diffusion {
            if let Some(w) = ph.wall_condition {
                return Err(invalid(
                    "physics.wall_condition",
                    format!("{w:?}"),
                    "a wall condition needs orientational diffusion (physics.diffusion is false): \
                     without it no flux reaches the walls",
                ));
            }
        }
        let stress = if prescribed {
            absent(
                "physics.stress",
                &ph.stress,
                "the velocity is prescribed, so no stress is computed",
            )?;
            None
        } else if ph.orientation {
            Some(ph.stress.unwrap_or(StressSpec::Anisotropic))
        } else {
            Some(StressSpec::Isotropic)
        };
        Ok(Effects {
            orientation: ph.orientation,
            diffusion,
            wall_condition: diffusion.then(|| ph.wall_condition.unwrap_or(WallConditionSpec::Jump)),
            stress,
            prescribed_velocity: prescribed,
        })
    }

    /// Validate and resolve every number of a scene with space to SI units.
    pub fn derived(&self) -> Result<Derived, ScenarioError> {
        self.check_text()?;
        let kind = self.geometry.kind;
        if kind == GeometryKind::Homogeneous {
            return Err(invalid(
                "geometry.kind",
                "\"homogeneous\"",
                "a homogeneous scene has no layer (use Scenario::homogeneous)",
            ));
        }
        let effects = self.effects()?;
        self.geometry.check_fields(kind)?;
        let diameter = match self.grains.diameter_m {
            Some(d) => positive("grains.diameter_m", d)?,
            None => {
                return Err(invalid(
                    "grains.diameter_m",
                    "missing",
                    format!("geometry.kind = {} needs the grain diameter", kind.name()),
                ))
            }
        };
        let height_m = self.geometry.height(diameter)?;
        let slope_rad = match kind {
            GeometryKind::Incline => {
                let slope = self.geometry.slope_deg.ok_or_else(|| {
                    invalid(
                        "geometry.slope_deg",
                        "missing",
                        "an incline needs its slope, in (0, 90)",
                    )
                })?;
                Some(in_open("geometry.slope_deg", slope, 0.0, 90.0)?.to_radians())
            }
            _ => None,
        };
        let (shape_factor, shape) = self.grains.shape(diameter)?;
        let rheology_spec = self.rheology.as_ref().ok_or_else(|| {
            invalid(
                "rheology",
                "missing",
                format!("geometry.kind = {} needs the rheology", kind.name()),
            )
        })?;
        let mut rheology = rheology_spec.shear_rheology(diameter)?;
        if effects.stress != Some(StressSpec::Anisotropic) {
            rheology.anisotropy.eta = 0.0;
        }
        let bulk_density_kg_m3 = rheology_spec.bulk_density()?;
        let (alpha_m2, bed, top) = self.walls(kind, height_m, &effects)?;
        self.numerics.check()?;
        self.transient.check()?;
        Ok(Derived {
            kind,
            height_m,
            diameter_m: diameter,
            slope_rad,
            gravity_m_s2: positive("gravity_m_s2", self.gravity_m_s2)?,
            shape_factor,
            shape,
            alpha_m2,
            bed,
            top,
            rheology,
            bulk_density_kg_m3,
            slip_m_per_pa_s: non_negative(
                "velocity.slip_m_per_pa_s",
                self.velocity.slip_m_per_pa_s,
            )?,
            effects,
        })
    }

    /// `α` and the wall conditions of the bed and the top.
    fn walls(
        &self,
        kind: GeometryKind,
        height: f64,
        effects: &Effects,
    ) -> Check<(f64, WallCondition, WallCondition)> {
        let Some(spec) = &self.orientation else {
            if effects.orientation {
                return Err(invalid(
                    "orientation",
                    "missing",
                    "the orientation evolves (physics.orientation): give its diffusion and wall conditions",
                ));
            }
            return Ok((0.0, WallCondition::ZeroFlux, WallCondition::ZeroFlux));
        };
        if !effects.orientation {
            return Err(invalid(
                "orientation",
                "given",
                "not used: physics.orientation is false",
            ));
        }
        let Some(wall) = effects.wall_condition else {
            let why = "physics.diffusion is false";
            absent("orientation.alpha_bar", &spec.alpha_bar, why)?;
            absent("orientation.alpha_m2", &spec.alpha_m2, why)?;
            absent("orientation.nu_bar_s", &spec.nu_bar_s, why)?;
            absent("orientation.nu_m_s", &spec.nu_m_s, why)?;
            absent("orientation.bed", &spec.bed, why)?;
            absent("orientation.top_wall", &spec.top_wall, why)?;
            return Ok((0.0, WallCondition::ZeroFlux, WallCondition::ZeroFlux));
        };
        let alpha = match exactly_one(
            ("orientation.alpha_bar", spec.alpha_bar),
            ("orientation.alpha_m2", spec.alpha_m2),
        )? {
            Either::First(a) => non_negative("orientation.alpha_bar", a)? * height * height,
            Either::Second(a) => non_negative("orientation.alpha_m2", a)?,
        };
        let bed = wall_condition(
            wall,
            "orientation",
            "bed",
            spec.nu_bar_s,
            spec.nu_m_s,
            &spec.bed,
            height,
        )?;
        let top = match kind {
            GeometryKind::Couette => {
                let t = spec.top_wall.as_ref().ok_or_else(|| {
                    invalid(
                        "orientation.top_wall",
                        "missing",
                        "a Couette cell needs the top wall's condition ({\"nu_bar_s\", \"tensor\"})",
                    )
                })?;
                wall_condition(
                    wall,
                    "orientation.top_wall",
                    "tensor",
                    t.nu_bar_s,
                    t.nu_m_s,
                    &t.tensor,
                    height,
                )?
            }
            _ => {
                absent(
                    "orientation.top_wall",
                    &spec.top_wall,
                    "an incline's top is a free surface (zero flux, Eq. 4.6)",
                )?;
                WallCondition::ZeroFlux
            }
        };
        Ok((alpha, bed, top))
    }

    /// The layer problem (incline or Couette) in SI units, on the grid of `numerics`.
    pub fn layer(&self) -> Result<Layer, ScenarioError> {
        let d = self.derived()?;
        let grid = Grid::clustered(d.height_m, self.numerics.cells, self.numerics.clustering)
            .map_err(|e| invalid("numerics", format!("{:?}", self.numerics), e.to_string()))?;
        let material = Material {
            bulk_density: d.bulk_density_kg_m3,
            slip: d.slip_m_per_pa_s,
            rheology: d.rheology,
            orientation: OrientationBalance {
                grid,
                shape: d.shape,
                alpha: d.alpha_m2,
                bed: d.bed,
                top: d.top,
            },
        };
        let geometry = match d.kind {
            GeometryKind::Couette => {
                let g = &self.geometry;
                let p = positive(
                    "geometry.normal_stress_pa",
                    g.normal_stress_pa.ok_or_else(|| {
                        invalid(
                            "geometry.normal_stress_pa",
                            "missing",
                            "a Couette cell needs the normal stress on its top wall, > 0",
                        )
                    })?,
                )?;
                let drive = match exactly_one(
                    ("geometry.top_wall_speed_m_s", g.top_wall_speed_m_s),
                    (
                        "geometry.top_wall_shear_stress_pa",
                        g.top_wall_shear_stress_pa,
                    ),
                )? {
                    Either::First(u) => {
                        CouetteDrive::Speed(positive("geometry.top_wall_speed_m_s", u)?)
                    }
                    Either::Second(t) => {
                        CouetteDrive::ShearStress(positive("geometry.top_wall_shear_stress_pa", t)?)
                    }
                };
                model::Geometry::Couette {
                    normal_stress: p,
                    drive,
                }
            }
            _ => model::Geometry::Incline {
                slope: d.slope_rad.expect("an incline has a slope"),
                gravity: d.gravity_m_s2,
            },
        };
        let layer = Layer::new(geometry, material);
        let velocity = self.prescribed_velocity(&layer)?;
        layer
            .with_physics(Physics {
                orientation: d.effects.orientation,
                velocity,
            })
            .map_err(|e| invalid("physics", format!("{:?}", self.physics), e.to_string()))
    }

    /// The layer problem of an incline scenario (see [`Scenario::layer`]).
    pub fn incline(&self) -> Result<Layer, ScenarioError> {
        self.layer()
    }

    /// The node velocities of `physics.velocity` on the layer's grid.
    fn prescribed_velocity(&self, layer: &Layer) -> Check<VelocityField> {
        let nodes = layer.grid().nodes();
        let h = layer.height();
        let v = match &self.physics.velocity {
            VelocitySource::Momentum => return Ok(VelocityField::Momentum),
            VelocitySource::UniformShear { shear_rate_per_s } => {
                let rate = positive("physics.velocity.shear_rate_per_s", *shear_rate_per_s)?;
                nodes.iter().map(|y| rate * y).collect()
            }
            VelocitySource::Bagnold => {
                let tau = layer.top_shear_stress().ok_or_else(|| {
                    invalid(
                        "physics.velocity.from",
                        "\"bagnold\"",
                        "a Couette cell driven at a wall speed has no stress to invert: \
                         use \"uniform_shear\" (its isotropic steady profile)",
                    )
                })?;
                layer.isotropic_velocity(tau).map_err(|d| {
                    invalid(
                        "physics.velocity.from",
                        "\"bagnold\"",
                        format!("the isotropic rheology has no steady flow here: {d}"),
                    )
                })?
            }
            VelocitySource::Table { y_m, v_m_s } => table_velocity(y_m, v_m_s, nodes, h)?,
        };
        Ok(VelocityField::Prescribed(v))
    }

    /// The homogeneous scene, validated.
    pub fn homogeneous(&self) -> Result<HomogeneousScene, ScenarioError> {
        self.check_text()?;
        let kind = self.geometry.kind;
        if kind != GeometryKind::Homogeneous {
            return Err(invalid(
                "geometry.kind",
                format!("{:?}", kind.name()),
                "not a homogeneous scene",
            ));
        }
        self.effects()?;
        self.geometry.check_fields(kind)?;
        let why = "a homogeneous scene has only the orientation law";
        absent("rheology", &self.rheology, why)?;
        absent("orientation", &self.orientation, why)?;
        if self.velocity != VelocitySpec::default() {
            return Err(invalid(
                "velocity",
                format!("{:?}", self.velocity),
                format!("not used: {why}"),
            ));
        }
        let (shape_factor, shape) = match self.grains.diameter_m {
            Some(d) => self.grains.shape(positive("grains.diameter_m", d)?)?,
            None => self.grains.shape(f64::NAN)?,
        };
        let g = &self.geometry;
        let velocity_gradient = match (g.flow, g.velocity_gradient_per_s) {
            (Some(flow), None) => {
                let rate = g.rate_per_s.ok_or_else(|| {
                    invalid("geometry.rate_per_s", "missing", "a named flow needs its rate, > 0")
                })?;
                flow.velocity_gradient(positive("geometry.rate_per_s", rate)?)
            }
            (None, Some(m)) => {
                absent("geometry.rate_per_s", &g.rate_per_s, "the velocity gradient is given in full")?;
                for (i, row) in m.iter().enumerate() {
                    for (j, &x) in row.iter().enumerate() {
                        finite(&format!("geometry.velocity_gradient_per_s[{i}][{j}]"), x)?;
                    }
                }
                let l = Matrix3::from_fn(|i, j| m[i][j]);
                if l.trace().abs() > 1e-9 * l.amax().max(f64::MIN_POSITIVE) {
                    return Err(invalid(
                        "geometry.velocity_gradient_per_s",
                        format!("{m:?}"),
                        format!(
                            "must be traceless (the flow is incompressible), but tr L = {:e} 1/s",
                            l.trace()
                        ),
                    ));
                }
                if l.amax() == 0.0 {
                    return Err(invalid(
                        "geometry.velocity_gradient_per_s",
                        format!("{m:?}"),
                        "must not be zero: nothing would move",
                    ));
                }
                l
            }
            (None, None) => {
                return Err(invalid(
                    "geometry.flow",
                    "missing",
                    "give exactly one of geometry.flow (with rate_per_s) or geometry.velocity_gradient_per_s",
                ))
            }
            (Some(f), Some(_)) => {
                return Err(invalid(
                    "geometry.velocity_gradient_per_s",
                    format!("{f:?}"),
                    "geometry.flow is also given: give exactly one",
                ))
            }
        };
        let initial_orientation = match &g.initial_orientation {
            Some(b) => b.checked_at("geometry.initial_orientation")?,
            None => SymTensor::isotropic(),
        };
        self.transient.check()?;
        Ok(HomogeneousScene {
            velocity_gradient,
            shape,
            shape_factor,
            initial_orientation,
        })
    }

    fn check_text(&self) -> Check<()> {
        if let Some(path) = &self.output.path {
            if path.as_os_str().is_empty() {
                return Err(invalid("output.path", "\"\"", "must not be empty"));
            }
        }
        Ok(())
    }
}

/// A wall's condition for the wall-condition kind `wall`.
fn wall_condition(
    wall: WallConditionSpec,
    section: &str,
    tensor_name: &str,
    nu_bar: Option<f64>,
    nu_m_s: Option<f64>,
    tensor: &Option<Bed>,
    height: f64,
) -> Check<WallCondition> {
    let tensor_field = format!("{section}.{tensor_name}");
    let a_s = |what: &str| -> Check<SymTensor> {
        match tensor {
            Some(b) => b.checked_at(&tensor_field),
            None => Err(invalid(
                &tensor_field,
                "missing",
                format!("the {what} condition needs the wall tensor A_s"),
            )),
        }
    };
    match wall {
        WallConditionSpec::Jump => {
            let nu = match exactly_one(
                (&format!("{section}.nu_bar_s"), nu_bar),
                (&format!("{section}.nu_m_s"), nu_m_s),
            )? {
                Either::First(n) => non_negative(&format!("{section}.nu_bar_s"), n)? * height,
                Either::Second(n) => non_negative(&format!("{section}.nu_m_s"), n)?,
            };
            Ok(WallCondition::jump_condition(nu, a_s("jump")?))
        }
        WallConditionSpec::Dirichlet => {
            let why = "physics.wall_condition is dirichlet (A = A_s at the wall)";
            absent(&format!("{section}.nu_bar_s"), &nu_bar, why)?;
            absent(&format!("{section}.nu_m_s"), &nu_m_s, why)?;
            Ok(WallCondition::Fixed(a_s("dirichlet")?))
        }
        WallConditionSpec::ZeroFlux => {
            let why = "physics.wall_condition is zero_flux";
            absent(&format!("{section}.nu_bar_s"), &nu_bar, why)?;
            absent(&format!("{section}.nu_m_s"), &nu_m_s, why)?;
            absent(&tensor_field, tensor, why)?;
            Ok(WallCondition::ZeroFlux)
        }
    }
}

/// Node velocities from a table `v(y)`, linear between the points.
fn table_velocity(y: &[f64], v: &[f64], nodes: &[f64], h: f64) -> Check<Vec<f64>> {
    let fy = "physics.velocity.y_m";
    let fv = "physics.velocity.v_m_s";
    if y.len() < 2 {
        return Err(invalid(fy, format!("{y:?}"), "give at least two points"));
    }
    if v.len() != y.len() {
        return Err(invalid(
            fv,
            format!("{} values", v.len()),
            format!("must have as many values as {fy} ({})", y.len()),
        ));
    }
    for (k, (&yk, &vk)) in y.iter().zip(v).enumerate() {
        finite(&format!("{fy}[{k}]"), yk)?;
        finite(&format!("{fv}[{k}]"), vk)?;
        if k > 0 && yk <= y[k - 1] {
            return Err(invalid(
                &format!("{fy}[{k}]"),
                yk,
                format!(
                    "must be > {fy}[{}] = {} (strictly increasing)",
                    k - 1,
                    y[k - 1]
                ),
            ));
        }
    }
    let (lo, hi) = (y[0], y[y.len() - 1]);
    if lo > 0.0 || hi < h * (1.0 - 1e-12) {
        return Err(invalid(
            fy,
            format!("[{lo}, …, {hi}]"),
            format!("must cover the layer [0, {h}] m"),
        ));
    }
    Ok(nodes
        .iter()
        .map(|&x| {
            let k = y.partition_point(|&yk| yk <= x).clamp(1, y.len() - 1);
            let t = (x - y[k - 1]) / (y[k] - y[k - 1]);
            v[k - 1] + t * (v[k] - v[k - 1])
        })
        .collect())
}

impl Geometry {
    fn height(&self, diameter: f64) -> Check<f64> {
        let given = exactly_one(
            ("geometry.height_m", self.height_m),
            ("geometry.height_diameters", self.height_diameters),
        )?;
        match given {
            Either::First(h) => positive("geometry.height_m", h),
            Either::Second(n) => Ok(positive("geometry.height_diameters", n)? * diameter),
        }
    }

    /// Refuse the fields of the other kinds.
    fn check_fields(&self, kind: GeometryKind) -> Check<()> {
        let why = format!("not a field of a {} geometry", kind.name());
        if kind != GeometryKind::Incline {
            absent("geometry.slope_deg", &self.slope_deg, &why)?;
        }
        if kind != GeometryKind::Couette {
            absent("geometry.normal_stress_pa", &self.normal_stress_pa, &why)?;
            absent(
                "geometry.top_wall_speed_m_s",
                &self.top_wall_speed_m_s,
                &why,
            )?;
            absent(
                "geometry.top_wall_shear_stress_pa",
                &self.top_wall_shear_stress_pa,
                &why,
            )?;
        }
        if kind != GeometryKind::Homogeneous {
            absent("geometry.flow", &self.flow, &why)?;
            absent("geometry.rate_per_s", &self.rate_per_s, &why)?;
            absent(
                "geometry.velocity_gradient_per_s",
                &self.velocity_gradient_per_s,
                &why,
            )?;
            absent(
                "geometry.initial_orientation",
                &self.initial_orientation,
                &why,
            )?;
        } else {
            absent("geometry.height_m", &self.height_m, &why)?;
            absent("geometry.height_diameters", &self.height_diameters, &why)?;
        }
        Ok(())
    }
}

impl Grains {
    /// `(r_g if a length was given, (λ, ψ))` for grains of diameter `diameter`
    /// (NaN when none is given: then a length is refused).
    fn shape(&self, diameter: f64) -> Check<(Option<f64>, GrainShape)> {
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
    fn shear_rheology(&self, diameter: f64) -> Check<ShearRheology> {
        Ok(ShearRheology {
            friction: self.friction.friction()?,
            anisotropy: Anisotropy {
                phi: positive("rheology.phi", self.phi)?,
                eta: finite("rheology.eta", self.eta)?,
            },
            diameter,
            solid_density: positive("rheology.solid_density_kg_m3", self.solid_density_kg_m3)?,
        })
    }

    fn bulk_density(&self) -> Check<f64> {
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

impl Numerics {
    fn check(&self) -> Check<()> {
        count_in("numerics.cells", self.cells, 2, MAX_CELLS)?;
        in_closed("numerics.clustering", self.clustering, 0.0, 1.0)?;
        positive("numerics.newton_tolerance", self.newton_tolerance)?;
        count_in(
            "numerics.max_newton_iterations",
            self.max_newton_iterations,
            1,
            100_000,
        )?;
        Ok(())
    }
}

impl TransientSpec {
    fn check(&self) -> Check<()> {
        in_open("transient.rtol", self.rtol, 0.0, 1.0)?;
        positive("transient.atol", self.atol)?;
        positive("transient.regularisation_per_s", self.regularisation_per_s)?;
        let t_end = positive("transient.t_end_s", self.t_end_s)?;
        positive("transient.steady_tolerance", self.steady_tolerance)?;
        if let Some(times) = &self.snapshot_times_s {
            snapshot_times("transient.snapshot_times_s", times, t_end)?;
        }
        Ok(())
    }
}
