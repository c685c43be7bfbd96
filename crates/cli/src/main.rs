//! `rodflow`: command-line simulator for dense flows of rod-like grains down
//! an incline.
//!
//! Exit codes: 0 success, 2 invalid input (scenario or command line),
//! 3 no steady flow exists for the scenario (static or runaway layer),
//! 1 anything else; `rodflow run` stopped by SIGINT 130, by SIGTERM 143.
//! Errors go to stderr, prefixed `rodflow: error:`.

mod check;
mod fit;
mod run;
mod steady;
mod sweep;

use clap::{Parser, Subcommand};
use rodflow::Failure;
use std::path::PathBuf;
use std::process::ExitCode;

/// Simulate dense flows of rod-like grains down an incline.
#[derive(Debug, Parser)]
#[command(name = "rodflow", version, about, long_about = None)]
struct Cli {
    /// What to do.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Solve for the steady flow of a scenario and write an HDF5 file.
    Steady {
        /// Scenario file (JSON, see docs/scenarios.md).
        scenario: PathBuf,
        /// Output file [default: the scenario's output.path, else <scenario stem>.h5 here].
        #[arg(short, long, value_name = "OUT.h5")]
        output: Option<PathBuf>,
        /// Overwrite the output file if it exists.
        #[arg(long)]
        force: bool,
        /// Print nothing on success.
        #[arg(short, long)]
        quiet: bool,
        /// Skip the error estimate (a second solve on half the cells).
        #[arg(long)]
        no_error_estimate: bool,
        /// Also write the derivatives of the profiles with respect to these
        /// parameters (dotted paths, comma-separated, e.g.
        /// orientation.alpha_bar,orientation.nu_bar_s) to /steady/sensitivities.
        #[arg(long, value_name = "PARAMS", value_delimiter = ',')]
        sensitivities: Vec<String>,
    },
    /// Run the cases of a sweep file in parallel: one HDF5 file per case and
    /// an index (see docs/figures.md).
    Sweep {
        /// Sweep file (JSON: a base scenario and lists of values to vary).
        #[arg(required_unless_present = "merge")]
        sweep: Option<PathBuf>,
        /// Output directory [default: the sweep file's stem, here].
        #[arg(short, long, value_name = "OUTDIR")]
        output: Option<PathBuf>,
        /// Overwrite existing case files and indexes.
        #[arg(long)]
        force: bool,
        /// No progress bar and no summary line.
        #[arg(short, long)]
        quiet: bool,
        /// Run only the cases with index = i-1 (mod n), e.g. for a Slurm job array.
        #[arg(long, value_name = "i/n")]
        shard: Option<rodflow::scenario::sweep::Shard>,
        /// Merge the shard indexes in OUTDIR into index.csv/json instead of running.
        #[arg(long, value_name = "OUTDIR", conflicts_with_all = ["sweep", "shard", "output"])]
        merge: Option<PathBuf>,
        /// Skip each case's error estimate (a second solve on half the cells).
        #[arg(long)]
        no_error_estimate: bool,
    },
    /// Integrate a scenario in time (from rest to steady state, t_end, a
    /// diagnosis or a signal), writing its history to an HDF5 file as it goes.
    Run {
        /// Scenario file (JSON, see docs/scenarios.md).
        scenario: PathBuf,
        /// Output file [default: the scenario's output.path, else <scenario stem>.h5 here].
        #[arg(short, long, value_name = "OUT.h5", conflicts_with = "resume")]
        output: Option<PathBuf>,
        /// Overwrite the output file if it exists.
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// No progress bar and no summary line.
        #[arg(short, long)]
        quiet: bool,
        /// Continue the (interrupted or killed) run in OUT.h5 from its last snapshot.
        #[arg(long, value_name = "OUT.h5")]
        resume: Option<PathBuf>,
        /// Skip the error estimate (a second solve on half the cells).
        #[arg(long)]
        no_error_estimate: bool,
        /// Wall time between two writes of the history to OUT.h5 (s, from 0
        /// to 1e9; 0: every snapshot as it comes, with the step rows before
        /// it) [default: 1]. A run killed without warning loses at most
        /// this much of its history (with 0, the step rows since the last
        /// snapshot).
        #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
        write_interval: Option<f64>,
    },
    /// Fit scenario parameters to measured profiles (weighted least squares
    /// with exact sensitivities); writes OUTDIR/fit.json, best.json and fit.h5.
    Fit {
        /// Fit file (JSON, see docs/calibration.md).
        fit: PathBuf,
        /// Output directory [default: the fit file's stem, here].
        #[arg(short, long, value_name = "OUTDIR")]
        output: Option<PathBuf>,
        /// Overwrite fit.json, best.json and fit.h5 if they exist.
        #[arg(long)]
        force: bool,
        /// Print nothing on success.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Validate a scenario and print the numbers derived from it.
    Check {
        /// Scenario file (JSON, see docs/scenarios.md).
        scenario: PathBuf,
    },
}

/// The exit code of a failure: 2 invalid input, 3 a physical diagnosis,
/// 1 anything else.
fn exit_code(failure: &Failure) -> u8 {
    match failure {
        Failure::Input(_) => 2,
        Failure::Diagnosis(_) => 3,
        Failure::Other(_) => 1,
    }
}

fn main() -> ExitCode {
    // Usage errors exit with clap's code 2; --help and --version with 0.
    let cli = Cli::parse();
    catch_file_size_limit();
    if let Err(message) = rodflow::transient::kernel_setting() {
        eprintln!("rodflow: error: {message}");
        return ExitCode::from(exit_code(&Failure::Input(message)));
    }
    let result = match cli.command {
        Command::Steady {
            scenario,
            output,
            force,
            quiet,
            no_error_estimate,
            sensitivities,
        } => steady::run(
            &scenario,
            output,
            steady::Options {
                force,
                quiet,
                error_estimate: !no_error_estimate,
                sensitivities,
            },
        ),
        Command::Sweep {
            sweep,
            output,
            force,
            quiet,
            shard,
            merge,
            no_error_estimate,
        } => sweep::run(sweep::Args {
            sweep,
            output,
            force,
            quiet,
            shard,
            merge,
            error_estimate: !no_error_estimate,
        }),
        Command::Run {
            scenario,
            output,
            force,
            quiet,
            resume,
            no_error_estimate,
            write_interval,
        } => match run::run(run::Args {
            scenario,
            output,
            force,
            quiet,
            resume,
            error_estimate: !no_error_estimate,
            write_interval_s: write_interval,
        }) {
            // 0, or 130/143 after a signal (the run reported it).
            Ok(code) => return code,
            Err(failure) => Err(failure),
        },
        Command::Fit {
            fit,
            output,
            force,
            quiet,
        } => fit::run(&fit, output, force, quiet),
        Command::Check { scenario } => check::run(&scenario),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("rodflow: error: {}", failure.message());
            ExitCode::from(exit_code(&failure))
        }
    }
}

/// A write past the file-size limit (`ulimit -f`) raises SIGXFSZ, whose
/// default action kills the process before it can say why or mark its file.
/// With the signal caught (by a handler that does nothing) the write fails
/// with EFBIG instead, and the failure is reported like any I/O error: a
/// message, exit code 1, a steady file never published, a transient file
/// keeping the snapshots flushed before the fault (crates/cli/tests/faults.rs).
fn catch_file_size_limit() {
    let caught = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    if let Err(e) = signal_hook::flag::register(signal_hook::consts::SIGXFSZ, caught) {
        eprintln!(
            "rodflow: warning: cannot catch SIGXFSZ ({e}); a file-size limit will kill the run"
        );
    }
}
