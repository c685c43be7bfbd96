//! The incline problem (Sec. 4 of the paper, MODEL.md Secs. 1–6): physical
//! parameters in SI units, the grid, and the discrete relations that the
//! steady solver and the transient driver share, so their end states can
//! differ only by the solver.
//!
//! Layout on the grid: orientation `A` and velocity `v` at nodes; shear rates,
//! stresses and orientational fluxes at faces. At steady state the discrete
//! momentum balance in flux form gives the face shear stress
//! `σ_xy = ρ g sin γ (h − y_f)` exactly, so the face rate follows from the
//! steady inversion with the face orientation `A_f = (A_i + A_{i+1})/2`.

use orientation::{GrainShape, Grid, OrientationBalance, SymTensor, WallCondition};
use rheology::{ShearDiagnosis, ShearRheology, SteadyShear};

/// Gravitational acceleration used when a scenario does not set one (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The incline problem, fully resolved to SI units.
#[derive(Clone, Debug)]
pub struct Incline {
    /// Slope angle `γ` (rad), `0 < γ < π/2`.
    pub slope: f64,
    /// Gravitational acceleration `g` (m/s²).
    pub gravity: f64,
    /// Bulk density `ρ` (kg/m³).
    pub bulk_density: f64,
    /// Tangential slip coefficient `ν_t` (m/(Pa·s)): `v(0) = ν_t σ_xy(0)`, Eq. (4.5).
    pub slip: f64,
    /// Rheology in simple shear.
    pub rheology: ShearRheology,
    /// The orientation balance on the grid (grid, shape, `α`, wall conditions).
    pub orientation: OrientationBalance,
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

impl Incline {
    /// Assemble the problem. The free surface has zero orientational flux, Eq. (4.6).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        grid: Grid,
        slope: f64,
        gravity: f64,
        bulk_density: f64,
        slip: f64,
        shape: GrainShape,
        rheology: ShearRheology,
        alpha: f64,
        bed: WallCondition,
    ) -> Self {
        Self {
            slope,
            gravity,
            bulk_density,
            slip,
            rheology,
            orientation: OrientationBalance {
                grid,
                shape,
                alpha,
                bed,
                top: WallCondition::ZeroFlux,
            },
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.orientation.grid
    }

    /// Layer height `h` (m).
    pub fn height(&self) -> f64 {
        self.grid().height()
    }

    /// Overburden `ρ g cos γ (h − y)` (Pa) = `−σ_yy(y)`, Sec. 5.
    pub fn normal_load(&self, y: f64) -> f64 {
        self.bulk_density * self.gravity * self.slope.cos() * (self.height() - y).max(0.0)
    }

    /// Steady shear stress `σ_xy(y) = ρ g sin γ (h − y)` (Pa), Sec. 5.
    pub fn steady_shear_stress(&self, y: f64) -> f64 {
        self.bulk_density * self.gravity * self.slope.sin() * (self.height() - y).max(0.0)
    }

    /// Velocity at the bed, `v(0) = ν_t σ_xy(0)` (m/s).
    pub fn bed_velocity(&self, bed_shear_stress: f64) -> f64 {
        self.slip * bed_shear_stress
    }

    /// The steady shear at every face for node orientations `a`; the first
    /// face where no steady state exists is reported with its height.
    pub fn steady_face_shear(&self, a: &[SymTensor]) -> Result<Vec<SteadyShear>, LocatedDiagnosis> {
        let tan = self.slope.tan();
        self.grid()
            .faces()
            .iter()
            .enumerate()
            .map(|(f, &y)| {
                let af = SymTensor((a[f].0 + a[f + 1].0) * 0.5);
                self.rheology
                    .steady_shear(tan, self.normal_load(y), &af)
                    .map_err(|diagnosis| LocatedDiagnosis {
                        height: y,
                        diagnosis,
                    })
            })
            .collect()
    }

    /// Node pressures (Pa) of a steady state from the node orientations, by the
    /// same inversion (`p = 0` at the free surface).
    pub fn steady_node_pressure(&self, a: &[SymTensor]) -> Result<Vec<f64>, LocatedDiagnosis> {
        let tan = self.slope.tan();
        self.grid()
            .nodes()
            .iter()
            .zip(a)
            .map(|(&y, ai)| {
                self.rheology
                    .steady_shear(tan, self.normal_load(y), ai)
                    .map(|s| s.pressure)
                    .map_err(|diagnosis| LocatedDiagnosis {
                        height: y,
                        diagnosis,
                    })
            })
            .collect()
    }

    /// Node velocities (m/s) from face shear rates `v'` (1/s), integrated from
    /// the bed velocity: `v_{i+1} = v_i + v'_{i+1/2} Δ_{i+1/2}`.
    pub fn velocity_from_shear(&self, bed_velocity: f64, shear: &[f64]) -> Vec<f64> {
        let mut v = Vec::with_capacity(shear.len() + 1);
        v.push(bed_velocity);
        for (s, w) in shear.iter().zip(self.grid().widths()) {
            let last = *v.last().expect("non-empty");
            v.push(last + s * w);
        }
        v
    }
}
