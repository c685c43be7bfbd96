//! Drives that change in time on a layer (docs/model.md Sec. 6.1): a Couette
//! wall reversed or ramped up, an incline's slope stepped. Each run is
//! checked against an independent end state: the mirror image of the forward
//! run, the steady solver at the new loads, the run with the constant drive.
//!
//! Run with `cargo test --release -p rodflow-acceptance --test drives -- --nocapture`
//! to see the measured numbers (steps, strains).
//!
//! # Tolerances
//!
//! [`END_STATE_TOL`] = 1e-5 = 10 × the transient's steady tolerance (1e-6),
//! as in `scenes.rs` and `hard_cases_transient.rs`: a run stops once the
//! scaled time derivative is below 1e-6, so its end state lies within
//! O(1e-6) of the fixed point; orientation components absolute, velocities
//! relative to the largest speed.

use orientation::{invariants, SymTensor};
use rodflow::Scenario;
use rodflow_acceptance::load;
use serde_json::{json, Value};
use std::ops::ControlFlow;
use transient::{Ending, Observer, RunStats, Snapshot, StepInfo, StepState};

/// See the crate documentation.
const END_STATE_TOL: f64 = 1e-5;
/// The reversal scene's time of reversal (s) and wall speed (m/s).
const REVERSAL_TIME: f64 = 20.0;
const WALL_SPEED: f64 = 0.5;

/// The reversal scene on 100 cells (its cost grows with the grid:
/// docs/hard-cases.md).
fn reversal() -> Scenario {
    load("scenes/couette-shear-reversal.json")
        .with_value("numerics.cells", json!(100))
        .unwrap()
}

/// The mid-gap orientation after every step past the reversal.
#[derive(Default)]
struct MidGap {
    a: Vec<(f64, SymTensor)>,
}

impl Observer for MidGap {
    fn snapshot(&mut self, _: &Snapshot, _: &StepInfo) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn step(&mut self, state: &StepState<'_>, _: &StepInfo) -> ControlFlow<()> {
        if state.time > REVERSAL_TIME {
            let mid = state.orientation.len() / 2;
            self.a.push((state.time, state.orientation[mid]));
        }
        ControlFlow::Continue(())
    }
    fn wants_steps(&self) -> bool {
        true
    }
}

fn run_with(scenario: &Scenario, observer: &mut dyn Observer) -> (Snapshot, Ending, RunStats) {
    let layer = rodflow::problem::layer(scenario).expect("a valid scenario");
    let options = rodflow::settings::transient_options(scenario);
    transient::run(&layer, None, &options, observer).expect("the run ends")
}

fn run(scenario: &Scenario) -> (Snapshot, Ending, RunStats) {
    run_with(scenario, &mut |_: &Snapshot, _: &StepInfo| {
        ControlFlow::Continue(())
    })
}

/// Largest differences of two end states: velocity relative to `speed`,
/// orientation absolute, `b` seen in the mirror `x → −x` if `mirror`.
fn distance(a: &Snapshot, b: &Snapshot, speed: f64, mirror: bool) -> (f64, f64) {
    let sign = if mirror { -1.0 } else { 1.0 };
    let dv = a
        .velocity
        .iter()
        .zip(&b.velocity)
        .map(|(x, y)| (x - sign * y).abs())
        .fold(0.0, f64::max);
    let da = a
        .orientation
        .iter()
        .zip(&b.orientation)
        .map(|(x, y)| {
            let y = if mirror { y.mirrored_x() } else { *y };
            (x.0 - y.0).amax()
        })
        .fold(0.0, f64::max);
    (dv / speed, da)
}

/// A Couette cell reversed after its start-up ends at the mirror image of
/// its first steady state: `x → −x` maps the law under `U` onto the law
/// under `−U` (`v → −v`, `A_xy → −A_xy`), and the discrete equations are
/// exactly equivariant. On the way the grains counter-rotate: the mid-gap
/// order `a_3` dips below its steady value.
#[test]
fn a_couette_reversal_ends_at_the_mirror_image_of_its_steady_state() {
    let reversed = reversal();
    let forward = reversed
        .with_value("geometry.drive_scale_schedule", Value::Null)
        .unwrap();
    let (fwd, fwd_end, fwd_stats) = run(&forward);
    assert_eq!(fwd_end, Ending::Steady);
    assert!(
        fwd.time < REVERSAL_TIME,
        "the forward start-up settles before the reversal ({} s)",
        fwd.time
    );
    let mut mid = MidGap::default();
    let (rev, rev_end, rev_stats) = run_with(&reversed, &mut mid);
    assert_eq!(rev_end, Ending::Steady);
    assert!(rev.time > REVERSAL_TIME, "steady only after the reversal");
    let (dv, da) = distance(&rev, &fwd, WALL_SPEED, true);
    let gap = rodflow::problem::layer(&reversed).unwrap().height();
    let strain = WALL_SPEED / gap * (rev.time - REVERSAL_TIME);
    let a3_steady = invariants(&fwd.orientation[fwd.orientation.len() / 2]).nematic_order;
    let a3_min = mid
        .a
        .iter()
        .map(|(_, a)| invariants(a).nematic_order)
        .fold(f64::INFINITY, f64::min);
    println!(
        "reversal: forward {} steps, reversed {} steps; steady {:.2} s after it \
         (mean strain {strain:.1}); |dv|/U = {dv:.2e}, |dA| = {da:.2e}; \
         mid-gap a_3 {a3_steady:.4} dips to {a3_min:.4}",
        fwd_stats.steps,
        rev_stats.steps,
        rev.time - REVERSAL_TIME
    );
    assert!(dv < END_STATE_TOL, "velocity differs by {dv:.2e} of U");
    assert!(da < END_STATE_TOL, "orientation differs by {da:.2e}");
    assert!(
        a3_min < a3_steady - 0.01,
        "the counter-rotation: a_3 {a3_steady} only dips to {a3_min}"
    );
}

/// A shear start-up with the wall speed ramped from 0 over 2 s reaches the
/// steady state of the constant wall speed.
#[test]
fn a_ramped_start_up_reaches_the_steady_state_of_the_constant_drive() {
    let ramped = reversal()
        .with_value(
            "geometry.drive_scale_schedule",
            json!({"times_s": [0, 2], "values": [0, 1]}),
        )
        .unwrap();
    let constant = ramped
        .with_value("geometry.drive_scale_schedule", Value::Null)
        .unwrap();
    let (fin, end, stats) = run(&ramped);
    assert_eq!(end, Ending::Steady);
    assert!(fin.time > 2.0);
    let (reference, _, _) = run(&constant);
    let (dv, da) = distance(&fin, &reference, WALL_SPEED, false);
    println!(
        "ramped start-up: {} steps, steady at {:.2} s; |dv|/U = {dv:.2e}, |dA| = {da:.2e}",
        stats.steps, fin.time
    );
    assert!(dv < END_STATE_TOL && da < END_STATE_TOL);
}

/// The annular cell's inner cylinder started up over 1 s reaches the steady
/// state of its constant speed: the drive scales an annular wall as it
/// scales a Couette one.
#[test]
fn an_annular_start_up_reaches_the_steady_state_of_the_constant_drive() {
    let constant = load("scenes/annular.json");
    let ramped = constant
        .with_value(
            "geometry.drive_scale_schedule",
            json!({"times_s": [0, 1], "values": [0, 1]}),
        )
        .unwrap();
    let (fin, end, stats) = run(&ramped);
    assert_eq!(end, Ending::Steady);
    let (reference, _, _) = run(&constant);
    let speed = *reference.velocity.last().unwrap();
    let (dv, da) = distance(&fin, &reference, speed, false);
    println!(
        "annular start-up: {} steps, steady at {:.1} s; |dv|/U = {dv:.2e}, |dA| = {da:.2e}",
        stats.steps, fin.time
    );
    assert!(dv < END_STATE_TOL && da < END_STATE_TOL);
}

/// A constant table is the constant drive: twice the wall stress as a
/// scale ends where the run under twice the stress ends, and a one-value
/// slope table where the slope does. (Not step for step: a layer with a
/// drive refreshes its Jacobian every step, `transient::JACOBIAN_EVERY_DRIVEN`.)
#[test]
fn a_constant_table_is_the_constant_drive() {
    let stress = load("scenes/couette-two-walls.json")
        .with_values(&[
            ("numerics.cells".into(), json!(50)),
            ("geometry.top_wall_speed_m_s".into(), Value::Null),
            ("geometry.top_wall_shear_stress_pa".into(), json!(20.0)),
        ])
        .unwrap();
    let doubled = stress
        .with_value("geometry.top_wall_shear_stress_pa", json!(40.0))
        .unwrap();
    let scaled = stress
        .with_value(
            "geometry.drive_scale_schedule",
            json!({"times_s": [0], "values": [2]}),
        )
        .unwrap();
    let (a, ea, _) = run(&doubled);
    let (b, eb, _) = run(&scaled);
    assert_eq!((ea, eb), (Ending::Steady, Ending::Steady));
    let top = *a.velocity.last().unwrap();
    let (dv, da) = distance(&b, &a, top, false);
    println!("stress scale 2 against 40 Pa: |dv|/v_top = {dv:.2e}, |dA| = {da:.2e}");
    assert!(dv < END_STATE_TOL && da < END_STATE_TOL);

    let paper = load("paper/alpha-0.01_nu-0.05.json")
        .with_value("numerics.cells", json!(50))
        .unwrap();
    let tabled = paper
        .with_values(&[
            ("geometry.slope_deg".into(), Value::Null),
            (
                "geometry.slope_deg_schedule".into(),
                json!({"times_s": [0], "values": [30]}),
            ),
        ])
        .unwrap();
    let (a, ea, _) = run(&paper);
    let (b, eb, _) = run(&tabled);
    assert_eq!((ea, eb), (Ending::Steady, Ending::Steady));
    let top = *a.velocity.last().unwrap();
    let (dv, da) = distance(&b, &a, top, false);
    println!("slope table against the slope: |dv|/v_top = {dv:.2e}, |dA| = {da:.2e}");
    assert!(dv < END_STATE_TOL && da < END_STATE_TOL);
}

/// The paper case's slope stepped from 30° to 31° after its steady state
/// relaxes to the steady solution at 31° (the steady solver's, an
/// independent computation).
#[test]
fn a_step_in_slope_relaxes_to_the_steady_state_of_the_new_slope() {
    const STEP: f64 = 600.0;
    let paper = load("paper/alpha-0.01_nu-0.05.json")
        .with_value("numerics.cells", json!(100))
        .unwrap();
    let stepped = paper
        .with_values(&[
            ("geometry.slope_deg".into(), Value::Null),
            (
                "geometry.slope_deg_schedule".into(),
                json!({"times_s": [STEP, STEP], "values": [30, 31]}),
            ),
            ("transient.t_end_s".into(), json!(3000)),
        ])
        .unwrap();
    let (fin, end, stats) = run(&stepped);
    assert_eq!(end, Ending::Steady);
    assert!(fin.time > STEP);
    let steeper = paper.with_value("geometry.slope_deg", json!(31)).unwrap();
    let st = rodflow_acceptance::solve(&steeper);
    let vmax = st.solution.velocity.iter().cloned().fold(0.0, f64::max);
    let reference = Snapshot {
        time: fin.time,
        velocity: st.solution.velocity.clone(),
        pressure: st.solution.pressure.clone(),
        orientation: st.solution.orientation.clone(),
    };
    let (dv, da) = distance(&fin, &reference, vmax, false);
    println!(
        "slope step 30° → 31° at {STEP} s: {} steps, steady at {:.1} s; \
         |dv|/vmax = {dv:.2e}, |dA| = {da:.2e}",
        stats.steps, fin.time
    );
    assert!(dv < END_STATE_TOL, "velocity differs by {dv:.2e}");
    assert!(da < END_STATE_TOL, "orientation differs by {da:.2e}");
}
