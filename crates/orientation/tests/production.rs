//! The production term (2.6) against an index-by-index evaluation of the
//! full 3×3 formula, the component form of docs/model.md Sec. 2.3, and finite differences.

mod common;

use common::Rng;
use nalgebra::Matrix3;
use orientation::*;

/// Eq. (2.2) written with explicit index sums, independent of the crate's
/// matrix code: `P_ij = W_ik A_kj − A_ik W_kj + λ(A_ik D_kj + D_ik A_kj −
/// 2 (A_kl D_kl) A_ij) − ψ D' (A_ij − δ_ij/3)`.
fn production_by_indices(
    a: &Matrix3<f64>,
    l: &Matrix3<f64>,
    lambda: f64,
    psi: f64,
) -> Matrix3<f64> {
    let d = Matrix3::from_fn(|i, j| 0.5 * (l[(i, j)] + l[(j, i)]));
    let w = Matrix3::from_fn(|i, j| 0.5 * (l[(i, j)] - l[(j, i)]));
    let tr_d = (0..3).map(|i| d[(i, i)]).sum::<f64>();
    let mut dp2 = 0.0;
    let mut a_d = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let dev = d[(i, j)] - if i == j { tr_d / 3.0 } else { 0.0 };
            dp2 += dev * dev;
            a_d += a[(i, j)] * d[(i, j)];
        }
    }
    let dp = dp2.sqrt();
    Matrix3::from_fn(|i, j| {
        let mut s = 0.0;
        for k in 0..3 {
            s += w[(i, k)] * a[(k, j)] - a[(i, k)] * w[(k, j)];
            s += lambda * (a[(i, k)] * d[(k, j)] + d[(i, k)] * a[(k, j)]);
        }
        let delta = if i == j { 1.0 } else { 0.0 };
        s - lambda * 2.0 * a_d * a[(i, j)] - psi * dp * (a[(i, j)] - delta / 3.0)
    })
}

#[test]
fn production_matches_full_tensor_formula_for_random_states_and_gradients() {
    let mut rng = Rng(0x5eed);
    for _ in 0..200 {
        let a = rng.orientation();
        let l = rng.matrix();
        let shape = GrainShape {
            lambda: rng.uniform(),
            psi: rng.uniform().abs(),
        };
        let p = production(&a, &l, &shape).to_matrix();
        let reference = production_by_indices(&a.to_matrix(), &l, shape.lambda, shape.psi);
        assert!((p - reference).amax() < 1e-14, "{p} vs {reference}");
        assert!(p.trace().abs() < 1e-14, "trace of P = {}", p.trace());
        assert!((p - p.transpose()).amax() < 1e-15, "P must be symmetric");
    }
}

#[test]
fn production_in_simple_shear_matches_model_component_form() {
    // docs/model.md Sec. 2, with s = v'/2 and D' = √2 |s|.
    let mut rng = Rng(7);
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    for _ in 0..50 {
        let a = rng.orientation();
        let vp = 3.0 * rng.uniform();
        let s = vp / 2.0;
        let dp = 2f64.sqrt() * s.abs();
        let c = |i, j| a.get(i, j);
        let (l, ps) = (shape.lambda, shape.psi);
        let xx = 2.0 * s * c(0, 1) + l * (2.0 * s * c(0, 1) - 4.0 * s * c(0, 1) * c(0, 0))
            - ps * dp * (c(0, 0) - 1.0 / 3.0);
        let yy = -2.0 * s * c(0, 1) + l * (2.0 * s * c(0, 1) - 4.0 * s * c(0, 1) * c(1, 1))
            - ps * dp * (c(1, 1) - 1.0 / 3.0);
        let xy = s * (c(1, 1) - c(0, 0))
            + l * (s * (c(0, 0) + c(1, 1)) - 4.0 * s * c(0, 1).powi(2))
            - ps * dp * c(0, 1);
        let zz = l * (-4.0 * s * c(0, 1) * c(2, 2)) - ps * dp * (c(2, 2) - 1.0 / 3.0);
        let p = production(&a, &(unit_simple_shear() * vp), &shape);
        for (k, want) in [(0, xx), (1, yy), (3, xy), (2, zz)] {
            assert!(
                (p.0[k] - want).abs() < 1e-14,
                "component {k}: {} vs {want}",
                p.0[k]
            );
        }
    }
}

#[test]
fn production_jacobian_matches_central_differences() {
    let mut rng = Rng(11);
    let h = 1e-6;
    for _ in 0..50 {
        let a = rng.orientation();
        let l = rng.matrix();
        let shape = GrainShape {
            lambda: rng.uniform(),
            psi: rng.uniform().abs(),
        };
        let jac = production_jacobian(&a, &l, &shape);
        for k in 0..NCOMP {
            let e = SymTensor::basis(k).0 * h;
            let fd = (production(&SymTensor(a.0 + e), &l, &shape).0
                - production(&SymTensor(a.0 - e), &l, &shape).0)
                / (2.0 * h);
            assert!((jac.column(k) - fd).amax() < 1e-8, "column {k}");
        }
    }
}

#[test]
fn shape_functions_give_the_papers_rounded_values_for_l_over_d_3_5() {
    // Eq. (2.3) at l = 3.5 d: r_g = 2.5/4.5 = 5/9, so λ = (2/π) atan(55/18) = 0.79865
    // and ψ = 0.85 exp(−100/81) = 0.24732 (hand-evaluated).
    let r = shape_factor(3.5, 1.0);
    assert!((r - 5.0 / 9.0).abs() < 1e-15);
    let s = GrainShape::from_shape_factor(r);
    assert!((s.lambda - 0.79865).abs() < 1e-5, "λ = {}", s.lambda);
    assert!((s.psi - 0.24732).abs() < 1e-5, "ψ = {}", s.psi);
    // The paper's rounded r_g = 0.55 gives λ = 0.79675, ψ = 0.25347
    // (docs/model.md Sec. 2.2), which the paper rounds again to 0.8 and 0.25.
    let rounded = GrainShape::from_shape_factor(0.55);
    assert!(
        (rounded.lambda - 0.79675).abs() < 1e-5,
        "λ(0.55) = {}",
        rounded.lambda
    );
    assert!(
        (rounded.psi - 0.25347).abs() < 1e-5,
        "ψ(0.55) = {}",
        rounded.psi
    );
    // Spheres: no alignment; discs: negative λ.
    assert_eq!(GrainShape::from_shape_factor(0.0).lambda, 0.0);
    assert!(GrainShape::from_shape_factor(shape_factor(0.5, 1.0)).lambda < 0.0);
}

#[test]
fn homogeneous_equilibrium_is_an_admissible_fixed_point() {
    // (The steady solver's tests check it against RK4 time integration.)
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let l = unit_simple_shear();
    let eq = homogeneous_equilibrium(&l, &shape).expect("equilibrium exists in simple shear");
    assert!(production(&eq, &l, &shape).0.amax() < 1e-15);
    assert!((eq.trace() - 1.0).abs() < 1e-14);
    assert!(invariants(&eq).eigenvalues[0] > 0.0);
    assert_eq!((eq.0[4], eq.0[5]), (0.0, 0.0));
    // Spheres (λ = 0) stay isotropic.
    let sphere = GrainShape::from_shape_factor(0.0);
    let iso = homogeneous_equilibrium(&l, &sphere).unwrap();
    assert!((iso.0 - SymTensor::isotropic().0).amax() < 1e-15);
}

#[test]
fn rank_one_state_stays_rank_one_without_randomisation() {
    // With ψ = 0, A = p⊗p evolves as a rigid rod (Jeffery): det A stays 0 to first order.
    let shape = GrainShape {
        lambda: 0.6,
        psi: 0.0,
    };
    let p = nalgebra::Vector3::new(0.6, 0.8, 0.0);
    let a = SymTensor::from_matrix(&(p * p.transpose()));
    let pd = production(&a, &unit_simple_shear(), &shape).to_matrix();
    // d/dt (det A) = det A · tr(A⁻¹ Ȧ) is 0 at rank one iff the null space is kept;
    // for a rank-one A it suffices that Ȧ maps the null space of A to zero.
    let n1 = nalgebra::Vector3::new(0.0, 0.0, 1.0);
    let n2 = nalgebra::Vector3::new(-0.8, 0.6, 0.0);
    for n in [n1, n2] {
        for m in [n1, n2] {
            assert!((n.transpose() * pd * m)[0].abs() < 1e-15);
        }
    }
}

/// The closed form of the flow production in the incline's simple shear
/// equals the general operator of the full 3×3 tensor formula, for every
/// component (out-of-plane ones included) and for rods, spheres and discs.
#[test]
fn simple_shear_production_matches_the_general_operator() {
    let mut rng = Rng(11);
    for lambda in [0.8, 0.0, -0.6, 1.0] {
        for _ in 0..50 {
            let a = rng.orientation();
            let want = flow_production(&a, &unit_simple_shear(), lambda);
            let got = simple_shear_production(&a, lambda);
            assert!(
                (got - want.0).amax() < 1e-15,
                "λ = {lambda}: {got} vs {}",
                want.0
            );
        }
    }
}
