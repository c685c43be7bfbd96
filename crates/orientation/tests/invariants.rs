//! Eigen-data for output, Eqs. (4.8)–(4.9): known tensors, NaN where undefined.

mod common;

use common::Rng;
use nalgebra::{Matrix3, Rotation3, Vector3};
use orientation::*;

fn rotated_diag(eigs: [f64; 3], angle: f64) -> SymTensor {
    // Principal axes rotated by `angle` about k: largest eigenvalue along (cos, sin, 0).
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), angle);
    let d = Matrix3::from_diagonal(&Vector3::new(eigs[2], eigs[0], eigs[1]));
    SymTensor::from_matrix(&(r.matrix() * d * r.matrix().transpose()))
}

#[test]
fn theta_is_the_angle_of_the_principal_direction() {
    for deg in [-80.0f64, -30.0, 0.0, 9.3, 45.0, 89.0] {
        let inv = invariants(&rotated_diag([0.1, 0.2, 0.7], deg.to_radians()));
        assert!(
            (inv.theta.to_degrees() - deg).abs() < 1e-9,
            "{deg}: {}",
            inv.theta.to_degrees()
        );
        assert!((inv.nematic_order - 0.7).abs() < 1e-14);
        assert_eq!(
            inv.eigenvalues.map(|e| (e * 1e12).round() / 1e12),
            [0.1, 0.2, 0.7]
        );
    }
}

#[test]
fn ordering_formula_at_the_extremes_and_in_between() {
    assert!(ordering(&[1.0 / 3.0; 3]).abs() < 1e-15);
    assert!((ordering(&[0.0, 0.0, 1.0]) - 1.0).abs() < 1e-15);
    // (0.1, 0.2, 0.7): ((0.1)² + (0.6)² + (0.5)²)/2 = 0.31.
    assert!((ordering(&[0.1, 0.2, 0.7]) - 0.31f64.sqrt()).abs() < 1e-15);
}

#[test]
fn theta_is_nan_where_undefined() {
    // Isotropic: all eigenvalues coincide.
    assert!(invariants(&SymTensor::isotropic()).theta.is_nan());
    // Flat bed: A_xx = A_zz, the two largest coincide.
    let flat = invariants(&SymTensor::flat_bed());
    assert!(flat.theta.is_nan());
    assert_eq!(flat.nematic_order, 0.5);
    // Principal direction along k (across the slope).
    let across = SymTensor::from_components([0.2, 0.1, 0.7, 0.0, 0.0, 0.0]);
    assert!(invariants(&across).theta.is_nan());
    // Slightly broken degeneracy with an in-plane principal direction is defined.
    let nearly = SymTensor::from_components([0.5 + 1e-6, 0.0, 0.5 - 1e-6, 0.0, 0.0, 0.0]);
    assert_eq!(invariants(&nearly).theta, 0.0);
}

#[test]
fn random_admissible_tensors_have_sorted_non_negative_eigenvalues_summing_to_one() {
    let mut rng = Rng(3);
    for _ in 0..200 {
        let inv = invariants(&rng.orientation());
        let [a1, a2, a3] = inv.eigenvalues;
        assert!(a1 <= a2 && a2 <= a3);
        assert!(a1 > -1e-15);
        assert!((a1 + a2 + a3 - 1.0).abs() < 1e-14);
        assert!((0.0..=1.0 + 1e-15).contains(&inv.ordering));
    }
}

/// The closed form of the in-plane tensors against the general eigensolver:
/// random admissible tensors with their out-of-plane parts removed
/// (renormalised to unit trace), the shipped flat bed and isotropic
/// tensors, and in-plane tensors whose principal direction is along k.
#[test]
fn closed_form_in_plane_invariants_agree_with_the_general_eigensolver() {
    let mut rng = Rng(11);
    let mut cases: Vec<SymTensor> = (0..2000)
        .map(|_| {
            let mut c = rng.orientation().0;
            c[4] = 0.0;
            c[5] = 0.0;
            SymTensor::from_components([c[0], c[1], c[2], c[3], 0.0, 0.0])
        })
        .collect();
    cases.extend([
        SymTensor::isotropic(),
        SymTensor::flat_bed(),
        SymTensor::from_components([0.2, 0.1, 0.7, 0.05, 0.0, 0.0]),
        SymTensor::from_components([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]),
        SymTensor::from_components([0.5, 0.5, 0.0, 0.0, 0.0, 0.0]),
    ]);
    let mut worst = (0.0f64, 0.0f64);
    for a in &cases {
        let (closed, general) = (in_plane_invariants(a), general_invariants(a));
        for k in 0..3 {
            let d = (closed.eigenvalues[k] - general.eigenvalues[k]).abs();
            worst.0 = worst.0.max(d);
            assert!(d < 1e-14, "{a:?}: {:?} {:?}", closed, general);
        }
        assert!((closed.ordering - general.ordering).abs() < 1e-13);
        assert_eq!(closed.theta.is_nan(), general.theta.is_nan(), "{a:?}");
        if !closed.theta.is_nan() {
            // θ is conditioned by the gap of the two largest eigenvalues.
            let gap = closed.eigenvalues[2] - closed.eigenvalues[1];
            let d = (closed.theta - general.theta).abs();
            worst.1 = worst.1.max(d * gap);
            assert!(
                d * gap < 1e-14,
                "{a:?}: θ {} vs {}",
                closed.theta,
                general.theta
            );
        }
        // The dispatcher takes the closed form for these tensors.
        assert_eq!(invariants(a).eigenvalues, closed.eigenvalues);
    }
    println!(
        "worst |Δ eigenvalue| = {:.1e}, worst |Δθ| · gap = {:.1e}",
        worst.0, worst.1
    );
    // A tensor with out-of-plane parts goes to the general solver.
    let full = rng.orientation();
    assert_eq!(invariants(&full), general_invariants(&full));
}

/// [`eigenvalues`] are those of [`invariants`], bit for bit, in and out of
/// the plane, and so are the nematic order and key of
/// [`nematic_order_and_theta_key`] in the plane.
#[test]
fn eigenvalues_are_those_of_the_invariants() {
    let mut rng = Rng(5);
    for k in 0..500 {
        let mut a = rng.orientation();
        if k % 2 == 0 {
            a = SymTensor::from_components([a.0[0], a.0[1], a.0[2], a.0[3], 0.0, 0.0]);
        }
        assert_eq!(eigenvalues(&a), invariants(&a).eigenvalues, "{a:?}");
        if k % 2 == 0 {
            let (order, key) = nematic_order_and_theta_key(&a);
            assert_eq!(order.to_bits(), invariants(&a).nematic_order.to_bits());
            assert_eq!(key.to_bits(), theta_key(&a).to_bits());
        }
    }
    for a in [SymTensor::isotropic(), SymTensor::flat_bed()] {
        assert_eq!(eigenvalues(&a), invariants(&a).eigenvalues);
    }
}

/// [`theta_key`] orders in-plane tensors as `θ` does: over angles on a fine
/// grid of the whole range (−90°, 90°] and at random, a larger key goes
/// with a larger `θ` wherever the angles differ by more than rounding, and
/// the key is NaN exactly where `θ` is.
#[test]
fn theta_key_orders_tensors_as_theta_does() {
    let mut rng = Rng(17);
    let mut cases: Vec<SymTensor> = (0..=3600)
        .map(|k| rotated_diag([0.1, 0.25, 0.65], (-90.0 + 0.05 * k as f64).to_radians()))
        .collect();
    cases.extend((0..2000).map(|_| {
        let c = rng.orientation().0;
        SymTensor::from_components([c[0], c[1], c[2], c[3], 0.0, 0.0])
    }));
    // The axes, where the key's branches meet: θ = 0 and θ = 90° with both
    // signs of a zero A_xy, and the undefined ones.
    cases.extend([
        SymTensor::from_components([0.6, 0.3, 0.1, 0.0, 0.0, 0.0]),
        SymTensor::from_components([0.6, 0.3, 0.1, -0.0, 0.0, 0.0]),
        SymTensor::from_components([0.3, 0.6, 0.1, 0.0, 0.0, 0.0]),
        SymTensor::from_components([0.3, 0.6, 0.1, -0.0, 0.0, 0.0]),
        SymTensor::from_components([0.45, 0.45, 0.1, 0.2, 0.0, 0.0]),
        SymTensor::from_components([0.45, 0.45, 0.1, -0.2, 0.0, 0.0]),
        SymTensor::isotropic(),
        SymTensor::flat_bed(),
        SymTensor::from_components([0.2, 0.1, 0.7, 0.05, 0.0, 0.0]),
    ]);
    let theta: Vec<f64> = cases.iter().map(|a| invariants(a).theta).collect();
    let key: Vec<f64> = cases.iter().map(theta_key).collect();
    for (t, k) in theta.iter().zip(&key) {
        assert_eq!(t.is_nan(), k.is_nan());
        assert!(k.is_nan() || (-2.0..=2.0).contains(k));
    }
    let defined: Vec<usize> = (0..cases.len()).filter(|&i| !theta[i].is_nan()).collect();
    let mut compared = 0;
    for &i in &defined {
        for &j in &defined {
            if theta[i] > theta[j] + 1e-13 {
                assert!(
                    key[i] > key[j],
                    "θ {} > {} but key {} ≤ {}",
                    theta[i],
                    theta[j],
                    key[i],
                    key[j]
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 10_000_000, "{compared}");
    // θ = 90° is the largest key whichever the sign of the zero.
    assert_eq!(key[key.len() - 7], 2.0);
    assert_eq!(key[key.len() - 6], 2.0);
    // Out-of-plane parts: no key.
    assert!(theta_key(&rng.orientation()).is_nan());
}

/// The closed form's eigenvalues are `[m − r, m + r, A_zz]` sorted as
/// `sort_by(total_cmp)` sorts them, for every sign of zero, NaN, infinity
/// and overflow: in `total_cmp` order, and the same values (NaNs counted,
/// their payloads being the compiler's choice).
#[test]
fn closed_form_eigenvalues_sort_as_total_cmp_sorts() {
    let specials = [
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        0.25,
        -0.25,
        1.0,
        1e308,
        -1e308,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
    ];
    let finite_bits = |v: [f64; 3]| {
        let mut b: Vec<u64> = v
            .iter()
            .filter(|x| !x.is_nan())
            .map(|x| x.to_bits())
            .collect();
        b.sort_unstable();
        (b, v.iter().filter(|x| x.is_nan()).count())
    };
    let mut checked = 0;
    for &xx in &specials {
        for &yy in &specials {
            for &zz in &specials {
                for &xy in &specials {
                    let a = SymTensor::from_components([xx, yy, zz, xy, 0.0, 0.0]);
                    let m = 0.5 * (xx + yy);
                    let half_difference = 0.5 * (xx - yy);
                    let r = (half_difference * half_difference + xy * xy).sqrt();
                    let expected = [m - r, m + r, zz];
                    for got in [eigenvalues(&a), in_plane_invariants(&a).eigenvalues] {
                        assert!(
                            got.is_sorted_by(|p, q| p.total_cmp(q).is_le()),
                            "{a:?}: {got:?}"
                        );
                        assert_eq!(finite_bits(got), finite_bits(expected), "{a:?}");
                    }
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 13usize.pow(4));
    // The case a comparison sort by `≤` gets wrong: `m − r = −∞`, `m + r`
    // NaN (∞ − ∞), which `total_cmp` puts first where its sign is negative.
    let ev = eigenvalues(&SymTensor::from_components([
        0.0,
        f64::NEG_INFINITY,
        0.0,
        0.0,
        0.0,
        0.0,
    ]));
    assert!(ev.is_sorted_by(|p, q| p.total_cmp(q).is_le()), "{ev:?}");
}
