//! The annular orientation balance (docs/model.md Sec. 13.7) against a
//! manufactured solution built in Cartesian components: `div(κ grad A)` of
//! the Cartesian field `Q(θ) A(r) Qᵀ` is computed by finite differences in
//! `(x, y)` and rotated back into the local basis, so the curvature terms
//! (13.3) are not assumed anywhere but in the scheme under test.

use nalgebra::{DMatrix, DVector, Matrix3};
use orientation::*;

/// Gap `h = 1 m`, outer radius 3 m (inner 2 m): curvature `h/R_i = 1/2`,
/// strong enough that a wrong curvature term is an O(1) error.
const GAP: f64 = 1.0;
const OUTER: f64 = 3.0;
/// Diffusion coefficient (m²) and the two cylinders' jump coefficients (m·s).
const ALPHA: f64 = 0.1;
const NU_OUTER: f64 = 0.2;
const NU_INNER: f64 = 0.5;

/// The manufactured local components `(rr, θθ, zz, rθ, rz, θz)` at radius `r`:
/// smooth, unit trace, every part (spin 0, 1, 2) present.
fn local(r: f64) -> [f64; 6] {
    let rr = 1.0 / 3.0 + 0.10 * (2.0 * r + 0.3).sin();
    let tt = 1.0 / 3.0 + 0.08 * (1.5 * r - 0.2).cos();
    [
        rr,
        tt,
        1.0 - rr - tt,
        0.05 * (r + 1.0).sin(),
        0.03 * (2.5 * r).cos(),
        0.04 * (3.0 * r - 0.5).sin(),
    ]
}

/// The rate `D'(r)` (1/s), smooth and positive; `κ = α D'`.
fn rate(r: f64) -> f64 {
    1.0 + 0.5 * r.cos()
}

fn local_matrix(c: [f64; 6]) -> Matrix3<f64> {
    let [rr, tt, zz, rt, rz, tz] = c;
    Matrix3::new(rr, rt, rz, rt, tt, tz, rz, tz, zz)
}

/// Columns `e_r, e_θ, e_z` at the angle `θ`.
fn basis(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The Cartesian field `A(x, y) = Q A_loc(r) Qᵀ`.
fn cartesian(x: f64, y: f64) -> Matrix3<f64> {
    let q = basis(y.atan2(x));
    q * local_matrix(local(x.hypot(y))) * q.transpose()
}

/// Fourth-order central first and second differences of `f` along a line.
fn differences<T>(f: impl Fn(f64) -> T, step: f64) -> (T, T)
where
    T: std::ops::Add<Output = T>
        + std::ops::Sub<Output = T>
        + std::ops::Mul<f64, Output = T>
        + Copy,
{
    let (m2, m1, z, p1, p2) = (f(-2.0 * step), f(-step), f(0.0), f(step), f(2.0 * step));
    let first = (m2 - p2 + (p1 - m1) * 8.0) * (1.0 / (12.0 * step));
    let second = ((m2 + p2) * -1.0 + (m1 + p1) * 16.0 - z * 30.0) * (1.0 / (12.0 * step * step));
    (first, second)
}

/// `div(κ grad A) = κ ΔA + grad κ · grad A` of the Cartesian field at radius
/// `r` and angle `θ`, rotated into the local basis and written in the
/// layer's slots `[θθ, rr, zz, −rθ, θz, −rz]` (Sec. 13.1).
fn exact_operator(r: f64, theta: f64) -> Sym6 {
    let (x, y) = (r * theta.cos(), r * theta.sin());
    let step = 1e-3;
    let kappa = |x: f64, y: f64| ALPHA * rate(x.hypot(y));
    let (ax, axx) = differences(|s| cartesian(x + s, y), step);
    let (ay, ayy) = differences(|s| cartesian(x, y + s), step);
    let (kx, _) = differences(|s| kappa(x + s, y), step);
    let (ky, _) = differences(|s| kappa(x, y + s), step);
    let op = (axx + ayy) * kappa(x, y) + ax * kx + ay * ky;
    let q = basis(theta);
    slots(q.transpose() * op * q)
}

/// A local matrix (rows and columns `r, θ, z`) in the layer's slots.
fn slots(m: Matrix3<f64>) -> Sym6 {
    Sym6::from([
        m[(1, 1)],
        m[(0, 0)],
        m[(2, 2)],
        -m[(0, 1)],
        m[(1, 2)],
        -m[(0, 2)],
    ])
}

/// `dA/dr` of the local components in slots, by the same differences.
fn radial_derivative(r: f64) -> Sym6 {
    let (d, _) = differences(|s| local_matrix(local(r + s)), 1e-3);
    slots(d)
}

/// The jump condition (13.5) solved for the wall tensor that the
/// manufactured field satisfies: `A_s = A + ν D' ∂A/∂n`, `n = +e_r` at
/// `R_o`, `−e_r` at `R_i`.
fn wall_tensor(r: f64, nu: f64, outward: f64) -> SymTensor {
    SymTensor(slots(local_matrix(local(r))) + radial_derivative(r) * (nu * rate(r) * outward))
}

fn balance(cells: usize) -> OrientationBalance {
    let inner = OUTER - GAP;
    OrientationBalance {
        grid: Grid::clustered(GAP, cells, 0.5)
            .unwrap()
            .with_outer_radius(OUTER)
            .unwrap(),
        // No production: the balance is the diffusion alone.
        shape: GrainShape {
            lambda: 0.0,
            psi: 0.0,
        },
        alpha: ALPHA,
        bed: WallCondition::Jump {
            nu: NU_OUTER,
            wall: wall_tensor(OUTER, NU_OUTER, 1.0),
        },
        top: WallCondition::Jump {
            nu: NU_INNER,
            wall: wall_tensor(inner, NU_INNER, -1.0),
        },
    }
}

struct Errors {
    /// Largest interior `|R_i/V_i − div(κ grad A)(r_i)|` at the exact field.
    truncation: f64,
    /// Largest `|A_h − A|` of the discrete solution with the exact forcing.
    solution: f64,
    /// Largest `|tr R_i|` at the exact field, relative to the flux
    /// coefficient `α max D' R_o / Δ_min` (the scale of the cancelling terms).
    trace: f64,
    /// The truncation error of the scheme with its curvature sources taken
    /// out again (the radial part alone).
    without_sources: f64,
}

fn errors(cells: usize) -> Errors {
    let b = balance(cells);
    let g = &b.grid;
    let cyl = g.cylinder().expect("annular grid");
    let radii = cyl.node_radii();
    let exact: Vec<SymTensor> = radii
        .iter()
        .map(|&r| SymTensor(slots(local_matrix(local(r)))))
        .collect();
    let face_rates: Vec<f64> = cyl.face_radii().iter().map(|&r| rate(r)).collect();
    let mut residual = vec![Sym6::zeros(); cells + 1];
    let mut jac = vec![NodeJacobian::default(); cells + 1];
    b.evaluate(
        &exact,
        &vec![0.0; cells],
        &face_rates,
        &mut residual,
        Some(&mut jac),
    );
    // The angle of evaluation is arbitrary: the rotation back must undo it.
    let forcing: Vec<Sym6> = radii.iter().map(|&r| exact_operator(r, 0.7)).collect();
    let vols = cyl.volumes();
    let node_rates = g.face_to_nodes(&face_rates);
    let min_width = g.widths().iter().cloned().fold(f64::INFINITY, f64::min);
    let flux_scale = ALPHA * 1.5 * OUTER / min_width;
    let mut truncation: f64 = 0.0;
    let mut trace: f64 = 0.0;
    let mut without_sources: f64 = 0.0;
    for i in 0..=cells {
        let r = residual[i] / vols[i];
        let t = residual[i][0] + residual[i][1] + residual[i][2];
        trace = trace.max(t.abs() / flux_scale);
        if i > 0 && i < cells {
            truncation = truncation.max((r - forcing[i]).amax());
            let source =
                curvature_source(&exact[i]) * (ALPHA * node_rates[i] / (radii[i] * radii[i]));
            without_sources = without_sources.max((r - source - forcing[i]).amax());
        }
    }
    // The scheme is linear in A here (no production, given rates): the
    // discrete solution of R(A_h) = V f is A + J⁻¹ (V f − R(A)).
    let n = 6 * (cells + 1);
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut rhs = DVector::<f64>::zeros(n);
    for i in 0..=cells {
        for a in 0..6 {
            rhs[6 * i + a] = vols[i] * forcing[i][a] - residual[i][a];
            for c in 0..6 {
                m[(6 * i + a, 6 * i + c)] = jac[i].diag[(a, c)];
            }
            if i > 0 {
                m[(6 * i + a, 6 * (i - 1) + a)] = jac[i].lower;
            }
            if i < cells {
                m[(6 * i + a, 6 * (i + 1) + a)] = jac[i].upper;
            }
        }
    }
    let delta = m
        .lu()
        .solve(&rhs)
        .expect("the diffusion operator is invertible");
    Errors {
        truncation,
        solution: delta.amax(),
        trace,
        without_sources,
    }
}

#[test]
fn manufactured_cartesian_solution_converges_at_second_order() {
    let cells = [20, 40, 80, 160];
    let e: Vec<Errors> = cells.iter().map(|&n| errors(n)).collect();
    for (n, e) in cells.iter().zip(&e) {
        println!(
            "N = {n:4}: truncation {:.3e}, solution error {:.3e}, trace {:.1e}, \
             without the curvature sources {:.3e}",
            e.truncation, e.solution, e.trace, e.without_sources
        );
    }
    for w in e.windows(2) {
        let truncation_order = (w[0].truncation / w[1].truncation).log2();
        let solution_order = (w[0].solution / w[1].solution).log2();
        println!("orders: truncation {truncation_order:.3}, solution {solution_order:.3}");
        // Second order: the error quarters when the cells halve.
        assert!((truncation_order - 2.0).abs() < 0.1, "{truncation_order}");
        assert!((solution_order - 2.0).abs() < 0.1, "{solution_order}");
    }
    // The finest grid's error is far above the finite differences' (about
    // 1e-10 at the step 1e-3), so the orders measure the scheme.
    assert!(e[3].solution > 1e-7);
    // The trace: fluxes of unit-trace fields and traceless sources, zero to
    // round-off of the cancelling flux terms.
    assert!(e.iter().all(|e| e.trace < 1e-14), "trace not conserved");
    // The test sees the curvature terms: without them the scheme misses the
    // Cartesian operator by O(κ A/r²) on every grid, no smaller when refined.
    assert!(e[3].without_sources > 100.0 * e[3].truncation);
    assert!(e[3].without_sources > 0.9 * e[2].without_sources);
}

#[test]
fn annular_volumes_tile_the_annulus_and_bad_radii_are_refused() {
    let g = Grid::clustered(GAP, 37, 0.9)
        .unwrap()
        .with_outer_radius(OUTER)
        .unwrap();
    let c = g.cylinder().unwrap();
    let total: f64 = c.volumes().iter().sum();
    // ∫ r dr from R_i to R_o = (R_o² − R_i²)/2 = (9 − 4)/2.
    assert!((total - 2.5).abs() < 1e-14, "{total}");
    assert_eq!(c.inner_radius(), OUTER - GAP);
    assert!(Grid::clustered(GAP, 10, 0.5)
        .unwrap()
        .with_outer_radius(GAP)
        .is_err());
    assert!(Grid::clustered(GAP, 10, 0.5)
        .unwrap()
        .with_outer_radius(f64::NAN)
        .is_err());
    assert!(Grid::clustered(GAP, 10, 0.5).unwrap().cylinder().is_none());
}
