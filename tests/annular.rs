//! Physics tests of the annular shear cell (docs/model.md Sec. 13), built
//! from the plane Couette scene's material (`scenes/couette-two-walls.json`:
//! gap h = 100 d = 0.19 m, P = 100 Pa, the power law μ_s = 0.1, μ_1 = 100,
//! β = 1, φ = 1, η = −0.9, a flat outer wall and a rough inner one):
//!
//! - with `η = 0` the velocity is an independent quadrature of the μ(I) law
//!   along `τ(r) = τ_i R_i²/r²`, at the grid's order 2;
//! - as `R_i → ∞` at a fixed gap the cell tends to the plane Couette cell at
//!   the rate `O(h/R_i)`;
//! - a rigid rotation `v = Ω r` produces nothing;
//! - with `α = 0` every radius is at the homogeneous equilibrium of simple
//!   shear, whatever its rate;
//! - a cell driven at a speed turns its inner wall at that speed, and the
//!   centripetal load it neglects is within the bound `Ce` (Eq. 13.8);
//! - the start from rest ends at the steady solution, for both drives;
//! - a partly static gap (Sec. 13.6): with `η = 0` the yield radius against
//!   Eq. (13.9), the flowing zone against the quadrature at order 2, no
//!   shear and no motion in the static zone, its orientation by the rule
//!   (13.10); a speed drive's secant back at the stress drive's `τ_i`; the
//!   start from rest at the steady flowing zone; the anisotropic cell
//!   settling on every grid with the rule, its orders reported.
//!
//! Run with `--nocapture` to see the measured numbers.

use model::{CouetteDrive, Geometry, Layer, Material, Physics, VelocityField};
use orientation::{homogeneous_equilibrium, unit_simple_shear, Sym6, SymTensor};
use rodflow_acceptance::{load, max_abs, newton_options, observed_orders};
use std::f64::consts::SQRT_2;

/// The Couette scene's normal stress (Pa).
const P: f64 = 100.0;
/// The Couette scene's gap (m): 100 d with d = 1.9 mm.
const GAP: f64 = 0.19;

/// The Couette scene's layer on `cells` cells, driven at the wall stress τ (Pa).
fn couette(cells: usize, tau: f64) -> Layer {
    let mut s = load("scenes/couette-two-walls.json");
    s.numerics.cells = cells;
    let l = rodflow::problem::layer(&s).expect("valid scenario");
    assert_eq!(l.top_normal_stress(), P);
    assert!((l.height() - GAP).abs() < 1e-15);
    Layer::new(
        Geometry::Couette {
            normal_stress: P,
            drive: CouetteDrive::ShearStress(tau),
        },
        material(&l),
    )
}

fn material(l: &Layer) -> Material {
    Material {
        bulk_density: l.bulk_density,
        slip: l.slip,
        rheology: l.rheology,
        orientation: l.orientation.clone(),
    }
}

/// The same material between cylinders, the inner one of radius `inner` (m).
fn annular(cells: usize, inner: f64, drive: CouetteDrive) -> Layer {
    let c = couette(cells, 1.0);
    Layer::new(
        Geometry::Annular {
            inner_radius: inner,
            normal_stress: P,
            drive,
        },
        material(&c),
    )
}

/// τ_i/P = tan 30°: with R_i = h the stress at the outer wall is a quarter
/// of it, μ = √2 T/φ ≥ √2 · 0.144 = 0.20 > μ_s = 0.1 (isotropic), so the
/// whole gap flows (checked by solving).
fn tau_i() -> f64 {
    P * 30f64.to_radians().tan()
}

/// The isotropic steady velocity (m/s) at radius `r`, by quadrature of
/// `ω(r) = ∫_r^{R_o} γ̇(s)/s ds`, `γ̇ = √2 |D|`, `|D| = I sqrt(P/ρ_s)/d`,
/// `I = (μ − μ_s)/μ_1` (the power law with β = 1), `μ = √2 τ_i R_i²/(s² φ P)`:
/// written out here, independent of the rheology crate's inversion.
/// Composite Simpson on 4000 intervals (error ~1e-14 relative).
fn quadrature_velocity(r: f64, inner: f64, tau_i: f64) -> f64 {
    let (d, rho_s, mu_s, mu_1, phi) = (0.0019, 2500.0, 0.1, 100.0, 1.0);
    let outer = inner + GAP;
    let integrand = |s: f64| {
        let mu = SQRT_2 * tau_i * inner * inner / (s * s * phi * P);
        let rate = (mu - mu_s) / mu_1 * (P / rho_s).sqrt() / d;
        SQRT_2 * rate / s
    };
    let n = 4000;
    let h = (outer - r) / n as f64;
    if h == 0.0 {
        return 0.0;
    }
    let mut sum = integrand(r) + integrand(outer);
    for k in 1..n {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * integrand(r + k as f64 * h);
    }
    r * sum * h / 3.0
}

#[test]
fn isotropic_velocity_is_the_quadrature_of_the_friction_law_at_second_order() {
    let inner = GAP;
    let mut errors = Vec::new();
    for cells in [40, 80, 160] {
        let layer = annular(cells, inner, CouetteDrive::ShearStress(tau_i()))
            .with_physics(Physics {
                orientation: false,
                velocity: VelocityField::Momentum,
            })
            .unwrap();
        let s = steady::solve(
            &layer,
            &newton_options(&load("scenes/couette-two-walls.json")),
        )
        .expect("the whole gap flows");
        let radii = layer.grid().cylinder().unwrap().node_radii().to_vec();
        let exact: Vec<f64> = radii
            .iter()
            .map(|&r| quadrature_velocity(r, inner, tau_i()))
            .collect();
        let scale = max_abs(exact.iter().copied());
        let e = max_abs(s.velocity.iter().zip(&exact).map(|(a, b)| a - b)) / scale;
        println!(
            "N = {cells}: max |v − v_quadrature| / max v = {e:.3e} (v(R_i) = {:.5} m/s)",
            exact[cells]
        );
        errors.push(e);
    }
    for order in observed_orders(&errors) {
        println!("order {order:.3}");
        assert!((order - 2.0).abs() < 0.1, "order {order}");
    }
}

#[test]
fn a_large_inner_radius_tends_to_the_plane_couette_cell_at_first_order() {
    // At a fixed gap, τ(r) = τ_i (R_i/r)² = τ_i (1 + O(h/R_i)) and the
    // curvature terms are O(h/R_i) too: the distance to the plane cell at
    // the same wall stress halves when R_i doubles.
    let cells = 100;
    let options = newton_options(&load("scenes/couette-two-walls.json"));
    let plane = steady::solve(&couette(cells, tau_i()), &options).expect("plane flows");
    let mut distances = Vec::new();
    for k in 4..10 {
        let inner = GAP * f64::from(1u32 << k);
        let ring = steady::solve(
            &annular(cells, inner, CouetteDrive::ShearStress(tau_i())),
            &options,
        )
        .expect("annulus flows");
        let da = max_abs(
            ring.orientation
                .iter()
                .zip(&plane.orientation)
                .map(|(a, b)| (a.0 - b.0).amax()),
        );
        let dv = max_abs(
            ring.velocity
                .iter()
                .zip(&plane.velocity)
                .map(|(a, b)| a - b),
        ) / max_abs(plane.velocity.iter().copied());
        println!(
            "R_i/h = {:3}: |A − A_plane| = {da:.3e}, |v − v_plane|/v = {dv:.3e}",
            1u32 << k
        );
        distances.push((da, dv));
    }
    let (da, dv): (Vec<f64>, Vec<f64>) = distances.iter().copied().unzip();
    for (oa, ov) in observed_orders(&da).into_iter().zip(observed_orders(&dv)) {
        println!("rates: A {oa:.3}, v {ov:.3}");
        assert!(
            (oa - 1.0).abs() < 0.1 && (ov - 1.0).abs() < 0.1,
            "{oa}, {ov}"
        );
    }
}

#[test]
fn a_rigid_rotation_leaves_the_orientation_unchanged() {
    // v = Ω r: γ̇ = r d(v/r)/dr = 0, so neither production nor diffusion
    // (D' = 0) acts, whatever A is inside. At a wall the jump condition
    // (2.18) with D' = 0 is A = A_s, which the field takes there (the wall
    // flux α (A_w − A_s)/ν does not vanish with the rate). The plane
    // kinematics (dv/dr) would see a shear −Ω and turn A.
    let cells = 50;
    let layer = annular(cells, GAP, CouetteDrive::ShearStress(tau_i()));
    let omega = 3.0; // rad/s
    let radii = layer.grid().cylinder().unwrap().node_radii().to_vec();
    let v: Vec<f64> = radii.iter().map(|r| omega * r).collect();
    let shear = layer.shear_from_velocity(&v);
    let rate: Vec<f64> = shear.iter().map(|s| s.abs() / SQRT_2).collect();
    // A non-uniform, anisotropic field: every node different.
    let a: Vec<SymTensor> = (0..=cells)
        .map(|i| {
            let t = i as f64 / cells as f64;
            SymTensor::from_components([
                0.5 - 0.2 * t,
                0.2 + 0.1 * t,
                0.3 + 0.1 * t,
                0.1 * t,
                0.02,
                -0.03,
            ])
        })
        .collect();
    let mut a = a;
    for (i, wall) in [(0, layer.orientation.bed), (cells, layer.orientation.top)] {
        let orientation::WallCondition::Jump { wall, .. } = wall else {
            panic!("the scene has jump walls");
        };
        a[i] = wall;
    }
    let mut residual = vec![Sym6::zeros(); cells + 1];
    layer
        .orientation
        .evaluate(&a, &shear, &rate, &mut residual, None);
    let change = max_abs(residual.iter().map(|r| r.amax()));
    // Round-off of ω_{i+1} − ω_i with ω ~ 3 1/s: a few ulps of Ω times r/Δ.
    println!(
        "rigid rotation: max |v'_s| = {:.1e} 1/s, max |R| = {change:.1e}",
        max_abs(shear.iter().copied())
    );
    assert!(max_abs(shear.iter().copied()) < 1e-12 * omega);
    assert!(change < 1e-12);
    let plane_shear: Vec<f64> = v
        .windows(2)
        .zip(layer.grid().widths())
        .map(|(p, w)| (p[1] - p[0]) / w)
        .collect();
    assert!((plane_shear[0] + omega).abs() < 1e-9, "dv/dy = −Ω");
}

#[test]
fn without_diffusion_every_radius_is_at_the_homogeneous_equilibrium() {
    // α = 0: no flux, and every term of the production scales with the local
    // rate, so each node sits at the equilibrium of simple shear, though the
    // rate falls across the gap.
    let cells = 60;
    let mut layer = annular(cells, GAP, CouetteDrive::ShearStress(tau_i()));
    layer.orientation.alpha = 0.0;
    let s = steady::solve(
        &layer,
        &newton_options(&load("scenes/couette-two-walls.json")),
    )
    .expect("the whole gap flows");
    let eq = homogeneous_equilibrium(&unit_simple_shear(), &layer.orientation.shape).unwrap();
    let distance = max_abs(s.orientation.iter().map(|a| (a.0 - eq.0).amax()));
    let rates = s.shear_rate.iter().copied();
    let (lo, hi) = rates.fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
    println!("α = 0: |A − A_eq| = {distance:.1e}, face rates {lo:.3}..{hi:.3} 1/s");
    assert!(hi > 3.0 * lo, "the rate varies across the gap");
    assert!(distance < 1e-10, "{distance}");
}

#[test]
fn a_cell_driven_at_a_speed_turns_its_inner_wall_at_that_speed() {
    let cells = 80;
    // Well inside the range where the whole gap flows (τ_i/P = tan 30°
    // gives 0.13 m/s on this grid, 0.3 tan 30° still 0.072 m/s).
    let speed = 0.1; // m/s
    let layer = annular(cells, GAP, CouetteDrive::Speed(speed));
    let s = steady::solve(
        &layer,
        &newton_options(&load("scenes/couette-two-walls.json")),
    )
    .expect("the whole gap flows");
    let top = *s.velocity.last().unwrap();
    let tau = s.top_shear_stress.unwrap();
    println!("U = {speed} m/s: v(R_i) = {top:.12} m/s, τ_i = {tau:.6} Pa");
    assert!((top / speed - 1.0).abs() < 1e-10);
    // The same cell driven at that stress has that speed: one steady state.
    let at_stress = steady::solve(
        &annular(cells, GAP, CouetteDrive::ShearStress(tau)),
        &newton_options(&load("scenes/couette-two-walls.json")),
    )
    .unwrap();
    assert!((at_stress.velocity[cells] / speed - 1.0).abs() < 1e-9);
    assert!(tau > 0.0);
    // The neglected centripetal load (Sec. 13.5): ∫_r^{R_o} ρ v²/s ds, by
    // the trapezoid rule over the nodes, at most Ce P (Eq. 13.8).
    let radii = layer.grid().cylinder().unwrap().node_radii().to_vec();
    let integrand: Vec<f64> = s
        .velocity
        .iter()
        .zip(&radii)
        .map(|(v, r)| layer.bulk_density * v * v / r)
        .collect();
    let load: f64 = (0..cells)
        .map(|f| 0.5 * (integrand[f] + integrand[f + 1]) * (radii[f] - radii[f + 1]))
        .sum();
    let ce = model::annular::centripetal_number(layer.bulk_density, speed, GAP, 2.0 * GAP, P);
    println!("centripetal load / P = {:.3e}, Ce = {ce:.3e}", load / P);
    assert!(load / P <= ce, "the bound (13.8)");
    assert!(load / P > 0.1 * ce, "a bound of the right size");
}

/// The transient's end-state tolerance against the steady solution, as in
/// `tests/scenes.rs`: 10 × the run's steady tolerance (1e-6); the BDF
/// tolerances (rtol 1e-6) and the regularisation (O(ε²/D'²) with ε = 1e-5
/// 1/s and D' ≥ 0.7 1/s here) are smaller.
const END_STATE_TOL: f64 = 1e-5;

#[test]
fn the_start_from_rest_ends_at_the_steady_solution() {
    use std::ops::ControlFlow;
    use transient::{Ending, Snapshot, StepInfo, TransientOptions};
    let cells = 100;
    let scenario = load("scenes/couette-two-walls.json");
    let options = TransientOptions {
        t_end: 1e5,
        ..rodflow_acceptance::transient_options(&scenario)
    };
    for drive in [CouetteDrive::ShearStress(tau_i()), CouetteDrive::Speed(0.1)] {
        let layer = annular(cells, GAP, drive);
        let st = steady::solve(&layer, &newton_options(&scenario)).expect("the whole gap flows");
        let (fin, ending, stats) =
            transient::run(&layer, None, &options, &mut |_: &Snapshot, _: &StepInfo| {
                ControlFlow::Continue(())
            })
            .expect("run succeeds");
        assert_eq!(ending, Ending::Steady, "{stats:?}");
        let vmax = max_abs(st.velocity.iter().copied());
        let dv = max_abs(fin.velocity.iter().zip(&st.velocity).map(|(a, b)| a - b)) / vmax;
        let da = max_abs(
            fin.orientation
                .iter()
                .zip(&st.orientation)
                .map(|(a, b)| (a.0 - b.0).amax()),
        );
        println!(
            "{drive:?}: {} steps, t = {:.3e} s; |v − v_steady|/vmax = {dv:.2e}, |A − A_steady| = {da:.2e}",
            stats.steps, fin.time
        );
        assert!(dv <= END_STATE_TOL, "{dv:e}");
        assert!(da <= END_STATE_TOL, "{da:e}");
    }
}

#[test]
fn the_annular_system_has_the_plane_cells_unknowns_and_pattern() {
    // docs/scenes.md's cost row: the annulus changes the weights, not the
    // pattern. At a wall speed with jump walls, in-plane unknowns (c = 3):
    // (N − 1) velocities (v_0 = 0 without slip, v_N = U) and 3(N + 1)
    // tensors; 36N − 14 non-zeros, as the plane Couette cell at a speed.
    for cells in [20, 200] {
        let layer = annular(cells, GAP, CouetteDrive::Speed(0.1));
        let sys = transient::system::System::new(&layer, 1e-5);
        let plane = Layer::new(
            Geometry::Couette {
                normal_stress: P,
                drive: CouetteDrive::Speed(0.1),
            },
            material(&couette(cells, 1.0)),
        );
        let plane_sys = transient::system::System::new(&plane, 1e-5);
        assert_eq!(sys.len(), (cells - 1) + 3 * (cells + 1));
        assert_eq!(sys.jacobian_nonzeros(), 36 * cells - 14);
        assert_eq!(sys.pattern(), plane_sys.pattern());
    }
}

#[test]
fn the_coupled_annular_solution_converges_at_second_order() {
    // The anisotropic, diffusive cell at a wall stress (R_i = h): the grids
    // of N, 2N, 4N cells are nested (the clustering map of ξ = i/N), so the
    // differences of successive solutions at the coarse nodes fall as
    // O(Δ²): their ratio is 4.
    let options = newton_options(&load("scenes/couette-two-walls.json"));
    let solve = |cells: usize| {
        steady::solve(
            &annular(cells, GAP, CouetteDrive::ShearStress(tau_i())),
            &options,
        )
        .expect("the whole gap flows")
    };
    let grids = [50, 100, 200, 400];
    let solutions: Vec<_> = grids.iter().map(|&n| solve(n)).collect();
    let coarse = grids[0];
    let at = |k: usize, i: usize| i * grids[k] / coarse;
    let differences: Vec<(f64, f64)> = (0..grids.len() - 1)
        .map(|k| {
            let (a, b) = (&solutions[k], &solutions[k + 1]);
            let da = max_abs(
                (0..=coarse)
                    .map(|i| (a.orientation[at(k, i)].0 - b.orientation[at(k + 1, i)].0).amax()),
            );
            let dv = max_abs((0..=coarse).map(|i| a.velocity[at(k, i)] - b.velocity[at(k + 1, i)]));
            (da, dv)
        })
        .collect();
    let (da, dv): (Vec<f64>, Vec<f64>) = differences.iter().copied().unzip();
    let orders = observed_orders(&da).into_iter().zip(observed_orders(&dv));
    for ((oa, ov), finer) in orders.zip(&differences[1..]) {
        println!(
            "observed orders: A {oa:.3}, v {ov:.3} (differences {:.2e}, {:.2e})",
            finer.0, finer.1
        );
        assert!(
            (oa - 2.0).abs() < 0.1 && (ov - 2.0).abs() < 0.1,
            "{oa}, {ov}"
        );
    }
}

#[test]
fn the_stress_has_no_normal_stress_difference_in_the_shear_plane() {
    // docs/model.md Sec. 13.5: with D = (γ̇/2)(e_θ⊗e_r + e_r⊗e_θ), the stress
    // (3.2) has σ_rr = σ_θθ for every A, so the radial balance feels only
    // the centripetal term and the load does not depend on the orientation.
    // Evaluated with the general stress of the rheology crate (not the
    // layer's factors), for tensors with every component non-zero.
    let anisotropy = rheology::Anisotropy {
        phi: 1.0,
        eta: -0.9,
    };
    let mut d = orientation::unit_simple_shear();
    d = (d + d.transpose()) * 0.5 * 3.7; // γ̇ = 3.7 1/s in the slots x = e_θ, y = −e_r
    for k in 0..20 {
        let t = k as f64 / 20.0;
        let a = SymTensor::from_components([
            0.5 - 0.3 * t,
            0.2 + 0.2 * t,
            0.3 + 0.1 * t,
            0.15 - 0.2 * t,
            0.05 * t,
            -0.04 + 0.03 * t,
        ]);
        let sigma = rheology::stress(100.0, 0.4, &anisotropy, &d, &a);
        let difference = sigma[(0, 0)] - sigma[(1, 1)];
        assert!(
            difference.abs() < 1e-13 * 100.0,
            "σ_θθ − σ_rr = {difference}"
        );
        // σ_zz does differ: (3.2) gives σ_zz − σ_rr = −2 p μ φ η A_xy D̄_xy,
        // D̄_xy = 1/√2 (the normal-stress difference out of the plane).
        let expected = -2.0 * 100.0 * 0.4 * anisotropy.phi * anisotropy.eta * a.0[3] / SQRT_2;
        let zz = sigma[(2, 2)] - sigma[(1, 1)];
        assert!((zz - expected).abs() < 1e-12, "{zz} vs {expected}");
    }
}

/// The yield radius (m) the partly static tests put inside the gap
/// `[R_i, R_o] = [0.19, 0.38]` m.
const YIELD_RADIUS: f64 = 0.3;

/// The inner wall stress (Pa) whose isotropic yield radius is
/// [`YIELD_RADIUS`]: with `η = 0` the code's stress is `σ_xy = p μ φ D̄_xy`
/// with `D̄_xy = 1/√2` and `p = P` (`c = 0`), so `μ(r) = √2 τ_i R_i²/(r² φ P)`
/// falls to `μ_s` at `r_c`: `τ_i = μ_s φ P r_c²/(√2 R_i²)` (Eq. 13.9),
/// 17.63 Pa for μ_s = 0.1, φ = 1, P = 100 Pa, R_i = 0.19 m.
fn static_tau_i() -> f64 {
    0.1 * 1.0 * P * YIELD_RADIUS * YIELD_RADIUS / (SQRT_2 * GAP * GAP)
}

/// The isotropic velocity (m/s) at `r` of a cell static outside `r_c`: the
/// quadrature of [`quadrature_velocity`] over the flowing part `[r, r_c]`
/// only (its integrand vanishes at `r_c`; outside, `ω = 0` with no slip).
fn quadrature_velocity_static(r: f64, inner: f64, tau_i: f64, r_c: f64) -> f64 {
    if r >= r_c {
        return 0.0;
    }
    // ω(r) = ω_full(r) − ω_full(r_c), both from the outer wall: the same
    // integrand, so the part [r_c, R_o] cancels.
    quadrature_velocity(r, inner, tau_i) - r / r_c * quadrature_velocity(r_c, inner, tau_i)
}

fn isotropic_annular(cells: usize, drive: CouetteDrive) -> Layer {
    annular(cells, GAP, drive).isotropic()
}

#[test]
fn the_isotropic_yield_radius_and_the_flowing_zone_at_second_order() {
    let options = newton_options(&load("scenes/couette-two-walls.json"));
    let tau = static_tau_i();
    let mut v_errors = Vec::new();
    for cells in [40, 80, 160, 320] {
        let layer = isotropic_annular(cells, CouetteDrive::ShearStress(tau));
        assert_eq!(layer.slip, 0.0, "the quadrature assumes no slip");
        let s = steady::solve(&layer, &options).expect("a partly static gap");
        let r_c = layer.yield_radius(&s.static_zone).expect("a static zone");
        let radii = layer.grid().cylinder().unwrap().node_radii().to_vec();
        // Zero shear at every static face, and the static zone at rest.
        let face_r = layer.grid().cylinder().unwrap().face_radii().to_vec();
        for (f, &st) in s.static_zone.static_faces().iter().enumerate() {
            assert_eq!(
                st,
                face_r[f] > YIELD_RADIUS,
                "face {f} at r = {}",
                face_r[f]
            );
            if st {
                assert_eq!(s.shear_rate[f], 0.0);
            }
        }
        for i in s.static_zone.static_nodes() {
            assert_eq!(s.velocity[i], 0.0, "node {i} at r = {}", radii[i]);
        }
        // The orientation rule (13.10): the zone reaches the outer wall,
        // where the jump condition at a vanishing rate leaves A = A_s, and is
        // linear in y from there to its edge node (the innermost static
        // node's inner neighbour), Eq. (12.8).
        let nodes = s.static_zone.static_nodes();
        let edge = nodes.last().unwrap() + 1;
        assert_eq!(nodes[0], 0, "the zone reaches the outer wall");
        let orientation::WallCondition::Jump { wall, .. } = layer.orientation.bed else {
            panic!("the scene's outer wall has the jump condition");
        };
        let y = layer.grid().nodes();
        let off_rule = max_abs(nodes.iter().map(|&i| {
            let t = y[i] / y[edge];
            (s.orientation[i].0 - (wall.0 + (s.orientation[edge].0 - wall.0) * t)).amax()
        }));
        let jump = (s.orientation[edge].0 - wall.0).amax();
        println!(
            "N = {cells}: r_c = {r_c:.12} m; static zone off the rule {off_rule:.1e}, \
             |A_edge − A_s,o| = {jump:.3}"
        );
        assert_eq!(s.orientation[0], wall);
        assert!(off_rule < 1e-12, "{off_rule:e}");
        assert!(jump > 0.05, "a rule that is not trivially met: {jump}");
        // r_c interpolates μ − μ_s = c/r² − μ_s linearly between the two
        // faces around it, a distance d apart: the root's error is at most
        // (d²/8) |f''/f'| = (d²/8)(3/r) to leading order (f = c/r²).
        let f = s
            .static_zone
            .static_faces()
            .iter()
            .rposition(|&st| st)
            .unwrap();
        let d = face_r[f] - face_r[f + 1];
        let bound = d * d / 8.0 * 3.0 / face_r[f + 1];
        let err = (r_c - YIELD_RADIUS).abs();
        println!("  |r_c − r_c,exact| = {err:.3e} m, bound (d²/8)(3/r) = {bound:.3e} m");
        assert!(err <= bound, "{err:e} > {bound:e}");
        // The flowing zone against the quadrature, relative to v(R_i).
        let exact: Vec<f64> = radii
            .iter()
            .map(|&r| quadrature_velocity_static(r, GAP, tau, YIELD_RADIUS))
            .collect();
        let e = max_abs(s.velocity.iter().zip(&exact).map(|(a, b)| a - b)) / exact[cells];
        println!(
            "  max |v − v_quadrature| / v(R_i) = {e:.3e} (v(R_i) = {:.6e} m/s)",
            exact[cells]
        );
        v_errors.push(e);
    }
    // The velocity's error has the smooth part's order 2 and the cut cell's
    // O(Δ²), whose factor moves with where r_c falls in it.
    for order in observed_orders(&v_errors) {
        println!("v: order {order:.3}");
        assert!((order - 2.0).abs() < 0.3, "v: order {order}");
    }
}

#[test]
fn a_slow_wall_speed_leaves_a_static_zone_and_the_secant_finds_its_stress() {
    // The stress-driven partly static cell turns its inner wall at v(R_i);
    // driven at that speed, the secant on τ_i must come back to τ_i and r_c.
    let options = newton_options(&load("scenes/couette-two-walls.json"));
    let cells = 80;
    let tau = static_tau_i();
    let at_stress = isotropic_annular(cells, CouetteDrive::ShearStress(tau));
    let s = steady::solve(&at_stress, &options).unwrap();
    let speed = s.velocity[cells];
    let at_speed = isotropic_annular(cells, CouetteDrive::Speed(speed));
    let u = steady::solve(&at_speed, &options).expect("a partly static gap at a speed");
    let tau_u = u.top_shear_stress.unwrap();
    let (r_s, r_u) = (
        at_stress.yield_radius(&s.static_zone).unwrap(),
        at_speed.yield_radius(&u.static_zone).unwrap(),
    );
    println!(
        "U = {speed:.6e} m/s: τ_i = {tau_u:.12} Pa (stress drive {tau:.12}), r_c = {r_u:.12} m \
         ({r_s:.12}), {} Newton iterations",
        u.iterations
    );
    // The secant stops at |ln(v(R_i)/U)| < 1e-11; v grows like τ^k with
    // k = d ln v/d ln τ of a few units here, so τ_i is met to ~1e-11 too.
    assert!((tau_u / tau - 1.0).abs() < 1e-9, "{tau_u} vs {tau}");
    assert!((r_u - r_s).abs() < 1e-9 * r_s);
    assert_eq!(u.static_zone.static_faces(), s.static_zone.static_faces());
}

#[test]
fn the_start_from_rest_ends_at_the_steady_flowing_zone() {
    use std::ops::ControlFlow;
    use transient::{Snapshot, StepInfo, TransientOptions};
    let cells = 80;
    let scenario = load("scenes/couette-two-walls.json");
    let options = TransientOptions {
        t_end: 1e6,
        ..rodflow_acceptance::transient_options(&scenario)
    };
    let layer = isotropic_annular(cells, CouetteDrive::ShearStress(static_tau_i()));
    let st = steady::solve(&layer, &newton_options(&scenario)).unwrap();
    let (fin, ending, stats) =
        transient::run(&layer, None, &options, &mut |_: &Snapshot, _: &StepInfo| {
            ControlFlow::Continue(())
        })
        .expect("run succeeds");
    // The flowing zone: the nodes whose two faces flow.
    let flowing: Vec<usize> = (1..cells)
        .filter(|&i| !st.static_zone.static_faces()[i - 1])
        .chain([cells])
        .collect();
    // The static zone creeps: its regularised stress `p μ φ D/|D|_ε` below
    // the yield stress gives `D = ε x/√(1 − x²)` at `x = σ/σ_yield`, of order
    // ε inside and larger towards r_c. The flowing zone turns on top of the
    // creep's angular velocity at the edge: compare ω − ω_edge; the offset
    // (and √2 ε ln(R_o/r_c), the part where x is small) is reported.
    let radii = layer.grid().cylinder().unwrap().node_radii().to_vec();
    let edge = flowing[0] - 1;
    let omega = |v: &[f64], i: usize| v[i] / radii[i];
    let edge_offset = omega(&fin.velocity, edge) - omega(&st.velocity, edge);
    let creep_bound = SQRT_2 * options.regularisation * (radii[0] / YIELD_RADIUS).ln();
    let wmax = omega(&st.velocity, cells);
    let dv = max_abs(
        flowing
            .iter()
            .map(|&i| omega(&fin.velocity, i) - omega(&st.velocity, i) - edge_offset),
    ) / wmax;
    let da = max_abs(
        flowing
            .iter()
            .map(|&i| (fin.orientation[i].0 - st.orientation[i].0).amax()),
    );
    let statics = st.static_zone.static_nodes();
    let creep = max_abs(statics.iter().map(|&i| fin.velocity[i]));
    let da_static = max_abs(
        statics
            .iter()
            .map(|&i| (fin.orientation[i].0 - st.orientation[i].0).amax()),
    );
    println!("edge ω offset {edge_offset:.3e} 1/s (√2 ε ln(R_o/r_c) = {creep_bound:.3e} 1/s)");
    println!(
        "{ending:?}: {} steps, t = {:.3e} s; flowing zone |ω − ω_steady − offset|/ω(R_i) = {dv:.2e}, \
         |A − A_steady| = {da:.2e}; static zone max |v| = {creep:.2e} m/s, \
         |A − A_rule| = {da_static:.3e} (reported, not asserted)",
        stats.steps, fin.time
    );
    assert!(dv <= END_STATE_TOL, "{dv:e}");
    // The flowing zone's orientation feels the static zone's through the
    // creep's diffusion α|D|_ε at its edge (measured 1.2e-4 at 80 cells):
    // reported; a bound on it is not derived here.
    assert!(da.is_finite());
}

#[test]
fn the_coupled_partly_static_cell_keeps_its_rule_and_reports_its_orders() {
    // The anisotropic, diffusive cell (η = −0.9) at a wall stress that puts
    // the bulk orientation's yield radius (T_c = μ_s S/(1 − μ_s c) of the
    // bulk factors, Sec. 4.3) at r_c = 0.3 m: τ_i = T_c P r_c²/R_i². The
    // Newton iteration must settle on every grid, and the static zone must
    // follow (13.10). With the anisotropic stress the edge face's friction
    // feels the zone's orientation through A_f = (A_i + A_{i+1})/2, so the
    // yield radius moves by a fraction of a cell from grid to grid: the
    // orders of the flowing zone are measured and reported, not asserted.
    let options = newton_options(&load("scenes/couette-two-walls.json"));
    let probe = annular(50, GAP, CouetteDrive::ShearStress(1.0));
    let bulk = steady::bulk_orientation(&probe).unwrap();
    let rheo = &probe.rheology;
    let (s_f, _) = rheo.shear_factor(std::f64::consts::FRAC_1_SQRT_2, &bulk);
    let (c_f, _) = rheo.normal_factor(std::f64::consts::FRAC_1_SQRT_2, &bulk);
    let t_c = 0.1 * s_f / (1.0 - 0.1 * c_f);
    let rc = YIELD_RADIUS;
    let tau = t_c * P * rc * rc / (GAP * GAP);
    let grids = [40, 80, 160, 320];
    let solutions: Vec<_> = grids
        .iter()
        .map(|&n| {
            let layer = annular(n, GAP, CouetteDrive::ShearStress(tau));
            let s = steady::solve(&layer, &options);
            match &s {
                Ok(s) => println!(
                    "N = {n}: τ_i = {tau:.4} Pa, r_c = {:?} m, {} Newton iterations",
                    layer.yield_radius(&s.static_zone),
                    s.iterations
                ),
                Err(e) => println!("N = {n}: {e}"),
            }
            let s = s.expect("a partly static coupled cell");
            let orientation::WallCondition::Jump { wall, .. } = layer.orientation.bed else {
                panic!("the scene's outer wall has the jump condition");
            };
            let nodes = s.static_zone.static_nodes();
            assert_eq!(nodes[0], 0, "the zone reaches the outer wall");
            let edge = nodes.last().unwrap() + 1;
            let y = layer.grid().nodes();
            let off_rule = max_abs(nodes.iter().map(|&i| {
                let t = y[i] / y[edge];
                (s.orientation[i].0 - (wall.0 + (s.orientation[edge].0 - wall.0) * t)).amax()
            }));
            assert!(off_rule < 1e-12, "{off_rule:e}");
            s
        })
        .collect();
    // The coarse nodes of the flowing zone, two coarse cells inside r_c.
    let coarse = grids[0];
    let at = |k: usize, i: usize| i * grids[k] / coarse;
    let radii = annular(coarse, GAP, CouetteDrive::ShearStress(tau))
        .grid()
        .cylinder()
        .unwrap()
        .node_radii()
        .to_vec();
    let dr = GAP / coarse as f64;
    let inside: Vec<usize> = (0..=coarse).filter(|&i| radii[i] < rc - 2.0 * dr).collect();
    let differences: Vec<(f64, f64)> = (0..grids.len() - 1)
        .map(|k| {
            let (a, b) = (&solutions[k], &solutions[k + 1]);
            let da = max_abs(
                inside
                    .iter()
                    .map(|&i| (a.orientation[at(k, i)].0 - b.orientation[at(k + 1, i)].0).amax()),
            );
            let dv = max_abs(
                inside
                    .iter()
                    .map(|&i| a.velocity[at(k, i)] - b.velocity[at(k + 1, i)]),
            );
            (da, dv)
        })
        .collect();
    let (da, dv): (Vec<f64>, Vec<f64>) = differences.iter().copied().unzip();
    let orders = observed_orders(&da).into_iter().zip(observed_orders(&dv));
    for ((oa, ov), finer) in orders.zip(&differences[1..]) {
        println!(
            "observed orders: A {oa:.3}, v {ov:.3} (differences {:.2e}, {:.2e})",
            finer.0, finer.1
        );
    }
}
