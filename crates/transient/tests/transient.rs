//! Transient driver tests: end states against the steady solver, the
//! convergence as ε → 0, admissibility over the history, the Jacobian
//! pattern and the analytic Jacobian against finite differences.
//!
//! Run with `cargo test --release -p transient`.

use model::{CouetteDrive, Geometry, Layer, Material};
use orientation::{GrainShape, Grid, OrientationBalance, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};
use std::ops::ControlFlow;
use transient::system::System;
use transient::{run, Ending, Snapshot, StepInfo, TransientOptions};

const D: f64 = 1.9e-3;

/// The paper's case (docs/model.md Sec. 8), built as in `crates/steady/examples/paper.rs`.
fn incline(abar: f64, nubar: f64, cells: usize, rho: f64, eta: f64, slip: f64) -> Layer {
    let h = 100.0 * D;
    let rheology = ShearRheology {
        friction: Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        anisotropy: Anisotropy { phi: 1.0, eta },
        diameter: D,
        solid_density: 2500.0,
    };
    Layer::new(
        Geometry::Incline {
            slope: 30f64.to_radians(),
            gravity: 9.81,
        },
        Material {
            bulk_density: rho,
            slip,
            rheology,
            orientation: OrientationBalance {
                grid: Grid::clustered(h, cells, 0.9).expect("valid grid"),
                shape: GrainShape {
                    lambda: 0.8,
                    psi: 0.25,
                },
                alpha: abar * h * h,
                bed: WallCondition::jump_condition(nubar * h, SymTensor::flat_bed()),
                top: WallCondition::ZeroFlux,
            },
        },
    )
}

/// The incline's material in an annular cell (docs/model.md Sec. 13) with
/// a strong curvature (inner radius 0.05 m, the gap 0.19 m) under 100 Pa,
/// the inner wall driven by `drive`; jump conditions on both cylinders.
fn annular(cells: usize, slip: f64, drive: CouetteDrive) -> Layer {
    let inc = incline(0.01, 0.05, cells, 1500.0, -0.9, slip);
    let top = inc.orientation.bed;
    Layer::new(
        Geometry::Annular {
            inner_radius: 0.05,
            normal_stress: 100.0,
            drive,
        },
        Material {
            bulk_density: inc.bulk_density,
            slip,
            rheology: inc.rheology,
            orientation: OrientationBalance {
                top,
                ..inc.orientation
            },
        },
    )
}

fn paper(abar: f64, nubar: f64, cells: usize) -> Layer {
    incline(abar, nubar, cells, 0.1, -0.9, 0.0)
}

fn options(rtol: f64, eps: f64) -> TransientOptions {
    TransientOptions {
        rtol,
        atol: 1e-3 * rtol,
        regularisation: eps,
        ..Default::default()
    }
}

/// Run to steady state, collecting every snapshot.
fn run_to_steady(p: &Layer, o: &TransientOptions) -> (Snapshot, Vec<Snapshot>) {
    let mut history = Vec::new();
    let (fin, ending, stats) = run(p, None, o, &mut |s: &Snapshot, _: &StepInfo| {
        history.push(s.clone());
        ControlFlow::Continue(())
    })
    .expect("run succeeds");
    assert_eq!(ending, Ending::Steady, "{stats:?}");
    (fin, history)
}

/// Largest differences to the steady solution: velocity relative to its
/// maximum, orientation absolute, pressure relative to its maximum.
fn distance(p: &Layer, fin: &Snapshot) -> (f64, f64, f64) {
    let st = steady::solve(p, &Default::default()).expect("steady solve");
    let vmax = st.velocity.iter().cloned().fold(0.0, f64::max);
    let pmax = st.pressure.iter().cloned().fold(0.0, f64::max);
    let dv = fin
        .velocity
        .iter()
        .zip(&st.velocity)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let da = fin
        .orientation
        .iter()
        .zip(&st.orientation)
        .map(|(a, b)| (a.0 - b.0).amax())
        .fold(0.0, f64::max);
    let dp = fin
        .pressure
        .iter()
        .zip(&st.pressure)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (dv / vmax, da, dp / pmax)
}

/// End state vs `steady::solve`. The tolerance on `v` and `A` is tied to the
/// integration: the steady test stops at a scaled rate of 1e-6 and the error
/// control runs at `rtol`, the regularisation adds `O(ε²/D'²)` (≈ 1e-6 for
/// ε = 1e-6 s⁻¹ and the smallest face rate ~1e-3 s⁻¹). The node pressures
/// differ also by the node closure (a node rate averaged from the faces
/// against the steady inversion at the node), an `O(Δ)` difference at the
/// end nodes, hence the looser bound.
fn check_against_steady(p: &Layer, rtol: f64, v_tol: f64, a_tol: f64, p_tol: f64) {
    check_against_steady_with(p, &options(rtol, 1e-6), v_tol, a_tol, p_tol);
}

/// [`check_against_steady`] with the options `o`.
fn check_against_steady_with(p: &Layer, o: &TransientOptions, v_tol: f64, a_tol: f64, p_tol: f64) {
    let (fin, _) = run_to_steady(p, o);
    let (dv, da, dp) = distance(p, &fin);
    println!("|dv|/vmax = {dv:.3e}, |dA| = {da:.3e}, |dp|/pmax = {dp:.3e}");
    assert!(dv < v_tol, "velocity differs by {dv:.3e} (relative)");
    assert!(da < a_tol, "orientation differs by {da:.3e}");
    assert!(dp < p_tol, "pressure differs by {dp:.3e} (relative)");
}

#[test]
fn paper_case_reaches_the_steady_solution() {
    check_against_steady(&paper(0.01, 0.05, 200), 1e-6, 1e-5, 1e-5, 1e-4);
}

#[test]
fn dirichlet_bed_reaches_the_steady_solution() {
    check_against_steady(&paper(0.01, 0.0, 100), 1e-6, 1e-5, 1e-5, 5e-4);
}

#[test]
fn dense_case_reaches_the_steady_solution() {
    check_against_steady(
        &incline(0.01, 0.05, 100, 1500.0, -0.9, 0.0),
        1e-6,
        1e-5,
        1e-5,
        5e-4,
    );
}

#[test]
fn isotropic_bagnold_case_reaches_the_steady_solution() {
    // Steady only at t ≈ 2.1e3 s: past the default t_end of 2000 s.
    let o = TransientOptions {
        t_end: 1e5,
        ..options(1e-6, 1e-6)
    };
    check_against_steady_with(
        &incline(0.01, 0.05, 100, 0.1, 0.0, 0.0),
        &o,
        1e-5,
        1e-5,
        5e-4,
    );
}

#[test]
fn slip_case_reaches_the_steady_solution() {
    // ν_t chosen so that the bed velocity is a fair share of the surface velocity.
    let p = incline(0.01, 0.05, 100, 0.1, -0.9, 0.0);
    let nu_t = 0.01 / p.shear_stress(0.0, 0.0);
    check_against_steady(
        &incline(0.01, 0.05, 100, 0.1, -0.9, nu_t),
        1e-6,
        1e-5,
        1e-5,
        5e-4,
    );
}

/// The end state converges to the steady solver's as ε → 0 (docs/model.md Sec. 6),
/// at the rate 2 expected of `|D|_ε = |D| (1 + O(ε²/|D|²))`.
#[test]
fn end_state_converges_to_steady_as_regularisation_vanishes() {
    let p = paper(0.01, 0.05, 50);
    let eps = [4e-4, 2e-4, 1e-4];
    let errors: Vec<f64> = eps
        .iter()
        .map(|&e| {
            let mut o = options(1e-8, e);
            o.steady_tolerance = 1e-8;
            let (fin, _) = run_to_steady(&p, &o);
            distance(&p, &fin).1
        })
        .collect();
    let rates: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("ε = {eps:?}: max |dA| = {errors:?}, rates {rates:.2?}");
    assert!(errors[2] < 1e-6);
    for r in rates {
        assert!((1.6..2.6).contains(&r), "rate {r:.2} is not ≈ 2");
    }
}

/// `tr A = 1` to round-off and the smallest eigenvalue `≥ −1e-10` at every
/// snapshot, and the out-of-plane components stay zero (docs/model.md Secs. 1–2).
#[test]
fn orientation_stays_admissible_over_the_history() {
    let p = paper(0.01, 0.05, 100);
    let (fin, history) = run_to_steady(&p, &options(1e-6, 1e-6));
    assert!(history.len() > 30, "{} snapshots", history.len());
    let mut worst_trace: f64 = 0.0;
    let mut lowest: f64 = 1.0;
    for s in history.iter().chain(std::iter::once(&fin)) {
        for a in &s.orientation {
            worst_trace = worst_trace.max((a.trace() - 1.0).abs());
            let inv = orientation::invariants(a);
            lowest = lowest.min(inv.eigenvalues[0]);
            assert_eq!(a.0[4], 0.0);
            assert_eq!(a.0[5], 0.0);
        }
    }
    println!("max |tr A − 1| = {worst_trace:.3e}, smallest eigenvalue {lowest:.3e}");
    assert!(worst_trace < 1e-9);
    assert!(lowest >= -1e-10);
}

/// The pattern diffsol detects by pushing NaN through the product equals the
/// analytic one, for a jump bed, a fixed (Dirichlet) bed, no diffusion and slip.
#[test]
fn detected_sparsity_equals_the_analytic_pattern() {
    let cases = [
        ("jump", paper(0.01, 0.05, 20)),
        ("dirichlet", paper(0.01, 0.0, 20)),
        ("no diffusion", paper(0.0, 0.05, 20)),
        ("slip", incline(0.01, 0.05, 20, 0.1, -0.9, 1e-3)),
        (
            "annular, stress",
            annular(20, 0.0, CouetteDrive::ShearStress(50.0)),
        ),
        (
            "annular, speed, slip",
            annular(20, 1e-3, CouetteDrive::Speed(0.1)),
        ),
    ];
    for (name, p) in cases {
        let sys = System::new(&p, 1e-6);
        let analytic = sys.pattern();
        let detected = transient::detected_pattern(&p, 1e-6);
        // An independent count: per node pair, the blocks listed in the docs.
        assert_eq!(detected, analytic, "{name}");
        println!(
            "{name}: {} unknowns, {} non-zeros",
            sys.len(),
            analytic.len()
        );
    }
}

/// A small deterministic generator, so the test needs no crates.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random admissible state: increasing velocities with some faces sheared
/// at about ε (the regularised region), and tensors `A = (1 − w) I/3 + w n⊗n`
/// with random unit `n` (all six components non-zero).
fn random_state(p: &Layer, sys: &System, eps: f64, rng: &mut Lcg) -> Vec<f64> {
    let g = p.grid();
    let n = g.cells();
    let mut v = vec![0.0; n + 1];
    for f in 0..n {
        let rate = if rng.next() < 0.3 {
            eps * (rng.next() - 0.5)
        } else {
            0.01 + 0.1 * rng.next()
        };
        v[f + 1] = v[f] + rate * g.widths()[f];
    }
    if p.slip > 0.0 {
        for x in v.iter_mut() {
            *x += 1e-3;
        }
    }
    let a: Vec<SymTensor> = (0..=n)
        .map(|_| {
            let w = 0.8 * rng.next();
            let mut d = [rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            d.iter_mut().for_each(|x| *x /= len);
            let iso = (1.0 - w) / 3.0;
            SymTensor::from_components([
                iso + w * d[0] * d[0],
                iso + w * d[1] * d[1],
                iso + w * d[2] * d[2],
                w * d[0] * d[1],
                w * d[0] * d[2],
                w * d[1] * d[2],
            ])
        })
        .collect();
    sys.layout().pack(&v, &a)
}

/// The analytic Jacobian (by products with unit vectors, and as assembled
/// into the CSC matrix the integrator factorises) against central
/// differences of the right-hand side at random states.
#[test]
fn analytic_jacobian_matches_finite_differences() {
    let eps = 1e-2;
    let cases = [
        ("jump", paper(0.01, 0.05, 12)),
        ("dirichlet", paper(0.01, 0.0, 12)),
        ("dense", incline(0.01, 0.05, 12, 1500.0, -0.9, 0.0)),
        ("slip", incline(0.01, 0.05, 12, 0.1, -0.9, 1e-2)),
        (
            "annular, stress",
            annular(12, 0.0, CouetteDrive::ShearStress(50.0)),
        ),
        (
            "annular, speed, slip",
            annular(12, 1e-2, CouetteDrive::Speed(0.1)),
        ),
    ];
    let mut rng = Lcg(12345);
    for (name, p) in cases {
        let sys = System::new(&p, eps);
        for _ in 0..3 {
            let y = random_state(&p, &sys, eps, &mut rng);
            let m = y.len();
            let mut base = vec![0.0; m];
            sys.rhs(&y, &mut base).expect("valid state");
            let fmax = base.iter().map(|x| x.abs()).fold(0.0, f64::max);
            let mut worst: f64 = 0.0;
            // The assembled CSC Jacobian, as dense columns.
            let pattern = sys.pattern();
            let mut values = vec![0.0; pattern.len()];
            assert!(sys.jacobian_values(&y, &mut values));
            let mut assembled = vec![vec![0.0; m]; m];
            for (&(r, c), &x) in pattern.iter().zip(&values) {
                assembled[c][r] = x;
            }
            for j in 0..m {
                let mut e = vec![0.0; m];
                e[j] = 1.0;
                let mut col = vec![0.0; m];
                sys.jac_mul(&y, &e, &mut col);
                // The assembly and the product apply the same derivatives.
                for i in 0..m {
                    let scale = col[i].abs().max(assembled[j][i].abs()).max(1e-300);
                    assert!(
                        (col[i] - assembled[j][i]).abs() <= 1e-12 * scale,
                        "{name}: J[{i}, {j}] assembled {} vs product {}",
                        assembled[j][i],
                        col[i]
                    );
                }
                // Velocity entries are ~1e-3 m/s, tensor entries ~0.3; a step
                // much below 1e-8 drowns in round-off of the stresses.
                let h = 1e-6 * y[j].abs().max(1e-2);
                let (mut yp, mut ym) = (y.clone(), y.clone());
                yp[j] += h;
                ym[j] -= h;
                let (mut fp, mut fm) = (vec![0.0; m], vec![0.0; m]);
                sys.rhs(&yp, &mut fp).expect("valid state");
                sys.rhs(&ym, &mut fm).expect("valid state");
                // Relative to the column's largest entry: entries far below
                // it are at the level of the differencing noise.
                let colmax = col.iter().map(|x| x.abs()).fold(1e-300, f64::max);
                // Round-off of the difference quotient (a few ulps of the largest entry of F).
                let noise = 4e-16 * fmax / h;
                for i in 0..m {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let rel = ((fd - col[i]).abs() - noise).max(0.0) / colmax;
                    worst = worst.max(rel);
                }
            }
            println!("{name}: worst relative difference {worst:.3e}");
            assert!(worst < 1e-6, "{name}: {worst:.3e}");
        }
    }
}

/// Resuming from a snapshot continues to the same steady state.
#[test]
fn resume_from_snapshot_reaches_the_same_state() {
    let p = paper(0.01, 0.05, 50);
    let o = options(1e-6, 1e-6);
    let mut mid = None;
    let (fin, ending, _) = run(&p, None, &o, &mut |s: &Snapshot, _: &StepInfo| {
        if s.time >= 10.0 && mid.is_none() {
            mid = Some(s.clone());
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .expect("run");
    assert_eq!(ending, Ending::Interrupted);
    assert!(fin.time >= 10.0);
    let mid = mid.expect("a snapshot after 10 s");
    let (resumed, ending, _) = run(&p, Some(mid), &o, &mut |_: &Snapshot, _: &StepInfo| {
        ControlFlow::Continue(())
    })
    .expect("run");
    assert_eq!(ending, Ending::Steady);
    let (full, _) = run_to_steady(&p, &o);
    let da = resumed
        .orientation
        .iter()
        .zip(&full.orientation)
        .map(|(a, b)| (a.0 - b.0).amax())
        .fold(0.0, f64::max);
    assert!(da < 1e-5, "{da:.3e}");
}

/// A slope below the static friction does not flow: the steady diagnosis.
#[test]
fn static_layer_ends_with_the_diagnosis() {
    let mut p = paper(0.01, 0.05, 30);
    // μ demanded ≈ tan γ / S, S ≈ 0.3 for these tensors: tan γ = 0.02 is static.
    if let model::Geometry::Incline { slope, .. } = &mut p.geometry {
        *slope = 0.02f64.atan();
    }
    let mut o = options(1e-6, 1e-6);
    o.t_end = 1e6;
    let (_, ending, _) = run(&p, None, &o, &mut |_: &Snapshot, _: &StepInfo| {
        ControlFlow::Continue(())
    })
    .expect("run");
    match ending {
        Ending::Diagnosis(d) => {
            assert!(
                matches!(d.diagnosis, rheology::ShearDiagnosis::Static { .. }),
                "{d}"
            )
        }
        other => panic!("expected the static diagnosis, got {other:?}"),
    }
}

/// A friction law that saturates below the friction the slope demands: the
/// layer accelerates without bound, and the run ends with the steady
/// solver's runaway diagnosis.
#[test]
fn runaway_layer_ends_with_the_diagnosis() {
    let mut p = paper(0.01, 0.05, 30);
    p.rheology.friction = Friction::Jop(rheology::JopLaw {
        mu_s: 0.1,
        mu_2: 0.5,
        i_0: 0.3,
    });
    let o = options(1e-6, 1e-6);
    let (fin, ending, _) = run(&p, None, &o, &mut |_: &Snapshot, _: &StepInfo| {
        ControlFlow::Continue(())
    })
    .expect("run");
    match ending {
        Ending::Diagnosis(d) => assert!(
            matches!(d.diagnosis, rheology::ShearDiagnosis::Runaway { .. }),
            "{d}"
        ),
        other => panic!("expected the runaway diagnosis, got {other:?}"),
    }
    println!(
        "runaway detected at t = {:.3e} s, surface velocity {:.3e} m/s",
        fin.time,
        fin.velocity.last().unwrap()
    );
    assert!(steady::solve(&p, &Default::default()).is_err());
}

/// A fixed sparse matrix as the linear operator a linear solver factorises.
struct MatrixOp(diffsol::FaerSparseMat<f64>, diffsol::FaerContext);

impl diffsol::LaLinearOp for MatrixOp {
    type T = f64;
    type V = diffsol::FaerVec<f64>;
    type M = diffsol::FaerSparseMat<f64>;
    type C = diffsol::FaerContext;
    fn nrows(&self) -> usize {
        diffsol::MatrixCommon::nrows(&self.0)
    }
    fn ncols(&self) -> usize {
        diffsol::MatrixCommon::ncols(&self.0)
    }
    fn context(&self) -> &Self::C {
        &self.1
    }
    fn matrix_inplace(&self, y: &mut Self::M) {
        diffsol::Matrix::copy_from(y, &self.0);
    }
    fn sparsity(&self) -> Option<faer::sparse::SymbolicSparseColMat<usize>> {
        Some(
            diffsol::MatrixCommon::inner(&self.0)[0]
                .symbolic()
                .to_owned()
                .expect("copy"),
        )
    }
}

/// The block-tridiagonal LU solves `(I − cJ) x = b` and its transpose like
/// faer's sparse LU, for step factors `c` from tiny (near the identity) to
/// huge (near `−cJ`), at random states of the four bed/slip cases.
#[test]
fn block_tridiagonal_lu_agrees_with_faer_sparse_lu() {
    use diffsol::{FaerContext, FaerSparseLU, FaerSparseMat, FaerVec, Vector};
    use diffsol_la::LinearSolver;
    use transient::block::{BlockTridiagonalLu, BlockTridiagonalLu4};
    let eps = 1e-2;
    let cases = [
        ("jump", paper(0.01, 0.05, 40)),
        ("dirichlet", paper(0.01, 0.0, 40)),
        ("no diffusion", paper(0.0, 0.05, 40)),
        ("slip", incline(0.01, 0.05, 40, 0.1, -0.9, 1e-2)),
    ];
    let mut rng = Lcg(777);
    for (name, p) in cases {
        let sys = System::new(&p, eps);
        let m = sys.len();
        let y = random_state(&p, &sys, eps, &mut rng);
        let pattern = sys.pattern();
        let mut values = vec![0.0; pattern.len()];
        assert!(sys.jacobian_values(&y, &mut values));
        for c in [1e-8, 1e-4, 1e-1, 1e2, 1e5] {
            // I − cJ on the pattern (which holds the diagonal).
            let triplets: Vec<(usize, usize, f64)> = pattern
                .iter()
                .zip(&values)
                .map(|(&(r, col), &v)| (r, col, if r == col { 1.0 } else { 0.0 } - c * v))
                .collect();
            let ctx = FaerContext::default();
            let mat = <FaerSparseMat<f64> as diffsol::Matrix>::try_from_triplets(
                m,
                m,
                triplets.iter().map(|&(r, col, _)| (r, col)).collect(),
                triplets.iter().map(|&(_, _, v)| v).collect(),
                ctx,
            )
            .expect("valid triplets");
            let op = MatrixOp(mat, ctx);
            let mut block = BlockTridiagonalLu::default();
            block.set_sparsity(&op);
            block.set_linearisation(&op);
            // At most one block per node (the node partition is one valid choice).
            let blocks = block.block_starts().len() - 1;
            assert!(blocks <= p.grid().cells() + 1, "{name}: {blocks} blocks");
            // The default for in-plane unknowns (four per node), with its
            // cofactor inverses of the blocks, as well.
            let mut block4 = BlockTridiagonalLu4::default();
            block4.set_sparsity(&op);
            block4.set_linearisation(&op);
            let mut faer = FaerSparseLU::<f64>::default();
            faer.set_sparsity(&op);
            faer.set_linearisation(&op);
            let b: Vec<f64> = (0..m).map(|_| rng.next() - 0.5).collect();
            for (transpose, four) in [(false, false), (true, false), (false, true), (true, true)] {
                let mut x1 = FaerVec::from_slice(&b, ctx);
                let mut x2 = FaerVec::from_slice(&b, ctx);
                match (transpose, four) {
                    (true, false) => block.solve_transpose_in_place(&mut x1),
                    (false, false) => block.solve_in_place(&mut x1),
                    (true, true) => block4.solve_transpose_in_place(&mut x1),
                    (false, true) => block4.solve_in_place(&mut x1),
                }
                .expect("solve");
                if transpose {
                    faer.solve_transpose_in_place(&mut x2).expect("solve");
                } else {
                    faer.solve_in_place(&mut x2).expect("solve");
                }
                let (x1, x2) = (x1.clone_as_vec(), x2.clone_as_vec());
                // Componentwise backward error: the residual relative to |M| |x| + |b|.
                let backward_error = |x: &[f64]| {
                    let mut res = b.clone();
                    let mut scale = b.iter().map(|v| v.abs()).collect::<Vec<_>>();
                    for &(r, col, v) in &triplets {
                        let (i, j) = if transpose { (col, r) } else { (r, col) };
                        res[i] -= v * x[j];
                        scale[i] += (v * x[j]).abs();
                    }
                    res.iter()
                        .zip(&scale)
                        .map(|(r, s)| r.abs() / s)
                        .fold(0.0, f64::max)
                };
                let worst_res = backward_error(&x1);
                let faer_res = backward_error(&x2);
                let xmax = x2.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let diff = x1
                    .iter()
                    .zip(&x2)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / xmax;
                println!("{name}, c = {c:e}, transpose {transpose}, blocks of four {four}: residual {worst_res:.2e} (faer {faer_res:.2e}), |x − x_faer|/|x| {diff:.2e}");
                // Backward stable: 1e-12, or within 10× of the partial-pivoting
                // LU where the matrix itself costs that much (the slip case
                // at c = 1e5, where faer's own backward error is 7.9e-13).
                assert!(
                    worst_res < 1e-12f64.max(10.0 * faer_res),
                    "{name}, c = {c:e}, four {four}: residual {worst_res:.3e} (faer {faer_res:.3e})"
                );
                assert!(
                    diff < 1e-8,
                    "{name}, c = {c:e}, four {four}: differs from faer by {diff:.3e}"
                );
            }
        }
    }
}

/// Both linear solvers take the paper case to the same end state.
#[test]
fn linear_solvers_give_the_same_end_state() {
    let p = paper(0.01, 0.05, 100);
    let mut o = options(1e-6, 1e-6);
    o.linear_solver = transient::LinearSolverKind::BlockTridiagonalLu;
    let (block_lu, _) = run_to_steady(&p, &o);
    o.linear_solver = transient::LinearSolverKind::FaerSparseLu;
    let (faer, _) = run_to_steady(&p, &o);
    let da = block_lu
        .orientation
        .iter()
        .zip(&faer.orientation)
        .map(|(a, b)| (a.0 - b.0).amax())
        .fold(0.0, f64::max);
    let vmax = faer.velocity.iter().cloned().fold(0.0, f64::max);
    let dv = block_lu
        .velocity
        .iter()
        .zip(&faer.velocity)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / vmax;
    println!(
        "|dA| = {da:.3e}, |dv|/vmax = {dv:.3e}, t = {} vs {}",
        block_lu.time, faer.time
    );
    assert!(da < 1e-7, "{da:.3e}");
    assert!(dv < 1e-7, "{dv:.3e}");
}

/// An observer of every step: admissible node fields at each accepted step,
/// one call per step; a Break ends the run as interrupted, with the final
/// state delivered as the last snapshot.
#[test]
fn step_observer_sees_every_step_and_can_stop_the_run() {
    struct Steps {
        calls: usize,
        last_steps: usize,
        last_time: f64,
        worst_trace: f64,
        lowest: f64,
        stop_after: Option<usize>,
        snapshots: Vec<f64>,
    }
    impl transient::Observer for Steps {
        fn snapshot(&mut self, s: &Snapshot, _: &StepInfo) -> ControlFlow<()> {
            self.snapshots.push(s.time);
            ControlFlow::Continue(())
        }
        fn step(&mut self, state: &transient::StepState<'_>, info: &StepInfo) -> ControlFlow<()> {
            self.calls += 1;
            assert_eq!(
                info.steps,
                self.last_steps + 1,
                "one call per accepted step"
            );
            assert!(state.time > self.last_time);
            assert_eq!(state.time, info.time);
            self.last_steps = info.steps;
            self.last_time = state.time;
            for a in state.orientation {
                self.worst_trace = self.worst_trace.max((a.trace() - 1.0).abs());
                self.lowest = self.lowest.min(orientation::invariants(a).eigenvalues[0]);
            }
            assert_eq!(state.velocity[0], 0.0, "no slip");
            match self.stop_after {
                Some(n) if self.calls >= n => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        }
        fn wants_steps(&self) -> bool {
            true
        }
    }
    let new = |stop_after| Steps {
        calls: 0,
        last_steps: 0,
        last_time: 0.0,
        worst_trace: 0.0,
        lowest: 1.0,
        stop_after,
        snapshots: Vec::new(),
    };
    let p = paper(0.01, 0.05, 50);
    let o = options(1e-6, 1e-6);
    let mut all = new(None);
    let (fin, ending, stats) = run(&p, None, &o, &mut all).expect("run");
    assert_eq!(ending, Ending::Steady);
    assert_eq!(all.calls, stats.steps);
    assert_eq!(all.last_time, fin.time);
    assert_eq!(
        *all.snapshots.last().expect("snapshots"),
        fin.time,
        "final state delivered"
    );
    assert_eq!(
        all.snapshots.iter().filter(|&&t| t == fin.time).count(),
        1,
        "once"
    );
    println!(
        "{} steps: max |tr A − 1| = {:.3e}, smallest eigenvalue {:.3e}",
        all.calls, all.worst_trace, all.lowest
    );
    assert!(all.worst_trace < 1e-9);
    assert!(all.lowest >= -1e-10);

    let mut stop = new(Some(25));
    let (fin, ending, stats) = run(&p, None, &o, &mut stop).expect("run");
    assert_eq!(ending, Ending::Interrupted);
    assert_eq!(stop.calls, 25);
    assert_eq!(stats.steps, 25);
    assert_eq!(fin.time, stop.last_time);
    assert_eq!(
        *stop.snapshots.last().expect("snapshots"),
        fin.time,
        "final state delivered"
    );
}

/// A Break from a snapshot ends the run as interrupted and the final state
/// still arrives, once, as the last snapshot; so does the `t_end` state.
#[test]
fn final_state_is_the_last_snapshot() {
    let p = paper(0.01, 0.05, 30);
    let o = options(1e-6, 1e-6);
    let mut times = Vec::new();
    let (fin, ending, _) = run(&p, None, &o, &mut |s: &Snapshot, _: &StepInfo| {
        times.push(s.time);
        if s.time >= 1e-2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .expect("run");
    assert_eq!(ending, Ending::Interrupted);
    assert_eq!(*times.last().expect("snapshots"), fin.time);
    assert!(times[times.len() - 2] >= 1e-2 && times[times.len() - 2] <= fin.time);

    let mut o = options(1e-6, 1e-6);
    o.t_end = 1.0;
    let mut times = Vec::new();
    let (fin, ending, _) = run(&p, None, &o, &mut |s: &Snapshot, _: &StepInfo| {
        times.push(s.time);
        ControlFlow::Continue(())
    })
    .expect("run");
    assert_eq!(ending, Ending::TEnd);
    assert_eq!(fin.time, 1.0);
    assert_eq!(times.iter().filter(|&&t| t == 1.0).count(), 1, "{times:?}");
    assert_eq!(*times.last().expect("snapshots"), 1.0);
}

/// The in-plane unknowns (`A_xx, A_yy, A_xy`, with `A_zz = 1 − A_xx − A_yy`
/// and `A_xz = A_yz = 0`) solve the same semi-discrete system as all six
/// components from the isotropic start: the right-hand sides agree at
/// random in-plane states to round-off, both runs reach the steady solution,
/// and only the full set carries a trace error and out-of-plane components
/// (exactly zero here, since they obey a linear homogeneous law from zero).
#[test]
fn in_plane_unknowns_solve_the_full_system() {
    use transient::system::{Components, System};
    let p = paper(0.01, 0.05, 100);
    let full = System::with_components(&p, 1e-6, Components::Full);
    let plane = System::with_components(&p, 1e-6, Components::InPlane);
    assert_eq!((full.len(), plane.len()), (7 * 100 + 6, 4 * 100 + 3));
    let n = p.grid().cells();
    let mut worst: f64 = 0.0;
    for seed in 0..5u64 {
        // A flowing, in-plane, unit-trace state near the rest state.
        let mut rng = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1);
            (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let v: Vec<f64> = (0..=n)
            .map(|i| 0.01 * i as f64 / n as f64 + 1e-4 * next())
            .collect();
        let a: Vec<SymTensor> = (0..=n)
            .map(|_| {
                let (xx, yy, xy) = (
                    1.0 / 3.0 + 0.1 * next(),
                    1.0 / 3.0 + 0.1 * next(),
                    0.1 * next(),
                );
                SymTensor::from_components([xx, yy, 1.0 - xx - yy, xy, 0.0, 0.0])
            })
            .collect();
        let (yf, yp) = (full.layout().pack(&v, &a), plane.layout().pack(&v, &a));
        let (mut ff, mut fp) = (vec![0.0; yf.len()], vec![0.0; yp.len()]);
        full.rhs(&yf, &mut ff).expect("flows");
        plane.rhs(&yp, &mut fp).expect("flows");
        let scale = ff.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Every unknown of the in-plane set is one of the full set.
        for i in 0..=n {
            if let (Some(kf), Some(kp)) = (full.layout().velocity[i], plane.layout().velocity[i]) {
                worst = worst.max((ff[kf] - fp[kp]).abs() / scale);
            }
            if let (Some(kf), Some(kp)) =
                (full.layout().orientation[i], plane.layout().orientation[i])
            {
                for (m, c) in [0, 1, 3].into_iter().enumerate() {
                    worst = worst.max((ff[kf + c] - fp[kp + m]).abs() / scale);
                }
                // The full set's dA_zz/dt = −(dA_xx + dA_yy)/dt: the trace is conserved.
                let dtrace = ff[kf] + ff[kf + 1] + ff[kf + 2];
                worst = worst.max(dtrace.abs() / scale);
            }
        }
    }
    println!("largest relative difference of the right-hand sides: {worst:.3e}");
    assert!(worst < 1e-13, "{worst:.3e}");
    // Whole runs: both reach the steady solution within the run tolerance.
    for components in [Components::Full, Components::InPlane] {
        let mut o = options(1e-6, 1e-6);
        o.components = Some(components);
        let (fin, history) = run_to_steady(&p, &o);
        let (dv, da, _) = distance(&p, &fin);
        let trace = history
            .iter()
            .flat_map(|s| &s.orientation)
            .map(|a| (a.trace() - 1.0).abs())
            .fold(0.0, f64::max);
        println!("{components:?}: |dv|/vmax = {dv:.3e}, |dA| = {da:.3e}, |tr A − 1| ≤ {trace:.3e}");
        assert!(dv < 1e-5 && da < 1e-5, "{components:?}: {dv:.3e}, {da:.3e}");
        if components == Components::InPlane {
            assert!(trace <= 4.0 * f64::EPSILON, "{trace:.3e}");
        }
    }
}
