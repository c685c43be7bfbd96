//! Physics tests of the scenes of `model::Layer`: a plane Couette cell
//! between identical walls (driven by a shear stress or at a wall speed), a
//! prescribed velocity, the isotropic rheology, the orientation switched off,
//! the cost of each scene (state length and Jacobian non-zeros) and the
//! refusals of inconsistent scenes.
//!
//! Run with `cargo test --release -p rodflow-acceptance --test scenes -- --nocapture`
//! to see the measured numbers.
//!
//! # Tolerances
//!
//! - Steady against steady: [`TOL`], the Newton tolerance (largest update
//!   of the last iteration, 1e-10). Newton converges quadratically, so a
//!   converged iterate lies within about its last update of the discrete
//!   solution; two solutions of the same discrete equations differ by at
//!   most `2 TOL` per tensor component. A face rate depends on the face
//!   orientation through the steady inversion: its relative change is at
//!   most `K δA`, with `K = max_f Σ_k |∂D'_f/∂A_k| / D'_f` measured on the
//!   solution itself ([`rate_sensitivity`]).
//! - Transient against steady: [`END_STATE_TOL`] = 1e-5 = 10 × the
//!   transient's steady tolerance (1e-6), as in `hard_cases_transient.rs`
//!   and `crates/transient/tests/transient.rs`: the run stops once the
//!   scaled time derivative is below 1e-6, so the end state is within
//!   O(1e-6) of the fixed point; the BDF tolerances (rtol 1e-6, atol 1e-9)
//!   and the regularisation (O(ε²/D'²), ε = 1e-6 1/s, D' ≥ 1e-3 1/s) are
//!   smaller still.
//! - Round-off: identities that hold in exact arithmetic are checked at a
//!   few hundred ulps ([`ROUND_OFF`]), with the count of operations they
//!   accumulate where that matters (the velocity is a sum over `N` cells).

use model::{CouetteDrive, Geometry, Layer, Material, Physics, PhysicsError, VelocityField};
use orientation::{OrientationBalance, SymTensor, WallCondition};
use rheology::{Friction, FrictionLaw};
use rodflow_acceptance::{max_abs, newton_options, observed_orders, paper_scenario};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};
use std::ops::ControlFlow;
use steady::{SteadyError, SteadySolution};
use transient::system::{Components, System};
use transient::{Ending, Snapshot, StepInfo, TransientOptions};

/// Cells of every grid but the Bagnold ladder (50, 100, 200) and the
/// refusals (20); the whole binary takes about a second in release.
const CELLS: usize = 200;
/// The Newton tolerance of the shipped scenarios (`numerics.newton_tolerance`).
const TOL: f64 = 1e-10;
/// See the crate documentation.
const END_STATE_TOL: f64 = 1e-5;
/// Relative round-off allowance of a short chain of floating-point operations.
const ROUND_OFF: f64 = 1e-13;
/// Normal stress on the Couette cell's top wall (Pa).
const P: f64 = 100.0;

/// The paper's case (ᾱ = 0.01, ν̄ = 0.05 s, the printed ρ = 0.1 kg/m³) on `cells` cells.
fn incline(cells: usize) -> Layer {
    let mut s = paper_scenario("paper", 0.01, 0.05);
    s.numerics.cells = cells;
    assert_eq!(
        newton_options(&s).tolerance,
        TOL,
        "the shipped Newton tolerance"
    );
    rodflow::problem::layer(&s).expect("valid scenario")
}

fn newton() -> steady::NewtonOptions {
    newton_options(&paper_scenario("paper", 0.01, 0.05))
}

/// A plane Couette cell with the paper incline's grid (gap h = 100 d,
/// clustered toward both walls), grains, rheology and α, the normal stress
/// [`P`], and at both walls the incline's bed condition: the jump condition
/// with ν = ν̄ h, ν̄ = 0.05 s, toward the flat tensor.
fn couette(cells: usize, drive: CouetteDrive) -> Layer {
    let inc = incline(cells);
    couette_with_walls(cells, drive, inc.orientation.bed)
}

/// [`couette`] with the same condition `walls` at both walls.
fn couette_with_walls(cells: usize, drive: CouetteDrive, walls: WallCondition) -> Layer {
    let inc = incline(cells);
    Layer::new(
        Geometry::Couette {
            normal_stress: P,
            drive,
        },
        Material {
            bulk_density: inc.bulk_density,
            slip: 0.0,
            rheology: inc.rheology,
            orientation: OrientationBalance {
                bed: walls,
                top: walls,
                ..inc.orientation
            },
        },
    )
}

/// The two wall conditions of the Couette tests: the jump condition
/// (ν̄ = 0.05 s) and the fixed (Dirichlet, ν̄ = 0) flat tensor.
fn identical_walls() -> [(&'static str, WallCondition); 2] {
    let jump = incline(2).orientation.bed;
    assert!(matches!(jump, WallCondition::Jump { .. }));
    [
        ("jump walls", jump),
        ("fixed walls", WallCondition::Fixed(SymTensor::flat_bed())),
    ]
}

/// The Couette cell's shear stress: τ/P = tan 30°, the stress ratio of the
/// paper incline at every height, so the steady inversion at each face is
/// the incline's (same μ for the same A), which flows (checked by solving).
fn tau_30() -> f64 {
    P * 30f64.to_radians().tan()
}

/// Largest component difference of two orientation fields.
fn orientation_distance(a: &[SymTensor], b: &[SymTensor]) -> f64 {
    assert_eq!(a.len(), b.len());
    max_abs(a.iter().zip(b).map(|(x, y)| (x.0 - y.0).amax()))
}

/// Largest difference of two node fields relative to the largest |value| of `b`.
fn relative_distance(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    max_abs(a.iter().zip(b).map(|(x, y)| x - y)) / max_abs(b.iter().copied())
}

/// Mirror asymmetry of a node field of tensors: `max_i |A_i − A_{N−i}|`.
fn tensor_asymmetry(a: &[SymTensor]) -> f64 {
    let n = a.len() - 1;
    max_abs((0..=n).map(|i| (a[i].0 - a[n - i].0).amax()))
}

/// Mirror asymmetry of a face field relative to its largest |value|.
fn face_asymmetry(s: &[f64]) -> f64 {
    let n = s.len();
    max_abs((0..n).map(|f| s[f] - s[n - 1 - f])) / max_abs(s.iter().copied())
}

/// `K = max_f Σ_k |∂D'_f/∂A_k| / D'_f` at the solution's orientation: a
/// change `δ` of every component of the face orientation changes the face
/// rate by at most `K δ` relatively (first order).
fn rate_sensitivity(layer: &Layer, a: &[SymTensor], tau: f64) -> f64 {
    let faces = layer.steady_face_shear(a, tau).expect("flows");
    faces
        .iter()
        .map(|f| f.rate_gradient.iter().map(|g| g.abs()).sum::<f64>() / f.rate)
        .fold(0.0, f64::max)
}

fn solve(layer: &Layer) -> SteadySolution {
    steady::solve(layer, &newton()).unwrap_or_else(|e| panic!("steady solve: {e}"))
}

/// The transient's settings: the shipped scenarios' (rtol 1e-6, atol 1e-9,
/// ε = 1e-6 1/s, steady tolerance 1e-6), with a late enough `t_end`.
fn transient_options() -> TransientOptions {
    TransientOptions {
        t_end: 1e5,
        snapshot_times: vec![1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0],
        ..rodflow_acceptance::transient_options(&paper_scenario("paper", 0.01, 0.05))
    }
}

/// Run from rest to steady state; the final state and every snapshot.
fn run_to_steady(layer: &Layer) -> (Snapshot, Vec<Snapshot>) {
    let mut history = Vec::new();
    let start = std::time::Instant::now();
    let (fin, ending, stats) = transient::run(
        layer,
        None,
        &transient_options(),
        &mut |s: &Snapshot, _: &StepInfo| {
            history.push(s.clone());
            ControlFlow::Continue(())
        },
    )
    .expect("run succeeds");
    assert_eq!(ending, Ending::Steady, "{stats:?}");
    println!(
        "  transient: {} unknowns, {} steps, t = {:.3e} s, wall {:.2?}",
        stats.unknowns,
        stats.steps,
        fin.time,
        start.elapsed()
    );
    (fin, history)
}

/// 1. A Couette cell between identical walls: under the half-turn about the
///    mid-gap axis `(x, y) → (−x, h − y)` the shear `v'` keeps its sign, the
///    live components `A_xx, A_yy, A_zz, A_xy` are unchanged (`A_xy` picks
///    up `(−1)(−1)`), the walls swap (same ν, same flat `A_s`, which is
///    invariant) and the stress ratio τ/P is the same at every height. So
///    the steady state is invariant: `A(y) = A(h − y)` and `v'(y) = v'(h − y)`.
///    On a grid symmetric about mid-gap the discrete equations have the same
///    symmetry, and Newton's iterates from the (uniform) homogeneous start
///    keep it, so the asymmetry is bounded by `2 TOL` (each side within TOL
///    of the symmetric discrete solution).
///
///    With `α = 0` there is no diffusion and no wall condition: every node
///    obeys the homogeneous model, whose equilibrium does not depend on the
///    magnitude of `v'` (every term of (2.6) is proportional to `v'` or
///    `D'`), so `A` is `steady::bulk_orientation` everywhere, the face
///    inputs (A_f, τ/P, P) are the same at every face, so the rate is
///    uniform and the velocity linear.
#[test]
fn couette_between_identical_walls_is_symmetric_about_mid_gap() {
    let layer = couette(CELLS, CouetteDrive::ShearStress(tau_30()));
    let g = layer.grid().clone();
    let (n, h) = (g.cells(), g.height());
    // Grid::clustered maps ξ → 1 − ξ to y → h − y: y/h = ξ − c sin(2πξ)/(2π).
    let grid_asym = max_abs((0..=n).map(|i| g.nodes()[i] + g.nodes()[n - i] - h));
    println!("grid: max |y_i + y_(N−i) − h| = {grid_asym:.2e} m (h = {h} m)");
    assert!(grid_asym <= 4.0 * f64::EPSILON * h, "{grid_asym:e}");

    for (walls, condition) in identical_walls() {
        let layer = couette_with_walls(CELLS, CouetteDrive::ShearStress(tau_30()), condition);
        let s = solve(&layer);
        let k = rate_sensitivity(&layer, &s.orientation, tau_30());
        let a_asym = tensor_asymmetry(&s.orientation);
        let rate_asym = face_asymmetry(&s.shear_rate);
        // v(y) + v(h − y) = v(h): the mirror of a symmetric rate on a symmetric grid.
        let top = s.velocity[n];
        let v_asym = max_abs((0..=n).map(|i| s.velocity[i] + s.velocity[n - i] - top)) / top;
        println!(
            "Couette τ/P = tan 30°, {walls}, {n} cells: {} Newton iterations, top speed \
             {top:.6e} m/s, face rate from {:.4} to {:.4} 1/s; asymmetry: A {a_asym:.2e}, \
             v' {rate_asym:.2e} (relative), v {v_asym:.2e} (relative); K = {k:.3}",
            s.iterations,
            s.shear_rate.iter().copied().fold(f64::MAX, f64::min),
            s.shear_rate.iter().copied().fold(f64::MIN, f64::max),
        );
        assert!(a_asym <= 2.0 * TOL, "{walls}: {a_asym:e}");
        assert!(
            rate_asym <= k * 2.0 * TOL + ROUND_OFF,
            "{walls}: {rate_asym:e}"
        );
        assert!(
            v_asym <= k * 2.0 * TOL + n as f64 * f64::EPSILON,
            "{walls}: {v_asym:e}"
        );
        // The walls matter: the profile is not uniform (else the test is void).
        assert!(
            spread(&s.shear_rate) > 0.1,
            "{walls}: {}",
            spread(&s.shear_rate)
        );
    }

    // α = 0, from the isotropic state (so Newton has to find the equilibrium).
    let mut homogeneous = layer;
    homogeneous.orientation.alpha = 0.0;
    let bulk = steady::bulk_orientation(&homogeneous).expect("equilibrium");
    let s = steady::solve_from(&homogeneous, vec![SymTensor::isotropic(); n + 1], &newton())
        .expect("converges");
    let da = max_abs(s.orientation.iter().map(|a| (a.0 - bulk.0).amax()));
    let k = rate_sensitivity(&homogeneous, &s.orientation, tau_30());
    let rate_spread = spread(&s.shear_rate);
    let top = s.velocity[n];
    let linear = max_abs(
        g.nodes()
            .iter()
            .zip(&s.velocity)
            .map(|(y, v)| v - top * y / h),
    ) / top;
    println!(
        "α = 0: {} Newton iterations from I/3, max |A − A_bulk| = {da:.2e}, rate spread \
         {rate_spread:.2e}, departure from a linear v {linear:.2e} (relative)",
        s.iterations
    );
    assert!(s.iterations > 1, "Newton had something to do");
    assert!(da <= TOL, "{da:e}");
    assert!(rate_spread <= k * 2.0 * TOL + ROUND_OFF, "{rate_spread:e}");
    assert!(
        linear <= k * 2.0 * TOL + n as f64 * f64::EPSILON,
        "{linear:e}"
    );
}

/// `(max − min)/max` of a positive field.
fn spread(x: &[f64]) -> f64 {
    let max = x.iter().copied().fold(f64::MIN, f64::max);
    let min = x.iter().copied().fold(f64::MAX, f64::min);
    (max - min) / max
}

/// The face shear stress `σ_xy = p μ(I) S(A_f)` of the steady face rates,
/// recomputed from the rheology (Eq. 3.2 in simple shear, docs/model.md Sec. 4):
/// `S = φ D̄_xy [1 + η (A_xx + A_yy)]`, `c = φ η D̄_xy (2/3) A_xy` with
/// `D̄_xy = 1/√2`, and the pressure closure `p (1 − μ c) = P` at the face
/// rate `D' = v'/√2`.
fn face_stresses(layer: &Layer, s: &SteadySolution) -> Vec<f64> {
    let r = &layer.rheology;
    (0..layer.grid().cells())
        .map(|f| {
            let af = SymTensor((s.orientation[f].0 + s.orientation[f + 1].0) * 0.5);
            let (sf, _) = r.shear_factor(FRAC_1_SQRT_2, &af);
            let (c, _) = r.normal_factor(FRAC_1_SQRT_2, &af);
            let closure = r
                .pressure_closure(layer.top_normal_stress(), s.shear_rate[f] / SQRT_2, c)
                .expect("closure");
            closure.pressure * closure.friction * sf
        })
        .collect()
}

/// 2. A Couette cell driven at a wall speed `U`: the secant on `ln τ`
///    accepts `|ln(v(h)/U)| < 1e-11`, so `|v(h)/U − 1| ≤ 1e-11`; the face
///    stress recomputed from the rheology at the steady rates is the
///    solution's τ at every face (the momentum balance with `g = 0`), to the
///    round-off of the inversion and the closure. Driving by that τ solves
///    the same discrete equations (Newton at that τ, from another start):
///    `A` within `2 TOL`, and `v` within `K 2 TOL` relatively.
///
///    With the isotropic rheology (η = 0, φ = 1) and α = 0 it is exact:
///    `σ_xy = p μ φ D̄_xy` and `σ_yy = −p`, so `p = P` and μ are the same at
///    every height, the rate is uniform, `v' = U/h`, `|D| = U/(√2 h)`,
///    `I = |D| d / sqrt(P/ρ_s)` and `τ = P μ(I) φ/√2`. The secant's miss
///    `1e-11` in `ln U` is at most `1e-11` in `ln τ`, since
///    `d ln τ / d ln U = d ln μ / d ln I = μ_1 I/μ < 1`.
#[test]
fn couette_at_a_wall_speed_has_the_speed_and_a_uniform_stress() {
    let u = 0.5;
    let layer = couette(CELLS, CouetteDrive::Speed(u));
    let n = CELLS;
    let s = solve(&layer);
    let tau = s.top_shear_stress.expect("τ is solved for");
    let speed_miss = (s.velocity[n] / u - 1.0).abs();
    let sigma = face_stresses(&layer, &s);
    let stress_miss = max_abs(sigma.iter().map(|x| x / tau - 1.0));
    println!(
        "Couette at U = {u} m/s: τ = {tau:.9} Pa (τ/P = {:.6}), {} Newton iterations in all; \
         |v(h)/U − 1| = {speed_miss:.2e}, max |σ_f/τ − 1| = {stress_miss:.2e}",
        tau / P,
        s.iterations
    );
    assert!(speed_miss <= 1e-11 * (1.0 + 1e-11), "{speed_miss:e}");
    assert!(stress_miss <= ROUND_OFF, "{stress_miss:e}");
    assert_eq!(s.velocity[0], 0.0, "no slip at the fixed wall");

    // Driven by that τ instead.
    let by_stress = couette(CELLS, CouetteDrive::ShearStress(tau));
    let t = solve(&by_stress);
    let k = rate_sensitivity(&layer, &s.orientation, tau);
    let da = orientation_distance(&t.orientation, &s.orientation);
    let dv = relative_distance(&t.velocity, &s.velocity);
    println!("driven by τ: |ΔA| = {da:.2e}, |Δv|/U = {dv:.2e} (K = {k:.3})");
    assert!(da <= 2.0 * TOL, "{da:e}");
    assert!(dv <= k * 2.0 * TOL + ROUND_OFF, "{dv:e}");
    assert_eq!(t.top_shear_stress, Some(tau));

    // Isotropic, α = 0: exact.
    let mut iso = couette(CELLS, CouetteDrive::Speed(u)).isotropic();
    iso.orientation.alpha = 0.0;
    let s = solve(&iso);
    let r = &iso.rheology;
    let h = iso.height();
    let inertia = u / (SQRT_2 * h) * r.diameter / (P / r.solid_density).sqrt();
    let Friction::Power(law) = r.friction else {
        panic!("the paper's power law")
    };
    let mu = r.friction.friction(inertia);
    let exact_tau = P * mu * r.anisotropy.phi / SQRT_2;
    let tau = s.top_shear_stress.expect("τ");
    let tau_miss = (tau / exact_tau - 1.0).abs();
    let v_miss = max_abs(
        iso.grid()
            .nodes()
            .iter()
            .zip(&s.velocity)
            .map(|(y, v)| v - u * y / h),
    ) / u;
    println!(
        "isotropic, α = 0: I = {inertia:.6e}, μ = {mu:.6}, τ = {exact_tau:.9} Pa; \
         |τ/τ_exact − 1| = {tau_miss:.2e}, max |v − U y/h|/U = {v_miss:.2e}"
    );
    assert!(law.mu_1 * inertia / mu < 1.0);
    assert!(tau_miss <= 1e-11 + ROUND_OFF, "{tau_miss:e}");
    assert!(v_miss <= 1e-11 + n as f64 * f64::EPSILON, "{v_miss:e}");
    for p in &s.pressure {
        assert!((p / P - 1.0).abs() <= ROUND_OFF, "p = {p}");
    }
}

/// The node pressures the transient reports (`System::node_pressure`: the
/// closure `p (1 − μ(I) c(A_i)) = N(y_i)` at the node rate, the
/// volume-weighted mean of the adjacent face rates, `D̄_xy = 1/√2` up to
/// O(ε²)) evaluated on a steady solution. The steady solver's own node
/// pressure inverts at the node instead; the two differ by the
/// discretisation (O(Δ) at the end nodes, whose rate is the single face's).
fn node_closure_pressure(layer: &Layer, st: &SteadySolution) -> Vec<f64> {
    let g = layer.grid();
    let rate: Vec<f64> = st.shear_rate.iter().map(|s| s / SQRT_2).collect();
    let rate = g.face_to_nodes(&rate);
    g.nodes()
        .iter()
        .zip(&rate)
        .zip(&st.orientation)
        .map(|((&y, &r), a)| {
            let (c, _) = layer.rheology.normal_factor(FRAC_1_SQRT_2, a);
            layer
                .rheology
                .pressure_closure(layer.normal_load(y), r, c)
                .expect("closure")
                .pressure
        })
        .collect()
}

/// Largest differences of a transient end state to a steady solution:
/// velocity relative to its maximum, orientation absolute, pressure
/// relative to its maximum (against the node closure at the steady state,
/// [`node_closure_pressure`], the quantity the transient reports), and the
/// relative difference of that closure to the steady solver's pressure.
fn end_state_distance(layer: &Layer, fin: &Snapshot, st: &SteadySolution) -> [f64; 4] {
    let closure = node_closure_pressure(layer, st);
    [
        relative_distance(&fin.velocity, &st.velocity),
        orientation_distance(&fin.orientation, &st.orientation),
        relative_distance(&fin.pressure, &closure),
        relative_distance(&closure, &st.pressure),
    ]
}

/// 3. A transient Couette cell from rest (`v = 0` but for the moving wall,
///    `A = I/3`) reaches the steady solver's state on the same grid, for
///    both drives and both wall conditions, to [`END_STATE_TOL`] (the
///    pressure against the node closure the transient reports, see
///    [`node_closure_pressure`]). At the steady end the face stresses are
///    uniform: the run stops at `|dv_i/dt| < 1e-6 a` with `a = P/(ρ h)`, and
///    `ρ vol_i dv_i/dt = σ_{i+1/2} − σ_{i−1/2}`, so neighbouring faces differ
///    by less than `1e-6 P vol_i/h` and any two by less than `1e-6 P`; their
///    common value is the steady τ to `END_STATE_TOL P` (it is set by `A`
///    and the rates, each within that). Between identical walls the end
///    state is symmetric like the steady one, within `2 END_STATE_TOL`. The
///    start from rest is not mirror-symmetric: the velocity diffuses in from
///    the driven wall for a few momentum times `ρ h²/(p μ/D') ≈ 1e-4 s`,
///    and meanwhile the orientation near that wall moves first (with fixed
///    walls its first cells relax toward `A_s` at the rate `α D'/Δ²`,
///    ~10⁴ D' in the clustered end cells, while the far wall is still at
///    rest: measured asymmetries up to 8e-2 at 1e-4 s). Once the velocity
///    follows `A` the dynamics is mirror-equivariant and the asymmetry must
///    not grow: non-increasing from snapshot to snapshot.
#[test]
fn transient_couette_reaches_the_steady_state_and_stays_symmetric() {
    let u = 0.5;
    let drives = [CouetteDrive::ShearStress(tau_30()), CouetteDrive::Speed(u)];
    for ((walls, condition), drive) in identical_walls()
        .into_iter()
        .flat_map(|w| drives.map(|d| (w, d)))
    {
        let layer = couette_with_walls(CELLS, drive, condition);
        println!("{walls}, {drive:?}:");
        let st = solve(&layer);
        let (fin, history) = run_to_steady(&layer);
        let [dv, da, dp, closure] = end_state_distance(&layer, &fin, &st);
        let asym = tensor_asymmetry(&fin.orientation);
        let asymmetries: Vec<f64> = history
            .iter()
            .map(|s| tensor_asymmetry(&s.orientation))
            .collect();
        let history_asym: Vec<String> = history
            .iter()
            .zip(&asymmetries)
            .map(|(s, a)| format!("t = {:.0e} s: {a:.1e}", s.time))
            .collect();
        let sys = System::new(&layer, transient_options().regularisation);
        let y = sys.layout().pack(&fin.velocity, &fin.orientation);
        let sigma = sys.face_stress(&y).expect("flows");
        let tau = st.top_shear_stress.expect("τ");
        let stress_spread = max_abs(sigma.iter().map(|x| x - tau)) / P;
        println!(
            "  |dv|/vmax = {dv:.2e}, |dA| = {da:.2e}, |dp|/pmax = {dp:.2e} (node closure vs \
             steady inversion {closure:.2e}); asymmetry of A at \
             the end {asym:.2e}; max |σ_f − τ|/P = {stress_spread:.2e}; history asymmetry \
             {history_asym:?}"
        );
        assert!(dv <= END_STATE_TOL, "{dv:e}");
        assert!(da <= END_STATE_TOL, "{da:e}");
        assert!(dp <= END_STATE_TOL, "{dp:e}");
        assert!(asym <= 2.0 * END_STATE_TOL, "{asym:e}");
        // Made in the first milliseconds, while the velocity diffuses in from
        // the driven wall; not amplified afterwards.
        assert!(
            asymmetries.windows(2).all(|w| w[1] <= w[0]),
            "{history_asym:?}"
        );
        assert!(stress_spread <= END_STATE_TOL, "{stress_spread:e}");
    }
}

/// 4. A prescribed velocity: the paper incline's coupled steady velocity.
///    The coupled Newton solves `R(A, v'(A)) = 0` with the face rate
///    `v'_f = √2 D'_f(A_f)` of the inversion; the velocity is integrated from
///    those rates, `v_{f+1} = v_f + v'_f Δ_f`, so the prescribed face rate
///    `(v_{f+1} − v_f)/Δ_f` is the same `v'_f` (to the round-off of one
///    addition of `v'_f Δ_f` to `v_f`, relative `ε v_f/(v'_f Δ_f)`), and
///    `D' = |v'|/√2` too. The converged coupled `A*` is thus a root of the
///    prescribed problem `R(A, v'_fixed) = 0`, and Newton on it converges to
///    the same root: within `2 TOL`. The transient at that velocity from
///    `A = I/3` reaches it to [`END_STATE_TOL`].
#[test]
fn prescribed_velocity_gives_the_coupled_orientation() {
    let coupled = incline(CELLS);
    let c = solve(&coupled);
    let prescribed = coupled
        .clone()
        .with_physics(Physics {
            orientation: true,
            velocity: VelocityField::Prescribed(c.velocity.clone()),
        })
        .expect("consistent");
    let p = solve(&prescribed);
    // Round-off of v'_f → v_{f+1} = v_f + v'_f Δ_f → (v_{f+1} − v_f)/Δ_f: the
    // sum rounds by ε |v_{f+1}| (and the product, difference and quotient by
    // ε |v'_f| each), so |Δv'_f| ≤ ε |v_{f+1}|/Δ_f + 3 ε |v'_f|; measured
    // against twice that.
    let widths = coupled.grid().widths();
    let worst_rate = (0..CELLS)
        .map(|f| {
            let bound =
                f64::EPSILON * (c.velocity[f + 1].abs() / widths[f] + 3.0 * c.shear_rate[f]);
            (p.shear_rate[f] - c.shear_rate[f]).abs() / bound
        })
        .fold(0.0, f64::max);
    let d_rate = relative_distance(&p.shear_rate, &c.shear_rate);
    let da = orientation_distance(&p.orientation, &c.orientation);
    println!(
        "prescribed velocity, {CELLS} cells: {} Newton iterations (coupled {}); \
         |Δv'|/max v' = {d_rate:.2e} (at most {worst_rate:.2} of the round-off bound), \
         |ΔA| = {da:.2e}",
        p.iterations, c.iterations
    );
    assert_eq!(p.velocity, c.velocity);
    assert_eq!(p.top_shear_stress, None, "momentum is not solved");
    assert!(worst_rate <= 2.0, "{worst_rate}");
    assert!(da <= 2.0 * TOL, "{da:e}");

    // The transient at that velocity (state: orientation only), from A = I/3.
    let (fin, _) = run_to_steady(&prescribed);
    let [dv, da, dp, closure] = end_state_distance(&prescribed, &fin, &p);
    let da_coupled = orientation_distance(&fin.orientation, &c.orientation);
    println!(
        "  transient: |dv|/vmax = {dv:.2e}, |dA| = {da:.2e} (to the coupled: {da_coupled:.2e}), \
         |dp|/pmax = {dp:.2e} (steady closure vs inversion {closure:.2e})"
    );
    assert!(dp <= END_STATE_TOL, "{dp:e}");
    assert_eq!(fin.velocity, c.velocity, "the velocity stays as prescribed");
    assert!(da <= END_STATE_TOL, "{da:e}");
    assert!(da_coupled <= END_STATE_TOL + 2.0 * TOL, "{da_coupled:e}");
}

/// 5. The isotropic incline (η = 0): the stress does not depend on `A`, so
///    the steady face rates are the isotropic inversion's whatever `A` is,
///    and the velocity is `Layer::isotropic_velocity(0)` (the same
///    operations: equal to round-off). With φ = 1 and β = 1 that is the
///    discrete Bagnold profile (docs/model.md Sec. 5; as `exact.rs`): the face
///    rates are exact and the integration is the midpoint rule, second
///    order. The orientation is the one of a prescribed velocity equal to
///    that velocity (same face rates, as in test 4): within `2 TOL`. With
///    the orientation off the velocity is the same (the same inversion at
///    `A = I/3`, which η = 0 ignores), the steady solution has no
///    orientation, and the transient, whose state is the velocities of the
///    nodes above the bed only, reaches it.
#[test]
fn isotropic_incline_is_bagnold_and_needs_no_orientation() {
    let paper = incline(CELLS);
    let iso = paper.clone().isotropic();
    assert!(!iso.feedback());
    let s = solve(&iso);
    let exact_discrete = iso.isotropic_velocity(0.0).expect("flows");
    let dv = relative_distance(&s.velocity, &exact_discrete);
    println!("isotropic incline: |v − isotropic_velocity|/vmax = {dv:.2e}");
    assert!(dv <= ROUND_OFF, "{dv:e}");

    // Bagnold: v(y) = (2/3) √2 I_0 sqrt(ρ g cos γ/ρ_s)/d (h^{3/2} − (h − y)^{3/2}).
    let Geometry::Incline { slope, gravity } = iso.geometry else {
        panic!("an incline")
    };
    let r = &iso.rheology;
    let Friction::Power(law) = r.friction else {
        panic!("the paper's power law")
    };
    assert_eq!(
        (r.anisotropy.eta, r.anisotropy.phi, law.beta),
        (0.0, 1.0, 1.0)
    );
    let mut errors = Vec::new();
    for cells in [50, 100, 200] {
        let layer = incline(cells).isotropic();
        let h = layer.height();
        let load = layer.bulk_density * gravity * slope.cos();
        let i0 = (SQRT_2 * slope.tan() - law.mu_s) / law.mu_1;
        let bagnold = |y: f64| {
            2.0 / 3.0 * SQRT_2 * i0 * (load / r.solid_density).sqrt() / r.diameter
                * (h.powf(1.5) - (h - y).powf(1.5))
        };
        let v = layer.isotropic_velocity(0.0).expect("flows");
        let err = max_abs(
            layer
                .grid()
                .nodes()
                .iter()
                .zip(&v)
                .map(|(&y, v)| v - bagnold(y)),
        ) / bagnold(h);
        errors.push(err);
    }
    let orders = observed_orders(&errors);
    println!("Bagnold: relative max errors {errors:?} on 50, 100, 200 cells, orders {orders:.3?}");
    assert!(errors[2] < 1e-4);
    for p in orders {
        assert!((1.8..=2.2).contains(&p), "observed order {p}");
    }

    // The prescribed-velocity orientation for that velocity (anisotropic
    // rheology: with a prescribed velocity it is not used).
    let prescribed = paper
        .clone()
        .with_physics(Physics {
            orientation: true,
            velocity: VelocityField::Prescribed(exact_discrete.clone()),
        })
        .expect("consistent");
    let p = solve(&prescribed);
    let da = orientation_distance(&p.orientation, &s.orientation);
    println!("orientation of the prescribed Bagnold velocity vs isotropic steady: {da:.2e}");
    assert!(da <= 2.0 * TOL, "{da:e}");

    // Orientation off: η is set to 0 by with_physics.
    let off = paper
        .with_physics(Physics {
            orientation: false,
            velocity: VelocityField::Momentum,
        })
        .expect("consistent");
    assert_eq!(off.rheology.anisotropy.eta, 0.0);
    let o = solve(&off);
    assert!(o.orientation.is_empty());
    let dv = relative_distance(&o.velocity, &s.velocity);
    let dp = relative_distance(&o.pressure, &s.pressure);
    println!("orientation off: |Δv|/vmax = {dv:.2e}, |Δp|/pmax = {dp:.2e}");
    assert!(dv <= ROUND_OFF && dp <= ROUND_OFF, "{dv:e} {dp:e}");
    assert_eq!(o.iterations, 0, "no Newton without orientation");

    // The transient: velocities above the bed only (no slip: v_0 = 0 is not an unknown).
    assert_eq!(System::new(&off, 1e-6).len(), CELLS);
    let (fin, _) = run_to_steady(&off);
    let dv = relative_distance(&fin.velocity, &o.velocity);
    let dp = relative_distance(&fin.pressure, &o.pressure);
    println!("  transient, orientation off: |dv|/vmax = {dv:.2e}, |dp|/pmax = {dp:.2e}");
    assert!(dv <= END_STATE_TOL, "{dv:e}");
    assert!(dp <= END_STATE_TOL, "{dp:e}");
    assert!(
        fin.orientation.iter().all(|a| *a == SymTensor::isotropic()),
        "I/3 stands in"
    );
}

/// 6. Cost counts on `N` = [`CELLS`] cells (nodes `0..=N`), from the layout
///    and the pattern of `transient/src/system.rs`, with `c` orientation
///    unknowns per node: `c = 3` in-plane (`A_xx, A_yy, A_xy`; the default
///    from rest with walls without out-of-plane components), `c = 6` with
///    every component. Unknowns: `v_i` at the nodes `V` (no slip: `1..=N` on
///    the incline), `A_i` (`c` unknowns) at the nodes `O` (all `0..=N`: a
///    jump bed and a free surface fix none). Non-zeros, column by column,
///    with `near(j) = {j−1, j, j+1} ∩ [0, N]`:
///
///    - column `v_j`, `j ∈ V`: one per velocity row `i ∈ near(j) ∩ V`, `c`
///      per orientation row `i ∈ near(j) ∩ O`;
///    - column of an orientation unknown of node `j ∈ O`: one per velocity
///      row `i ∈ near(j) ∩ V` (only with feedback: η ≠ 0 and the velocity
///      solved), `c` at `i = j` (the dense `c × c` block), one at `i = j ± 1`
///      (only with α > 0: the diffusion is diagonal in either set of unknowns).
///
///    Sums over the incline's nodes (`N ≥ 3`): `Σ_{j∈V} |near(j)| = 3N − 1`,
///    `Σ_{j∈V} |near(j) ∩ V| = 3N − 2`, `Σ_{j∈O} |near(j) ∩ V| = 3N − 1`,
///    `Σ_{j∈O} (|near(j)| − 1) = 2N`. Hence:
///
///    | scene | length | non-zeros |
///    | --- | --- | --- |
///    | coupled | `N + c(N+1)` | `(3N−2) + c(3N−1) + c[(3N−1) + c(N+1) + 2N]` (`c = 6`: `87N + 22`; `c = 3`: `36N + 1`) |
///    | isotropic | as coupled | coupled `− c(3N − 1)` |
///    | prescribed v | `c(N + 1)` | `c[c(N+1) + 2N]` |
///    | orientation off | `N` | `3N − 2` (tridiagonal) |
///    | α = 0 | as coupled | coupled `− c · 2N` |
///    | Couette, τ given, jump walls | as coupled | as the coupled incline |
///    | Couette, U given, jump walls | `(N−1) + c(N+1)` | `(3N−5) + 3c(N−1) + c[3(N−1) + c(N+1) + 2N]` |
///    | Couette, U given, fixed walls | `(1+c)(N − 1)` | `(1+c)(3N−5) + c[(3N−5) + c(N−1) + (2N−4)]` |
///
///    In a Couette cell driven at a speed the top wall's `v_N` is not an
///    unknown: `V = 1..=N−1`, `Σ_{j∈V} |near(j)| = 3(N − 1)`,
///    `Σ_{j∈V} |near(j) ∩ V| = 3N − 5`, and (`i ∈ near(j)` iff
///    `j ∈ near(i)`) `Σ_{j∈O} |near(j) ∩ V| = Σ_{i∈V} |near(i) ∩ O|`; with
///    fixed walls also `O = 1..=N−1`.
///
///    Each declared pattern must equal the one diffsol detects by pushing
///    NaN through the Jacobian-vector product, which checks the structural
///    claims (no entry declared that the product does not reach, none missed).
#[test]
fn cost_counts_are_exact_and_the_declared_patterns_are_detected() {
    let n = CELLS;
    let eps = 1e-6;
    let paper = incline(n);
    let sol = solve(&paper);
    let mut no_diffusion = paper.clone();
    no_diffusion.orientation.alpha = 0.0;
    let prescribed = paper
        .clone()
        .with_physics(Physics {
            orientation: true,
            velocity: VelocityField::Prescribed(sol.velocity.clone()),
        })
        .expect("consistent");
    let flow_only = paper
        .clone()
        .with_physics(Physics {
            orientation: false,
            velocity: VelocityField::Momentum,
        })
        .expect("consistent");
    let fixed_walls = couette_with_walls(
        n,
        CouetteDrive::Speed(0.5),
        WallCondition::Fixed(SymTensor::flat_bed()),
    );
    for components in [Components::InPlane, Components::Full] {
        let c = components.count();
        assert_eq!(
            c,
            if components == Components::InPlane {
                3
            } else {
                6
            }
        );
        let coupled = (3 * n - 2) + c * (3 * n - 1) + c * ((3 * n - 1) + c * (n + 1) + 2 * n);
        let scenes: [(&str, &Layer, usize, usize); 8] = [
            ("coupled", &paper, n + c * (n + 1), coupled),
            (
                "isotropic",
                &paper.clone().isotropic(),
                n + c * (n + 1),
                coupled - c * (3 * n - 1),
            ),
            (
                "prescribed velocity",
                &prescribed,
                c * (n + 1),
                c * (c * (n + 1) + 2 * n),
            ),
            ("orientation off", &flow_only, n, 3 * n - 2),
            ("α = 0", &no_diffusion, n + c * (n + 1), coupled - c * 2 * n),
            (
                "Couette, τ, jump",
                &couette(n, CouetteDrive::ShearStress(tau_30())),
                n + c * (n + 1),
                coupled,
            ),
            (
                "Couette, U, jump",
                &couette(n, CouetteDrive::Speed(0.5)),
                (n - 1) + c * (n + 1),
                (3 * n - 5) + 3 * c * (n - 1) + c * (3 * (n - 1) + c * (n + 1) + 2 * n),
            ),
            (
                "Couette, U, fixed",
                &fixed_walls,
                (1 + c) * (n - 1),
                (1 + c) * (3 * n - 5) + c * ((3 * n - 5) + c * (n - 1) + (2 * n - 4)),
            ),
        ];
        let mut patterns = Vec::new();
        for (name, layer, len, nonzeros) in scenes {
            // Without the orientation there is nothing to reduce.
            let components = if layer.physics.orientation {
                components
            } else {
                Components::Full
            };
            let sys = System::with_components(layer, eps, components);
            let pattern = sys.pattern();
            println!(
                "{name:>20} (c = {c}): {} unknowns, {} non-zeros ({:.2} per unknown)",
                sys.len(),
                sys.jacobian_nonzeros(),
                sys.jacobian_nonzeros() as f64 / sys.len() as f64
            );
            assert_eq!(sys.len(), len, "{name}, c = {c}: length");
            assert_eq!(
                sys.jacobian_nonzeros(),
                nonzeros,
                "{name}, c = {c}: non-zeros"
            );
            assert_eq!(pattern.len(), nonzeros, "{name}, c = {c}: pattern");
            let detected = transient::detected_pattern_with(layer, eps, components);
            assert_eq!(detected, pattern, "{name}, c = {c}: detected vs declared");
            patterns.push((sys.layout().clone(), pattern));
        }
        // The isotropic pattern is the coupled one without exactly the entries
        // (velocity row, orientation column).
        let (layout, coupled) = &patterns[0];
        let velocity_rows: std::collections::HashSet<usize> =
            layout.velocity.iter().flatten().copied().collect();
        let orientation_cols: std::collections::HashSet<usize> = layout
            .orientation
            .iter()
            .flatten()
            .flat_map(|&k| k..k + c)
            .collect();
        let expected: Vec<(usize, usize)> = coupled
            .iter()
            .copied()
            .filter(|(r, col)| !(velocity_rows.contains(r) && orientation_cols.contains(col)))
            .collect();
        assert_eq!(patterns[1].1, expected);
        assert_eq!(coupled.len() - expected.len(), c * (3 * n - 1));
    }
    // From rest with the paper's flat bed the driver takes the in-plane set.
    assert_eq!(
        transient::system::Layout::new(&paper).components,
        Components::InPlane
    );
}

/// 7. Scenes that do not fit together are refused: the orientation off with
///    a prescribed velocity (nothing to solve), a prescribed velocity of the
///    wrong length or not finite; and a prescribed velocity with an
///    unsheared face leaves the steady orientation undetermined there (no
///    production, no diffusion: every term of (2.6) has a factor `D'`),
///    reported with the face's height.
#[test]
fn inconsistent_scenes_are_refused() {
    let layer = incline(20);
    let nodes = 21;
    let ramp: Vec<f64> = (0..nodes).map(|i| 1e-3 * i as f64).collect();
    let refused = |physics: Physics| -> PhysicsError {
        layer.clone().with_physics(physics).expect_err("refused")
    };
    let e = refused(Physics {
        orientation: false,
        velocity: VelocityField::Prescribed(ramp.clone()),
    });
    println!("{e}");
    let e = refused(Physics {
        orientation: true,
        velocity: VelocityField::Prescribed(ramp[..nodes - 1].to_vec()),
    });
    println!("{e}");
    assert!(e.0.contains("20 values for 21 nodes"), "{e}");
    for bad in [f64::NAN, f64::INFINITY] {
        let mut v = ramp.clone();
        v[7] = bad;
        let e = refused(Physics {
            orientation: true,
            velocity: VelocityField::Prescribed(v),
        });
        println!("{e}");
        assert!(e.0.contains("node 7"), "{e}");
    }
    // Face 12 (between nodes 12 and 13) not sheared.
    let mut v = ramp.clone();
    v[13] = v[12];
    let layer = layer
        .with_physics(Physics {
            orientation: true,
            velocity: VelocityField::Prescribed(v),
        })
        .expect("consistent");
    match steady::solve(&layer, &newton()) {
        Err(SteadyError::NoShear { height }) => {
            println!("{}", SteadyError::NoShear { height });
            assert_eq!(height, layer.grid().faces()[12]);
        }
        other => panic!("expected NoShear, got {:?}", other.map(|_| ())),
    }
}
