//! Problems for the steady tests, built directly from the paper's numbers
//! (MODEL.md Sec. 8).

use model::Incline;
use orientation::{GrainShape, Grid, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};

/// Grain diameter of the paper (m).
pub const D: f64 = 1.9e-3;
/// Layer height of the paper, 100 d (m).
pub const H: f64 = 100.0 * D;

/// Parameters of one case.
#[derive(Clone, Copy)]
pub struct Case {
    pub alpha_bar: f64,
    pub nu_bar: f64,
    pub cells: usize,
    pub bulk_density: f64,
    pub clustering: f64,
    pub eta: f64,
    pub slope_deg: f64,
}

impl Case {
    pub fn paper(alpha_bar: f64, nu_bar: f64, cells: usize) -> Self {
        Self {
            alpha_bar,
            nu_bar,
            cells,
            bulk_density: 0.1,
            clustering: 0.9,
            eta: -0.9,
            slope_deg: 30.0,
        }
    }

    pub fn build(&self) -> Incline {
        let rheology = ShearRheology {
            friction: Friction::Power(PowerLaw {
                mu_s: 0.1,
                mu_1: 100.0,
                beta: 1.0,
            }),
            anisotropy: Anisotropy {
                phi: 1.0,
                eta: self.eta,
            },
            diameter: D,
            solid_density: 2500.0,
        };
        Incline::new(
            Grid::clustered(H, self.cells, self.clustering).unwrap(),
            self.slope_deg.to_radians(),
            9.81,
            self.bulk_density,
            0.0,
            GrainShape {
                lambda: 0.8,
                psi: 0.25,
            },
            rheology,
            self.alpha_bar * H * H,
            WallCondition::jump_condition(self.nu_bar * H, SymTensor::flat_bed()),
        )
    }
}
