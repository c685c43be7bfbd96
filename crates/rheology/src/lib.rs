//! Anisotropic μ(I) rheology of axisymmetric grains, Sec. 3 of the paper:
//! friction laws behind one trait, the stress of Eq. (3.2) for any rate of
//! deformation and orientation, and, for the simple shear of the incline, the
//! steady inversion `μ(tan γ, A)` and the pressure closure (docs/model.md Sec. 5).
//!
//! Pointwise physics only: no grids, no files.

pub mod friction;
pub mod shear;
pub mod stress;

pub use friction::{Friction, FrictionLaw, JopLaw, PowerLaw};
pub use shear::{PressureClosure, RunawayReason, ShearDiagnosis, ShearRheology, SteadyShear};
pub use stress::{inertia_number, rate_magnitude, stress, Anisotropy};
