//! The discrete orientation balance: conservation, trace, Jacobian, walls.

mod common;

use common::Rng;
use orientation::*;

fn balance(cells: usize, alpha: f64, bed: WallCondition, shape: GrainShape) -> OrientationBalance {
    OrientationBalance {
        grid: Grid::clustered(0.2, cells, 0.7).unwrap(),
        shape,
        alpha,
        bed,
        top: WallCondition::ZeroFlux,
    }
}

fn random_fields(rng: &mut Rng, n: usize) -> (Vec<SymTensor>, Vec<f64>, Vec<f64>) {
    let a = (0..=n).map(|_| rng.orientation()).collect();
    let shear: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    let rate = shear.iter().map(|s| s.abs() / 2f64.sqrt()).collect();
    (a, shear, rate)
}

#[test]
fn grid_volumes_tile_the_layer_and_clustering_refines_the_ends() {
    for c in [0.0, 0.5, 0.9, 1.0] {
        let g = Grid::clustered(0.19, 64, c).unwrap();
        let total: f64 = g.volumes().iter().sum();
        assert!((total - 0.19).abs() < 1e-15);
        assert_eq!(g.nodes()[0], 0.0);
        assert_eq!(g.height(), 0.19);
        let w = g.widths();
        if c > 0.0 {
            assert!(w[0] < w[32] && w[63] < w[32]);
        }
        for i in 0..=64 {
            let (l, r) = g.node_weights(i);
            assert!((l + r - 1.0).abs() < 1e-15);
        }
    }
    assert!(Grid::clustered(0.19, 1, 0.5).is_err());
    assert!(Grid::clustered(0.0, 10, 0.5).is_err());
    assert!(Grid::clustered(0.19, 10, 1.5).is_err());
}

#[test]
fn pure_diffusion_conserves_every_component_with_closed_walls() {
    // No production (λ = ψ = 0, zero shear) and zero-flux walls: the integrated
    // balance is a telescoping sum of face fluxes, so it sums to zero exactly.
    let shape = GrainShape {
        lambda: 0.0,
        psi: 0.0,
    };
    let b = balance(40, 1e-3, WallCondition::ZeroFlux, shape);
    let mut rng = Rng(5);
    let (a, _, rate) = random_fields(&mut rng, 40);
    let mut r = vec![Sym6::zeros(); 41];
    b.evaluate(&a, &vec![0.0; 40], &rate, &mut r, None);
    let total: Sym6 = r.iter().sum();
    let scale: f64 = r.iter().map(|x| x.amax()).fold(0.0, f64::max);
    assert!(scale > 1e-6, "the test field must diffuse");
    assert!(total.amax() < 1e-15 * scale.max(1.0), "{total:?}");
}

#[test]
fn trace_of_the_balance_vanishes_for_admissible_fields() {
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let bed = WallCondition::jump_condition(0.01, SymTensor::flat_bed());
    let b = balance(30, 2e-4, bed, shape);
    let mut rng = Rng(9);
    let (a, shear, rate) = random_fields(&mut rng, 30);
    let mut r = vec![Sym6::zeros(); 31];
    b.evaluate(&a, &shear, &rate, &mut r, None);
    for ri in &r {
        assert!(
            (ri[0] + ri[1] + ri[2]).abs() < 1e-15,
            "trace {}",
            ri[0] + ri[1] + ri[2]
        );
    }
}

#[test]
fn balance_jacobian_matches_central_differences() {
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let bed = WallCondition::jump_condition(0.02, SymTensor::flat_bed());
    let n = 12;
    jacobian_matches_central_differences(balance(n, 3e-4, bed, shape));
}

#[test]
fn annular_balance_jacobian_matches_central_differences() {
    // The annulus's r weights and curvature sources (docs/model.md Sec. 13.7),
    // with a strong curvature (gap 0.2 m, R_i = 0.05 m) and jumps at both walls.
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let mut b = balance(
        12,
        3e-3,
        WallCondition::jump_condition(0.02, SymTensor::flat_bed()),
        shape,
    );
    b.grid = b.grid.with_outer_radius(0.25).unwrap();
    b.top = WallCondition::jump_condition(0.05, SymTensor::isotropic());
    jacobian_matches_central_differences(b);
}

fn jacobian_matches_central_differences(b: OrientationBalance) {
    let n = b.grid.cells();
    let mut rng = Rng(13);
    let (a, shear, rate) = random_fields(&mut rng, n);
    let mut r = vec![Sym6::zeros(); n + 1];
    let mut jac = vec![NodeJacobian::default(); n + 1];
    b.evaluate(&a, &shear, &rate, &mut r, Some(&mut jac));
    let eval = |a: &[SymTensor], shear: &[f64], rate: &[f64]| {
        let mut out = vec![Sym6::zeros(); n + 1];
        b.evaluate(a, shear, rate, &mut out, None);
        out
    };
    let h = 1e-6;
    let tol = 1e-7;
    for j in 0..=n {
        for k in 0..NCOMP {
            let (mut ap, mut am) = (a.clone(), a.clone());
            ap[j].0[k] += h;
            am[j].0[k] -= h;
            let (rp, rm) = (eval(&ap, &shear, &rate), eval(&am, &shear, &rate));
            for i in 0..=n {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                let analytic = if i == j {
                    jac[i].diag.column(k).into_owned()
                } else if j + 1 == i {
                    SymTensor::basis(k).0 * jac[i].lower
                } else if i + 1 == j {
                    SymTensor::basis(k).0 * jac[i].upper
                } else {
                    Sym6::zeros()
                };
                assert!((fd - analytic).amax() < tol, "node {i}, A_{j}[{k}]");
            }
        }
    }
    for f in 0..n {
        for (which, field) in [(0, "shear"), (1, "rate")] {
            let (mut sp, mut sm, mut rp_, mut rm_) =
                (shear.clone(), shear.clone(), rate.clone(), rate.clone());
            if which == 0 {
                sp[f] += h;
                sm[f] -= h;
            } else {
                rp_[f] += h;
                rm_[f] -= h;
            }
            let (rp, rm) = (eval(&a, &sp, &rp_), eval(&a, &sm, &rm_));
            for i in 0..=n {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                let pick = |d: &[Sym6; 2]| {
                    if f + 1 == i {
                        d[0]
                    } else if f == i {
                        d[1]
                    } else {
                        Sym6::zeros()
                    }
                };
                let analytic = if which == 0 {
                    pick(&jac[i].d_shear)
                } else {
                    pick(&jac[i].d_rate)
                };
                assert!(
                    (fd - analytic).amax() < tol,
                    "node {i}, {field} at face {f}"
                );
            }
        }
    }
}

#[test]
fn jump_condition_limits_are_dirichlet_and_zero_flux() {
    let w = SymTensor::flat_bed();
    assert_eq!(
        WallCondition::jump_condition(0.0, w),
        WallCondition::Fixed(w)
    );
    assert_eq!(
        WallCondition::jump_condition(f64::INFINITY, w),
        WallCondition::ZeroFlux
    );
    // The bed flux α (A_0 − A_s)/ν of Eq. (2.18) drives the bed node toward A_s.
    let shape = GrainShape {
        lambda: 0.0,
        psi: 0.0,
    };
    let nu = 0.05;
    let alpha = 1e-3;
    let b = balance(10, alpha, WallCondition::jump_condition(nu, w), shape);
    let a = vec![SymTensor::isotropic(); 11];
    let mut r = vec![Sym6::zeros(); 11];
    b.evaluate(&a, &[0.0; 10], &[1.0; 10], &mut r, None);
    let expected = (w.0 - SymTensor::isotropic().0) * (alpha / nu);
    assert!(
        (r[0] - expected).amax() < 1e-16,
        "{:?} vs {expected:?}",
        r[0]
    );
    assert!(r[1..].iter().all(|x| x.amax() == 0.0));
    // A fixed wall pins the node (no balance there); α = 0 switches walls off.
    let fixed = balance(10, alpha, WallCondition::Fixed(w), shape);
    assert_eq!(fixed.fixed_value(0), Some(w));
    let homogeneous = balance(10, 0.0, WallCondition::Fixed(w), shape);
    assert_eq!(homogeneous.fixed_value(0), None);
}

#[test]
fn the_right_hand_side_alone_gives_the_residual_of_the_full_evaluation() {
    // Without a Jacobian on a plane grid the balance takes a path of its own
    // (each face flux once); its residual must be the general path's, bit for
    // bit, for every wall condition, with and without diffusion, in-plane
    // tensors and general ones.
    let shape = GrainShape {
        lambda: 0.8,
        psi: 0.25,
    };
    let walls = [
        WallCondition::Fixed(SymTensor::flat_bed()),
        WallCondition::jump_condition(0.01, SymTensor::flat_bed()),
        WallCondition::ZeroFlux,
    ];
    let mut rng = Rng(17);
    for (k, bed) in walls.iter().enumerate() {
        for top in walls {
            for alpha in [0.0, 2e-4] {
                let mut b = balance(30, alpha, *bed, shape);
                b.top = top;
                let (mut a, shear, rate) = random_fields(&mut rng, 30);
                let in_plane = k == 1;
                if in_plane {
                    // In-plane tensors, as the incline's unknowns are.
                    for t in &mut a {
                        t.0[4] = 0.0;
                        t.0[5] = 0.0;
                    }
                }
                let mut alone = vec![Sym6::zeros(); 31];
                b.evaluate(&a, &shear, &rate, &mut alone, None);
                let mut full = vec![Sym6::zeros(); 31];
                let mut jac = vec![NodeJacobian::default(); 31];
                b.evaluate(&a, &shear, &rate, &mut full, Some(&mut jac));
                assert!(
                    alone.iter().any(|r| r.amax() > 1e-3),
                    "a residual to compare"
                );
                for (i, (x, y)) in alone.iter().zip(&full).enumerate() {
                    let (x, y) = (x.map(f64::to_bits), y.map(f64::to_bits));
                    assert_eq!(x, y, "node {i}, bed {bed:?}, top {top:?}, alpha {alpha}");
                }
            }
        }
    }
}
