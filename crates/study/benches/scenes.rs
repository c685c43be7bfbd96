//! What each scene costs: the shipped scene examples at a fixed grid, from
//! rest to steady state with the transient driver, and the steady solve.
//!
//! `cargo bench -p study --bench scenes [-- CELLS]` (default 200 cells)
//! prints one table: unknowns, Jacobian non-zeros, BDF steps, and the median
//! wall time of each scene over repeated runs, with its ratio to the fully
//! coupled incline measured in the same process. A simpler scene should
//! cost less, roughly in proportion to its unknowns.

use rodflow::settings::{newton_options, transient_options};
use rodflow::Problem;
use rodflow::Scenario;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::{Duration, Instant};
use transient::{Snapshot, StepInfo};

/// Repetitions per scene (the median is reported).
const RUNS: usize = 15;

fn load(name: &str, cells: usize) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/scenes")
        .join(format!("{name}.json"));
    let mut s = Scenario::from_path(&path).expect("shipped scene");
    s.numerics.cells = cells;
    // Same integrator settings for every scene: the paper's rtol 1e-6.
    s.transient.rtol = 1e-6;
    s.transient.atol = 1e-9;
    // Long enough for every scene to reach its steady state (the run stops there).
    s.transient.t_end_s = 1e5;
    s.transient.snapshot_times_s = Some(vec![s.transient.t_end_s]);
    s
}

fn median(mut d: Vec<Duration>) -> f64 {
    d.sort();
    d[d.len() / 2].as_secs_f64() * 1e3
}

struct Row {
    name: &'static str,
    unknowns: usize,
    nonzeros: usize,
    steps: usize,
    transient_ms: f64,
    steady_ms: f64,
}

fn measure(name: &'static str, cells: usize) -> Row {
    let s = load(name, cells);
    let o = transient_options(&s);
    let mut quiet = |_: &Snapshot, _: &StepInfo| ControlFlow::Continue(());
    let newton = newton_options(&s);
    let (mut times, mut steady_times) = (Vec::new(), Vec::new());
    let (unknowns, nonzeros, mut steps);
    match Problem::of(&s).expect("valid") {
        Problem::Layer(p) => {
            let sys = transient::system::System::new(&p, o.regularisation);
            (unknowns, nonzeros) = (sys.len(), sys.jacobian_nonzeros());
            steps = 0;
            for _ in 0..RUNS {
                let t = Instant::now();
                let (_, ending, stats) = transient::run(&p, None, &o, &mut quiet).expect("runs");
                times.push(t.elapsed());
                assert_eq!(ending, transient::Ending::Steady, "{name}");
                steps = stats.steps;
                let t = Instant::now();
                steady::solve(&p, &newton).expect("steady");
                steady_times.push(t.elapsed());
            }
        }
        Problem::Homogeneous(h) => {
            let flow = orientation::HomogeneousFlow::new(h.velocity_gradient, h.shape).unwrap();
            (unknowns, nonzeros) = (6, 36);
            steps = 0;
            for _ in 0..RUNS {
                let t = Instant::now();
                let start = Some((0.0, h.initial_orientation));
                let (_, ending, stats) =
                    transient::homogeneous::run_homogeneous(&flow, start, &o, &mut quiet)
                        .expect("runs");
                times.push(t.elapsed());
                assert_eq!(ending, transient::Ending::Steady, "{name}");
                steps = stats.steps;
                steady_times.push(Duration::ZERO);
            }
        }
    }
    Row {
        name,
        unknowns,
        nonzeros,
        steps,
        transient_ms: median(times),
        steady_ms: median(steady_times),
    }
}

fn main() {
    let cells: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200);
    let names = [
        "incline-coupled",
        "incline-isotropic",
        "incline-prescribed-bagnold",
        "incline-flow-only",
        "homogeneous-simple-shear",
    ];
    let rows: Vec<Row> = names.iter().map(|n| measure(n, cells)).collect();
    let base = &rows[0];
    println!(
        "scene costs at {cells} cells, rtol 1e-6, median of {RUNS} runs (ratio to incline-coupled)"
    );
    println!(
        "| scene | unknowns | Jacobian non-zeros | BDF steps | transient (ms) | ratio | steady solve (ms) | ratio |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {:.2} | {:.3} | {:.3} | {:.3} |",
            r.name,
            r.unknowns,
            r.nonzeros,
            r.steps,
            r.transient_ms,
            r.transient_ms / base.transient_ms,
            r.steady_ms,
            r.steady_ms / base.steady_ms
        );
    }
}
