//! Benchmark: the paper case (ᾱ = 0.01, ν̄ = 0.05, 200 cells, rtol = 1e-6)
//! from rest to steady state. Prints the median wall time over the runs and
//! the work counters of one run.
//!
//! `cargo bench -p transient --bench paper [-- runs] [--baseline]`

use model::Layer;
use rodflow::Scenario;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

/// The shipped paper scenario `alpha-0.01_nu-0.05` on `cells` cells.
pub fn paper(cells: usize) -> Layer {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut scenario = Scenario::from_path(&path).expect("shipped scenario");
    scenario.numerics.cells = cells;
    rodflow::problem::layer(&scenario).expect("valid scenario")
}

/// Median wall time and the work counters of `runs` runs with `options`.
fn measure(
    problem: &Layer,
    options: &transient::TransientOptions,
    runs: usize,
) -> (Duration, f64, transient::RunStats, Vec<Duration>) {
    let mut times: Vec<Duration> = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let (snapshot, ending, stats) = transient::run(
            problem,
            None,
            options,
            &mut |_: &transient::Snapshot, _: &transient::StepInfo| ControlFlow::Continue(()),
        )
        .expect("run succeeds");
        assert_eq!(ending, transient::Ending::Steady);
        times.push(stats.wall_time);
        last = Some((snapshot.time, stats));
    }
    times.sort();
    let (t_final, stats) = last.expect("at least one run");
    (times[runs / 2], t_final, stats, times)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs: usize = args
        .iter()
        .find_map(|a| a.parse().ok())
        .unwrap_or(11)
        .max(1);
    // `--baseline`: also time faer's sparse LU (the previous default) in the same process.
    let baseline = args.iter().any(|a| a == "--baseline");
    let problem = paper(200);
    let options = transient::TransientOptions {
        rtol: 1e-6,
        ..Default::default()
    };
    let (median, t_final, stats, times) = measure(&problem, &options, runs);
    println!(
        "paper case, 200 cells, rtol 1e-6, {:?}: median {:.2} ms over {runs} runs (min {:.2}, max {:.2}); steady at t = {t_final:.1} s",
        options.linear_solver,
        median.as_secs_f64() * 1e3,
        times[0].as_secs_f64() * 1e3,
        times[runs - 1].as_secs_f64() * 1e3,
    );
    println!("{stats:#?}");
    if baseline {
        let faer = transient::TransientOptions {
            linear_solver: transient::LinearSolverKind::FaerSparseLu,
            ..options.clone()
        };
        let (base, _, base_stats, _) = measure(&problem, &faer, runs);
        println!(
            "baseline FaerSparseLu: median {:.2} ms ({} steps, {} factorisations); ratio {:.2}",
            base.as_secs_f64() * 1e3,
            base_stats.steps,
            base_stats.factorisations,
            base.as_secs_f64() / median.as_secs_f64()
        );
    }
}
