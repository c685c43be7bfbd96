//! Benchmark: the worked calibration example, `scenarios/fit/fit.json` (two
//! parameters, 57 points, 400 cells), fitted from its initial values.
//!
//! `cargo bench -p study --bench fit [-- RUNS]`
//!
//! Prints the median wall time of the fit over RUNS (default 11) with its
//! iterations and solves, and beside it, in the same process, the median
//! of one steady solve of the fitted scenario and of the
//! profile-likelihood scans.

use rodflow::fit::{fit, profile::scans, Problem};
use std::path::Path;
use std::time::Instant;

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(11);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/fit/fit.json");
    let problem = Problem::read(&path).expect("the worked example");
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let f = fit(&problem).expect("fit");
        times.push(f.wall_time_s);
        last = Some(f);
    }
    let f = last.expect("one run");
    let layer = rodflow::problem::layer(&f.best).unwrap();
    let solve: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            rodflow::solution::solve(&layer, &f.best).unwrap();
            t.elapsed().as_secs_f64()
        })
        .collect();
    let scan: Vec<f64> = (0..3)
        .map(|_| {
            let t = Instant::now();
            scans(&problem, &f).unwrap();
            t.elapsed().as_secs_f64()
        })
        .collect();
    let points: usize = problem.data.iter().map(|d| d.points.len()).sum();
    println!(
        "fit of {} parameters to {points} points on {} cells: {} ({} iterations, {} solves), \
         median {:.1} ms over {runs} runs",
        f.names.len(),
        f.best.numerics.cells,
        f.status.name(),
        f.iterations,
        f.solves,
        1e3 * median(times)
    );
    println!(
        "one steady solve of the fitted scenario: median {:.2} ms",
        1e3 * median(solve)
    );
    println!(
        "profile-likelihood scans: median {:.0} ms over 3 runs",
        1e3 * median(scan)
    );
}
