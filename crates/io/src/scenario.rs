//! Scenario files: the JSON schema of an incline run, its validation, and the
//! resolution of the given numbers to the SI problem [`model::Layer`].
//!
//! Every number carries its unit in its name (`height_m`, `slope_deg`,
//! `nu_bar_s`, ...); dimensionless numbers have none. Unknown fields are
//! rejected. `docs/scenarios.md` is the reference for users.

mod validate;

use model::Layer;
use orientation::{shape_factor, GrainShape, Grid, SymTensor, WallCondition};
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
    /// Layer height and slope.
    pub geometry: Geometry,
    /// Gravitational acceleration `g` (m/s²); default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// Grain size and shape.
    pub grains: Grains,
    /// The anisotropic μ(I) rheology.
    pub rheology: RheologySpec,
    /// Orientational diffusion and the bed condition for `A`.
    pub orientation: OrientationSpec,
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

/// `geometry`: the layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Layer height `h` (m); exactly one of this and `height_diameters`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Layer height in grain diameters, `h/d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_diameters: Option<f64>,
    /// Slope angle `γ` (degrees), `0 < γ < 90`.
    pub slope_deg: f64,
}

/// `grains`: size, and shape either as a length or as `λ, ψ` directly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grains {
    /// Grain diameter `d` (m).
    pub diameter_m: f64,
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
    /// The bed's orientation tensor `A_s`.
    pub bed: Bed,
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
    /// Regularisation `ε` of `|D|_ε = sqrt(D:D + ε²)` (1/s, default 1e-6).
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
            regularisation_per_s: 1e-6,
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

/// The scenario's numbers resolved to SI units and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Derived {
    /// Layer height `h` (m).
    pub height_m: f64,
    /// Slope angle `γ` (rad).
    pub slope_rad: f64,
    /// Gravitational acceleration `g` (m/s²).
    pub gravity_m_s2: f64,
    /// Shape factor `r_g = (l − d)/(l + d)`, if a grain length was given.
    pub shape_factor: Option<f64>,
    /// Shape parameters `λ, ψ`.
    pub shape: GrainShape,
    /// Orientational diffusion coefficient `α` (m²).
    pub alpha_m2: f64,
    /// Jump coefficient `ν` (m·s).
    pub nu_m_s: f64,
    /// Bed tensor `A_s`.
    pub bed: SymTensor,
    /// The rheology in simple shear.
    pub rheology: ShearRheology,
    /// Bulk density `ρ` (kg/m³).
    pub bulk_density_kg_m3: f64,
    /// Slip coefficient `ν_t` (m/(Pa·s)).
    pub slip_m_per_pa_s: f64,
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
        self.derived().map(|_| ())
    }

    /// Canonical pretty JSON of the scenario with all defaults filled in; it
    /// parses back to the same scenario.
    pub fn to_json(&self) -> String {
        // Plain structs with string keys always serialise; non-finite numbers
        // cannot occur in a validated scenario (serde_json would write null).
        serde_json::to_string_pretty(self).expect("scenario types serialise infallibly")
    }

    /// Validate and resolve every number to SI units.
    pub fn derived(&self) -> Result<Derived, ScenarioError> {
        self.check_text()?;
        let diameter = positive("grains.diameter_m", self.grains.diameter_m)?;
        let height_m = self.geometry.height(diameter)?;
        let slope_deg = in_open("geometry.slope_deg", self.geometry.slope_deg, 0.0, 90.0)?;
        let (shape_factor, shape) = self.grains.shape()?;
        let rheology = self.rheology.shear_rheology(diameter)?;
        let bulk_density_kg_m3 = self.rheology.bulk_density()?;
        let (alpha_m2, nu_m_s) = self.orientation.coefficients(height_m)?;
        let bed = self.orientation.bed.tensor()?;
        self.numerics.check()?;
        self.transient.check()?;
        Ok(Derived {
            height_m,
            slope_rad: slope_deg.to_radians(),
            gravity_m_s2: positive("gravity_m_s2", self.gravity_m_s2)?,
            shape_factor,
            shape,
            alpha_m2,
            nu_m_s,
            bed,
            rheology,
            bulk_density_kg_m3,
            slip_m_per_pa_s: non_negative(
                "velocity.slip_m_per_pa_s",
                self.velocity.slip_m_per_pa_s,
            )?,
        })
    }

    /// The incline problem in SI units, on the grid of `numerics`.
    pub fn incline(&self) -> Result<Layer, ScenarioError> {
        let d = self.derived()?;
        let grid = Grid::clustered(d.height_m, self.numerics.cells, self.numerics.clustering)
            .map_err(|e| invalid("numerics", format!("{:?}", self.numerics), e.to_string()))?;
        Ok(Layer::incline(
            grid,
            d.slope_rad,
            d.gravity_m_s2,
            d.bulk_density_kg_m3,
            d.slip_m_per_pa_s,
            d.shape,
            d.rheology,
            d.alpha_m2,
            WallCondition::jump_condition(d.nu_m_s, d.bed),
        ))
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
}

impl Grains {
    /// `(r_g if a length was given, (λ, ψ))`.
    fn shape(&self) -> Check<(Option<f64>, GrainShape)> {
        match (self.length_m, self.lambda, self.psi) {
            (Some(l), None, None) => {
                let r_g = shape_factor(positive("grains.length_m", l)?, self.diameter_m);
                Ok((Some(r_g), GrainShape::from_shape_factor(r_g)))
            }
            (None, Some(lambda), Some(psi)) => Ok((
                None,
                GrainShape {
                    lambda: in_open("grains.lambda", lambda, -1.0, 1.0)?,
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

impl OrientationSpec {
    /// `(α in m², ν in m·s)` for the layer height `h` (m).
    fn coefficients(&self, height: f64) -> Check<(f64, f64)> {
        let alpha = match exactly_one(
            ("orientation.alpha_bar", self.alpha_bar),
            ("orientation.alpha_m2", self.alpha_m2),
        )? {
            Either::First(a) => non_negative("orientation.alpha_bar", a)? * height * height,
            Either::Second(a) => non_negative("orientation.alpha_m2", a)?,
        };
        let nu = match exactly_one(
            ("orientation.nu_bar_s", self.nu_bar_s),
            ("orientation.nu_m_s", self.nu_m_s),
        )? {
            Either::First(n) => non_negative("orientation.nu_bar_s", n)? * height,
            Either::Second(n) => non_negative("orientation.nu_m_s", n)?,
        };
        Ok((alpha, nu))
    }
}

impl Bed {
    /// The bed tensor `A_s`, checked: symmetric (by construction), unit
    /// trace within [`BED_TRACE_TOL`], eigenvalues `>=` [`BED_EIGENVALUE_TOL`].
    pub fn tensor(&self) -> Result<SymTensor, ScenarioError> {
        match self {
            Bed::Named(BedKind::Flat) => Ok(SymTensor::flat_bed()),
            Bed::Named(BedKind::Isotropic) => Ok(SymTensor::isotropic()),
            Bed::Tensor(t) => t.checked(),
        }
    }
}

impl BedTensor {
    fn checked(&self) -> Check<SymTensor> {
        let c = [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz];
        for (name, v) in orientation::COMPONENT_NAMES.iter().zip(c) {
            finite(&format!("orientation.bed.{name}"), v)?;
        }
        let a = SymTensor::from_components(c);
        let shown = format!("{c:?} ([xx, yy, zz, xy, xz, yz])");
        if (a.trace() - 1.0).abs() > BED_TRACE_TOL {
            return Err(invalid(
                "orientation.bed",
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
                "orientation.bed",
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
