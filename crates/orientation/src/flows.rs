//! Homogeneous flows: a constant velocity gradient `L` acting on a uniform
//! orientation, the model of Nadler, Guillard & Einav (2018). Without
//! gradients of `A` the diffusion of Eq. (2.6) vanishes and the law is the
//! ordinary differential equation of Eq. (2.2), `dA/dt = P(A, L)`.
//!
//! Conventions as everywhere in rodflow: `L_ij = ∂v_i/∂x_j`, `D = sym L`,
//! `W = skew L`, `|M| = sqrt(M:M)`. The named flows stretch along `x`.

use crate::production::{deviatoric_magnitude, production, production_jacobian, GrainShape};
use crate::tensor::{skew_part, sym_part, Jac6, Sym6, SymTensor};
use nalgebra::Matrix3;

/// The standard homogeneous flows, each fixed by one rate (see
/// [`NamedFlow::velocity_gradient`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NamedFlow {
    /// Simple shear `v = γ̇ y i`, `L = γ̇ i⊗j`: the incline's flow at every
    /// height (docs/model.md Sec. 1, [`crate::unit_simple_shear`]).
    SimpleShear,
    /// Planar extension `v = ε̇ (x i − y j)`: stretching along `x`,
    /// compression along `y`, nothing across `z`.
    PlanarExtension,
    /// Uniaxial extension `v = ε̇ (x i − y j/2 − z k/2)`: stretching along
    /// `x`, axisymmetric compression across it.
    UniaxialExtension,
}

impl NamedFlow {
    /// The three named flows.
    pub const ALL: [NamedFlow; 3] = [
        NamedFlow::SimpleShear,
        NamedFlow::PlanarExtension,
        NamedFlow::UniaxialExtension,
    ];

    /// The velocity gradient `L` of the flow at `rate` (1/s); every one is
    /// traceless (incompressible), so `D' = |D|`.
    ///
    /// - [`NamedFlow::SimpleShear`]: `rate` is the shear rate `γ̇ = L_xy =
    ///   ∂v_x/∂y`; `L = γ̇ i⊗j`, `D = (γ̇/2)(i⊗j + j⊗i)`,
    ///   `W = (γ̇/2)(i⊗j − j⊗i)`, `|D| = |W| = |γ̇|/√2`.
    /// - [`NamedFlow::PlanarExtension`]: `rate` is the stretching rate
    ///   `ε̇ = ∂v_x/∂x`; `L = D = ε̇ diag(1, −1, 0)`, `W = 0`, `|D| = √2 |ε̇|`.
    /// - [`NamedFlow::UniaxialExtension`]: `rate` is the stretching rate
    ///   `ε̇ = ∂v_x/∂x`; `L = D = ε̇ diag(1, −1/2, −1/2)`, `W = 0`,
    ///   `|D| = sqrt(3/2) |ε̇|`.
    ///
    /// So at equal `|D|` the rates are `γ̇ = √2 |D|`, `ε̇ = |D|/√2` (planar)
    /// and `ε̇ = sqrt(2/3) |D|` (uniaxial). A negative rate reverses the flow
    /// (uniaxial compression is equibiaxial extension across `x`). A
    /// non-finite rate gives a non-finite `L`, which
    /// [`HomogeneousFlow::new`] refuses.
    pub fn velocity_gradient(self, rate: f64) -> Matrix3<f64> {
        match self {
            NamedFlow::SimpleShear => crate::production::unit_simple_shear() * rate,
            NamedFlow::PlanarExtension => Matrix3::from_diagonal(&[1.0, -1.0, 0.0].into()) * rate,
            NamedFlow::UniaxialExtension => {
                Matrix3::from_diagonal(&[1.0, -0.5, -0.5].into()) * rate
            }
        }
    }
}

/// The homogeneous scene: a constant velocity gradient and a grain shape,
/// the right-hand side of Eq. (2.2) `dA/dt = P(A, L)` with its Jacobian.
///
/// The fields are public; [`HomogeneousFlow::new`] (or
/// [`HomogeneousFlow::check`] for a value built by hand) refuses bad input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HomogeneousFlow {
    /// Velocity gradient `L_ij = ∂v_i/∂x_j` (1/s).
    pub gradient: Matrix3<f64>,
    /// Alignment and randomisation coefficients `λ`, `ψ` of Eq. (2.2).
    pub shape: GrainShape,
}

impl HomogeneousFlow {
    /// The flow of gradient `L` for grains of `shape`, checked by
    /// [`HomogeneousFlow::check`].
    pub fn new(gradient: Matrix3<f64>, shape: GrainShape) -> Result<Self, String> {
        let flow = Self { gradient, shape };
        flow.check()?;
        Ok(flow)
    }

    /// A named flow at `rate` (see [`NamedFlow::velocity_gradient`]).
    pub fn named(flow: NamedFlow, rate: f64, shape: GrainShape) -> Result<Self, String> {
        Self::new(flow.velocity_gradient(rate), shape)
    }

    /// Every entry of `L` finite and `L ≠ 0` (nothing evolves without a
    /// flow, and the steady test needs a rate); `λ` finite with
    /// `|λ| ≤ 1` (`λ = 1` is the limit of infinitely slender rods); `ψ`
    /// finite and `≥ 0`.
    pub fn check(&self) -> Result<(), String> {
        if let Some(v) = self.gradient.iter().find(|v| !v.is_finite()) {
            return Err(format!("the velocity gradient has a non-finite entry {v}"));
        }
        if self.gradient.iter().all(|&v| v == 0.0) {
            return Err("the velocity gradient is zero: there is no flow".into());
        }
        let GrainShape { lambda, psi } = self.shape;
        if !(lambda.is_finite() && lambda.abs() <= 1.0) {
            return Err(format!("λ must be finite with |λ| ≤ 1, got {lambda}"));
        }
        if !(psi.is_finite() && psi >= 0.0) {
            return Err(format!("ψ must be finite and ≥ 0, got {psi}"));
        }
        Ok(())
    }

    /// Rate of deformation `D = (L + Lᵀ)/2`.
    pub fn rate_of_deformation(&self) -> Matrix3<f64> {
        sym_part(&self.gradient)
    }

    /// Vorticity `W = (L − Lᵀ)/2`.
    pub fn vorticity(&self) -> Matrix3<f64> {
        skew_part(&self.gradient)
    }

    /// The right-hand side of Eq. (2.2), the production
    /// `P = WA − AW + λ[AD + DA − 2(A:D)A] − ψ D'(A − I/3)` (see
    /// [`production`]).
    pub fn rhs(&self, a: &SymTensor) -> Sym6 {
        production(a, &self.gradient, &self.shape).0
    }

    /// `∂P/∂A` of Eq. (2.2), column `k` the derivative with respect to
    /// storage component `k` (see [`production_jacobian`]).
    pub fn jacobian(&self, a: &SymTensor) -> Jac6 {
        production_jacobian(a, &self.gradient, &self.shape)
    }

    /// The rate scale `max(|D|, |W|)` (1/s), `> 0` for every `L ≠ 0`. For
    /// an incompressible flow `|D| = D'`, the rate of every term of
    /// Eq. (2.2) but the rotation, so in simple shear (`|D| = |W| = D'`) it
    /// is the scale `D'` the incline's transient driver uses; `|W|` keeps it
    /// positive for a pure rotation.
    pub fn relaxation_rate(&self) -> f64 {
        let magnitude = |m: Matrix3<f64>| m.component_mul(&m).sum().sqrt();
        magnitude(self.rate_of_deformation()).max(magnitude(self.vorticity()))
    }

    /// The largest component of `dA/dt = P(A, L)` divided by
    /// [`HomogeneousFlow::relaxation_rate`]: the change of `A` per unit of
    /// strain, the measure of the steady test.
    pub fn scaled_production(&self, a: &SymTensor) -> f64 {
        self.rhs(a).amax() / self.relaxation_rate()
    }

    /// Whether Eq. (2.2) has a term besides the rotation `WA − AW`: true iff
    /// `D' > 0` and `(λ, ψ) ≠ (0, 0)`. Otherwise (a pure rotation, possibly
    /// with an isotropic dilatation, or spheres without randomisation) `A`
    /// turns rigidly with `W`: every state lies on a closed orbit, none
    /// attracts, and a state such as `I/3` that does not move is not an
    /// equilibrium the flow relaxes to.
    pub fn relaxes(&self) -> bool {
        let d_prime = deviatoric_magnitude(&self.rate_of_deformation());
        d_prime > 0.0 && (self.shape.lambda != 0.0 || self.shape.psi != 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::production::unit_simple_shear;
    use crate::tensor::NCOMP;

    const PAPER: GrainShape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };

    /// Admissible test states: isotropic, the flat bed, a rank-one tensor
    /// and a general one (`M Mᵀ / tr(M Mᵀ)` of a fixed `M`).
    fn states() -> Vec<SymTensor> {
        let p = nalgebra::Vector3::new(0.6, 0.0, 0.8);
        let m = Matrix3::new(0.3, -0.7, 0.2, 0.5, 0.1, -0.4, 0.9, 0.6, 0.25);
        let g = m * m.transpose();
        vec![
            SymTensor::isotropic(),
            SymTensor::flat_bed(),
            SymTensor::from_matrix(&(p * p.transpose())),
            SymTensor::from_matrix(&(g / g.trace())),
        ]
    }

    /// Gradients: the named flows at a negative and a positive rate and a
    /// general (compressible, rotational) one.
    fn gradients() -> Vec<Matrix3<f64>> {
        let mut ls: Vec<_> = NamedFlow::ALL
            .iter()
            .flat_map(|f| [f.velocity_gradient(-0.7), f.velocity_gradient(2.5)])
            .collect();
        ls.push(Matrix3::new(0.4, -1.3, 0.2, 0.8, -0.1, 0.6, -0.5, 0.9, 0.3));
        ls
    }

    #[test]
    fn named_flows_have_the_documented_d_and_w() {
        let rate = 1.7;
        let d = |f: NamedFlow| sym_part(&f.velocity_gradient(rate));
        let w = |f: NamedFlow| skew_part(&f.velocity_gradient(rate));
        // Simple shear: D_xy = D_yx = W_xy = −W_yx = γ̇/2, nothing else.
        let mut d_shear = Matrix3::zeros();
        d_shear[(0, 1)] = rate / 2.0;
        d_shear[(1, 0)] = rate / 2.0;
        let mut w_shear = Matrix3::zeros();
        w_shear[(0, 1)] = rate / 2.0;
        w_shear[(1, 0)] = -rate / 2.0;
        assert_eq!(d(NamedFlow::SimpleShear), d_shear);
        assert_eq!(w(NamedFlow::SimpleShear), w_shear);
        assert_eq!(
            NamedFlow::SimpleShear.velocity_gradient(rate),
            unit_simple_shear() * rate
        );
        // Extensions: D = L diagonal, W = 0.
        let planar = Matrix3::from_diagonal(&[rate, -rate, 0.0].into());
        let uniaxial = Matrix3::from_diagonal(&[rate, -rate / 2.0, -rate / 2.0].into());
        assert_eq!(d(NamedFlow::PlanarExtension), planar);
        assert_eq!(d(NamedFlow::UniaxialExtension), uniaxial);
        for f in [NamedFlow::PlanarExtension, NamedFlow::UniaxialExtension] {
            assert_eq!(w(f), Matrix3::zeros());
        }
        // Incompressible, and the documented magnitudes |D| = D'.
        let expected = [
            rate / 2f64.sqrt(),
            2f64.sqrt() * rate,
            (1.5f64).sqrt() * rate,
        ];
        for (f, e) in NamedFlow::ALL.into_iter().zip(expected) {
            let l = f.velocity_gradient(rate);
            assert_eq!(l.trace(), 0.0, "{f:?}");
            let dm = d(f);
            let magnitude = dm.component_mul(&dm).sum().sqrt();
            assert!((magnitude - e).abs() < 1e-15, "{f:?}: |D| = {magnitude}");
            assert!((deviatoric_magnitude(&dm) - e).abs() < 1e-15, "{f:?}: D'");
        }
    }

    #[test]
    fn relaxation_rate_is_max_of_d_and_w() {
        let shear = HomogeneousFlow::named(NamedFlow::SimpleShear, -3.0, PAPER).unwrap();
        assert!((shear.relaxation_rate() - 3.0 / 2f64.sqrt()).abs() < 1e-15);
        let uni = HomogeneousFlow::named(NamedFlow::UniaxialExtension, 2.0, PAPER).unwrap();
        assert!((uni.relaxation_rate() - 2.0 * 1.5f64.sqrt()).abs() < 1e-15);
        // Pure rotation: D = 0, the scale is |W| = |ω|√2 for W_xy = −W_yx = ω.
        let rotation = Matrix3::new(0.0, 0.5, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
        let spin = HomogeneousFlow::new(rotation, PAPER).unwrap();
        assert!((spin.relaxation_rate() - 0.5 * 2f64.sqrt()).abs() < 1e-15);
        assert!(!spin.relaxes());
        assert!(shear.relaxes() && uni.relaxes());
        // Spheres without randomisation only rotate, even in shear.
        let inert = GrainShape {
            lambda: 0.0,
            psi: 0.0,
        };
        assert!(!HomogeneousFlow::named(NamedFlow::SimpleShear, 1.0, inert)
            .unwrap()
            .relaxes());
    }

    #[test]
    fn rhs_conserves_the_trace() {
        // tr P = (tr A − 1)(−2λ A:D − ψ D'), Eq. (2.2): zero for tr A = 1.
        for l in gradients() {
            let flow = HomogeneousFlow::new(l, PAPER).unwrap();
            for a in states() {
                let p = flow.rhs(&a);
                assert!((p[0] + p[1] + p[2]).abs() < 1e-14, "tr P = {p:?}");
            }
        }
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let h = 1e-6;
        for l in gradients() {
            let flow = HomogeneousFlow::new(l, PAPER).unwrap();
            for a in states() {
                let jac = flow.jacobian(&a);
                for k in 0..NCOMP {
                    let e = SymTensor::basis(k).0 * h;
                    let fd =
                        (flow.rhs(&SymTensor(a.0 + e)) - flow.rhs(&SymTensor(a.0 - e))) / (2.0 * h);
                    // The rhs is quadratic in A: central differences are
                    // exact up to round-off, ~1e-16 · |P| / h.
                    assert!((jac.column(k) - fd).amax() < 1e-8, "column {k}");
                }
            }
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let nan = NamedFlow::SimpleShear.velocity_gradient(f64::NAN);
        assert!(HomogeneousFlow::new(nan, PAPER).is_err());
        for rate in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.0] {
            for f in NamedFlow::ALL {
                assert!(
                    HomogeneousFlow::named(f, rate, PAPER).is_err(),
                    "{f:?} {rate}"
                );
            }
        }
        let l = unit_simple_shear();
        for (lambda, psi) in [
            (1.5, 0.2),
            (f64::NAN, 0.2),
            (0.8, -0.1),
            (0.8, f64::INFINITY),
        ] {
            assert!(HomogeneousFlow::new(l, GrainShape { lambda, psi }).is_err());
        }
        assert!(HomogeneousFlow::new(l, PAPER).is_ok());
    }
}
