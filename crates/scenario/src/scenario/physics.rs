//! The `physics` section (the effects a scene simulates, and where the
//! velocity comes from) with the check of a prescribed velocity, and the
//! `velocity` section (the bed's slip law). Which effects fit together is
//! decided where they are resolved, in `effects`.

use super::validate::{finite, invalid, positive, Check};
use serde::{Deserialize, Serialize};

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

/// `physics.orientation` when absent: the orientation evolves.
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

impl VelocitySource {
    /// Check a prescribed velocity on a layer of height `h` (m): a positive
    /// shear rate, or a table that covers `[0, h]` with strictly increasing
    /// heights and one finite velocity per height.
    pub(super) fn check(&self, h: f64) -> Check<()> {
        match self {
            VelocitySource::Momentum | VelocitySource::Bagnold => Ok(()),
            VelocitySource::UniformShear { shear_rate_per_s } => {
                positive("physics.velocity.shear_rate_per_s", *shear_rate_per_s).map(|_| ())
            }
            VelocitySource::Table { y_m, v_m_s } => check_table(y_m, v_m_s, h),
        }
    }
}

/// The rules of a velocity table `v(y)` on a layer of height `h` (m).
fn check_table(y: &[f64], v: &[f64], h: f64) -> Check<()> {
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
    Ok(())
}
