//! `rodflow sweep`: run a sweep file's cases (the library's
//! [`rodflow::sweep`]) with a progress bar, then report; `--merge` joins the
//! indexes of a sharded sweep.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rodflow::scenario::sweep::{CaseStatus, Shard, Sweep, SweepIndex};
use rodflow::sweep::{merge, Plan};
use rodflow::Failure;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `rodflow sweep` was asked to do.
#[derive(Debug)]
pub struct Args {
    /// The sweep file (absent with `merge`).
    pub sweep: Option<PathBuf>,
    /// Output directory (default: the sweep file's stem, in the working directory).
    pub output: Option<PathBuf>,
    /// Overwrite existing case files and indexes.
    pub force: bool,
    /// No progress bar, no summary line.
    pub quiet: bool,
    /// Run only this shard of the cases.
    pub shard: Option<Shard>,
    /// Merge the shard indexes found in this directory instead of running.
    pub merge: Option<PathBuf>,
    /// Estimate each case's discretisation error (`--no-error-estimate` off).
    pub error_estimate: bool,
}

/// Run `rodflow sweep`.
pub fn run(args: Args) -> Result<(), Failure> {
    if let Some(dir) = &args.merge {
        let index = merge(dir, args.force)?;
        if !args.quiet {
            println!(
                "sweep {}: merged {}, wrote {}",
                index.sweep,
                index.counts.sentence(),
                dir.join("index.csv").display()
            );
        }
        return Ok(());
    }
    let Some(sweep_path) = &args.sweep else {
        return Err(Failure::Input(
            "give a sweep file, or --merge OUTDIR".into(),
        ));
    };
    let sweep = Sweep::from_path(sweep_path).map_err(|e| Failure::Input(e.to_string()))?;
    let mut plan = Plan::new(
        &sweep,
        sweep_path,
        args.output.clone(),
        args.shard,
        args.force,
    )?;
    plan.error_estimate = args.error_estimate;
    let start = Instant::now();
    let progress = progress_bar(plan.cases.len() as u64, args.quiet);
    let index = plan.run(&|row| {
        if row.status != CaseStatus::Ok {
            progress.set_message(format!("{} {}", row.name, row.status.as_str()));
        }
        progress.inc(1);
    });
    progress.finish_and_clear();
    report(&index?, &plan.index_csv(), start, args.quiet)
}

/// One progress bar for the whole sweep, on stderr (drawn only when stderr is
/// a terminal), hidden with `--quiet`.
fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("sweep {bar:30} {pos}/{len} cases, {elapsed} {msg}")
    {
        bar.set_style(style);
    }
    bar
}

/// Print the failed cases and the summary line; an error if any case hit
/// an unexpected error.
fn report(index: &SweepIndex, csv: &Path, start: Instant, quiet: bool) -> Result<(), Failure> {
    for row in &index.cases {
        if row.status == CaseStatus::Ok && !row.message.is_empty() {
            eprintln!("rodflow: warning: case {}: {}", row.name, row.message);
            continue;
        }
        let show = match row.status {
            CaseStatus::Ok => false,
            CaseStatus::Diagnosis => !quiet,
            CaseStatus::Error => true,
        };
        if show {
            eprintln!(
                "rodflow: case {} {}: {}",
                row.name,
                row.status.as_str(),
                row.message
            );
        }
    }
    let shard = index
        .shard
        .map_or_else(String::new, |s| format!(" (shard {}/{})", s.index, s.count));
    if !quiet {
        println!(
            "sweep {}{shard}: {} in {:.2} s, wrote {}",
            index.sweep,
            index.counts.sentence(),
            start.elapsed().as_secs_f64(),
            csv.display()
        );
    }
    if index.counts.error > 0 {
        return Err(Failure::Other(format!(
            "{} of {} cases failed with an error (see {})",
            index.counts.error,
            index.cases.len(),
            csv.display()
        )));
    }
    Ok(())
}
