//! `rodflow-study accuracy SCENARIO -o DIR`: the work-precision study of one
//! scenario (see `docs/accuracy.md`).

use clap::{Parser, Subcommand};
use rodflow::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use study::peer::{compare, PeerConfig};
use study::report::{load, Machine, Report};
use study::study::{steady_ladder, transient_ladder, StudyConfig};

#[derive(Parser)]
#[command(
    name = "rodflow-study",
    about = "Work-precision studies of rodflow's solvers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Steady grid ladder, transient grid × tolerance ladder, the scipy peer;
    /// writes table.csv, table.json, summary.md and SVG plots.
    Accuracy {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory.
        #[arg(short, long, default_value = "out/study")]
        out: PathBuf,
        /// Cells of the steady ladder (comma-separated).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "25,50,100,200,400,800,1600,3200"
        )]
        steady_cells: Vec<usize>,
        /// Cells of the transient ladder.
        #[arg(long, value_delimiter = ',', default_value = "25,50,100,200,400,800")]
        transient_cells: Vec<usize>,
        /// Tolerances of the transient ladder.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "1e-3,1e-4,1e-5,1e-6,1e-7,1e-8,1e-9"
        )]
        rtols: Vec<f64>,
        /// Tolerance of the reference run on each grid.
        #[arg(long, default_value_t = 1e-10)]
        reference_rtol: f64,
        /// `atol = min(scenario atol, atol_per_rtol · rtol)` in the transient ladder.
        #[arg(long, default_value_t = 1e-3)]
        atol_per_rtol: f64,
        /// Mid-run snapshot times (s).
        #[arg(long, value_delimiter = ',', default_value = "10,100")]
        snapshot_times: Vec<f64>,
        /// Wall-time budget of one transient run (s).
        #[arg(long, default_value_t = 2.0)]
        run_budget: f64,
        /// Skip the scipy peer.
        #[arg(long)]
        no_peer: bool,
        /// Python interpreter of the peer.
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        /// Cells of the peer comparison.
        #[arg(long, default_value_t = 200)]
        peer_cells: usize,
        /// Tolerance (rtol) of the peer comparison.
        #[arg(long, default_value_t = 1e-6)]
        peer_rtol: f64,
        /// End time of the peer comparison (s).
        #[arg(long, default_value_t = 511.0)]
        peer_t_end: f64,
    },
    /// Medians of `cargo bench -p study --bench solvers` and the exponent of
    /// time against cells, as a Markdown table.
    Scaling {
        /// criterion's output directory.
        #[arg(default_value = "target/criterion")]
        criterion_dir: PathBuf,
    },
}

fn main() -> ExitCode {
    let command = Cli::parse().command;
    if let Command::Scaling { criterion_dir } = &command {
        print!(
            "{}",
            study::scaling::table(criterion_dir, &[100, 400, 1600])
        );
        return ExitCode::SUCCESS;
    }
    let Command::Accuracy {
        scenario: path,
        out,
        steady_cells,
        transient_cells,
        rtols,
        reference_rtol,
        atol_per_rtol,
        snapshot_times,
        run_budget,
        no_peer,
        python,
        peer_cells,
        peer_rtol,
        peer_t_end,
    } = command
    else {
        unreachable!("scaling returned above")
    };
    let start = Instant::now();
    let scenario = match Scenario::from_path(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rodflow-study: {e}");
            return ExitCode::from(2);
        }
    };
    let machine = Machine::probe();
    let config = StudyConfig {
        steady_cells,
        transient_cells,
        rtols,
        reference_rtol,
        atol_per_rtol,
        snapshot_times: snapshot_times.clone(),
        run_budget_s: run_budget,
        ..StudyConfig::default()
    };
    let result = (|| -> Result<Report, String> {
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let steady = steady_ladder(&scenario, &config)?;
        eprintln!(
            "steady ladder: {} grids in {:.2} s",
            steady.len(),
            start.elapsed().as_secs_f64()
        );
        let transient = transient_ladder(&scenario, &config, |r| {
            eprintln!(
                "transient {:>5} cells rtol {:.0e}: {:>8.1} ms, {:>6} steps, {}",
                r.cells,
                r.rtol,
                r.wall_s * 1e3,
                r.steps,
                r.ending
            );
        })?;
        let peer = if no_peer {
            Err("skipped (--no-peer)".to_string())
        } else {
            let pc = PeerConfig {
                python,
                cells: peer_cells,
                rtol: peer_rtol,
                t_end: peer_t_end,
                snapshot_times,
                ..PeerConfig::default()
            };
            compare(&path, &scenario, &pc, &out)
        };
        if let Err(e) = &peer {
            eprintln!("peer: {e}");
        }
        let mut machine = machine;
        machine.load_after = load();
        Ok(Report::new(
            &path.display().to_string(),
            scenario.name.clone(),
            machine,
            config,
            steady,
            transient,
            peer,
            start.elapsed().as_secs_f64(),
        ))
    })();
    match result {
        Ok(report) => {
            if let Err(e) = report.write(&out) {
                eprintln!("rodflow-study: {}: {e}", out.display());
                return ExitCode::FAILURE;
            }
            print!("{}", report.summary());
            eprintln!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("rodflow-study: {e}");
            ExitCode::FAILURE
        }
    }
}
