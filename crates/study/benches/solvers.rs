//! Criterion benchmarks of the solvers on the paper case at 100, 400 and
//! 1600 cells: the steady solve, one transient run from rest to steady
//! state, the transient right-hand side and the Jacobian assembly.
//!
//! `cargo bench -p study --bench solvers`, then
//! `cargo run --release -p study -- scaling` for the medians and the
//! exponents of time against cells.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use model::Layer;
use rodflow::settings::{newton_options, transient_options};
use rodflow::Scenario;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;
use transient::system::System;
use transient::{Snapshot, StepInfo};

/// The grids of every benchmark.
const CELLS: [usize; 3] = [100, 400, 1600];

fn paper(cells: usize) -> (Scenario, Layer) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut scenario = Scenario::from_path(&path).expect("the paper scenario");
    scenario.numerics.cells = cells;
    let problem = rodflow::problem::layer(&scenario).expect("valid");
    (scenario, problem)
}

/// The steady state of the problem, packed as the transient's state vector.
fn steady_state(scenario: &Scenario, problem: &Layer, sys: &System) -> Vec<f64> {
    let s = steady::solve(problem, &newton_options(scenario)).expect("steady flow");
    sys.layout().pack(&s.velocity, &s.orientation)
}

fn steady_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("study_steady_solve");
    for n in CELLS {
        let (scenario, problem) = paper(n);
        let opts = newton_options(&scenario);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| steady::solve(black_box(&problem), &opts).expect("steady flow"))
        });
    }
    group.finish();
}

fn transient_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("study_transient_run");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    for n in CELLS {
        let (scenario, problem) = paper(n);
        let opts = transient_options(&scenario);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                transient::run(
                    black_box(&problem),
                    None,
                    &opts,
                    &mut |_: &Snapshot, _: &StepInfo| ControlFlow::Continue(()),
                )
                .expect("run")
            })
        });
    }
    group.finish();
}

fn transient_rhs(c: &mut Criterion) {
    let mut group = c.benchmark_group("study_transient_rhs");
    for n in CELLS {
        let (scenario, problem) = paper(n);
        let sys = System::new(&problem, scenario.transient.regularisation_per_s);
        let y = steady_state(&scenario, &problem, &sys);
        let mut out = vec![0.0; sys.len()];
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| sys.rhs(black_box(&y), &mut out).expect("evaluates"))
        });
    }
    group.finish();
}

fn transient_jacobian(c: &mut Criterion) {
    let mut group = c.benchmark_group("study_transient_jacobian");
    for n in CELLS {
        let (scenario, problem) = paper(n);
        let sys = System::new(&problem, scenario.transient.regularisation_per_s);
        let y = steady_state(&scenario, &problem, &sys);
        // The system caches the derivatives of the last state: alternate
        // between two states so that every call assembles afresh.
        let mut y2 = y.clone();
        y2[0] *= 1.0 + 1e-9;
        let states = [y, y2];
        let mut values = vec![0.0; sys.pattern().len()];
        let mut k = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                k ^= 1;
                assert!(sys.jacobian_values(black_box(&states[k]), &mut values));
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    steady_solve,
    transient_rhs,
    transient_jacobian,
    transient_run
);
criterion_main!(benches);
