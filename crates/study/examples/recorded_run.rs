//! The user path of `rodflow run` in one process, for a profiler: the paper
//! case (200 cells, or `cells=N`) run ROUNDS times, recorded to a file as
//! `rodflow run` records it (`rodflow::history::run`, no error estimate),
//! or with `bare` the integration alone (`transient::run`). Prints the
//! median wall time. On a shared host the instruction count is the figure
//! that does not drift:
//!
//! ```sh
//! cargo build --release -p study --example recorded_run
//! valgrind --tool=callgrind target/release/examples/recorded_run 3
//! valgrind --tool=callgrind target/release/examples/recorded_run 3 bare
//! ```
//!
//! The block of snapshots is written once, at the end, whatever the wall
//! time (a write interval of 1000 s): under valgrind a run takes seconds,
//! and blocks written by the clock would make the count depend on the
//! speed of the host.

use rodflow::history::{self, RunRequest};
use rodflow::Scenario;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rounds: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(10);
    let bare = args.iter().any(|a| a == "bare");
    let cells = args
        .iter()
        .find_map(|a| a.strip_prefix("cells=")?.parse().ok())
        .unwrap_or(200);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut scenario = Scenario::from_path(&repo.join("scenarios/paper/alpha-0.01_nu-0.05.json"))
        .expect("shipped scenario");
    scenario.numerics.cells = cells;
    let workdir = std::env::temp_dir().join(format!("rodflow-recorded-run-{}", std::process::id()));
    std::fs::create_dir_all(&workdir).expect("a temporary directory");
    let scenario_path = workdir.join("paper.json");
    std::fs::write(&scenario_path, scenario.to_json()).expect("the scenario written");
    let problem = rodflow::Problem::of(&scenario).expect("a problem");
    let layer = problem.layer().expect("a layer").clone();
    let options = rodflow::settings::transient_options(&scenario);
    let request = RunRequest {
        output: Some(workdir.join("paper.h5")),
        force: true,
        write_interval: Some(Duration::from_secs(1000)),
        ..RunRequest::default()
    };
    let mut times_ms: Vec<f64> = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            if bare {
                transient::run(
                    &layer,
                    None,
                    &options,
                    &mut |_: &transient::Snapshot, _: &transient::StepInfo| {
                        ControlFlow::Continue(())
                    },
                )
                .expect("run");
            } else {
                history::run(&scenario, &problem, &scenario_path, &request, &mut ())
                    .expect("recorded run");
            }
            1e3 * start.elapsed().as_secs_f64()
        })
        .collect();
    times_ms.sort_by(f64::total_cmp);
    let what = if bare {
        "bare integration"
    } else {
        "recorded run"
    };
    println!(
        "{what}, {cells} cells, {rounds} rounds, {} kernels: median {:.2} ms, min {:.2} ms",
        transient::kernel_path(),
        times_ms[rounds / 2],
        times_ms[0]
    );
    let _ = std::fs::remove_dir_all(PathBuf::from(&workdir));
}
