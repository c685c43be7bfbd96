//! The `physics` section resolved: [`Effects`], every default filled in
//! from the others, and the combinations that do not fit together refused
//! with the reason.

use super::validate::{absent, invalid};
use super::{GeometryKind, Scenario, ScenarioError, StressSpec, VelocitySource, WallConditionSpec};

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

impl Scenario {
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
}
