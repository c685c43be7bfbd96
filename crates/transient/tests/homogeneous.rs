//! The homogeneous scene (no space), Eq. (2.2) `dA/dt = P(A, L)` for a
//! constant `L`, against exact solutions and the steady incline without
//! diffusion.
//!
//! The references are exact. With `ψ = 0` the law is solved by
//! `A = B / tr B`, `dB/dt = L̃B + BL̃ᵀ`, `L̃ = W + λD` (differentiate:
//! `dA/dt = L̃A + AL̃ᵀ − A tr(L̃A + AL̃ᵀ) = WA − AW + λ(DA + AD) − 2λ(A:D)A`,
//! since `tr(WA) = 0`), so `A(t) = F A0 Fᵀ / tr(F A0 Fᵀ)` with
//! `F = exp(L̃ t)`: the affine deformation of rods by the effective gradient
//! `L̃` (Jeffery's orbits). The uniaxial case of slender rods is written out
//! by hand, and so are the equilibria of the extensions; the equilibrium of
//! simple shear is the steady incline's with `α = 0`.
//!
//! Run with `cargo test --release -p transient --test homogeneous`.

use model::{Geometry, Layer, Material};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use orientation::{
    homogeneous_equilibrium, invariants, GrainShape, Grid, HomogeneousFlow, NamedFlow,
    OrientationBalance, SymTensor, WallCondition,
};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};
use std::f64::consts::PI;
use std::ops::ControlFlow;
use transient::homogeneous::run_homogeneous;
use transient::{
    Ending, Observer, RunStats, Snapshot, StepInfo, StepState, TransientError, TransientOptions,
};

/// The paper's rounded shape (docs/model.md Sec. 8).
const PAPER: GrainShape = GrainShape {
    lambda: 0.8,
    psi: 0.25,
};

fn options(
    rtol: f64,
    steady_tolerance: f64,
    t_end: f64,
    snapshot_times: Vec<f64>,
) -> TransientOptions {
    TransientOptions {
        rtol,
        atol: 1e-3 * rtol,
        t_end,
        steady_tolerance,
        snapshot_times,
        ..Default::default()
    }
}

/// Every snapshot and, per step, `(t, scaled production)`.
#[derive(Default)]
struct Recorder {
    snapshots: Vec<Snapshot>,
    steps: Vec<(f64, f64)>,
}

impl Observer for Recorder {
    fn snapshot(&mut self, snapshot: &Snapshot, _info: &StepInfo) -> ControlFlow<()> {
        self.snapshots.push(snapshot.clone());
        ControlFlow::Continue(())
    }
    fn step(&mut self, state: &StepState<'_>, info: &StepInfo) -> ControlFlow<()> {
        self.steps.push((state.time, info.residual));
        ControlFlow::Continue(())
    }
    fn wants_steps(&self) -> bool {
        true
    }
}

/// Run and record; returns the final state, the ending, the stats and the record.
fn run_recorded(
    flow: &HomogeneousFlow,
    initial: Option<(f64, SymTensor)>,
    o: &TransientOptions,
) -> (SymTensor, Ending, RunStats, Recorder) {
    let mut rec = Recorder::default();
    let (fin, ending, stats) = run_homogeneous(flow, initial, o, &mut rec).expect("run succeeds");
    assert!(fin.velocity.is_empty() && fin.pressure.is_empty());
    assert_eq!(fin.orientation.len(), 1);
    // The final state is delivered once, last.
    assert_eq!(rec.snapshots.last(), Some(&fin));
    let n_final = rec.snapshots.iter().filter(|s| s.time == fin.time).count();
    assert_eq!(n_final, 1, "the final state is delivered exactly once");
    println!(
        "{:?}: t = {:.4}, {} steps, {} rhs, {} jacobians, {} factorisations, {:.1} ms",
        ending,
        fin.time,
        stats.steps,
        stats.rhs_evaluations,
        stats.jacobian_evaluations,
        stats.factorisations,
        stats.wall_time.as_secs_f64() * 1e3
    );
    assert_eq!(stats.unknowns, 6);
    assert!(stats.steps > 0 && stats.jacobian_evaluations > 0 && stats.factorisations > 0);
    (fin.orientation[0], ending, stats, rec)
}

/// Largest `|tr A − 1|` and smallest eigenvalue over a history.
fn admissibility(history: &[Snapshot]) -> (f64, f64) {
    history.iter().fold((0.0, f64::INFINITY), |(dt, ev), s| {
        let a = &s.orientation[0];
        let e = eigenvalues(a);
        (dt.max((a.trace() - 1.0).abs()), ev.min(e[0]))
    })
}

/// Eigenvalues, ascending.
fn eigenvalues(a: &SymTensor) -> [f64; 3] {
    let mut e: Vec<f64> = SymmetricEigen::new(a.to_matrix())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(f64::total_cmp);
    [e[0], e[1], e[2]]
}

/// `A(t) = F A0 Fᵀ / tr(F A0 Fᵀ)`, `F = exp((W + λD) t)`: the exact solution
/// for `ψ = 0` (module documentation).
fn affine_solution(flow: &HomogeneousFlow, a0: &SymTensor, t: f64) -> SymTensor {
    let effective = flow.vorticity() + flow.rate_of_deformation() * flow.shape.lambda;
    let f = (effective * t).exp();
    let b = f * a0.to_matrix() * f.transpose();
    SymTensor::from_matrix(&(b / b.trace()))
}

/// The incline of the paper (docs/model.md Sec. 8) with `α = 0`, 40 cells.
fn incline_without_diffusion(shape: GrainShape) -> Layer {
    let d = 1.9e-3;
    let h = 100.0 * d;
    let rheology = ShearRheology {
        friction: Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        anisotropy: Anisotropy {
            phi: 1.0,
            eta: -0.9,
        },
        diameter: d,
        solid_density: 2500.0,
    };
    Layer::new(
        Geometry::Incline {
            slope: 30f64.to_radians(),
            gravity: 9.81,
        },
        Material {
            bulk_density: 0.1,
            slip: 0.0,
            rheology,
            orientation: OrientationBalance {
                grid: Grid::clustered(h, 40, 0.9).expect("valid grid"),
                shape,
                alpha: 0.0,
                bed: WallCondition::jump_condition(0.05 * h, SymTensor::flat_bed()),
                top: WallCondition::ZeroFlux,
            },
        },
    )
}

/// The strain `rate · t` at which the per-step scaled production first
/// falls below `level`, interpolated log-linearly between steps (it decays
/// exponentially near the equilibrium).
fn strain_at_level(steps: &[(f64, f64)], level: f64, rate: f64) -> f64 {
    let k = steps
        .iter()
        .position(|&(_, r)| r < level)
        .expect("the level is reached");
    assert!(k > 0, "the first step is already below the level");
    let ((t0, r0), (t1, r1)) = (steps[k - 1], steps[k]);
    let s = (level.ln() - r0.ln()) / (r1.ln() - r0.ln());
    rate * (t0 + s * (t1 - t0))
}

#[test]
fn simple_shear_reaches_the_incline_bulk_equilibrium_independently_of_the_rate() {
    // Reference 1: the steady incline with α = 0 is the homogeneous model at
    // every height (docs/model.md Sec. 3); its bulk node is the equilibrium of
    // simple shear, by a Newton solve of a different code path.
    let incline = incline_without_diffusion(PAPER);
    let newton = steady::NewtonOptions {
        tolerance: 1e-13,
        ..Default::default()
    };
    let steady = steady::solve(&incline, &newton).expect("the incline flows");
    let bulk = steady.orientation[steady.orientation.len() / 2];
    // Reference 2: Newton on P(A, i⊗j) = 0 directly.
    let direct =
        homogeneous_equilibrium(&orientation::unit_simple_shear(), &PAPER).expect("exists");
    let references = (bulk.0 - direct.0).amax();
    println!("incline bulk vs homogeneous_equilibrium: {references:.2e}");
    // Both are converged Newton solutions of the same equations (the
    // incline's steps below 1e-13, the direct one to a residual of 1e-15).
    assert!(references < 1e-12, "{references:.2e}");

    let steady_tolerance = 1e-9;
    let rtol = 1e-8;
    // Snapshot strains 0.1 .. 100, then the same strains at rate 7.
    let strains: Vec<f64> = (1..=1000).map(|k| 0.1 * k as f64).collect();
    let mut runs = Vec::new();
    for rate in [1.0, 7.0] {
        let flow = HomogeneousFlow::named(NamedFlow::SimpleShear, rate, PAPER).unwrap();
        let times = strains.iter().map(|s| s / rate).collect();
        let o = options(rtol, steady_tolerance, 1e4 / rate, times);
        let (fin, ending, _, rec) = run_recorded(&flow, None, &o);
        assert_eq!(ending, Ending::Steady);
        // Distance to the equilibrium from the residual at the end state:
        // A − A_eq ≈ J⁻¹ P(A) to first order, so
        // |A − A_eq|_max ≤ ‖J⁻¹‖_∞ |P(A)|_max < ‖J⁻¹‖_∞ · rate · steady_tolerance;
        // a factor 2 covers the second-order term. This bound does not
        // involve rtol: the residual is evaluated at the state itself.
        let jac_inv = flow.jacobian(&bulk).try_inverse().expect("regular");
        let norm_inf = jac_inv
            .row_iter()
            .map(|r| r.abs().sum())
            .fold(0.0, f64::max);
        let bound = 2.0 * norm_inf * flow.relaxation_rate() * steady_tolerance;
        let residual_bound = norm_inf * flow.rhs(&fin).amax();
        let distance = (fin.0 - bulk.0).amax();
        println!(
            "rate {rate}: |A_end − A_bulk| = {distance:.2e} (first-order estimate {residual_bound:.2e}, bound {bound:.2e}), end strain {:.2}",
            rate * rec.snapshots.last().unwrap().time
        );
        assert!(distance < bound, "{distance:.2e} ≥ {bound:.2e}");
        let (trace_err, smallest) = admissibility(&rec.snapshots);
        assert!(
            trace_err < 1e-14 && smallest >= -1e-12,
            "{trace_err:.1e}, {smallest:.1e}"
        );
        runs.push((rate, rec));
    }
    // P(A, cL) = c P(A, L) for c > 0 (every term is linear in L, D' is
    // homogeneous of degree 1), so A_c(t) = A_1(c t): the two histories at
    // equal strain differ only by the integration errors, each a small
    // multiple of rtol (both runs take steps of equal strain to within the
    // initial-step heuristic, which is not rate invariant).
    let (rec1, rec7) = (&runs[0].1, &runs[1].1);
    let mut compared = 0;
    let mut history = 0.0f64;
    for a in &rec1.snapshots[..rec1.snapshots.len() - 1] {
        let s = a.time;
        let b = rec7
            .snapshots
            .iter()
            .find(|b| (b.time * 7.0 - s).abs() < 1e-12 * s)
            .expect("the same strain was requested at rate 7");
        history = history.max((a.orientation[0].0 - b.orientation[0].0).amax());
        compared += 1;
    }
    // The time to equilibrium scales as 1/rate: the strain at which the
    // scaled production falls below 1e-6 is the same.
    let strain1 = strain_at_level(&rec1.steps, 1e-6, 1.0);
    let strain7 = strain_at_level(&rec7.steps, 1e-6, 7.0);
    println!(
        "rate 1 vs 7: {compared} snapshots at equal strain differ by ≤ {history:.2e}; strain to 1e-6: {strain1:.4} vs {strain7:.4}"
    );
    assert!(compared > 100, "{compared} snapshots compared");
    // Measured 8e-9 and a relative 3e-6.
    assert!(history < 10.0 * rtol, "{history:.2e}");
    assert!(
        (strain1 - strain7).abs() < 1e-4 * strain1,
        "{strain1} vs {strain7}"
    );
}

#[test]
fn uniaxial_extension_of_slender_rods_follows_the_exact_alignment() {
    // λ = 1, ψ = 0, L = ε̇ diag(1, −1/2, −1/2) (W = 0, D = L), from I/3. By
    // symmetry A = diag(a, b, b) with b = (1 − a)/2, A:D = ε̇(a − b) =
    // ε̇(3a − 1)/2, and (2.2) reads
    //   da/dt = 2ε̇ a − 2(A:D) a = ε̇ a (2 − (3a − 1)) = 3ε̇ a (1 − a),
    // the logistic equation: a(t) = 1 / (1 + (1/a0 − 1) e^{−3ε̇t})
    // = 1 / (1 + 2 e^{−3ε̇t}) for a0 = 1/3, which tends to 1 (all rods
    // along x). (Also F A0 Fᵀ/tr with F = exp(Lt), checked below.)
    let rate = 2.0;
    let shape = GrainShape {
        lambda: 1.0,
        psi: 0.0,
    };
    let flow = HomogeneousFlow::named(NamedFlow::UniaxialExtension, rate, shape).unwrap();
    let exact_a = |t: f64| 1.0 / (1.0 + 2.0 * (-3.0 * rate * t).exp());
    // Steady end: scaled production 3ε̇ a(1 − a) / (sqrt(3/2) ε̇) < 1e-6 ⇔
    // 1 − a < 4.1e-7 ⇔ 2 e^{−3ε̇t} ≈ 4.1e-7 ⇔ ε̇t ≈ 5.1, t ≈ 2.6 s; the
    // snapshots every 0.01 s cover the whole approach.
    let rtol = 1e-8;
    let times = (1..=300).map(|k| 0.01 * k as f64).collect();
    let (fin, ending, _, rec) = run_recorded(&flow, None, &options(rtol, 1e-6, 100.0, times));
    assert_eq!(ending, Ending::Steady);
    let mut error = 0.0f64;
    let mut closed_forms = 0.0f64;
    for s in &rec.snapshots {
        let c = &s.orientation[0].0;
        let a = exact_a(s.time);
        let exact =
            SymTensor::from_components([a, (1.0 - a) / 2.0, (1.0 - a) / 2.0, 0.0, 0.0, 0.0]);
        error = error.max((c - exact.0).amax());
        // The off-diagonal components and the y–z symmetry are exact:
        // P_xy etc. vanish with A_xy etc., and y and z are treated alike.
        assert_eq!((c[3], c[4], c[5]), (0.0, 0.0, 0.0));
        assert_eq!(c[1], c[2]);
        let affine = affine_solution(&flow, &SymTensor::isotropic(), s.time);
        closed_forms = closed_forms.max((affine.0 - exact.0).amax());
    }
    println!(
        "uniaxial: {} snapshots, max |A − A_exact| = {error:.2e}, 1 − A_xx at the end (t = {:.3}) = {:.2e}",
        rec.snapshots.len(),
        rec.snapshots.last().unwrap().time,
        1.0 - fin.0[0]
    );
    assert!(closed_forms < 1e-14, "{closed_forms:.1e}");
    assert!(rec.snapshots.len() > 250);
    // The global error of the BDF at rtol on a solution of size 1.
    assert!(error < 10.0 * rtol, "{error:.2e}");
    // Fully aligned at the end.
    assert!(1.0 - fin.0[0] < 1e-6 && fin.0[1] < 1e-6, "{:?}", fin.0);
    let (trace_err, smallest) = admissibility(&rec.snapshots);
    assert!(
        trace_err < 1e-14 && smallest >= -1e-12,
        "{trace_err:.1e}, {smallest:.1e}"
    );
}

/// What [`jeffery_orbit`] measures.
#[derive(Debug)]
struct JefferyMeasures {
    /// `|T_measured − T| / T`.
    period_error: f64,
    /// `|t_1 − t_1,exact|` of the first sign change of `A_xy`.
    phase_error: f64,
    /// `max |A − A_exact|` over the snapshots.
    history: f64,
    /// `max |A·A − A|` (zero for `A = p⊗p` with `|p| = 1`).
    idempotency: f64,
    /// Largest magnitude of the two smallest eigenvalues (zero at rank one).
    small_eigenvalues: f64,
    /// Smallest eigenvalue.
    smallest: f64,
    /// `max |tr A − 1|`.
    trace_error: f64,
}

/// A rank-one start `p⊗p`, `p` at 30° from `x` in the `x`–`y` plane, in
/// simple shear at `γ̇ = 1.5` with `ψ = 0`, `λ = 0.8`, over 10.25 Jeffery
/// periods with snapshots every `T/800`, at `rtol` (`atol = 1e-3 rtol`).
///
/// `λ = (r_e² − 1)/(r_e² + 1) = 0.8` for `r_e = 3`. A = p⊗p stays rank one
/// (the ψ = 0 solution is `F A0 Fᵀ/tr`, module documentation), with
/// `p ∝ (r_e cos ω, sin ω, 0)`, `ω = ω0 − γ̇ r_e t/(r_e² + 1)`: Jeffery's
/// orbit, `tan φ = tan(ω)/r_e`. The rod returns after `ω` advances by 2π,
/// Jeffery's period `T = 2π(r_e + 1/r_e)/γ̇`; the tensor `p⊗p` (`p` and `−p`
/// are the same grain) after `T/2`. `A_xy = sin(2φ)/2` vanishes where `φ`,
/// and hence `ω`, is a multiple of π/2: four sign changes per period `T`,
/// equally spaced by `T/4` in time, the first at
/// `t_1 = ω0 (r_e² + 1)/(γ̇ r_e)`, `ω0 = atan(r_e tan φ0)`. Each is an
/// inflection of `A_xy` (`φ̈ ∝ sin 2φ = 0` there), so linear interpolation
/// between snapshots locates it to `O(Δt³)`.
fn jeffery_orbit(rtol: f64) -> JefferyMeasures {
    let r_e = 3.0f64;
    let shape = GrainShape {
        lambda: (r_e * r_e - 1.0) / (r_e * r_e + 1.0),
        psi: 0.0,
    };
    assert_eq!(shape.lambda, 0.8);
    let shear_rate = 1.5;
    let period = 2.0 * PI * (r_e + 1.0 / r_e) / shear_rate;
    let flow = HomogeneousFlow::named(NamedFlow::SimpleShear, shear_rate, shape).unwrap();
    let angle = 30f64.to_radians();
    let p = Vector3::new(angle.cos(), angle.sin(), 0.0);
    let a0 = SymTensor::from_matrix(&(p * p.transpose()));
    let t_end = 10.25 * period;
    let dt = period / 800.0;
    let times = (1..)
        .map(|k| k as f64 * dt)
        .take_while(|&t| t < t_end)
        .collect();
    let o = options(rtol, 1e-6, t_end, times);
    let (_, ending, _, rec) = run_recorded(&flow, Some((0.0, a0)), &o);
    // Tumbling never gets steady: the slowest rotation, at φ = 0, is
    // |φ̇| = γ̇/(r_e² + 1), a scaled production of order 0.1.
    assert_eq!(ending, Ending::TEnd);

    // Sign changes of A_xy, linearly interpolated.
    let xy: Vec<(f64, f64)> = rec
        .snapshots
        .iter()
        .map(|s| (s.time, s.orientation[0].0[3]))
        .collect();
    let crossings: Vec<f64> = xy
        .windows(2)
        .filter(|w| w[0].1 * w[1].1 < 0.0)
        .map(|w| w[0].0 - w[0].1 * (w[1].0 - w[0].0) / (w[1].1 - w[0].1))
        .collect();
    // 10.25 periods from t_1 ≈ 0.35 T/4: 41 crossings; the least-squares
    // slope of t_k against k is T/4.
    assert_eq!(crossings.len(), 41, "{crossings:?}");
    let n = crossings.len() as f64;
    let (kbar, tbar) = ((n - 1.0) / 2.0, crossings.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, t) in crossings.iter().enumerate() {
        sxy += (k as f64 - kbar) * (t - tbar);
        sxx += (k as f64 - kbar).powi(2);
    }
    let measured = 4.0 * sxy / sxx;
    let omega0 = (r_e * angle.tan()).atan();
    let first = omega0 * (r_e * r_e + 1.0) / (r_e * shear_rate);

    let (mut history, mut idempotency, mut small) = (0.0f64, 0.0f64, 0.0f64);
    for s in &rec.snapshots {
        let a = &s.orientation[0];
        history = history.max((a.0 - affine_solution(&flow, &a0, s.time).0).amax());
        let m = a.to_matrix();
        idempotency = idempotency.max((m * m - m).amax());
        let e = eigenvalues(a);
        small = small.max(e[0].abs()).max(e[1].abs());
    }
    let (trace_error, smallest) = admissibility(&rec.snapshots);
    let m = JefferyMeasures {
        period_error: (measured - period).abs() / period,
        phase_error: (crossings[0] - first).abs(),
        history,
        idempotency,
        small_eigenvalues: small,
        smallest,
        trace_error,
    };
    println!("Jeffery at rtol {rtol:.0e}: T = {period:.9}, measured {measured:.9}, {m:?}");
    m
}

#[test]
fn rank_one_state_tumbles_with_jefferys_period() {
    let rtol = 1e-8;
    let m = jeffery_orbit(rtol);
    // The period is the slope over 40 crossing intervals, each located to
    // the integration error: measured 2.5 rtol (5.5e-7 at rtol 1e-6, 2.2e-10
    // at 1e-10).
    assert!(m.period_error < 10.0 * rtol, "{m:?}");
    // The first crossing carries the linear interpolation's O(Δt³) error,
    // about (|φ̇|Δt)³/|φ̇| ≈ 1e-7 at the slow crossing (|φ̇| = γ̇/(r_e² + 1) =
    // 0.15/s, Δt = T/800 = 0.017 s), which the slope does not see (the
    // crossings repeat at the same place in the snapshot grid every T/4 =
    // 200 Δt).
    assert!(m.phase_error < 1e-6, "{m:?}");
    // The BDF does not keep rank one exactly: the in-plane small eigenvalue
    // drifts (A_zz stays exactly 0, its production being ∝ A_zz), with a
    // sign that depends on the step sequence, at a rate set by rtol and
    // atol = 1e-3 rtol (components pass through 0, where atol governs),
    // growing linearly over the 41 tumbles: measured +8.9e-6 at rtol 1e-8
    // (+5.7e-4 at 1e-6, −7.0e-8 at 1e-10). The history error is that defect.
    // So here the eigenvalue bound is the defect's, not the −1e-12 of the
    // relaxing flows.
    assert!(m.history < 1e4 * rtol, "{m:?}");
    assert!(m.idempotency < 1e4 * rtol, "{m:?}");
    assert!(m.small_eigenvalues < 1e4 * rtol, "{m:?}");
    assert!(m.smallest >= -1e4 * rtol, "{m:?}");
    assert!(m.trace_error < 1e-13, "{m:?}");
    // The errors are the integration's: 100 times the tolerances give more
    // than 10 times the errors (measured 22× and 64×).
    let coarse = jeffery_orbit(100.0 * rtol);
    assert!(coarse.period_error > 10.0 * m.period_error, "{coarse:?}");
    assert!(coarse.idempotency > 10.0 * m.idempotency, "{coarse:?}");
}

#[test]
fn pure_rotation_turns_a_rigidly_and_never_gets_steady() {
    // L = W = ω(i⊗j − j⊗i): D = 0, so D' = 0 and (2.2) is dA/dt = WA − AW,
    // solved by A = R A0 Rᵀ with R = exp(W t) (affine_solution with
    // L̃ = W). I/3 commutes with W and does not move, yet the flow does not
    // relax towards it: the run goes to t_end.
    let omega = 0.8;
    let w = Matrix3::new(0.0, omega, 0.0, -omega, 0.0, 0.0, 0.0, 0.0, 0.0);
    let flow = HomogeneousFlow::new(w, PAPER).unwrap();
    assert!(!flow.relaxes());
    let o = options(1e-8, 1e-6, 10.0, Vec::new());
    let (fin, ending, _, _) = run_recorded(&flow, None, &o);
    assert_eq!(ending, Ending::TEnd);
    assert_eq!(fin, SymTensor::isotropic());
    let a0 = SymTensor::flat_bed();
    let (fin, ending, _, rec) = run_recorded(&flow, Some((1.0, a0)), &o);
    assert_eq!(ending, Ending::TEnd);
    let mut error = 0.0f64;
    for s in &rec.snapshots {
        let exact = affine_solution(&flow, &a0, s.time - 1.0);
        error = error.max((s.orientation[0].0 - exact.0).amax());
    }
    println!("rotation: max |A − R A0 Rᵀ| = {error:.2e}");
    // A 9 s rotation at 0.8 rad/s, 1.1 turns: measured 1.8e-7 = 18 rtol.
    assert!(error < 100.0 * 1e-8, "{error:.2e}");
    assert!(rec.snapshots.first().unwrap().time > 1.0);
    assert!((fin.0 - affine_solution(&flow, &a0, 9.0).0).amax() < 1e-5);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut silent = |_: &Snapshot, _: &StepInfo| ControlFlow::Continue(());
    let o = TransientOptions::default();
    let shear = HomogeneousFlow::named(NamedFlow::SimpleShear, 1.0, PAPER).unwrap();
    // A flow built by hand with a NaN in L, or a zero L.
    for bad in [f64::NAN, f64::INFINITY] {
        let mut flow = shear;
        flow.gradient[(0, 1)] = bad;
        let r = run_homogeneous(&flow, None, &o, &mut silent);
        assert!(matches!(r, Err(TransientError::BadOption(_))), "{r:?}");
    }
    let zero = HomogeneousFlow {
        gradient: Matrix3::zeros(),
        shape: PAPER,
    };
    assert!(matches!(
        run_homogeneous(&zero, None, &o, &mut silent),
        Err(TransientError::BadOption(_))
    ));
    // Non-finite rates never make a flow.
    for rate in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
        assert!(HomogeneousFlow::named(NamedFlow::UniaxialExtension, rate, PAPER).is_err());
    }
    // Options, as `run` checks them, and t_end after t0.
    for o in [
        TransientOptions {
            rtol: f64::NAN,
            ..Default::default()
        },
        TransientOptions {
            t_end: 1.0,
            ..Default::default()
        },
    ] {
        let r = run_homogeneous(&shear, Some((2.0, SymTensor::isotropic())), &o, &mut silent);
        assert!(matches!(r, Err(TransientError::BadOption(_))), "{r:?}");
    }
    // Initial states: not finite, trace ≠ 1, a negative eigenvalue, t0 = ∞.
    let negative = SymTensor::from_components([1.2, -0.1, -0.1, 0.0, 0.0, 0.0]);
    for initial in [
        (
            0.0,
            SymTensor::from_components([f64::NAN, 0.5, 0.5, 0.0, 0.0, 0.0]),
        ),
        (
            0.0,
            SymTensor::from_components([0.5, 0.5, 0.5, 0.0, 0.0, 0.0]),
        ),
        (0.0, negative),
        (f64::INFINITY, SymTensor::isotropic()),
    ] {
        let r = run_homogeneous(&shear, Some(initial), &o, &mut silent);
        assert!(
            matches!(r, Err(TransientError::BadInitialState(_))),
            "{r:?}"
        );
    }
}

#[test]
fn an_interrupted_run_delivers_its_final_state_once() {
    let flow = HomogeneousFlow::named(NamedFlow::PlanarExtension, 1.0, PAPER).unwrap();
    let mut seen = Vec::new();
    let mut stop_at_third = |s: &Snapshot, _: &StepInfo| {
        seen.push(s.time);
        if seen.len() == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let times = vec![0.1, 0.2, 0.3, 0.4, 0.5];
    let o = options(1e-6, 1e-6, 100.0, times);
    let (fin, ending, _) = run_homogeneous(&flow, None, &o, &mut stop_at_third).unwrap();
    assert_eq!(ending, Ending::Interrupted);
    // Three requested snapshots, then the final state (the end of the step
    // that passed 0.3 s), once.
    assert_eq!(seen.len(), 4, "{seen:?}");
    assert_eq!(&seen[..3], &[0.1, 0.2, 0.3]);
    assert_eq!(seen[3], fin.time);
    assert!(fin.time >= 0.3 && fin.time < 0.4);
}

/// The admissible equilibrium of uniaxial extension at `|λ| > 0`, `ψ`:
/// `A = diag(a, b, b)`, `b = (1 − a)/2`, `A:D = ε̇(3a − 1)/2`,
/// `D' = sqrt(3/2) ε̇`, and `P_xx = 0` divided by `ε̇` reads
/// `2λa − λ(3a − 1)a − c(a − 1/3) = 0`, `c = sqrt(3/2) ψ`, i.e.
/// `3λa² − (3λ − c)a − c/3 = 0`, whose root in `[1/3, 1]` (the other one is
/// negative) is `a = [(3λ − c) + sqrt((3λ − c)² + 4λc)]/(6λ)`.
fn uniaxial_equilibrium(shape: &GrainShape) -> SymTensor {
    let (l, c) = (shape.lambda, 1.5f64.sqrt() * shape.psi);
    let a = ((3.0 * l - c) + ((3.0 * l - c).powi(2) + 4.0 * l * c).sqrt()) / (6.0 * l);
    SymTensor::from_components([a, (1.0 - a) / 2.0, (1.0 - a) / 2.0, 0.0, 0.0, 0.0])
}

/// The admissible equilibrium of planar extension at `λ > 0`, `ψ`:
/// `A = diag(a, b, 1 − a − b)`, `D = ε̇ diag(1, −1, 0)`, `D' = √2 ε̇`,
/// `A:D = ε̇ u` with `u = a − b`. `P_xx = P_yy = 0` divided by `2λε̇` read
/// `a(1 − u − κ) = −κ/3` and `b(1 + u + κ) = κ/3`, `κ = ψ√2/(2λ)`, so
/// `a = κ/(3(u + κ − 1))`, `b = κ/(3(u + κ + 1))` and `u = a − b` gives
/// `g(u) = u((u + κ)² − 1) − 2κ/3 = 0`. `a ≥ 0` needs `u > 1 − κ`; there
/// `g` rises from `g(max(1 − κ, 0)) < 0` to `g(1) = 4κ/3 + κ² > 0`: one
/// root, found by bisection.
fn planar_equilibrium(shape: &GrainShape) -> SymTensor {
    let kappa = shape.psi * 2f64.sqrt() / (2.0 * shape.lambda);
    let g = |u: f64| u * ((u + kappa).powi(2) - 1.0) - 2.0 * kappa / 3.0;
    let (mut lo, mut hi) = ((1.0 - kappa).max(0.0), 1.0);
    assert!(g(lo) < 0.0 && g(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let u = 0.5 * (lo + hi);
    let a = kappa / (3.0 * (u + kappa - 1.0));
    let b = kappa / (3.0 * (u + kappa + 1.0));
    SymTensor::from_components([a, b, 1.0 - a - b, 0.0, 0.0, 0.0])
}

#[test]
fn extensions_reach_their_closed_form_equilibria_admissibly() {
    // From I/3 and from the flat bed, with the paper's shape: the end state
    // within the residual bound of the closed-form equilibrium (as in the
    // simple shear test), tr A = 1 to round-off and the smallest eigenvalue
    // ≥ −1e-12 over the history (Sec. 2.2: the exact law keeps both). A
    // general gradient (rotation, stretching and a dilatation, tr L = 0.6)
    // is checked for admissibility and a steady end only.
    let rate = 1.3;
    let general = Matrix3::new(0.4, -1.3, 0.2, 0.8, -0.1, 0.6, -0.5, 0.9, 0.3);
    let cases = [
        (
            NamedFlow::UniaxialExtension.velocity_gradient(rate),
            Some(uniaxial_equilibrium(&PAPER)),
        ),
        (
            NamedFlow::PlanarExtension.velocity_gradient(rate),
            Some(planar_equilibrium(&PAPER)),
        ),
        (general, None),
    ];
    let steady_tolerance = 1e-9;
    let times: Vec<f64> = (1..=400).map(|k| 0.05 * k as f64).collect();
    for (l, equilibrium) in cases {
        let flow = HomogeneousFlow::new(l, PAPER).unwrap();
        for a0 in [SymTensor::isotropic(), SymTensor::flat_bed()] {
            let o = options(1e-8, steady_tolerance, 1e4, times.clone());
            let (fin, ending, _, rec) = run_recorded(&flow, Some((0.0, a0)), &o);
            assert_eq!(ending, Ending::Steady);
            let (trace_err, smallest) = admissibility(&rec.snapshots);
            println!(
                "L = {:?} from {:?}: |tr A − 1| ≤ {trace_err:.1e}, smallest eigenvalue {smallest:.3e}",
                l.as_slice(),
                a0.0.as_slice()
            );
            assert!(trace_err < 1e-13, "{trace_err:.1e}");
            assert!(smallest >= -1e-12, "{smallest:.3e}");
            if let Some(eq) = equilibrium {
                assert!(
                    flow.rhs(&eq).amax() < 1e-14,
                    "the closed form is a fixed point"
                );
                let jac_inv = flow.jacobian(&eq).try_inverse().expect("regular");
                let norm_inf = jac_inv
                    .row_iter()
                    .map(|r| r.abs().sum())
                    .fold(0.0, f64::max);
                let bound = 2.0 * norm_inf * flow.relaxation_rate() * steady_tolerance;
                let distance = (fin.0 - eq.0).amax();
                println!(
                    "  A_eq = {:?}, |A_end − A_eq| = {distance:.1e} (bound {bound:.1e})",
                    eq.0.as_slice()
                );
                assert!(distance < bound, "{distance:.2e} ≥ {bound:.2e}");
            }
        }
    }
}

/// The reflection `x → −x`: `A_xy` and `A_xz` change sign.
fn mirrored(a: &SymTensor) -> SymTensor {
    let c = a.0;
    SymTensor::from_components([c[0], c[1], c[2], -c[3], -c[4], c[5]])
}

/// A driven run: the final tensor and ending, and every step's
/// `(t, scaled production)`.
fn run_driven(
    flow: &HomogeneousFlow,
    table: &model::schedule::TimeTable,
    o: &TransientOptions,
) -> (SymTensor, Ending, Recorder) {
    let mut rec = Recorder::default();
    let (fin, ending, stats) =
        transient::homogeneous::run_homogeneous_driven(flow, Some(table), None, o, &mut rec)
            .expect("run succeeds");
    println!(
        "{ending:?}: t = {:.4}, {} steps, {} factorisations",
        fin.time, stats.steps, stats.factorisations
    );
    (fin.orientation[0], ending, rec)
}

#[test]
fn reversed_shear_ends_at_the_mirrored_equilibrium() {
    // Simple shear reversed (L → −L) after the law is steady: the reflection
    // x → −x maps the law for L onto the law for −L, so the equilibrium is
    // the mirrored one: θ → −θ, a_3 and ζ unchanged, A_xy → −A_xy. Both
    // ends are steady to the steady tolerance 1e-6 per unit strain; the
    // bound is ten times that.
    let flow = HomogeneousFlow::named(NamedFlow::SimpleShear, 1.0, PAPER).unwrap();
    // Snapshots every second through the reversal.
    let every_second: Vec<f64> = (51..=100).map(f64::from).collect();
    let o = options(1e-8, 1e-6, 400.0, every_second);
    let (forward, ending, _, _) =
        run_recorded(&flow, None, &options(1e-8, 1e-6, 400.0, Vec::new()));
    assert_eq!(ending, Ending::Steady);
    for (name, table) in [
        ("step at 50 s", vec![50.0, 50.0]),
        ("ramp over 50..60 s", vec![50.0, 60.0]),
    ] {
        let table = model::schedule::TimeTable::new(table, vec![1.0, -1.0]).unwrap();
        let (end, ending, rec) = run_driven(&flow, &table, &o);
        assert_eq!(ending, Ending::Steady, "{name}");
        let expected = mirrored(&forward);
        let gap = (end.0 - expected.0).amax();
        assert!(gap < 1e-5, "{name}: |A − mirrored A| = {gap:e}");
        let (i, j) = (invariants(&end), invariants(&forward));
        assert!(
            (i.theta + j.theta).abs() < 1e-4,
            "{name}: θ {} vs {}",
            i.theta,
            j.theta
        );
        assert!((i.nematic_order - j.nematic_order).abs() < 1e-5, "{name}");
        // Not steady before the reversal is over, though the law was.
        let first_steady = rec.steps.iter().find(|&&(_, r)| r < 1e-6).unwrap().0;
        assert!(first_steady < 50.0, "{name}: steady before the reversal");
        // The grains counter-rotate through a less ordered state: a_3
        // drops after the reversal and recovers.
        let changed = table.last_change();
        let lowest = rec
            .snapshots
            .iter()
            .filter(|s| s.time > 50.0)
            .map(|s| invariants(&s.orientation[0]).nematic_order)
            .fold(f64::INFINITY, f64::min);
        assert!(lowest < j.nematic_order - 0.01, "{name}: a_3 {lowest}");
        let after: Vec<(f64, f64)> = rec
            .steps
            .iter()
            .copied()
            .filter(|&(t, _)| t > changed)
            .collect();
        println!(
            "{name}: strain from the end of the reversal to the mirrored equilibrium {:.2}; \
             lowest a_3 after the reversal {lowest:.4} (steady {:.4})",
            strain_at_level(&after, 1e-6, 1.0) - changed,
            j.nematic_order
        );
    }
}

#[test]
fn a_constant_rate_scale_is_a_change_of_time() {
    // The law is rate-independent in strain: P(A, sL) = s P(A, L) for s > 0,
    // so with L(t) = 2 L the state at t is the unscaled state at 2t. The
    // bound is a hundred times rtol.
    let flow = HomogeneousFlow::named(NamedFlow::SimpleShear, 1.0, PAPER).unwrap();
    let times = vec![1.0, 2.0, 5.0];
    let doubled_times: Vec<f64> = times.iter().map(|t| 2.0 * t).collect();
    let o = |snapshots: Vec<f64>| options(1e-8, 1e-12, 10.0, snapshots);
    let (_, _, _, unscaled) = run_recorded(&flow, None, &o(doubled_times.clone()));
    let table = model::schedule::TimeTable::new(vec![0.0], vec![2.0]).unwrap();
    let (_, _, scaled) = run_driven(&flow, &table, &o(times.clone()));
    for (t, t2) in times.iter().zip(&doubled_times) {
        let at = |rec: &Recorder, t: f64| {
            rec.snapshots
                .iter()
                .find(|s| s.time == t)
                .map(|s| s.orientation[0])
                .unwrap()
        };
        let gap = (at(&scaled, *t).0 - at(&unscaled, *t2).0).amax();
        assert!(gap < 1e-6, "t = {t} s: |A(t; 2L) − A(2t; L)| = {gap:e}");
    }
}
