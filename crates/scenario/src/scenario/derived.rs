//! The resolution of a scene with space (an incline or a Couette cell) to
//! SI numbers: [`Derived`]. It runs the sections' checks in a fixed order
//! (the order decides which error a scenario with several faults reports)
//! and resolves the orientation's wall conditions, which depend on the
//! effects as well as on the `orientation` section.

use super::validate::{absent, exactly_one, invalid, non_negative, positive, Check, Either};
use super::{
    Bed, Effects, GeometryKind, Scenario, ScenarioError, StressSpec, VelocitySource,
    WallConditionSpec,
};
use model::{CouetteDrive, Drive};
use orientation::{GrainShape, SymTensor, WallCondition};
use rheology::ShearRheology;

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
    /// A Couette cell's top wall, or an annular cell's inner cylinder: the
    /// normal stress `P` (Pa) and the moving wall's drive.
    pub couette: Option<(f64, CouetteDrive)>,
    /// The loads' change in time (`rodflow run` only): an incline's slope or
    /// a Couette wall's drive over time.
    pub drive: Option<Drive>,
    /// A chute's normal stress on its walls `P` (Pa).
    pub chute_normal_stress_pa: Option<f64>,
    /// An annular cell's inner radius `R_i` (m).
    pub inner_radius_m: Option<f64>,
    /// The effects, resolved.
    pub effects: Effects,
}

impl Scenario {
    /// Validate and resolve every number of a scene with space to SI units.
    pub fn derived(&self) -> Result<Derived, ScenarioError> {
        self.output.check()?;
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
        let diameter = self.grains.diameter(kind)?;
        let height_m = self.geometry.height(diameter)?;
        let (slope_rad, slope_drive) = match kind {
            GeometryKind::Incline => {
                let (slope, drive) = self.geometry.slope_rad()?;
                (Some(slope), drive)
            }
            _ => (None, None),
        };
        let (shape_factor, shape) = self.grains.shape(diameter)?;
        let rheology_spec = self.rheology.as_ref().ok_or_else(|| {
            invalid(
                "rheology",
                "missing",
                format!("geometry.kind = {} needs the rheology", kind.name()),
            )
        })?;
        let rheology = rheology_spec
            .shear_rheology(diameter, effects.stress == Some(StressSpec::Anisotropic))?;
        let bulk_density_kg_m3 = rheology_spec.bulk_density()?;
        let (alpha_m2, bed, top) = self.walls(kind, height_m, &effects)?;
        self.numerics.check()?;
        self.transient.check()?;
        let (couette, wall_drive, inner_radius_m) = match kind {
            GeometryKind::Couette => (
                Some(self.geometry.couette_loads()?),
                self.geometry.wall_drive()?,
                None,
            ),
            GeometryKind::Annular => {
                let (radius, p, drive) = self.geometry.annular_loads(height_m)?;
                (Some((p, drive)), self.geometry.wall_drive()?, Some(radius))
            }
            _ => (None, None, None),
        };
        let chute_normal_stress_pa = match kind {
            GeometryKind::Chute => Some(self.geometry.chute_normal_stress()?),
            _ => None,
        };
        self.physics.velocity.check(height_m)?;
        match (kind, &self.physics.velocity) {
            (
                GeometryKind::Chute,
                VelocitySource::UniformShear { .. } | VelocitySource::Bagnold,
            ) => {
                let name = match self.physics.velocity {
                    VelocitySource::Bagnold => "\"bagnold\"",
                    _ => "\"uniform_shear\"",
                };
                return Err(invalid(
                    "physics.velocity.from",
                    name,
                    "a chute's walls are at rest: a uniform shear would move one, and the \
                     isotropic profile does not shear its plug; give a table",
                ));
            }
            (GeometryKind::Annular, VelocitySource::UniformShear { .. }) => {
                return Err(invalid(
                    "physics.velocity.from",
                    "\"uniform_shear\"",
                    "v = shear_rate_per_s y is not a uniform shear of an annular cell (its \
                     rate is r d(v/r)/dr); give a table",
                ))
            }
            _ => {}
        }
        let drive = slope_drive.or(wall_drive);
        if drive.is_some() && self.physics.velocity != VelocitySource::Momentum {
            let field = match kind {
                GeometryKind::Incline => "geometry.slope_deg_schedule",
                _ => "geometry.drive_scale_schedule",
            };
            return Err(invalid(
                field,
                "given",
                "a drive that changes in time needs the velocity solved (physics.velocity \
                 prescribes it)",
            ));
        }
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
            couette,
            drive,
            chute_normal_stress_pa,
            inner_radius_m,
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
        let top = match (kind, &spec.top_wall) {
            // A chute's second wall is the first one's mirror image unless given.
            (GeometryKind::Chute, None) => mirrored(bed),
            (GeometryKind::Couette | GeometryKind::Chute | GeometryKind::Annular, _) => {
                let t = spec.top_wall.as_ref().ok_or_else(|| {
                    invalid(
                        "orientation.top_wall",
                        "missing",
                        format!(
                            "{} needs the {} wall's condition ({{\"nu_bar_s\", \"tensor\"}})",
                            if kind == GeometryKind::Annular {
                                "an annular cell"
                            } else {
                                "a Couette cell"
                            },
                            if kind == GeometryKind::Annular {
                                "inner"
                            } else {
                                "top"
                            }
                        ),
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
}

/// The condition of a wall that faces the other way: the same `ν`, the
/// wall tensor reflected by `y → −y` (a chute's second wall when
/// `orientation.top_wall` is absent, docs/model.md Sec. 12.2).
fn mirrored(wall: WallCondition) -> WallCondition {
    match wall {
        WallCondition::Fixed(a) => WallCondition::Fixed(a.reflected_y()),
        WallCondition::Jump { nu, wall } => WallCondition::Jump {
            nu,
            wall: wall.reflected_y(),
        },
        WallCondition::ZeroFlux => WallCondition::ZeroFlux,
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
