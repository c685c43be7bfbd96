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
///
/// A tensor without out-of-plane parts (`A_xz = A_yz = 0`, every tensor of
/// the layer's shear) takes the closed form of [`in_plane_invariants`];
/// any other the general symmetric eigensolver, [`general_invariants`].
pub fn invariants(a: &SymTensor) -> Invariants {
    let c = &a.0;
    if c[4] == 0.0 && c[5] == 0.0 {
        in_plane_invariants(a)
    } else {
        general_invariants(a)
    }
}

/// [`invariants`] of a tensor with `A_xz = A_yz = 0`, in closed form: the
/// eigenvalues `m ± r` of the in-plane block, with `m = (A_xx + A_yy)/2`
/// and `r = √(((A_xx − A_yy)/2)² + A_xy²)`, and `A_zz` along `k`; the
/// in-plane principal direction at `φ = atan2(2 A_xy, A_xx − A_yy)/2`.
/// (The components are of order one: `hypot`'s guard against overflow
/// would buy nothing here, at several times the cost of a square root.)
/// The out-of-plane components are ignored.
pub fn in_plane_invariants(a: &SymTensor) -> Invariants {
    let c = &a.0;
    let (xx, yy, zz, xy) = (c[0], c[1], c[2], c[3]);
    let m = 0.5 * (xx + yy);
    let half_difference = 0.5 * (xx - yy);
    let r = (half_difference * half_difference + xy * xy).sqrt();
    let high = m + r;
    let mut ev = [m - r, high, zz];
    ev.sort_by(f64::total_cmp);
    // The principal direction is the in-plane one at `high` unless `A_zz`
    // is the largest eigenvalue (then it lies along k: θ is undefined).
    let theta = if ev[2] - ev[1] < EIGENVALUE_GAP_TOL || zz > high {
        f64::NAN
    } else {
        let phi = 0.5 * (2.0 * xy).atan2(xx - yy);
        // atan(e_y/e_x) of (cos φ, sin φ): φ itself, with −π/2 taken as π/2.
        if phi <= -std::f64::consts::FRAC_PI_2 {
            std::f64::consts::FRAC_PI_2
        } else {
            phi
        }
    };
    Invariants {
        eigenvalues: ev,
        theta,
        nematic_order: ev[2],
        ordering: ordering(&ev),
    }
}

/// [`invariants`] of any symmetric tensor, by nalgebra's symmetric
/// eigensolver (an iterative method).
pub fn general_invariants(a: &SymTensor) -> Invariants {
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
