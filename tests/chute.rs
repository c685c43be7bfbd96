//! Physics tests of the vertical chute (docs/model.md Sec. 12): grains
//! falling between two walls at rest a width `W` apart under the wall
//! normal stress `P`, shear bands at both walls and a plug in the middle.
//!
//! Run with `cargo test --release -p rodflow-acceptance --test chute -- --nocapture`
//! to see the measured numbers.
//!
//! # Tolerances
//!
//! - Round-off: identities that hold in exact arithmetic (the mirror
//!   symmetry of the symmetric chute, the yield positions of a linear
//!   demanded friction) at [`ROUND_OFF`] relative, a few hundred ulps, or
//!   that times the `N` terms of a sum where one is accumulated.
//! - The grid's order: the isotropic velocity against an independent
//!   quadrature of the μ(I) law converges at the scheme's order 2 (the
//!   face-midpoint rule of the velocity); the measured order must be within
//!   0.2 of it on three refinements.

use model::{Layer, StaticZone};
use orientation::invariants;
use rheology::{Friction, FrictionLaw, JopLaw};
use rodflow_acceptance::{load, max_abs, newton_options, observed_orders};
use std::f64::consts::SQRT_2;
use steady::SteadySolution;

/// Relative round-off allowance of a short chain of floating-point operations.
const ROUND_OFF: f64 = 1e-13;

/// The shipped chute scene on `cells` cells.
fn chute(cells: usize) -> Layer {
    let mut s = load("scenes/chute.json");
    s.numerics.cells = cells;
    rodflow::problem::layer(&s).expect("valid scene")
}

fn solve(layer: &Layer) -> SteadySolution {
    let s = load("scenes/chute.json");
    steady::solve(layer, &newton_options(&s)).unwrap_or_else(|e| panic!("steady solve: {e}"))
}

/// The plug's half-width of the isotropic rheology, docs/model.md Eq. (12.7):
/// a face is static where the demanded friction `μ = √2 |σ_xy|/(φ P)` is at
/// most `μ_s`, i.e. `|W/2 − y| ≤ μ_s φ P/(√2 ρ g)` (`μ_s P/(ρ g)` for `φ = √2`).
fn isotropic_half_width(layer: &Layer) -> f64 {
    let mu_s = layer.rheology.friction.static_friction();
    let phi = layer.rheology.anisotropy.phi;
    let (g, _) = layer.body_force();
    mu_s * phi * layer.top_normal_stress() / (SQRT_2 * layer.bulk_density * g)
}

/// 1. The symmetric chute (both walls alike: the same `ν`, mirrored flat
///    `A_s`): the reflection `y → W − y` with `x` kept maps the problem onto
///    itself, taking `σ_xy → −σ_xy`, `v' → −v'`, `A_xy → −A_xy` and leaving
///    `v`, `A_xx`, `A_yy`, `A_zz` unchanged. The discrete problem has the
///    same symmetry (a symmetric grid, the reflection in one place of the
///    steady inversion), so the solution is symmetric to round-off, and the
///    wall stress is `τ = −ρ g W/2` at the first secant iterate.
#[test]
fn symmetric_chute_is_symmetric_to_round_off() {
    let layer = chute(200);
    let s = solve(&layer);
    let n = layer.grid().cells();
    let tau = s.top_shear_stress.expect("solved stress");
    let expected = -0.5 * layer.bulk_density * layer.body_force().0 * layer.height();
    println!("  tau = {tau:.12e} Pa (rho g W/2 = {:.12e})", -expected);
    assert!(
        (tau - expected).abs() <= ROUND_OFF * expected.abs(),
        "{tau}"
    );
    let v_max = max_abs(s.velocity.iter().copied());
    // The velocity is a sum of N face terms from either wall.
    let dv = max_abs((0..=n).map(|i| s.velocity[i] - s.velocity[n - i]));
    println!("  max |v(y) − v(W − y)| / max v = {:.3e}", dv / v_max);
    assert!(dv <= ROUND_OFF * n as f64 * v_max, "{dv}");
    let a = &s.orientation;
    let mut worst = [0.0f64; 4];
    for i in 0..=n {
        let (p, q) = (a[i].0, a[n - i].0);
        for (k, w) in worst.iter_mut().take(3).enumerate() {
            *w = w.max((p[k] - q[k]).abs());
        }
        worst[3] = worst[3].max((p[3] + q[3]).abs());
    }
    println!("  max |ΔA_xx, ΔA_yy, ΔA_zz, A_xy + A_xy'| = {worst:?}");
    assert!(worst.iter().all(|&w| w <= ROUND_OFF), "{worst:?}");
    // The plug is centred and its edges mirror each other.
    let zone = &s.static_zone;
    assert_eq!(zone.intervals().len(), 1, "one plug");
    let (lo, hi) = zone.intervals()[0];
    println!(
        "  plug [{lo:.6e}, {hi:.6e}] m, width {:.3} d (isotropic estimate {:.3} d)",
        zone.width() / layer.rheology.diameter,
        2.0 * isotropic_half_width(&layer) / layer.rheology.diameter
    );
    assert!((lo + hi - layer.height()).abs() <= ROUND_OFF * layer.height());
    // v' = 0 at the static faces: the plug moves rigidly.
    for (f, &st) in zone.static_faces().iter().enumerate() {
        if st {
            assert_eq!(s.shear_rate[f], 0.0, "face {f}");
        }
    }
}

/// The inertia number of the friction `μ > μ_s` by the closed-form inverse
/// of the law, written out here rather than taken from `rheology`.
fn inverse_law(friction: &Friction, mu: f64) -> f64 {
    match *friction {
        Friction::Power(l) => ((mu - l.mu_s) / l.mu_1).powf(1.0 / l.beta),
        Friction::Jop(l) => l.i_0 * (mu - l.mu_s) / (l.mu_2 - mu),
    }
}

/// The isotropic shear rate `v'(y)` (1/s) along `σ_xy(y) = ρ g (W/2 − y)`:
/// `v' = sign(σ) √2 |D|`, `|D| = I sqrt(P/ρ_s)/d` with `μ(I) = √2 |σ|/(φ P)`
/// (`p = P`: with `η = 0` the normal stress is the pressure), zero where
/// `μ ≤ μ_s`.
fn isotropic_shear_rate(layer: &Layer, y: f64) -> f64 {
    let r = &layer.rheology;
    let p = layer.top_normal_stress();
    let sigma = layer.bulk_density * layer.body_force().0 * (0.5 * layer.height() - y);
    let mu = SQRT_2 * sigma.abs() / (r.anisotropy.phi * p);
    if mu <= r.friction.static_friction() {
        return 0.0;
    }
    let i = inverse_law(&r.friction, mu);
    sigma.signum() * SQRT_2 * i * (p / r.solid_density).sqrt() / r.diameter
}

/// The isotropic velocity at `y` by an independent quadrature of
/// [`isotropic_shear_rate`] from `v(0) = ν_t σ(0)`: composite Simpson on
/// 2000 intervals between the yield positions (where `v'` has its kink).
fn quadrature_velocity(layer: &Layer, y: f64) -> f64 {
    let simpson = |a: f64, b: f64| {
        let steps = 2000;
        let h = (b - a) / steps as f64;
        let f = |s: f64| isotropic_shear_rate(layer, s);
        let mut sum = f(a) + f(b);
        for k in 1..steps {
            sum += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    };
    let (w, half) = (layer.height(), isotropic_half_width(layer));
    let mut cuts = vec![0.0];
    cuts.extend(
        [0.5 * w - half, 0.5 * w + half]
            .into_iter()
            .filter(|&c| c < y),
    );
    cuts.push(y);
    let bed = layer.slip * layer.bulk_density * layer.body_force().0 * 0.5 * w;
    bed + cuts.windows(2).map(|c| simpson(c[0], c[1])).sum::<f64>()
}

/// The last node of the shear band at the wall `y = 0` whose velocity the
/// kink does not reach: the lower node of the cell the first yield
/// position cuts.
fn band_nodes(layer: &Layer, zone: &StaticZone) -> usize {
    let y_c = zone.intervals()[0].0;
    layer.grid().nodes().partition_point(|&y| y <= y_c) - 1
}

/// 2. The isotropic chute (`η = 0`) of the scene, with its power law of
///    `β = 1`: in the shear bands `v'` is linear in `y`, which the
///    face-midpoint sums of the scheme integrate exactly, so the band's
///    velocity is the quadrature's to round-off. The plug is
///    `|y − W/2| < μ_s φ P/(√2 ρ g)`, its edges exact to round-off (the
///    demanded friction is linear on each side), and rigid. Its velocity
///    carries the error of the one cell the yield point cuts: there the face
///    value stands for a `v'` with a kink, which misses at most
///    `|dv'/dy| Δ_c²/2` (the linear part over a width `≤ Δ_c`), an `O(Δ²)`
///    bound whose constant is fixed, though the error itself depends on
///    where in its cell the yield point falls.
#[test]
fn isotropic_chute_is_the_quadrature_of_the_law_and_its_plug_is_exact() {
    for cells in [50, 100, 200, 400] {
        let layer = chute(cells).isotropic();
        let s = solve(&layer);
        let nodes = layer.grid().nodes();
        let exact: Vec<f64> = nodes
            .iter()
            .map(|&y| quadrature_velocity(&layer, y))
            .collect();
        let scale = max_abs(exact.iter().copied());
        let band = band_nodes(&layer, &s.static_zone);
        let e_band = max_abs((0..=band).map(|i| s.velocity[i] - exact[i])) / scale;
        let half = isotropic_half_width(&layer);
        let (lo, hi) = s.static_zone.intervals()[0];
        let w = layer.height();
        // The kink cell and the slope of v' in the band (constant for β = 1).
        let width = layer.grid().widths()[band];
        let slope = (isotropic_shear_rate(&layer, 0.0) - isotropic_shear_rate(&layer, lo * 0.5))
            / (lo * 0.5);
        let plug: Vec<usize> = s.static_zone.static_nodes();
        let e_plug = (s.velocity[plug[0]] - exact[plug[0]]).abs();
        let bound = 0.5 * slope.abs() * width * width;
        println!(
            "  {cells:4} cells: band error {e_band:.3e}, plug error {e_plug:.3e} m/s \
             (bound {bound:.3e}); plug [{lo:.9e}, {hi:.9e}] m, expected W/2 ∓ {half:.9e} m"
        );
        assert!(e_band <= ROUND_OFF * cells as f64, "{e_band}");
        assert!(e_plug <= bound, "{e_plug} > {bound}");
        assert_eq!(s.static_zone.intervals().len(), 1);
        assert!((lo - (0.5 * w - half)).abs() <= ROUND_OFF * w, "{lo}");
        assert!((hi - (0.5 * w + half)).abs() <= ROUND_OFF * w, "{hi}");
        // The plug is rigid: one velocity over its nodes.
        assert!(plug.iter().all(|&i| s.velocity[i] == s.velocity[plug[0]]));
    }
}

/// 3. With a law whose inverse is not linear (Jop's, `I = I_0 (μ − μ_s)/(μ_2 − μ)`,
///    `μ_2 = 0.3`, `I_0 = 0.01`: smooth up to the yield point), the shear
///    band's velocity converges to the quadrature at the scheme's order 2
///    (docs/model.md Sec. 11), measured on the nested clustered grids of 50
///    to 400 cells (within 0.2).
#[test]
fn isotropic_band_converges_at_second_order() {
    let mut errors = Vec::new();
    for cells in [50, 100, 200, 400] {
        let mut layer = chute(cells).isotropic();
        layer.rheology.friction = Friction::Jop(JopLaw {
            mu_s: layer.rheology.friction.static_friction(),
            mu_2: 0.3,
            i_0: 0.01,
        });
        let s = solve(&layer);
        let nodes = layer.grid().nodes();
        let band = band_nodes(&layer, &s.static_zone);
        let exact: Vec<f64> = nodes[..=band]
            .iter()
            .map(|&y| quadrature_velocity(&layer, y))
            .collect();
        let scale = max_abs(exact.iter().copied());
        let e = max_abs((0..=band).map(|i| s.velocity[i] - exact[i])) / scale;
        println!("  {cells:4} cells: band error {e:.3e}");
        errors.push(e);
    }
    let orders = observed_orders(&errors);
    println!("  observed orders {orders:.3?}");
    for p in &orders {
        assert!((p - 2.0).abs() < 0.2, "order {p}");
    }
}

/// 4. Every state of the anisotropic scene is a state of the model: trace
///    1 and the smallest eigenvalue `≥ 0` to the Newton tolerance, and the plug's
///    orientation (docs/model.md Eq. (12.8), linear between its edges) is a
///    convex combination of the edge tensors.
#[test]
fn chute_scene_keeps_the_invariants() {
    let layer = chute(400);
    let s = solve(&layer);
    let zone: &StaticZone = &s.static_zone;
    // The discrete solution has trace 1 exactly (every row conserves it,
    // the plug rule is linear); Newton's iterate lies within its last
    // update, below the tolerance, of it.
    let tol = newton_options(&load("scenes/chute.json")).tolerance;
    let mut worst_trace = 0.0f64;
    let mut smallest = f64::INFINITY;
    for (i, a) in s.orientation.iter().enumerate() {
        worst_trace = worst_trace.max((a.trace() - 1.0).abs());
        let eig = a.to_matrix().symmetric_eigenvalues();
        smallest = smallest.min(eig.min());
        assert!(
            (a.trace() - 1.0).abs() <= tol,
            "trace at {i}: {}",
            a.trace()
        );
        assert!(eig.min() >= -tol, "eigenvalues at {i}: {eig}");
    }
    println!("  max |tr A − 1| = {worst_trace:.3e}, smallest eigenvalue {smallest:.4}");
    let nodes = zone.static_nodes();
    let (first, last) = (nodes[0] - 1, nodes[nodes.len() - 1] + 1);
    let (ya, yb) = (layer.grid().nodes()[first], layer.grid().nodes()[last]);
    let worst = max_abs(nodes.iter().flat_map(|&i| {
        let t = (layer.grid().nodes()[i] - ya) / (yb - ya);
        let lin = s.orientation[first].0 * (1.0 - t) + s.orientation[last].0 * t;
        (s.orientation[i].0 - lin)
            .iter()
            .copied()
            .collect::<Vec<_>>()
    }));
    println!(
        "  {} plug nodes; max departure from the linear rule {worst:.3e}; a_3 at the wall {:.4}, \
         at the centre {:.4}",
        nodes.len(),
        invariants(&s.orientation[0]).nematic_order,
        invariants(&s.orientation[layer.grid().cells() / 2]).nematic_order
    );
    assert!(worst <= ROUND_OFF, "{worst}");
}

/// 5. From rest to the steady state: the transient (regularised rate
///    `|D|_ε`, docs/model.md Sec. 6) runs to a detected steady state, and
///    there, in the flowing zones, it is the steady solver's solution to
///    `END_STATE_TOL` = 1e-5, 10 × the transient's steady tolerance as in
///    `scenes.rs`. It takes the creep's time scale: the plug creeps at
///    `|D|_ε ≈ ε`, and the diffusion `α |D|_ε` carries the difference
///    between the plug's orientation and its edges' at that rate, so the
///    scene's `t_end` is 1e6 s (`1/ε` = 1e5 s). In the plug the creep rate
///    is `|v'| ≤ √2 ε` (the regularised stress `p μ φ v'/(2|D|_ε)` stays
///    below the yield stress `p μ_s φ/√2`), so the velocity spreads by at
///    most `√2 ε` times the plug's width; its orientation is the creep's
///    limit, which the steady rule of Eq. (12.8) need not equal (the
///    difference is reported, not asserted).
#[test]
fn transient_from_rest_ends_at_the_steady_solution_in_the_flowing_zones() {
    const END_STATE_TOL: f64 = 1e-5;
    let scenario = load("scenes/chute.json");
    let layer = chute(100);
    let st = solve(&layer);
    let options = rodflow_acceptance::transient_options(&scenario);
    let start = std::time::Instant::now();
    let mut observer =
        |_: &transient::Snapshot, _: &transient::StepInfo| std::ops::ControlFlow::Continue(());
    let (fin, ending, stats) =
        transient::run(&layer, None, &options, &mut observer).expect("run succeeds");
    let e = end_state(&layer, &st, &fin, options.regularisation);
    println!(
        "  {ending:?} at t = {:.3e} s after {} steps ({:.2?}); {e}",
        fin.time,
        stats.steps,
        start.elapsed(),
    );
    assert_eq!(ending, transient::Ending::Steady, "{stats:?}");
    assert!(e.flowing_dv <= END_STATE_TOL);
    assert!(e.flowing_da <= END_STATE_TOL);
    assert!(e.spread <= e.creep_bound, "{e}");
}

/// A chute's end state `fin` against its steady solution `st`: the worst
/// `|Δv|/max v` and `|ΔA|` over the flowing nodes, the plug's velocity
/// spread with its creep bound `√2 ε` times its width (`ε = epsilon`), and
/// the plug's distance from the steady rule (reported, not asserted).
struct EndState {
    flowing_dv: f64,
    flowing_da: f64,
    spread: f64,
    creep_bound: f64,
    plug_dv: f64,
    plug_da: f64,
}

fn end_state(
    layer: &Layer,
    st: &SteadySolution,
    fin: &transient::Snapshot,
    epsilon: f64,
) -> EndState {
    let zone = &st.static_zone;
    let n = layer.grid().cells();
    let v_max = max_abs(st.velocity.iter().copied());
    let da = |i: usize| max_abs((fin.orientation[i].0 - st.orientation[i].0).iter().copied());
    let dv = |i: usize| (fin.velocity[i] - st.velocity[i]).abs() / v_max;
    let flowing: Vec<usize> = (0..=n).filter(|&i| !zone.is_static_node(i)).collect();
    let worst = |nodes: &[usize], f: &dyn Fn(usize) -> f64| max_abs(nodes.iter().map(|&i| f(i)));
    let plug = zone.static_nodes();
    let (lo, hi) = plug
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
            (a.min(fin.velocity[i]), b.max(fin.velocity[i]))
        });
    EndState {
        flowing_dv: worst(&flowing, &dv),
        flowing_da: worst(&flowing, &da),
        spread: hi - lo,
        creep_bound: SQRT_2 * epsilon * zone.width(),
        plug_dv: (fin.velocity[plug[0]] - st.velocity[plug[0]]).abs(),
        plug_da: worst(&plug, &da),
    }
}

impl std::fmt::Display for EndState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "flowing zones: |Δv|/max v = {:.3e}, |ΔA| = {:.3e}; plug: velocity spread \
             {:.3e} m/s (bound {:.3e}), |v − v_steady| {:.3e} m/s, |ΔA| = {:.3e}",
            self.flowing_dv,
            self.flowing_da,
            self.spread,
            self.creep_bound,
            self.plug_dv,
            self.plug_da
        )
    }
}

/// 5b. The steady test at the round-off of `F` (docs/model.md Sec. 11.4,
///     "The steady test"). In the plug the stress answers to the shear rate
///     with the viscosity `μ_s P/ε`, so the round-off of the velocities
///     gives `dv/dt` a floor that grows as `1/Δ²`: at 400 cells the scaled
///     rate stays at 3–7e-8 (measured) from `t` ≈ 1.4e6 s on. With a steady
///     tolerance of 3e-9, below that floor, the run is steady once its state
///     is within the integrator's tolerance of a steady state, long before
///     `t_end` = 1e7 s (without that test it ran to `t_end`). The test shows
///     that the end is the settled one (the last row's rate is above the
///     tolerance), that this rate is round-off (a relative change of the
///     velocities of 4e-16 changes it by more than the tolerance), and that
///     the end state is the steady solution in the flowing zones and a rigid
///     plug (its velocity spread within the creep bound), as in 5.
#[test]
fn a_plug_whose_rate_is_round_off_ends_steady() {
    const END_STATE_TOL: f64 = 1e-5;
    let mut scenario = load("scenes/chute.json");
    scenario.transient.steady_tolerance = 3e-9;
    scenario.transient.t_end_s = 1e7;
    let layer = chute(400);
    let st = solve(&layer);
    let options = rodflow_acceptance::transient_options(&scenario);
    let mut last = f64::NAN;
    let mut observer = |_: &transient::Snapshot, info: &transient::StepInfo| {
        last = info.residual;
        std::ops::ControlFlow::Continue(())
    };
    let (fin, ending, stats) =
        transient::run(&layer, None, &options, &mut observer).expect("run succeeds");
    // The rate at the end state and at the same state with its velocities
    // changed by a relative ±4e-16.
    let sys = transient::system::System::new(&layer, options.regularisation);
    sys.start_piece(fin.time);
    let y = sys.layout().pack(&fin.velocity, &fin.orientation);
    let mut f = vec![0.0; y.len()];
    let rate = |y: &[f64], f: &mut [f64]| sys.rhs(y, f).expect("F at the end state").residual;
    let at_end = rate(&y, &mut f);
    let mut nudged = y.clone();
    for (n, k) in sys.layout().velocity.iter().flatten().enumerate() {
        nudged[*k] *= 1.0 + if n % 2 == 0 { 4e-16 } else { -4e-16 };
    }
    let change = (rate(&nudged, &mut f) - at_end).abs();
    let e = end_state(&layer, &st, &fin, options.regularisation);
    println!(
        "  {ending:?} at t = {:.3e} s after {} steps; rate at the end {at_end:.3e} (last row \
         {last:.3e}), changed by {change:.3e} by the nudge; {e}",
        fin.time, stats.steps
    );
    assert_eq!(ending, transient::Ending::Steady, "{stats:?}");
    assert!(stats.settled, "{stats:?}");
    assert!(fin.time < 0.5 * options.t_end, "{}", fin.time);
    assert_eq!(last, at_end, "the last row is the rate at the end state");
    assert!(
        at_end >= options.steady_tolerance,
        "{at_end}: not the settled end"
    );
    assert!(
        change >= options.steady_tolerance,
        "{change}: the rate is not round-off"
    );
    assert!(e.flowing_dv <= END_STATE_TOL, "{e}");
    assert!(e.flowing_da <= END_STATE_TOL, "{e}");
    assert!(e.spread <= e.creep_bound, "{e}");
}

/// 6. The chute's transient system: without slip both wall velocities are
///    fixed (`v = 0`), so it has the unknowns and the Jacobian of a Couette
///    cell driven at a wall speed (docs/scenes.md), `(N − 1) + c(N + 1)`
///    and `(3N − 5) + 3c(N − 1) + c(3(N − 1) + c(N + 1) + 2N)` non-zeros;
///    with slip both are unknowns, `(N + 1) + c(N + 1)`. Either way the
///    declared pattern is the one diffsol detects.
#[test]
fn the_transient_system_has_the_declared_pattern() {
    use transient::system::{Components, System};
    let n = 60;
    let eps = 1e-6;
    let no_slip = chute(n);
    let mut slip = chute(n);
    slip.slip = 1e-5;
    for components in [Components::InPlane, Components::Full] {
        let c = components.count();
        let scenes = [
            (
                "no slip",
                &no_slip,
                Some((
                    (n - 1) + c * (n + 1),
                    (3 * n - 5) + 3 * c * (n - 1) + c * (3 * (n - 1) + c * (n + 1) + 2 * n),
                )),
            ),
            ("slip", &slip, None),
        ];
        for (name, layer, counts) in scenes {
            let sys = System::with_components(layer, eps, components);
            println!(
                "  {name} (c = {c}): {} unknowns, {} non-zeros",
                sys.len(),
                sys.jacobian_nonzeros()
            );
            match counts {
                Some((len, nonzeros)) => {
                    assert_eq!(sys.len(), len, "{name}");
                    assert_eq!(sys.jacobian_nonzeros(), nonzeros, "{name}");
                }
                None => assert_eq!(sys.len(), (n + 1) + c * (n + 1), "{name}"),
            }
            let detected = transient::detected_pattern_with(layer, eps, components);
            assert_eq!(detected, sys.pattern(), "{name}, c = {c}");
        }
    }
}

/// 7. With slip at both walls (`ν_t > 0`, the second wall's law
///    `v(W) = −ν_t σ_xy(W)`, Eq. (12.3)) the symmetric chute stays
///    symmetric, both walls slip at `ν_t ρ g W/2`, and the transient runs
///    to the same state in the flowing zones (the second wall's traction
///    `−v_N/ν_t` in the transient, its Jacobian entry `−1/ν_t`).
#[test]
fn slip_at_both_walls_is_symmetric_and_the_transient_agrees() {
    let mut layer = chute(100);
    layer.slip = 1e-6;
    let st = solve(&layer);
    let n = layer.grid().cells();
    let slip_velocity =
        layer.slip * layer.bulk_density * layer.body_force().0 * 0.5 * layer.height();
    let v_max = max_abs(st.velocity.iter().copied());
    println!(
        "  wall velocities {:.6e}, {:.6e} m/s (ν_t ρ g W/2 = {slip_velocity:.6e}), plug {v_max:.6e}",
        st.velocity[0], st.velocity[n]
    );
    assert!((st.velocity[0] - slip_velocity).abs() <= ROUND_OFF * slip_velocity);
    assert!((st.velocity[n] - slip_velocity).abs() <= ROUND_OFF * n as f64 * v_max);
    let scenario = load("scenes/chute.json");
    let options = rodflow_acceptance::transient_options(&scenario);
    let mut observer =
        |_: &transient::Snapshot, _: &transient::StepInfo| std::ops::ControlFlow::Continue(());
    let (fin, ending, stats) =
        transient::run(&layer, None, &options, &mut observer).expect("run succeeds");
    let dv = max_abs(
        (0..=n)
            .filter(|&i| !st.static_zone.is_static_node(i))
            .map(|i| fin.velocity[i] - st.velocity[i]),
    ) / v_max;
    println!(
        "  transient: {ending:?} after {} steps, flowing zones max |Δv|/max v = {dv:.3e}",
        stats.steps
    );
    // As in test 5.
    assert_eq!(ending, transient::Ending::Steady);
    assert!(dv <= 1e-5, "{dv}");
}

/// 8. Different walls (a rough isotropic second wall with its own `ν`):
///    the profile is no longer symmetric and `τ` is the secant's unknown,
///    fixed by the second wall's condition `v(W) = −ν_t τ` (Eq. (12.3)),
///    which the solution meets to the secant's tolerance (1e-11 of the
///    fastest velocity), with and without slip.
#[test]
fn different_walls_fix_the_wall_stress_by_the_second_wall() {
    for slip in [0.0, 1e-6] {
        let text = std::fs::read_to_string(rodflow_acceptance::scenario_path("scenes/chute.json"))
            .unwrap()
            .replace(
                "\"bed\": \"flat\"",
                "\"bed\": \"flat\", \"top_wall\": {\"nu_bar_s\": 0.02, \"tensor\": \"isotropic\"}",
            );
        let mut s = rodflow::Scenario::from_json_str(&text).expect("valid");
        s.numerics.cells = 200;
        s.velocity.slip_m_per_pa_s = slip;
        let layer = rodflow::problem::layer(&s).expect("valid");
        let st = steady::solve(&layer, &newton_options(&s)).expect("solves");
        let tau = st.top_shear_stress.unwrap();
        let symmetric = layer.symmetric_top_shear_stress().unwrap();
        let n = layer.grid().cells();
        let v_max = max_abs(st.velocity.iter().copied());
        let miss = st.velocity[n] + layer.slip * tau;
        println!(
            "  slip {slip:e}: tau = {tau:.6e} Pa (symmetric {symmetric:.6e}), v(W) + nu_t tau = \
             {miss:.3e} m/s, v(0) = {:.6e}, v(W) = {:.6e} m/s",
            st.velocity[0], st.velocity[n]
        );
        assert!(miss.abs() <= 1e-11 * v_max, "{miss}");
        assert!(
            (tau - symmetric).abs() > 1e-6 * symmetric.abs(),
            "asymmetric walls"
        );
    }
}
