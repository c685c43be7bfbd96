//! The layer problem: a granular layer sheared along `x`, varying in `y`,
//! either down an incline (Sec. 4 of the paper, docs/model.md Secs. 1–6),
//! between two walls (plane Couette) or between two cylinders (the annular
//! cell of docs/model.md Sec. 13, in its local basis: [`annular`]), with the
//! effects the scene asks for.
//! Physical parameters in SI units, the grid, and the discrete relations
//! that the steady solver and the transient driver share, so their end
//! states can differ only by the solver.
//!
//! Layout on the grid: orientation `A` and velocity `v` at nodes; shear rates,
//! stresses and orientational fluxes at faces.
//!
//! # One set of loads for both geometries
//!
//! An incline and a Couette cell differ only in their loads. With the body
//! force `ρ g (sin γ, −cos γ)` and a traction `(τ, −P)` on the top of the
//! layer, the steady momentum balance in flux form gives at every face
//!
//! `σ_xy(y) = τ + ρ g sin γ (h − y)`, `−σ_yy(y) = P + ρ g cos γ (h − y)`:
//!
//! an incline has `τ = P = 0` (a free surface, Eq. 4.6), a Couette cell has
//! `g = 0` and the wall's traction. The face rate follows from the steady
//! inversion at the face's stress ratio with `A_f = (A_i + A_{i+1})/2`.
//! A Couette cell driven at a wall speed `U` has `τ` as one more unknown,
//! fixed by `v(h) = U`.

pub mod accuracy;
pub mod admissibility;
pub mod annular;
pub mod measures;
pub mod schedule;

use orientation::{Grid, OrientationBalance, SymTensor};
use rheology::{Anisotropy, ShearDiagnosis, ShearRheology, SteadyShear};

/// Gravitational acceleration used when a scenario does not set one (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// What shears the layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Geometry {
    /// Gravity down a slope, a free surface on top (Sec. 4).
    Incline {
        /// Slope angle `γ` (rad), `0 < γ < π/2`.
        slope: f64,
        /// Gravitational acceleration `g` (m/s²).
        gravity: f64,
    },
    /// Plane shear between a fixed bottom wall and a moving top wall, gravity off.
    Couette {
        /// Normal stress `P` imposed on the top wall (Pa), `> 0`.
        normal_stress: f64,
        /// How the top wall moves.
        drive: CouetteDrive,
    },
    /// The annular shear cell (docs/model.md Sec. 13): the gap between a
    /// fixed outer cylinder (the grid's `y = 0`) and an inner one of radius
    /// `R_i` turning in `+θ` (the grid's `y = h`), gravity off. The layer's
    /// grid carries the radii ([`orientation::Grid::with_outer_radius`];
    /// [`Layer::new`] attaches them).
    Annular {
        /// Inner radius `R_i` (m), `> 0`.
        inner_radius: f64,
        /// Confining normal stress `P` at the outer wall (Pa), `> 0`; the
        /// radial load at every radius (the centripetal term neglected, Eq. 13.8).
        normal_stress: f64,
        /// How the inner cylinder turns: its surface speed `U` (m/s) or the
        /// shear stress `τ_i` (Pa) it exerts on the grains.
        drive: CouetteDrive,
    },
}

/// How the moving wall is driven: the top wall of a Couette cell, the inner
/// cylinder of an annular cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CouetteDrive {
    /// The wall moves at this speed (m/s); the shear stress follows.
    Speed(f64),
    /// The wall carries this shear stress (Pa); the speed follows.
    ShearStress(f64),
}

/// Where the velocity comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum VelocityField {
    /// Solved from the momentum balance with the rheology.
    Momentum,
    /// Prescribed at every node (m/s): the rheology and momentum are not solved.
    Prescribed(Vec<f64>),
}

/// The effects a scene simulates, beyond the orientation balance's own
/// switches (diffusion `α > 0`, the wall conditions).
#[derive(Clone, Debug, PartialEq)]
pub struct Physics {
    /// Whether the orientation `A` is an unknown. Off: the rheology must be
    /// isotropic (`η = 0`) and the velocity solved.
    pub orientation: bool,
    /// The velocity: solved or prescribed.
    pub velocity: VelocityField,
}

impl Default for Physics {
    /// The fully coupled model.
    fn default() -> Self {
        Self {
            orientation: true,
            velocity: VelocityField::Momentum,
        }
    }
}

/// The layer problem, fully resolved to SI units.
#[derive(Clone, Debug)]
pub struct Layer {
    /// Incline or Couette.
    pub geometry: Geometry,
    /// Bulk density `ρ` (kg/m³).
    pub bulk_density: f64,
    /// Tangential slip coefficient `ν_t` (m/(Pa·s)) at the bed: `v(0) = ν_t σ_xy(0)`, Eq. (4.5).
    pub slip: f64,
    /// Rheology in simple shear.
    pub rheology: ShearRheology,
    /// The orientation balance on the grid (grid, shape, `α`, wall conditions).
    pub orientation: OrientationBalance,
    /// Which effects are simulated.
    pub physics: Physics,
}

/// A face where no steady flowing state exists, with the diagnosis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocatedDiagnosis {
    /// Height above the bed where it happens (m).
    pub height: f64,
    /// What fails there.
    pub diagnosis: ShearDiagnosis,
}

impl std::fmt::Display for LocatedDiagnosis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at y = {:.6e} m: {}", self.height, self.diagnosis)
    }
}

impl std::error::Error for LocatedDiagnosis {}

/// An inconsistent combination of effects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PhysicsError(pub String);

impl std::fmt::Display for PhysicsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PhysicsError {}

/// What a layer is made of and how it is resolved: everything but the loads
/// ([`Geometry`]), the same for an incline and a Couette cell.
#[derive(Clone, Debug)]
pub struct Material {
    /// Bulk density `ρ` (kg/m³).
    pub bulk_density: f64,
    /// Tangential slip coefficient `ν_t` (m/(Pa·s)) at the bed, Eq. (4.5); 0
    /// for no slip.
    pub slip: f64,
    /// Rheology in simple shear.
    pub rheology: ShearRheology,
    /// The orientation balance: the grid (its height is the layer's), the
    /// grain shape, the diffusion `α` (m²) and the wall conditions; on an
    /// incline the free surface has zero orientational flux, Eq. (4.6).
    pub orientation: OrientationBalance,
}

impl Layer {
    /// The layer of `material` under the loads of `geometry`, fully coupled
    /// ([`Physics::default`]). An annular cell's grid gets its radii, outer
    /// radius `R_i + h`, if it does not have them.
    ///
    /// # Panics
    /// For an annular cell whose inner radius is not finite and positive (a
    /// scenario refuses it first).
    pub fn new(geometry: Geometry, material: Material) -> Self {
        let Material {
            bulk_density,
            slip,
            rheology,
            mut orientation,
        } = material;
        if let Geometry::Annular { inner_radius, .. } = geometry {
            if orientation.grid.cylinder().is_none() {
                let outer = inner_radius + orientation.grid.height();
                assert!(
                    inner_radius.is_finite() && inner_radius > 0.0,
                    "inner radius {inner_radius} m"
                );
                orientation.grid = orientation
                    .grid
                    .with_outer_radius(outer)
                    .expect("a positive inner radius");
            }
        }
        Self {
            geometry,
            bulk_density,
            slip,
            rheology,
            orientation,
            physics: Physics::default(),
        }
    }

    /// The same layer with other effects; refused if they do not fit
    /// together. Switching the orientation off makes the rheology isotropic
    /// (`η = 0`), since nothing else is defined without `A`.
    pub fn with_physics(mut self, physics: Physics) -> Result<Self, PhysicsError> {
        let nodes = self.grid().cells() + 1;
        if !physics.orientation {
            if let VelocityField::Prescribed(_) = physics.velocity {
                return Err(PhysicsError(
                    "orientation off with a prescribed velocity leaves nothing to solve".into(),
                ));
            }
            self.rheology.anisotropy.eta = 0.0;
        }
        if let VelocityField::Prescribed(v) = &physics.velocity {
            if v.len() != nodes {
                return Err(PhysicsError(format!(
                    "the prescribed velocity has {} values for {nodes} nodes",
                    v.len()
                )));
            }
            if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(PhysicsError(format!(
                    "the prescribed velocity at node {i} is {x}: must be finite"
                )));
            }
        }
        self.physics = physics;
        Ok(self)
    }

    /// The same layer with the isotropic rheology (`η = 0`): the stress no
    /// longer depends on `A`, so the velocity decouples from the orientation.
    pub fn isotropic(mut self) -> Self {
        self.rheology.anisotropy = Anisotropy {
            eta: 0.0,
            ..self.rheology.anisotropy
        };
        self
    }

    /// Whether the stress depends on the orientation (anisotropic rheology
    /// with the orientation evolving and the velocity solved).
    pub fn feedback(&self) -> bool {
        self.physics.orientation
            && self.rheology.anisotropy.eta != 0.0
            && self.physics.velocity == VelocityField::Momentum
    }

    /// Whether the velocity is solved from the momentum balance.
    pub fn solves_momentum(&self) -> bool {
        self.physics.velocity == VelocityField::Momentum
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.orientation.grid
    }

    /// Layer height `h` (m): the depth of an incline, the gap of a Couette cell.
    pub fn height(&self) -> f64 {
        self.grid().height()
    }

    /// Body force per unit mass along and across the layer, `(g sin γ, g cos γ)` (m/s²).
    pub fn body_force(&self) -> (f64, f64) {
        match self.geometry {
            Geometry::Incline { slope, gravity } => (gravity * slope.sin(), gravity * slope.cos()),
            Geometry::Couette { .. } | Geometry::Annular { .. } => (0.0, 0.0),
        }
    }

    /// Normal stress `P` on the top of the layer (Pa): zero on a free surface.
    pub fn top_normal_stress(&self) -> f64 {
        match self.geometry {
            Geometry::Incline { .. } => 0.0,
            Geometry::Couette { normal_stress, .. } | Geometry::Annular { normal_stress, .. } => {
                normal_stress
            }
        }
    }

    /// Shear stress `τ` on the top of the layer (Pa), if it is given: zero on
    /// a free surface, `None` for a Couette cell driven at a speed.
    pub fn top_shear_stress(&self) -> Option<f64> {
        match self.geometry {
            Geometry::Incline { .. } => Some(0.0),
            Geometry::Couette { drive, .. } | Geometry::Annular { drive, .. } => match drive {
                CouetteDrive::ShearStress(t) => Some(t),
                CouetteDrive::Speed(_) => None,
            },
        }
    }

    /// Speed of the top wall (m/s), for a Couette cell driven at a speed.
    pub fn top_speed(&self) -> Option<f64> {
        match self.geometry {
            Geometry::Couette {
                drive: CouetteDrive::Speed(u),
                ..
            }
            | Geometry::Annular {
                drive: CouetteDrive::Speed(u),
                ..
            } => Some(u),
            _ => None,
        }
    }

    /// `−σ_yy(y) = P + ρ g cos γ (h − y)` (Pa), the load the pressure closure carries.
    pub fn normal_load(&self, y: f64) -> f64 {
        let depth = (self.height() - y).max(0.0);
        self.top_normal_stress() + self.bulk_density * self.body_force().1 * depth
    }

    /// Steady shear stress `σ_xy(y) = τ + ρ g sin γ (h − y)` (Pa) for the top
    /// shear stress `τ`; in an annular cell `τ_i R_i²/r²`, Eq. (13.7).
    pub fn shear_stress(&self, y: f64, top_shear_stress: f64) -> f64 {
        if let Geometry::Annular { inner_radius, .. } = self.geometry {
            let r = inner_radius + (self.height() - y);
            return annular::shear_stress(inner_radius, r, top_shear_stress);
        }
        let depth = (self.height() - y).max(0.0);
        top_shear_stress + self.bulk_density * self.body_force().0 * depth
    }

    /// Steady stress ratio `σ_xy/(−σ_yy)` at `y`; on a free surface, where
    /// both vanish, its limit `tan γ`.
    pub fn stress_ratio(&self, y: f64, top_shear_stress: f64) -> f64 {
        let load = self.normal_load(y);
        if load > 0.0 {
            self.shear_stress(y, top_shear_stress) / load
        } else {
            match self.geometry {
                Geometry::Incline { slope, .. } => slope.tan(),
                Geometry::Couette { .. } | Geometry::Annular { .. } => 0.0,
            }
        }
    }

    /// Acceleration scale of the momentum balance (m/s²): `g sin γ` on an
    /// incline (the layer's acceleration at rest), `P/(ρ h)` in a Couette
    /// cell (the normal stress over the layer's mass per area).
    pub fn acceleration_scale(&self) -> f64 {
        match self.geometry {
            Geometry::Incline { .. } => self.body_force().0,
            Geometry::Couette { normal_stress, .. } | Geometry::Annular { normal_stress, .. } => {
                normal_stress / (self.bulk_density * self.height())
            }
        }
    }

    /// Velocity at the bed, `v(0) = ν_t σ_xy(0)` (m/s).
    pub fn bed_velocity(&self, bed_shear_stress: f64) -> f64 {
        self.slip * bed_shear_stress
    }

    /// The steady shear at every face for node orientations `a` and top
    /// shear stress `τ`; the first face where no steady state exists is
    /// reported with its height.
    pub fn steady_face_shear(
        &self,
        a: &[SymTensor],
        top_shear_stress: f64,
    ) -> Result<Vec<SteadyShear>, LocatedDiagnosis> {
        self.grid()
            .faces()
            .iter()
            .enumerate()
            .map(|(f, &y)| {
                let af = SymTensor((a[f].0 + a[f + 1].0) * 0.5);
                self.steady_shear_at(y, top_shear_stress, &af)
            })
            .collect()
    }

    /// Node pressures (Pa) of a steady state from the node orientations, by the
    /// same inversion (`p = 0` at a free surface).
    pub fn steady_node_pressure(
        &self,
        a: &[SymTensor],
        top_shear_stress: f64,
    ) -> Result<Vec<f64>, LocatedDiagnosis> {
        self.grid()
            .nodes()
            .iter()
            .zip(a)
            .map(|(&y, ai)| {
                self.steady_shear_at(y, top_shear_stress, ai)
                    .map(|s| s.pressure)
            })
            .collect()
    }

    fn steady_shear_at(
        &self,
        y: f64,
        top_shear_stress: f64,
        a: &SymTensor,
    ) -> Result<SteadyShear, LocatedDiagnosis> {
        self.rheology
            .steady_shear(
                self.stress_ratio(y, top_shear_stress),
                self.normal_load(y),
                a,
            )
            .map_err(|diagnosis| LocatedDiagnosis {
                height: y,
                diagnosis,
            })
    }

    /// Node velocities (m/s) from face shear rates `v'` (1/s), integrated from
    /// the bed velocity: `v_{i+1} = v_i + v'_{i+1/2} Δ_{i+1/2}`; on an annular
    /// grid `v = r ω` ([`annular::velocity_from_shear`]).
    pub fn velocity_from_shear(&self, bed_velocity: f64, shear: &[f64]) -> Vec<f64> {
        if let Some(c) = self.grid().cylinder() {
            return annular::velocity_from_shear(c, self.grid().widths(), bed_velocity, shear);
        }
        let mut v = Vec::with_capacity(shear.len() + 1);
        v.push(bed_velocity);
        for (s, w) in shear.iter().zip(self.grid().widths()) {
            let last = *v.last().expect("non-empty");
            v.push(last + s * w);
        }
        v
    }

    /// Face shear rates `v'` (1/s) of node velocities: `(v_{i+1} − v_i)/Δ_{i+1/2}`;
    /// on an annular grid `r (ω_{i+1} − ω_i)/Δ` ([`annular::shear_from_velocity`]).
    pub fn shear_from_velocity(&self, v: &[f64]) -> Vec<f64> {
        if let Some(c) = self.grid().cylinder() {
            return annular::shear_from_velocity(c, self.grid().widths(), v);
        }
        v.windows(2)
            .zip(self.grid().widths())
            .map(|(p, w)| (p[1] - p[0]) / w)
            .collect()
    }

    /// The steady velocity of the isotropic rheology (`η = 0`: the stress
    /// does not depend on `A`) for the top shear stress `τ` (m/s at the
    /// nodes): on an incline with the power law and `β = 1`, Bagnold's profile.
    pub fn isotropic_velocity(&self, top_shear_stress: f64) -> Result<Vec<f64>, LocatedDiagnosis> {
        let iso = self.clone().isotropic();
        let a = vec![SymTensor::isotropic(); self.grid().cells() + 1];
        let faces = iso.steady_face_shear(&a, top_shear_stress)?;
        let shear: Vec<f64> = faces
            .iter()
            .map(|f| std::f64::consts::SQRT_2 * f.rate)
            .collect();
        let bed = self.bed_velocity(self.shear_stress(0.0, top_shear_stress));
        Ok(self.velocity_from_shear(bed, &shear))
    }
}
