//! The production term of the orientation law, Eqs. (2.2)/(2.6), and the grain
//! shape functions, Eq. (2.3).

use crate::tensor::{skew_part, sym_part, Jac6, Sym6, SymTensor, NCOMP};
use nalgebra::Matrix3;

/// Shape parameters of the orientation law: the alignment coefficient `λ` and
/// the randomisation coefficient `ψ` of Eq. (2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrainShape {
    /// Alignment coefficient `λ` (dimensionless, `−1 < λ < 1`; negative for discs).
    pub lambda: f64,
    /// Randomisation coefficient `ψ` (dimensionless, `≥ 0`).
    pub psi: f64,
}

/// Shape factor `r_g = (l − d)/(l + d)` from length `l` and diameter `d`, Sec. 2.
pub fn shape_factor(length: f64, diameter: f64) -> f64 {
    (length - diameter) / (length + diameter)
}

impl GrainShape {
    /// `λ(r_g) = (2/π) atan(5.5 r_g)`, `ψ(r_g) = 0.85 exp(−4 r_g²)`, Eq. (2.3a,b).
    pub fn from_shape_factor(r_g: f64) -> Self {
        Self {
            lambda: 2.0 / std::f64::consts::PI * (5.5 * r_g).atan(),
            psi: 0.85 * (-4.0 * r_g * r_g).exp(),
        }
    }
}

/// Magnitude of the deviatoric rate of deformation, `D' = sqrt(D':D')` (Sec. 2).
pub fn deviatoric_magnitude(d: &Matrix3<f64>) -> f64 {
    let dev = d - Matrix3::identity() * (d.trace() / 3.0);
    dev.component_mul(&dev).sum().sqrt()
}

/// The production term of Eq. (2.6) for a general velocity gradient `L = grad v`:
///
/// `P = WA − AW + λ[AD + DA − 2(A:D)A] − ψ D'(A − I/3)`,
/// with `D = sym L`, `W = skew L`, `D' = |dev D|`.
///
/// Its trace is `(tr A − 1)(−2λ A:D − ψ D')`, zero for every admissible `A`.
/// It is the sum of [`flow_production`] and [`randomisation`].
pub fn production(a: &SymTensor, l: &Matrix3<f64>, shape: &GrainShape) -> SymTensor {
    let dp = deviatoric_magnitude(&sym_part(l));
    SymTensor(flow_production(a, l, shape.lambda).0 + randomisation(a, dp, shape.psi).0)
}

/// Derivative of [`production`] with respect to the six components of `A`:
/// column `k` is `∂P/∂A_k`, with the symmetric basis of [`SymTensor::basis`].
pub fn production_jacobian(a: &SymTensor, l: &Matrix3<f64>, shape: &GrainShape) -> Jac6 {
    let dp = deviatoric_magnitude(&sym_part(l));
    flow_production_jacobian(a, l, shape.lambda) + randomisation_jacobian(dp, shape.psi)
}

/// The part of Eq. (2.2) driven by the velocity gradient, linear in `L`:
/// `WA − AW + λ[AD + DA − 2(A:D)A]` (rotation by the vorticity and alignment
/// by the rate of deformation).
pub fn flow_production(a: &SymTensor, l: &Matrix3<f64>, lambda: f64) -> SymTensor {
    SymTensor(FlowProduction::new(l, lambda).apply(a))
}

/// Derivative of [`flow_production`] with respect to the six components of `A`.
pub fn flow_production_jacobian(a: &SymTensor, l: &Matrix3<f64>, lambda: f64) -> Jac6 {
    FlowProduction::new(l, lambda).jacobian(a)
}

/// [`flow_production`] for a fixed velocity gradient, split into the part
/// linear in `A`, `M A = WA − AW + λ(AD + DA)`, built once, and the
/// alignment closure `−2λ (A:D) A`; grid code evaluates it at every node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowProduction {
    linear: Jac6,
    /// `d·a = A:D` over the six stored components.
    contraction: Sym6,
    lambda: f64,
}

impl FlowProduction {
    /// The operator for velocity gradient `L` and alignment coefficient `λ`.
    pub fn new(l: &Matrix3<f64>, lambda: f64) -> Self {
        let d = sym_part(l);
        let w = skew_part(l);
        let dsym = SymTensor::from_matrix(&d);
        let mut linear = Jac6::zeros();
        let mut contraction = Sym6::zeros();
        for k in 0..NCOMP {
            let e = SymTensor::basis(k);
            let em = e.to_matrix();
            let mk = w * em - em * w + (em * d + d * em) * lambda;
            linear.set_column(k, &SymTensor::from_matrix(&mk).0);
            contraction[k] = e.contract(&dsym);
        }
        Self {
            linear,
            contraction,
            lambda,
        }
    }

    /// `WA − AW + λ[AD + DA − 2(A:D)A]`.
    #[inline]
    pub fn apply(&self, a: &SymTensor) -> Sym6 {
        let a_d = self.contraction.dot(&a.0);
        self.linear * a.0 - a.0 * (2.0 * self.lambda * a_d)
    }

    /// Derivative of [`FlowProduction::apply`]: `M − 2λ[A dᵀ + (A:D) I]`.
    pub fn jacobian(&self, a: &SymTensor) -> Jac6 {
        let a_d = self.contraction.dot(&a.0);
        self.linear
            - (a.0 * self.contraction.transpose() + Jac6::identity() * a_d) * (2.0 * self.lambda)
    }
}

/// The collisional randomisation of Eq. (2.2), `−ψ D'(A − I/3)`, which drives
/// `A` toward isotropy at a rate proportional to `D'`.
pub fn randomisation(a: &SymTensor, d_prime: f64, psi: f64) -> SymTensor {
    SymTensor((a.0 - SymTensor::isotropic().0) * (-psi * d_prime))
}

/// Derivative of [`randomisation`] with respect to the six components of `A`.
pub fn randomisation_jacobian(d_prime: f64, psi: f64) -> Jac6 {
    Jac6::identity() * (-psi * d_prime)
}

/// [`flow_production`] of the incline's simple shear at unit rate,
/// `L = i⊗j` ([`unit_simple_shear`]), component by component (docs/model.md
/// Sec. 2 with `v' = 1`): with `A:D = A_xy`,
///
/// `P_xx = (1 + λ) A_xy`, `P_yy = −(1 − λ) A_xy`, `P_zz = 0`,
/// `P_xy = [(1 + λ) A_yy − (1 − λ) A_xx]/2`, `P_xz = (1 + λ) A_yz/2`,
/// `P_yz = −(1 − λ) A_xz/2`, each minus `2λ A_xy A_ij`.
///
/// The grid code evaluates it at every node; the general operator
/// [`FlowProduction`] would spend a dense 6×6 product on its six non-zeros.
#[inline]
pub fn simple_shear_production(a: &SymTensor, lambda: f64) -> Sym6 {
    let [xx, yy, _, xy, xz, yz] = [a.0[0], a.0[1], a.0[2], a.0[3], a.0[4], a.0[5]];
    let (plus, minus) = (1.0 + lambda, 1.0 - lambda);
    let linear = Sym6::new(
        plus * xy,
        -minus * xy,
        0.0,
        0.5 * (plus * yy - minus * xx),
        0.5 * plus * yz,
        -0.5 * minus * xz,
    );
    linear - a.0 * (2.0 * lambda * xy)
}

/// Velocity gradient of the incline's simple shear at unit rate, `L = i⊗j`
/// (`v = v(y) i`, Sec. 4), so that `L = v' i⊗j` in general.
pub fn unit_simple_shear() -> Matrix3<f64> {
    let mut l = Matrix3::zeros();
    l[(0, 1)] = 1.0;
    l
}

/// The fixed point of the homogeneous model (Nadler et al. 2018), `P(A, L) = 0`
/// with `tr A = 1`, for a constant velocity gradient `L`: the equilibrium of
/// Eq. (2.2) without diffusion. Newton from `I/3` with step halving; `None` if
/// it does not converge (e.g. for a purely rotational `L`).
pub fn homogeneous_equilibrium(l: &Matrix3<f64>, shape: &GrainShape) -> Option<SymTensor> {
    let mut a = SymTensor::isotropic();
    let scale = deviatoric_magnitude(&sym_part(l)).max(f64::MIN_POSITIVE);
    let norm = |p: &SymTensor| p.0.amax() / scale;
    for _ in 0..100 {
        let p = production(&a, l, shape);
        if norm(&p) < 1e-15 {
            return Some(a);
        }
        let jac = production_jacobian(&a, l, shape);
        let step = jac.lu().solve(&(-p.0))?;
        let mut t = 1.0;
        loop {
            let trial = SymTensor(a.0 + step * t);
            if norm(&production(&trial, l, shape)) < norm(&p) || t < 1e-6 {
                a = trial;
                break;
            }
            t *= 0.5;
        }
        if step.amax() * t < 1e-15 {
            return Some(a);
        }
    }
    None
}
