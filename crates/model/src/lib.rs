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
//!
//! A vertical chute (docs/model.md Sec. 12) is the same layer turned upright:
//! `y` across the width `W = h`, `x` down along the walls, the whole of
//! gravity along the flow (`γ = π/2`: `σ_xy = τ + ρ g (W − y)`) and none
//! across it (`−σ_yy = P`, the walls' normal stress), the wall at `y = W`
//! at rest. Its `τ` is an unknown fixed by that wall's slip condition;
//! where `|σ_xy| ≤ μ_s (−σ_yy)` the grains form a plug, a [`StaticZone`].

pub mod accuracy;
pub mod admissibility;
pub mod annular;
pub mod measures;
pub mod schedule;
pub mod static_zone;

pub use static_zone::StaticZone;

pub use schedule::{Drive, DriveTarget};

use orientation::{Grid, OrientationBalance, SymTensor};
use rheology::{Anisotropy, FrictionLaw, ShearDiagnosis, ShearRheology, SteadyShear};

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
    /// Grains falling between two vertical walls at rest a width `W = h`
    /// apart (docs/model.md Sec. 12): gravity along the walls (`+x`, down),
    /// the normal stress `P` on both walls.
    Chute {
        /// Normal stress `P` on the walls (Pa), `> 0`.
        normal_stress: f64,
        /// Gravitational acceleration `g` (m/s²).
        gravity: f64,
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

/// How the top of the layer (`y = h`) holds the grains: what fixes the top
/// shear stress `τ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TopBoundary {
    /// A free surface: `τ = 0` (an incline).
    FreeSurface,
    /// A wall carrying a given shear stress `τ` (Pa).
    Stress(f64),
    /// A wall moving at a given speed `U` (m/s), the grains sticking to it.
    Speed(f64),
    /// A wall at rest with the slip law `v(h) = −ν_t σ_xy(h)` (a chute's
    /// second wall, docs/model.md Eq. (12.3)), `slip = ν_t` (m/(Pa·s)); no
    /// slip (`v(h) = 0`) when it is 0.
    WallAtRest {
        /// Tangential slip coefficient `ν_t` (m/(Pa·s)), the bed's.
        slip: f64,
    },
}

impl Geometry {
    /// Body force per unit mass along and across the layer, `(g sin γ, g cos γ)` (m/s²).
    pub fn body_force(&self) -> (f64, f64) {
        match *self {
            Geometry::Incline { slope, gravity } => (gravity * slope.sin(), gravity * slope.cos()),
            Geometry::Couette { .. } | Geometry::Annular { .. } => (0.0, 0.0),
            Geometry::Chute { gravity, .. } => (gravity, 0.0),
        }
    }

    /// Normal stress `P` on the top of the layer (Pa): zero on a free surface.
    pub fn top_normal_stress(&self) -> f64 {
        match *self {
            Geometry::Incline { .. } => 0.0,
            Geometry::Couette { normal_stress, .. }
            | Geometry::Chute { normal_stress, .. }
            | Geometry::Annular { normal_stress, .. } => normal_stress,
        }
    }

    /// Shear stress `τ` on the top of the layer (Pa), if it is given: zero on
    /// a free surface, `None` for a Couette cell driven at a speed and for a
    /// chute (its second wall is at rest: `τ` follows).
    pub fn top_shear_stress(&self) -> Option<f64> {
        match *self {
            Geometry::Incline { .. } => Some(0.0),
            Geometry::Couette { drive, .. } | Geometry::Annular { drive, .. } => match drive {
                CouetteDrive::ShearStress(t) => Some(t),
                CouetteDrive::Speed(_) => None,
            },
            Geometry::Chute { .. } => None,
        }
    }

    /// Speed of the top wall (m/s), for a Couette cell (or an annular
    /// cell's inner cylinder) driven at a speed.
    pub fn top_speed(&self) -> Option<f64> {
        match *self {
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
    /// The loads' change in time, if any (transient runs only; the steady
    /// solver refuses a layer with one).
    pub drive: Option<Drive>,
}

/// The steady shear of every face with the static zone it leaves
/// ([`Layer::steady_faces`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyFaces {
    /// The steady shear at each face (static faces: no rate).
    pub shear: Vec<SteadyShear>,
    /// The static faces and the yield positions.
    pub static_zone: StaticZone,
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
            drive: None,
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

    /// Whether the geometry's loads leave a static zone inside a flowing
    /// layer (a chute's plug, an annular cell's outer zone beyond its yield
    /// radius) rather than no steady flow at all: there the steady solvers
    /// follow docs/model.md Secs. 12.4 and 13.6 instead of diagnosing.
    pub fn admits_static_zone(&self) -> bool {
        matches!(
            self.geometry,
            Geometry::Chute { .. } | Geometry::Annular { .. }
        )
    }

    /// An annular cell's yield radius `r_c` (m) of a steady state's static
    /// zone (docs/model.md Eq. (13.9)): the radius of the static zone's
    /// edge nearest the inner cylinder, `R_o − y_c`; `None` in another
    /// geometry or when the whole gap flows.
    pub fn yield_radius(&self, zone: &StaticZone) -> Option<f64> {
        let c = self.grid().cylinder()?;
        annular::yield_radius_of(zone, c.outer_radius())
    }

    /// How the top of the layer holds the grains.
    pub fn top_boundary(&self) -> TopBoundary {
        match self.geometry {
            Geometry::Incline { .. } => TopBoundary::FreeSurface,
            Geometry::Couette { drive, .. } | Geometry::Annular { drive, .. } => match drive {
                CouetteDrive::ShearStress(t) => TopBoundary::Stress(t),
                CouetteDrive::Speed(u) => TopBoundary::Speed(u),
            },
            Geometry::Chute { .. } => TopBoundary::WallAtRest { slip: self.slip },
        }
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
        self.geometry.body_force()
    }

    /// Normal stress `P` on the top of the layer (Pa): zero on a free surface.
    pub fn top_normal_stress(&self) -> f64 {
        self.geometry.top_normal_stress()
    }

    /// Shear stress `τ` on the top of the layer (Pa), if it is given: zero on
    /// a free surface, `None` for a Couette cell driven at a speed and a
    /// chute (where a wall condition fixes it).
    pub fn top_shear_stress(&self) -> Option<f64> {
        self.geometry.top_shear_stress()
    }

    /// A chute's top shear stress when its two walls are alike,
    /// `τ = −ρ g W/2` (Pa), Eq. (12.4): the stress `σ_xy = ρ g (W/2 − y)` is
    /// then odd about the centre. `None` for the other geometries.
    pub fn symmetric_top_shear_stress(&self) -> Option<f64> {
        match self.geometry {
            Geometry::Chute { gravity, .. } => {
                Some(-0.5 * self.bulk_density * gravity * self.height())
            }
            _ => None,
        }
    }

    /// Speed of the top wall (m/s), for a Couette cell driven at a speed.
    pub fn top_speed(&self) -> Option<f64> {
        self.geometry.top_speed()
    }

    /// `−σ_yy(y) = P + ρ g cos γ (h − y)` (Pa), the load the pressure closure carries.
    pub fn normal_load(&self, y: f64) -> f64 {
        self.normal_load_under(&self.geometry, y)
    }

    /// [`Layer::normal_load`] under the loads of `geometry` (a drive's loads
    /// at some time, [`Layer::geometry_at`]).
    pub fn normal_load_under(&self, geometry: &Geometry, y: f64) -> f64 {
        let depth = (self.height() - y).max(0.0);
        geometry.top_normal_stress() + self.bulk_density * geometry.body_force().1 * depth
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
                Geometry::Couette { .. } | Geometry::Chute { .. } | Geometry::Annular { .. } => 0.0,
            }
        }
    }

    /// Acceleration scale of the momentum balance (m/s²): `g sin γ` on an
    /// incline (the layer's acceleration at rest), `P/(ρ h)` in a Couette
    /// cell (the normal stress over the layer's mass per area), `g` in a
    /// chute.
    pub fn acceleration_scale(&self) -> f64 {
        self.acceleration_scale_under(&self.geometry)
    }

    /// [`Layer::acceleration_scale`] under the loads of `geometry`.
    pub fn acceleration_scale_under(&self, geometry: &Geometry) -> f64 {
        match *geometry {
            Geometry::Incline { .. } | Geometry::Chute { .. } => geometry.body_force().0,
            Geometry::Couette { normal_stress, .. } | Geometry::Annular { normal_stress, .. } => {
                normal_stress / (self.bulk_density * self.height())
            }
        }
    }

    /// The same layer with its loads changing in time (docs/model.md
    /// Sec. 6.1); `geometry` then holds the loads the drive scales.
    pub fn with_drive(mut self, drive: Drive) -> Self {
        self.drive = Some(drive);
        self
    }

    /// The loads at time `t` (s): [`Layer::geometry`] changed by the
    /// drive, if there is one.
    pub fn geometry_at(&self, t: f64) -> Geometry {
        match &self.drive {
            Some(d) => d.geometry_at(&self.geometry, t),
            None => self.geometry,
        }
    }

    /// The same layer with the loads it has at time `t`, fixed (no drive):
    /// what a steady check at `t` sees.
    pub fn at_time(&self, t: f64) -> Self {
        let mut layer = self.clone();
        layer.geometry = self.geometry_at(t);
        layer.drive = None;
        layer
    }

    /// Velocity at the bed, `v(0) = ν_t σ_xy(0)` (m/s).
    pub fn bed_velocity(&self, bed_shear_stress: f64) -> f64 {
        self.slip * bed_shear_stress
    }

    /// The steady shear at every face for node orientations `a` and top
    /// shear stress `τ`; the first face where no steady state exists is
    /// reported with its height. In a geometry that admits a static zone
    /// ([`Layer::admits_static_zone`]) a static face is no failure: it has
    /// no shear ([`Layer::steady_faces`]).
    pub fn steady_face_shear(
        &self,
        a: &[SymTensor],
        top_shear_stress: f64,
    ) -> Result<Vec<SteadyShear>, LocatedDiagnosis> {
        self.steady_faces(a, top_shear_stress).map(|f| f.shear)
    }

    /// The steady shear at every face and the static zone (docs/model.md
    /// Sec. 12.4). Where the geometry admits one, a face whose demanded
    /// friction is at or below `μ_s` is static: zero rate and zero
    /// gradients, the pressure the normal load (the stress is indeterminate
    /// in a rigid zone; this is its value at `η = 0`), inertia number 0. A
    /// layer that is static everywhere has no flow to solve: the diagnosis
    /// at the face nearest to yielding (`y = 0` when that is the first
    /// face). Elsewhere a static face is the diagnosis it always was.
    pub fn steady_faces(
        &self,
        a: &[SymTensor],
        top_shear_stress: f64,
    ) -> Result<SteadyFaces, LocatedDiagnosis> {
        let faces = self.grid().faces();
        let mut shear = Vec::with_capacity(faces.len());
        let mut excess = Vec::with_capacity(faces.len());
        let mu_s = self.rheology.friction.static_friction();
        for (f, &y) in faces.iter().enumerate() {
            let af = SymTensor((a[f].0 + a[f + 1].0) * 0.5);
            match self.steady_shear_at(y, top_shear_stress, &af) {
                Ok(s) => {
                    excess.push(s.friction - mu_s);
                    shear.push(s);
                }
                Err(LocatedDiagnosis {
                    diagnosis: ShearDiagnosis::Static { friction, .. },
                    ..
                }) if self.admits_static_zone() => {
                    excess.push(friction - mu_s);
                    shear.push(self.static_shear(y, top_shear_stress, friction));
                }
                Err(d) => return Err(d),
            }
        }
        let static_zone = if self.admits_static_zone() {
            StaticZone::from_excess_friction(self.grid(), &excess)
        } else {
            StaticZone::none(faces.len())
        };
        if static_zone.is_everywhere() {
            // Reported where the grains are nearest to yielding.
            let (f, most) =
                excess
                    .iter()
                    .copied()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |m, (f, e)| if e > m.1 { (f, e) } else { m },
                    );
            return Err(LocatedDiagnosis {
                height: if f == 0 { 0.0 } else { faces[f] },
                diagnosis: ShearDiagnosis::Static {
                    friction: most + mu_s,
                    static_friction: mu_s,
                },
            });
        }
        Ok(SteadyFaces { shear, static_zone })
    }

    /// The face values of a static face at `y` (docs/model.md Sec. 12.4).
    fn static_shear(&self, y: f64, top_shear_stress: f64, friction: f64) -> SteadyShear {
        SteadyShear {
            friction,
            inertia_number: 0.0,
            pressure: self.normal_load(y),
            rate: 0.0,
            rate_gradient: orientation::Sym6::zeros(),
            pressure_gradient: orientation::Sym6::zeros(),
            direction: if self.shear_stress(y, top_shear_stress) < 0.0 {
                -1.0
            } else {
                1.0
            },
        }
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
            .map(
                |(&y, ai)| match self.steady_shear_at(y, top_shear_stress, ai) {
                    Ok(s) => Ok(s.pressure),
                    // A node in a static zone: the static face's pressure.
                    Err(LocatedDiagnosis {
                        diagnosis: ShearDiagnosis::Static { .. },
                        ..
                    }) if self.admits_static_zone() => Ok(self.normal_load(y)),
                    Err(d) => Err(d),
                },
            )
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
        let shear: Vec<f64> = faces.iter().map(SteadyShear::shear_rate).collect();
        let bed = self.bed_velocity(self.shear_stress(0.0, top_shear_stress));
        Ok(self.velocity_from_shear(bed, &shear))
    }
}
