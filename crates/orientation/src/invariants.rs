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
    if a.is_in_plane() {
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
    let block = InPlane::of(a);
    let theta = block
        .doubled_angle
        .map_or(f64::NAN, |(x, y)| theta_of_doubled_angle(x, y));
    let ev = block.eigenvalues;
    Invariants {
        eigenvalues: ev,
        theta,
        nematic_order: ev[2],
        ordering: ordering(&ev),
    }
}

/// The eigen-data of [`in_plane_invariants`] short of `θ` itself: one
/// computation for the invariants, [`eigenvalues`] and [`theta_key`].
struct InPlane {
    /// Sorted ascending.
    eigenvalues: [f64; 3],
    /// `(A_xx − A_yy, 2 A_xy)`, at twice the angle of the in-plane principal
    /// direction, where `θ` is defined.
    doubled_angle: Option<(f64, f64)>,
}

impl InPlane {
    #[inline]
    fn of(a: &SymTensor) -> InPlane {
        let c = &a.0;
        let (xx, yy, zz, xy) = (c[0], c[1], c[2], c[3]);
        let m = 0.5 * (xx + yy);
        let half_difference = 0.5 * (xx - yy);
        let r = (half_difference * half_difference + xy * xy).sqrt();
        let (low, high) = (m - r, m + r);
        // Sorted as `sort_by(f64::total_cmp)` sorts them: where neither is
        // NaN, `low ≤ high` (also in `total_cmp`, since `r ≥ +0`), and at
        // most two comparisons do instead of a general sort.
        let ev = if low.is_nan() || high.is_nan() {
            let mut ev = [low, high, zz];
            ev.sort_by(f64::total_cmp);
            ev
        } else if zz.total_cmp(&high).is_ge() {
            [low, high, zz]
        } else if zz.total_cmp(&low).is_ge() {
            [low, zz, high]
        } else {
            [zz, low, high]
        };
        // The principal direction is the in-plane one at `high` unless `A_zz`
        // is the largest eigenvalue (then it lies along k: θ is undefined).
        let defined = !(ev[2] - ev[1] < EIGENVALUE_GAP_TOL || zz > high);
        InPlane {
            eigenvalues: ev,
            doubled_angle: defined.then_some((xx - yy, 2.0 * xy)),
        }
    }
}

/// `θ` of the in-plane principal direction at half the angle of `(x, y)`:
/// `φ = atan2(y, x)/2`, the angle `atan(e_y/e_x)` of `(cos φ, sin φ)`, with
/// `−π/2` taken as `π/2`.
fn theta_of_doubled_angle(x: f64, y: f64) -> f64 {
    let phi = 0.5 * y.atan2(x);
    if phi <= -std::f64::consts::FRAC_PI_2 {
        std::f64::consts::FRAC_PI_2
    } else {
        phi
    }
}

/// Whether the in-plane components of `A` are finite and at most 1e150 in
/// magnitude: where [`theta_key`] orders tensors as `θ` does (the squares
/// and sums of its closed form cannot overflow).
pub fn is_tame(a: &SymTensor) -> bool {
    a.0.as_slice()[..4].iter().all(|c| c.abs() <= 1e150)
}

/// The eigenvalues of `A`, sorted ascending: those of [`invariants`],
/// without `θ`.
pub fn eigenvalues(a: &SymTensor) -> [f64; 3] {
    if a.is_in_plane() {
        InPlane::of(a).eigenvalues
    } else {
        general_invariants(a).eigenvalues
    }
}

/// A number that orders tensors without out-of-plane parts as their `θ`
/// ([`in_plane_invariants`]) orders them, to within rounding: a
/// pseudo-angle of the doubled-angle vector `(x, y) = (A_xx − A_yy,
/// 2 A_xy)`, in `[−2, 2]`, without a trigonometric function. It is
/// `y/(x + y)` for `x ≥ 0 < y`, `1 + x/(x − y)` for `x < 0 < y`, the
/// negative of its mirror image for `y < 0`, 0 on the positive `x` axis and
/// 2 on the negative one (where `θ = 90°`). Its slope in the angle of
/// `(x, y)` lies in `[1/2, 1]`, so two keys differ by at most the angles'
/// difference plus rounding. Next to the negative `x` axis, where `θ`
/// rounds to `−90°` and is taken as `90°`, the key follows `θ` (2 there).
/// NaN where `θ` is undefined or `A` has out-of-plane parts. For
/// components that are not finite, or so large that `x` or `y` overflows,
/// the key does not follow `θ`: [`is_tame`] says where it does.
pub fn theta_key(a: &SymTensor) -> f64 {
    if !a.is_in_plane() {
        return f64::NAN;
    }
    key_of(InPlane::of(a).doubled_angle)
}

/// The nematic order `a_3` and the [`theta_key`] of a tensor without
/// out-of-plane parts, from one evaluation of its closed form: what the
/// measures of a profile need at every node. The out-of-plane components
/// are ignored.
pub fn nematic_order_and_theta_key(a: &SymTensor) -> (f64, f64) {
    let block = InPlane::of(a);
    (block.eigenvalues[2], key_of(block.doubled_angle))
}

/// [`theta_key`] of the doubled-angle vector, NaN without one.
#[inline]
fn key_of(doubled_angle: Option<(f64, f64)>) -> f64 {
    let Some((x, y)) = doubled_angle else {
        return f64::NAN;
    };
    if y == 0.0 {
        return if x < 0.0 { 2.0 } else { 0.0 };
    }
    let up = y.abs();
    if x < 0.0 && y < 0.0 && up < -x * 1e-12 && theta_of_doubled_angle(x, y) > 0.0 {
        return 2.0;
    }
    let key = if x >= 0.0 {
        up / (x + up)
    } else {
        1.0 + x / (x - up)
    };
    key.copysign(y)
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
