//! Eigen-data of the orientation tensor for output: Eqs. (4.8)–(4.9).
//!
//! The solver never evolves eigenvectors; these are computed from the tensor
//! components only when results are reported, and are NaN where undefined.

use crate::tensor::SymTensor;
use nalgebra::SymmetricEigen;

/// Two eigenvalues closer than this are treated as coincident (their
/// eigenvectors are then not determined, so neither is `θ`).
pub const EIGENVALUE_GAP_TOL: f64 = 1e-9;

/// If the in-plane (`xy`) part of the principal direction is shorter than this,
/// the direction points across the slope (`a_3 ∥ k`) and `θ` is undefined.
pub const IN_PLANE_TOL: f64 = 1e-9;

/// Eigen-data of an orientation tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Invariants {
    /// Eigenvalues sorted ascending, `a_1 ≤ a_2 ≤ a_3` (dimensionless).
    pub eigenvalues: [f64; 3],
    /// Preferred angle `θ` of the principal direction to the incline, Eq. (4.8),
    /// in radians, in `(−π/2, π/2]`; NaN where undefined.
    pub theta: f64,
    /// Nematic order: the largest eigenvalue `a_3` (dimensionless).
    pub nematic_order: f64,
    /// Ordering `ζ`, Eq. (4.9) (dimensionless, `0` isotropic, `1` fully aligned).
    pub ordering: f64,
}

impl Invariants {
    /// NaN everywhere: the invariants of a scene without an orientation.
    pub fn undefined() -> Invariants {
        Invariants {
            eigenvalues: [f64::NAN; 3],
            theta: f64::NAN,
            nematic_order: f64::NAN,
            ordering: f64::NAN,
        }
    }
}

/// Eigen-decomposition of `A` and the derived measures of Sec. 4.
///
/// `θ = atan((a_3·j)/(a_3·i))` is NaN where the two largest eigenvalues
/// coincide (within [`EIGENVALUE_GAP_TOL`]) or where `a_3` lies along `k`
/// (within [`IN_PLANE_TOL`]).
pub fn invariants(a: &SymTensor) -> Invariants {
    let eig = SymmetricEigen::new(a.to_matrix());
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let ev = order.map(|i| eig.eigenvalues[i]);
    let principal = eig.eigenvectors.column(order[2]);
    let (ex, ey) = (principal[0], principal[1]);
    let theta = if ev[2] - ev[1] < EIGENVALUE_GAP_TOL || ex.hypot(ey) < IN_PLANE_TOL {
        f64::NAN
    } else if ex == 0.0 {
        std::f64::consts::FRAC_PI_2
    } else {
        // The ratio is invariant under a sign flip of the eigenvector.
        (ey / ex).atan()
    };
    Invariants {
        eigenvalues: ev,
        theta,
        nematic_order: ev[2],
        ordering: ordering(&ev),
    }
}

/// Ordering `ζ = sqrt(((a1−a2)² + (a1−a3)² + (a2−a3)²)/2)`, Eq. (4.9).
pub fn ordering(ev: &[f64; 3]) -> f64 {
    let [a1, a2, a3] = *ev;
    (((a1 - a2).powi(2) + (a1 - a3).powi(2) + (a2 - a3).powi(2)) / 2.0).sqrt()
}
