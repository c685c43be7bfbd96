//! Benchmark: what a user of `rodflow run` pays, against the scipy peer.
//!
//! `cargo build --release --bin rodflow && cargo bench -p study --bench user_path [-- ROUNDS]`
//!
//! On the paper case and the thin layer (200 cells, the shipped settings:
//! rtol 1e-6, atol 1e-9), each of ROUNDS rounds (default 7) runs, back to
//! back so that a drift of the shared host hits all alike:
//!
//! - the scipy peer once (`scripts/peer/incline_bdf.py`, its `solve_ivp`
//!   time; it writes no output), to t = 511 s;
//! - the bare integration three times: `transient::run` to the steady
//!   state with an observer that keeps nothing;
//! - the recorded run three times: `rodflow::history::run`, the library
//!   path of `rodflow run`, writing every snapshot and every step row to an
//!   HDF5 file (no error estimate);
//! - the whole process three times: `target/release/rodflow run SCENARIO
//!   -o FILE --force --quiet --no-error-estimate`, start-up and file
//!   included, and three times with the error estimate (the default).
//!
//! It prints the medians and, per round, the ratios recorder/bare,
//! peer/bare and peer/process, with their median, min and max.

use rodflow::history::{self, RunRequest};
use rodflow::Scenario;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use study::peer::{peer_wall_time, PeerConfig};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn spread(x: &[f64]) -> String {
    let (lo, hi) = x
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    format!("median {:.3}, min {lo:.3}, max {hi:.3}", median(x.to_vec()))
}

/// One case's rounds.
fn case(name: &str, file: &str, rounds: usize, binary: &Path, workdir: &Path) {
    let path = repo().join("scenarios").join(file);
    let mut scenario = Scenario::from_path(&path).expect("shipped scenario");
    scenario.numerics.cells = 200;
    let scenario_path = workdir.join(format!("{name}.json"));
    std::fs::write(&scenario_path, scenario.to_json()).unwrap();
    let problem = rodflow::Problem::of(&scenario).unwrap();
    let layer = problem.layer().expect("a layer").clone();
    let options = rodflow::settings::transient_options(&scenario);
    let out = workdir.join(format!("{name}.h5"));
    let peer = PeerConfig {
        python: repo().join(".venv/bin/python"),
        script: repo().join("scripts/peer/incline_bdf.py"),
        ..PeerConfig::default()
    };

    let bare = || {
        let start = Instant::now();
        let (_, ending, stats) = transient::run(
            &layer,
            None,
            &options,
            &mut |_: &transient::Snapshot, _: &transient::StepInfo| ControlFlow::Continue(()),
        )
        .expect("run");
        assert_eq!(ending, transient::Ending::Steady);
        (start.elapsed().as_secs_f64(), stats.steps)
    };
    let recorded = || {
        let request = RunRequest {
            output: Some(out.clone()),
            force: true,
            ..RunRequest::default()
        };
        let start = Instant::now();
        let outcome = history::run(&scenario, &problem, &scenario_path, &request, &mut ())
            .expect("recorded run");
        assert_eq!(outcome.ending, transient::Ending::Steady);
        start.elapsed().as_secs_f64()
    };
    let process = |estimate: bool| {
        let mut cmd = Command::new(binary);
        cmd.arg("run")
            .arg(&scenario_path)
            .arg("-o")
            .arg(&out)
            .args(["--force", "--quiet"]);
        if !estimate {
            cmd.arg("--no-error-estimate");
        }
        let start = Instant::now();
        let status = cmd.status().expect("rodflow runs");
        let wall = start.elapsed().as_secs_f64();
        assert!(status.success());
        wall
    };

    let (mut peers, mut bares, mut recs, mut procs, mut procs_est) =
        (vec![], vec![], vec![], vec![], vec![]);
    let (mut rec_ratio, mut bare_ratio, mut proc_ratio) = (vec![], vec![], vec![]);
    let mut steps = 0;
    for _ in 0..rounds {
        let p = peer_wall_time(&scenario_path, &scenario, &peer, workdir).expect("peer");
        let b = median(
            (0..3)
                .map(|_| {
                    let (t, s) = bare();
                    steps = s;
                    t
                })
                .collect(),
        );
        let r = median((0..3).map(|_| recorded()).collect());
        let w = median((0..3).map(|_| process(false)).collect());
        let we = median((0..3).map(|_| process(true)).collect());
        rec_ratio.push(r / b);
        bare_ratio.push(p / b);
        proc_ratio.push(p / w);
        peers.push(p);
        bares.push(b);
        recs.push(r);
        procs.push(w);
        procs_est.push(we);
    }
    let ms = |x: &[f64]| format!("{:.2} ms", 1e3 * median(x.to_vec()));
    println!("{name} ({file}, 200 cells, {steps} steps to the steady state), {rounds} rounds:");
    println!(
        "  scipy peer (solve_ivp to 511 s, no output)   {:>10}",
        format!("{:.3} s", median(peers.clone()))
    );
    println!(
        "  bare integration (transient::run)             {:>10}",
        ms(&bares)
    );
    println!(
        "  recorded run (history::run, every row)        {:>10}",
        ms(&recs)
    );
    println!(
        "  whole process, --no-error-estimate            {:>10}",
        ms(&procs)
    );
    println!(
        "  whole process, with the error estimate        {:>10}",
        ms(&procs_est)
    );
    println!("  recorder / bare per round: {}", spread(&rec_ratio));
    println!("  peer / bare per round:     {}", spread(&bare_ratio));
    println!("  peer / process per round:  {}", spread(&proc_ratio));
}

fn main() {
    let rounds: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(7);
    let binary = repo().join("target/release/rodflow");
    if !binary.exists() {
        eprintln!(
            "{} missing: run `cargo build --release --bin rodflow` first",
            binary.display()
        );
        std::process::exit(1);
    }
    let workdir = std::env::temp_dir().join(format!("rodflow-user-path-{}", std::process::id()));
    std::fs::create_dir_all(&workdir).unwrap();
    println!("kernels: {}", transient::kernel_path());
    case(
        "paper",
        "paper/alpha-0.01_nu-0.05.json",
        rounds,
        &binary,
        &workdir,
    );
    case(
        "thin",
        "paper/alpha-0.001_nu-0.05.json",
        rounds,
        &binary,
        &workdir,
    );
    let _ = std::fs::remove_dir_all(&workdir);
}
