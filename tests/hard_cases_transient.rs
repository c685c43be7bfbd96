//! Hard cases of the transient driver (issue: "hard cases stay numerically
//! stable"), the companions of `hard_cases.rs`: each run from rest either
//! reaches the steady state with the invariants held at every accepted step,
//! or ends with the steady solver's diagnosis. Coarse grids (≤ 100 cells).
//!
//! Run with `cargo test --release -p rodflow-acceptance --test hard_cases_transient -- --nocapture`
//! to see the measured numbers (they are quoted in `docs/hard-cases.md`).
//!
//! # Tolerances
//!
//! - Trace: `|tr A − 1| ≤` [`TRACE_TOL`] = 1e-9 = `transient.atol` at every
//!   step. The six-component law conserves the trace (`d tr A/dt = 0` on
//!   `tr A = 1`), and a Newton iteration with the exact Jacobian would keep
//!   it to round-off; but BDF's Newton iteration runs with a Jacobian up to
//!   [`transient::JACOBIAN_EVERY`] steps old and stops once its update is
//!   within the error-control tolerance (atol = 1e-9 on the A components),
//!   so each step's A, and with it its trace, is exact only to within that
//!   tolerance. Measured: ≤ 1e-13 for the paper density, 7.9e-12 (discs,
//!   dense variant), 2.0e-10 for needles l/d = 20 after 818 steps, the
//!   worst case. The steady solver's Newton converges to 1e-10 in the update
//!   with the exact Jacobian, hence its tighter 1e-12 (`hard_cases.rs`).
//! - Smallest eigenvalue `≥ −1e-12` at every step (measured, printed per
//!   case: it is exactly 0 at the Dirichlet flat bed, and ≥ 0 elsewhere).
//! - End state against `steady::solve`: [`END_STATE_TOL`] = 1e-5 in `A` and
//!   in `v` relative to its maximum, i.e. 10 × `transient.steady_tolerance`
//!   (1e-6): the run stops once the scaled time derivative (the change of `A`
//!   per unit of local strain, of `v` per `g sin γ`) is below 1e-6, so the end
//!   state lies within O(1e-6) of the fixed point; the integration
//!   tolerances (rtol 1e-6, atol 1e-9) and the regularisation (O(ε²/D'²),
//!   ε = 1e-5 1/s) are smaller still. The same bound as
//!   `crates/rodflow/tests/run.rs`.

use orientation::{invariants, SymTensor};
use rodflow::Scenario;
use rodflow_acceptance::{load, transient_options, OTHER_FRICTION_LAWS};
use std::ops::ControlFlow;
use transient::{Ending, Observer, RunStats, Snapshot, StepInfo, StepState};

/// See the crate documentation.
const END_STATE_TOL: f64 = 1e-5;

/// See the crate documentation.
const TRACE_TOL: f64 = 1e-9;

/// Invariants over every accepted step.
#[derive(Debug)]
struct Watch {
    steps: usize,
    worst_trace: f64,
    lowest_eigenvalue: f64,
    largest_out_of_plane: f64,
    non_finite: usize,
    /// The scaled rate of the last step row.
    last_residual: f64,
}

impl Default for Watch {
    fn default() -> Self {
        Watch {
            steps: 0,
            worst_trace: 0.0,
            lowest_eigenvalue: f64::INFINITY,
            largest_out_of_plane: 0.0,
            non_finite: 0,
            last_residual: f64::NAN,
        }
    }
}

impl Watch {
    fn record(&mut self, velocity: &[f64], orientation: &[SymTensor]) {
        for a in orientation {
            if a.0.iter().any(|c| !c.is_finite()) {
                self.non_finite += 1;
                continue;
            }
            self.worst_trace = self.worst_trace.max((a.trace() - 1.0).abs());
            self.lowest_eigenvalue = self.lowest_eigenvalue.min(invariants(a).eigenvalues[0]);
            self.largest_out_of_plane = self
                .largest_out_of_plane
                .max(a.0[4].abs().max(a.0[5].abs()));
        }
        self.non_finite += velocity.iter().filter(|v| !v.is_finite()).count();
    }

    /// The invariants held at every step.
    fn assert_admissible(&self, label: &str) {
        assert!(self.steps > 0, "{label}: no step observed");
        assert_eq!(self.non_finite, 0, "{label}: non-finite values");
        assert!(self.worst_trace <= TRACE_TOL, "{label}: {self:?}");
        assert!(self.lowest_eigenvalue >= -1e-12, "{label}: {self:?}");
        assert_eq!(self.largest_out_of_plane, 0.0, "{label}: {self:?}");
    }
}

impl Observer for Watch {
    fn snapshot(&mut self, s: &Snapshot, _: &StepInfo) -> ControlFlow<()> {
        self.record(&s.velocity, &s.orientation);
        ControlFlow::Continue(())
    }

    fn step(&mut self, state: &StepState<'_>, info: &StepInfo) -> ControlFlow<()> {
        self.steps += 1;
        self.last_residual = info.residual;
        self.record(state.velocity, state.orientation);
        ControlFlow::Continue(())
    }

    fn wants_steps(&self) -> bool {
        true
    }
}

/// A finished run with what was watched.
struct Run {
    scenario: Scenario,
    fin: Snapshot,
    ending: Ending,
    stats: RunStats,
    watch: Watch,
}

fn run(s: &Scenario) -> Run {
    let problem = rodflow::problem::layer(s).expect("valid scenario");
    let mut watch = Watch::default();
    let (fin, ending, stats) =
        transient::run(&problem, None, &transient_options(s), &mut watch).expect("the run ends");
    Run {
        scenario: s.clone(),
        fin,
        ending,
        stats,
        watch,
    }
}

impl Run {
    fn print(&self, label: &str) {
        println!(
            "{label}: {:?} at t = {:.3e} s after {} steps ({:.2} s); every step: \
             |tr A − 1| ≤ {:.1e}, smallest eigenvalue {:.3e}",
            self.ending,
            self.fin.time,
            self.stats.steps,
            self.stats.wall_time.as_secs_f64(),
            self.watch.worst_trace,
            self.watch.lowest_eigenvalue
        );
    }

    /// Steady ending, invariants at every step, and the end state within
    /// [`END_STATE_TOL`] of `steady::solve`; returns (|Δv|/vmax, |ΔA|).
    fn assert_steady_solution(&self, label: &str) -> (f64, f64) {
        self.print(label);
        assert_eq!(self.ending, Ending::Steady, "{label}");
        self.watch.assert_admissible(label);
        let problem = rodflow::problem::layer(&self.scenario).unwrap();
        let st = steady::solve(&problem, &Default::default()).expect("steady solve");
        let vmax = st.velocity.iter().cloned().fold(0.0, f64::max);
        let dv = self
            .fin
            .velocity
            .iter()
            .zip(&st.velocity)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / vmax;
        let da = self
            .fin
            .orientation
            .iter()
            .zip(&st.orientation)
            .map(|(a, b)| (a.0 - b.0).amax())
            .fold(0.0, f64::max);
        println!("{label}: end state vs steady::solve: |Δv|/vmax = {dv:.2e}, |ΔA| = {da:.2e}");
        assert!(
            dv < END_STATE_TOL && da < END_STATE_TOL,
            "{label}: {dv:.2e} {da:.2e}"
        );
        (dv, da)
    }

    /// A diagnosis ending of the given kind, near the bed for a static one.
    fn assert_diagnosis(&self, label: &str, runaway: bool) {
        self.print(label);
        self.watch.assert_admissible(label);
        let Ending::Diagnosis(d) = self.ending else {
            panic!("{label}: expected a diagnosis, got {:?}", self.ending);
        };
        let h = self.scenario.derived().unwrap().height_m;
        println!("{label}: {d} (y/h = {:.3e})", d.height / h);
        assert!(d.height >= 0.0 && d.height <= h, "{label}: {d}");
        if runaway {
            assert!(
                matches!(d.diagnosis, rheology::ShearDiagnosis::Runaway { .. }),
                "{label}: {d}"
            );
        } else {
            assert!(
                matches!(d.diagnosis, rheology::ShearDiagnosis::Static { .. }),
                "{label}: {d}"
            );
            assert!(d.height < 0.01 * h, "{label}: {d}");
        }
    }
}

fn paper(cells: usize) -> Scenario {
    let mut s = load("paper/alpha-0.01_nu-0.05.json");
    s.numerics.cells = cells;
    s
}

fn dense(cells: usize) -> Scenario {
    let mut s = load("paper-dense/alpha-0.01_nu-0.05.json");
    s.numerics.cells = cells;
    s
}

#[test]
fn dirichlet_flat_bed_keeps_the_smallest_eigenvalue_at_zero() {
    // ν̄ = 0: the bed node is held at the flat tensor, whose eigenvalue
    // across the bed is 0 (docs/model.md Sec. 3); every other node must stay ≥ 0.
    let mut s = paper(50);
    s.orientation.as_mut().unwrap().nu_bar_s = Some(0.0);
    let r = run(&s);
    r.assert_steady_solution("Dirichlet flat bed (ν̄ = 0)");
    assert!(r.watch.lowest_eigenvalue >= -1e-12);
}

#[test]
fn thin_layer_reaches_the_steady_solution_on_a_resolving_grid() {
    let mut s = paper(100);
    s.orientation.as_mut().unwrap().alpha_bar = Some(1e-4);
    let r = run(&s);
    r.assert_steady_solution("ᾱ = 1e-4, 100 cells");
    let layer = rodflow::problem::layer(&r.scenario)
        .unwrap()
        .bed_layer(&r.fin.orientation);
    println!("ᾱ = 1e-4, 100 cells: {layer:?}");
    assert!(!layer.under_resolved(), "{layer:?}");
}

#[test]
fn nearly_zero_flux_wall_puts_the_bed_near_the_bulk() {
    let mut s = dense(50);
    s.orientation.as_mut().unwrap().nu_bar_s = Some(10.0);
    let r = run(&s);
    r.assert_steady_solution("ν̄ = 10 (dense)");
    let (bed, bulk) = (
        invariants(&r.fin.orientation[0]).nematic_order,
        invariants(r.fin.orientation.last().unwrap()).nematic_order,
    );
    println!("ν̄ = 10: bed a_3 {bed:.6}, bulk a_3 {bulk:.6}");
    assert!((bed - bulk).abs() < 1e-3 * bulk, "bed {bed} bulk {bulk}");
}

/// A static layer creeps at the regularisation's rates (|v'| ~ ε = 1e-6 1/s),
/// so its orientation relaxes on the time 1/D' ~ 1/ε: the driver's steady
/// test is reached only after ~1e4–1e7 s of simulated time. Either way the
/// ending is the static diagnosis: at the steady test, or at `t_end` (the
/// default 2000 s here), where the driver applies the steady diagnosis to
/// the final orientation.
#[test]
fn gentle_slopes_end_with_the_static_diagnosis() {
    for (slope, label) in [
        (1.0, "1° (whole layer static)"),
        (1.7, "1.7° (bed layer static)"),
    ] {
        let mut s = paper(50);
        s.orientation.as_mut().unwrap().nu_bar_s = Some(0.0);
        s.geometry.slope_deg = Some(slope);
        s.transient.t_end_s = 1e9;
        run(&s).assert_diagnosis(label, false);
        s.transient.t_end_s = 2000.0;
        run(&s).assert_diagnosis(&format!("{label}, t_end = 2000 s"), false);
    }
}

#[test]
fn steep_slope_ends_on_the_runaway() {
    let mut s = paper(50);
    s.geometry.slope_deg = Some(80.0);
    run(&s).assert_diagnosis("80° (runaway)", true);
}

#[test]
fn spheres_stay_isotropic_in_the_bulk() {
    let mut s = paper(100);
    s.grains.lambda = None;
    s.grains.psi = None;
    s.grains.length_m = s.grains.diameter_m;
    s.orientation.as_mut().unwrap().alpha_bar = Some(0.001);
    let r = run(&s);
    r.assert_steady_solution("spheres (r_g = 0)");
    let h = s.derived().unwrap().height_m;
    let nodes = rodflow::problem::layer(&s).unwrap().grid().nodes().to_vec();
    let mut worst: f64 = 0.0;
    for (y, a) in nodes.iter().zip(&r.fin.orientation) {
        if *y > 0.8 * h {
            worst = worst.max((a.0 - SymTensor::isotropic().0).amax());
            assert!(invariants(a).theta.is_nan(), "θ undefined at y = {y}");
        }
    }
    println!("spheres: max |A − I/3| above y/h = 0.8: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn discs_and_needles_keep_admissible_orientation() {
    for length_over_diameter in [0.5, 0.1, 20.0, 199.0] {
        let mut s = dense(50);
        s.grains.lambda = None;
        s.grains.psi = None;
        s.grains.length_m = Some(length_over_diameter * s.grains.diameter_m.unwrap());
        run(&s).assert_steady_solution(&format!("l/d = {length_over_diameter}"));
    }
}

#[test]
fn other_friction_laws_agree_with_the_steady_solver() {
    for law in OTHER_FRICTION_LAWS {
        let mut s = dense(50);
        s.rheology.as_mut().unwrap().friction = law;
        // β = 0.5 with μ_1 = 1 is steady only at t ≈ 5.6e3 s (surface
        // velocity 1.1e3 m/s): past the default t_end of 2000 s.
        s.transient.t_end_s = 1e5;
        run(&s).assert_steady_solution(&format!("{law:?}"));
    }
}

#[test]
fn the_density_range_reaches_the_steady_solution() {
    for rho in [0.1, 2000.0] {
        let mut s = paper(50);
        s.rheology.as_mut().unwrap().bulk_density_kg_m3 = rho;
        run(&s).assert_steady_solution(&format!("ρ = {rho} kg/m³"));
    }
}

/// Fine grids: the start from rest sends a yield front through the layer,
/// every face crossing the regularisation's kink in turn, and a step may
/// need many Newton retries there. Under diffsol's default of ten failures
/// per step both runs below stopped with "too many nonlinear solver
/// failures"; with [`transient::NEWTON_FAILURES_PER_STEP`] they reach the
/// steady solution on the same grid.
#[test]
fn fine_grids_get_through_the_yield_front() {
    let mut bagnold = load("bagnold.json");
    bagnold.numerics.cells = 1600;
    run(&bagnold).assert_steady_solution("bagnold.json, 1600 cells");
}

/// The steps of a run of `s` from rest, which must reach the steady
/// solution (`label` names it).
fn steps_to_steady(s: &Scenario, label: &str) -> usize {
    let r = run(s);
    r.assert_steady_solution(label);
    r.stats.steps
}

/// The Couette scene's start from rest: the moving wall's shear enters the
/// first cells, and later the fixed wall's boundary layer yields face by
/// face; every face crosses the kink of `|D|_ε` in bursts of Newton
/// failures. With a Jacobian of its own at the steps after a failure
/// (`transient::FRESH_JACOBIAN_AFTER_FAILURE`) it took 1,848 steps at 4000
/// cells against 996 at 400 (without: 2,960 against 1,439, docs/hard-cases.md).
/// Bound: twice the steps at 400 cells, reaching the steady solution.
#[test]
fn couette_start_costs_at_most_twice_its_400_cell_steps_on_4000_cells() {
    let steps = |cells| {
        let mut s = load("scenes/couette-two-walls.json");
        s.numerics.cells = cells;
        steps_to_steady(&s, &format!("couette-two-walls, {cells} cells"))
    };
    let (coarse, fine) = (steps(400), steps(4000));
    assert!(
        fine <= 2 * coarse,
        "{fine} steps at 4000 cells, {coarse} at 400"
    );
}

/// The start from rest costs about the same on every grid. The dense cases
/// with a Dirichlet flat bed (ν̄ = 0) took 8,331 and 6,838 steps at 1600
/// cells against 433 and 432 at 400, with the step size stuck at 1e-12 s:
/// the velocity next to the bed grows as `ε Δ_0`, below a uniform `atol`
/// on a fine grid. With the velocity tolerances of
/// `System::absolute_tolerances` (docs/model.md Sec. 11.4) both must reach
/// the steady solution within twice their steps at 400 cells. A step count
/// is deterministic: the bound is on the work, not on the wall time.
#[test]
fn dense_dirichlet_start_costs_the_same_on_a_fine_grid() {
    for alpha in [0.001, 0.005] {
        let steps = |cells| {
            let mut s = dense(cells);
            s.orientation.as_mut().unwrap().alpha_bar = Some(alpha);
            s.orientation.as_mut().unwrap().nu_bar_s = Some(0.0);
            steps_to_steady(&s, &format!("dense, ᾱ = {alpha}, ν̄ = 0, {cells} cells"))
        };
        let (coarse, fine) = (steps(400), steps(1600));
        assert!(
            fine <= 2 * coarse,
            "ᾱ = {alpha}: {fine} steps at 1600 cells, {coarse} at 400"
        );
    }
}

/// A run that converges ends by the steady test itself, not by the steady
/// state next to its state (docs/model.md Sec. 11.4, "The steady test"),
/// which waits for `F(y)` to stall above the tolerance for three steps.
/// The dense case ᾱ = 0.001, ν̄ = 0.02 on 400 cells is one whose derivative
/// estimate passes the test a step before `F(y)` does (measured: `F(y)`
/// 1.11e-6 there, against the tolerance 1e-6): it must end by its own rate,
/// its last row below the tolerance.
#[test]
fn a_converging_run_ends_by_its_own_rate() {
    let mut s = load("paper-dense/alpha-0.001_nu-0.02.json");
    s.numerics.cells = 400;
    let r = run(&s);
    r.print("dense, alpha 0.001, nu 0.02, 400 cells");
    println!("  last row's rate {:.3e}", r.watch.last_residual);
    assert_eq!(r.ending, Ending::Steady);
    assert!(!r.stats.settled, "{:?}", r.stats);
    assert!(
        r.watch.last_residual < s.transient.steady_tolerance,
        "{}",
        r.watch.last_residual
    );
}
