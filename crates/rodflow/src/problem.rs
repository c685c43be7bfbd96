//! Scenario → problem: the layer (an incline, a Couette or an annular cell
//! on its grid)
//! or the homogeneous scene a scenario describes, in SI units.

use model::{Geometry, Layer, Material, Physics, VelocityField};
use orientation::{Grid, OrientationBalance};
use rodflow_scenario::scenario::{
    Derived, GeometryKind, HomogeneousScene, Scenario, ScenarioError, VelocitySource,
};

/// The problem a scenario describes.
#[derive(Clone, Debug)]
pub enum Problem {
    /// An incline or a Couette cell on a grid (boxed: it holds the grid).
    Layer(Box<Layer>),
    /// The orientation law at one material point.
    Homogeneous(HomogeneousScene),
}

impl Problem {
    /// The problem of a validated scenario.
    ///
    /// ```
    /// use rodflow::{Problem, Scenario};
    ///
    /// // A homogeneous scene has no space: one material point.
    /// let shear = Scenario::from_json_str(r#"{
    ///     "geometry": { "kind": "homogeneous", "flow": "simple_shear", "rate_per_s": 1.0 },
    ///     "grains":   { "lambda": 0.8, "psi": 0.25 }
    /// }"#)?;
    /// let problem = Problem::of(&shear)?;
    /// assert!(matches!(problem, Problem::Homogeneous(_)));
    /// assert!(problem.layer().is_none());
    /// assert_eq!(problem.heights_m(), [0.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// An incline or a Couette cell is a [`Problem::Layer`] on its grid (see
    /// [`layer`]).
    pub fn of(scenario: &Scenario) -> Result<Problem, ScenarioError> {
        match scenario.geometry.kind {
            GeometryKind::Homogeneous => scenario.homogeneous().map(Problem::Homogeneous),
            _ => layer(scenario).map(|l| Problem::Layer(Box::new(l))),
        }
    }

    /// The layer, if the problem has space.
    pub fn layer(&self) -> Option<&Layer> {
        match self {
            Problem::Layer(l) => Some(l),
            Problem::Homogeneous(_) => None,
        }
    }

    /// The node heights (m): the grid's, or `[0]` for a homogeneous scene.
    pub fn heights_m(&self) -> Vec<f64> {
        match self {
            Problem::Layer(l) => l.grid().nodes().to_vec(),
            Problem::Homogeneous(_) => vec![0.0],
        }
    }
}

/// The layer problem (incline or Couette) of a scenario in SI units, on the
/// grid of its `numerics` section.
///
/// ```
/// let scenario = rodflow::Scenario::from_json_str(r#"{
///     "geometry":    { "height_diameters": 100, "slope_deg": 30 },
///     "grains":      { "diameter_m": 0.0019, "lambda": 0.8, "psi": 0.25 },
///     "rheology":    { "friction": { "law": "power", "mu_s": 0.1, "mu_1": 100, "beta": 1 },
///                      "phi": 1, "eta": -0.9,
///                      "solid_density_kg_m3": 2500, "bulk_density_kg_m3": 0.1 },
///     "orientation": { "alpha_bar": 0.01, "nu_bar_s": 0.05, "bed": "flat" },
///     "numerics":    { "cells": 50 }
/// }"#)?;
/// let layer = rodflow::problem::layer(&scenario)?;
/// assert_eq!(layer.grid().cells(), 50);
/// assert!((layer.height() - 0.19).abs() < 1e-12); // 100 diameters (m)
/// assert!(layer.physics.orientation); // A is an unknown
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn layer(scenario: &Scenario) -> Result<Layer, ScenarioError> {
    let d = scenario.derived()?;
    let numerics = &scenario.numerics;
    let grid = Grid::clustered(d.height_m, numerics.cells, numerics.clustering)
        .map_err(|e| ScenarioError::invalid("numerics", format!("{numerics:?}"), e.to_string()))?;
    let layer = on_grid(&d, grid);
    let velocity = prescribed_velocity(&scenario.physics.velocity, &layer)?;
    layer
        .with_physics(Physics {
            orientation: d.effects.orientation,
            velocity,
        })
        .map_err(|e| {
            ScenarioError::invalid("physics", format!("{:?}", scenario.physics), e.to_string())
        })
}

/// The layer of the derived numbers on `grid`.
fn on_grid(d: &Derived, grid: Grid) -> Layer {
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
    let geometry = match (d.couette, d.chute_normal_stress_pa, d.inner_radius_m) {
        (Some((normal_stress, drive)), _, Some(inner_radius)) => Geometry::Annular {
            inner_radius,
            normal_stress,
            drive,
        },
        (Some((normal_stress, drive)), _, None) => Geometry::Couette {
            normal_stress,
            drive,
        },
        (None, Some(normal_stress), _) => Geometry::Chute {
            normal_stress,
            gravity: d.gravity_m_s2,
        },
        (None, None, _) => Geometry::Incline {
            slope: d.slope_rad.expect("an incline has a slope"),
            gravity: d.gravity_m_s2,
        },
    };
    let layer = Layer::new(geometry, material);
    match &d.drive {
        Some(drive) => layer.with_drive(drive.clone()),
        None => layer,
    }
}

/// The node velocities of `physics.velocity` on the layer's grid (the
/// scenario has checked the rate and the table).
fn prescribed_velocity(
    source: &VelocitySource,
    layer: &Layer,
) -> Result<VelocityField, ScenarioError> {
    let nodes = layer.grid().nodes();
    let v = match source {
        VelocitySource::Momentum => return Ok(VelocityField::Momentum),
        VelocitySource::UniformShear { shear_rate_per_s } => {
            nodes.iter().map(|y| shear_rate_per_s * y).collect()
        }
        VelocitySource::Bagnold => {
            let tau = layer
                .top_shear_stress()
                .or(layer.symmetric_top_shear_stress())
                .ok_or_else(|| {
                    ScenarioError::invalid(
                        "physics.velocity.from",
                        "\"bagnold\"",
                        "a Couette cell driven at a wall speed has no stress to invert: \
                     use \"uniform_shear\" (its isotropic steady profile)",
                    )
                })?;
            layer.isotropic_velocity(tau).map_err(|d| {
                ScenarioError::invalid(
                    "physics.velocity.from",
                    "\"bagnold\"",
                    format!("the isotropic rheology has no steady flow here: {d}"),
                )
            })?
        }
        VelocitySource::Table { y_m, v_m_s } => interpolate(y_m, v_m_s, nodes),
    };
    Ok(VelocityField::Prescribed(v))
}

/// Node velocities from a table `v(y)`, linear between the points.
fn interpolate(y: &[f64], v: &[f64], nodes: &[f64]) -> Vec<f64> {
    nodes
        .iter()
        .map(|&x| {
            let k = y.partition_point(|&yk| yk <= x).clamp(1, y.len() - 1);
            let t = (x - y[k - 1]) / (y[k] - y[k - 1]);
            v[k - 1] + t * (v[k] - v[k - 1])
        })
        .collect()
}
