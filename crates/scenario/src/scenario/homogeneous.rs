//! The resolution of a homogeneous scene: the orientation law alone in a
//! constant velocity gradient, with no layer, rheology or walls.

use super::validate::{absent, invalid, positive};
use super::{GeometryKind, Scenario, ScenarioError, VelocitySpec};
use model::schedule::TimeTable;
use nalgebra::Matrix3;
use orientation::{GrainShape, SymTensor};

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
    /// The velocity gradient's scale over time, `L(t) = s(t) L`, if given.
    pub rate_scale: Option<TimeTable>,
}

impl Scenario {
    /// The homogeneous scene, validated.
    pub fn homogeneous(&self) -> Result<HomogeneousScene, ScenarioError> {
        self.output.check()?;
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
        let velocity_gradient = self.geometry.velocity_gradient()?;
        let initial_orientation = self.geometry.initial_tensor()?;
        let rate_scale = self
            .geometry
            .rate_scale_schedule
            .as_ref()
            .map(|s| s.table("geometry.rate_scale_schedule"))
            .transpose()?;
        self.transient.check()?;
        Ok(HomogeneousScene {
            velocity_gradient,
            shape,
            shape_factor,
            initial_orientation,
            rate_scale,
        })
    }
}
