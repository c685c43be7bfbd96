//! `rodflow sweep`: run the cases of a sweep file in parallel, one HDF5 file
//! per case plus an index (`index.csv`, `index.json`); `--merge` joins the
//! indexes of a sharded sweep. Schema and layout: `docs/figures.md`.

use crate::steady_run::{self, Summary};
use crate::Failure;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rodflow_io::sweep::{
    index_paths, merge_shards, write_index, Case, CaseResults, CaseStatus, Counts, IndexRow, Shard,
    Solver, Sweep, SweepIndex,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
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
}

/// Run `rodflow sweep`.
pub fn run(args: Args) -> Result<(), Failure> {
    if let Some(dir) = &args.merge {
        return merge(dir, args.force, args.quiet);
    }
    let Some(sweep_path) = &args.sweep else {
        return Err(Failure::Input(
            "give a sweep file, or --merge OUTDIR".into(),
        ));
    };
    let sweep = Sweep::from_path(sweep_path).map_err(|e| Failure::Input(e.to_string()))?;
    let out_dir = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(sweep_path.file_stem().unwrap_or_else(|| "sweep".as_ref()))
    });
    let cases: Vec<&Case> = sweep
        .cases
        .iter()
        .filter(|c| args.shard.is_none_or(|s| s.selects(c.index)))
        .collect();
    let stem = args
        .shard
        .map_or_else(|| "index".to_owned(), |s| s.index_stem());
    std::fs::create_dir_all(&out_dir).map_err(|e| {
        Failure::Other(format!(
            "cannot create output directory {}: {e}",
            out_dir.display()
        ))
    })?;
    if !args.force {
        // Fail before any solve, not after some.
        let files = cases.iter().map(|c| case_file(&out_dir, c));
        if let Some(existing) = files
            .chain(index_paths(&out_dir, &stem))
            .find(|p| p.exists())
        {
            return Err(Failure::Other(format!(
                "{} exists; use --force to overwrite the sweep's files",
                existing.display()
            )));
        }
    }

    let start = Instant::now();
    let progress = progress_bar(cases.len() as u64, args.quiet);
    let rows = run_cases(&cases, &sweep, &out_dir, args.force, &progress);
    progress.finish_and_clear();

    let counts = Counts::of(&rows);
    let index = SweepIndex {
        sweep: sweep.name.clone(),
        sweep_file: sweep.path.display().to_string(),
        base: sweep.base_path.display().to_string(),
        solver: sweep.file.solver,
        vary: sweep.file.vary.0.iter().map(|(k, _)| k.clone()).collect(),
        cases_total: sweep.cases.len(),
        shard: args.shard,
        counts,
        cases: rows,
    };
    write_index(&out_dir, &stem, &index).map_err(|e| {
        Failure::Other(format!(
            "cannot write the sweep index in {}: {e}",
            out_dir.display()
        ))
    })?;
    report(&index, &out_dir, &stem, start, args.quiet)
}

/// The HDF5 file of a case.
fn case_file(dir: &Path, case: &Case) -> PathBuf {
    dir.join(format!("{}.h5", case.name))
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

/// Solve and write every case, in parallel over the machine's cores; the
/// rows come back in case order.
fn run_cases(
    cases: &[&Case],
    sweep: &Sweep,
    out_dir: &Path,
    force: bool,
    progress: &ProgressBar,
) -> Vec<IndexRow> {
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<IndexRow>>> = Mutex::new(vec![None; cases.len()]);
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(cases.len())
        .max(1);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(k) else { break };
                let row = run_case(case, sweep.file.solver, out_dir, force);
                if row.status != CaseStatus::Ok {
                    progress.set_message(format!("{} {}", row.name, row.status.as_str()));
                }
                if let Ok(mut slots) = slots.lock() {
                    slots[k] = Some(row);
                }
                progress.inc(1);
            });
        }
    });
    // A worker that panicked leaves its slot empty; record that as an error.
    let slots = slots.into_inner().unwrap_or_else(|e| e.into_inner());
    slots
        .into_iter()
        .zip(cases)
        .map(|(slot, case)| {
            slot.unwrap_or_else(|| {
                failed_row(
                    case,
                    CaseStatus::Error,
                    "internal error: the case's worker stopped".into(),
                    0.0,
                )
            })
        })
        .collect()
}

/// Solve and write one case; its index row.
fn run_case(case: &Case, solver: Solver, out_dir: &Path, force: bool) -> IndexRow {
    let start = Instant::now();
    let outcome = match solver {
        Solver::Steady => solve_steady(case, out_dir, force),
    };
    // Whole microseconds: finer digits are noise.
    let wall_time_ms = (start.elapsed().as_secs_f64() * 1e6).round() / 1e3;
    match outcome {
        Ok((summary, file, warning)) => IndexRow {
            index: case.index,
            name: case.name.clone(),
            overrides: case.override_map(),
            status: CaseStatus::Ok,
            // An under-resolved boundary layer (reported by `report`).
            message: warning.unwrap_or_default(),
            results: Some(results(&summary)),
            wall_time_ms,
            file: Some(file),
        },
        Err(Failure::Diagnosis(m)) => failed_row(case, CaseStatus::Diagnosis, m, wall_time_ms),
        Err(other) => failed_row(
            case,
            CaseStatus::Error,
            other.message().to_owned(),
            wall_time_ms,
        ),
    }
}

/// The steady run of one case, through the code path of `rodflow steady`;
/// the summary, the file name relative to `out_dir` and the warning of an
/// under-resolved boundary layer.
fn solve_steady(
    case: &Case,
    out_dir: &Path,
    force: bool,
) -> Result<(Summary, String, Option<String>), Failure> {
    let problem = case
        .scenario
        .incline()
        .map_err(|e| Failure::Input(e.to_string()))?;
    let solved = steady_run::solve(&problem, &case.scenario.numerics)?;
    let path = case_file(out_dir, case);
    steady_run::write(&path, &case.scenario, &solved, force)?;
    Ok((
        solved.summary,
        format!("{}.h5", case.name),
        solved.layer.warning(),
    ))
}

fn failed_row(case: &Case, status: CaseStatus, message: String, wall_time_ms: f64) -> IndexRow {
    IndexRow {
        index: case.index,
        name: case.name.clone(),
        overrides: case.override_map(),
        status,
        message,
        results: None,
        wall_time_ms,
        file: None,
    }
}

fn results(s: &Summary) -> CaseResults {
    CaseResults {
        surface_velocity_m_s: s.surface_velocity_m_s,
        bulk_theta_deg: s.bulk_theta_deg,
        bulk_a3: s.bulk_a3,
        bulk_zeta: s.bulk_zeta,
        boundary_layer_thickness_m: s.boundary_layer_thickness_m,
        theta_max_deg: s.theta_max_deg,
        theta_max_height_m: s.theta_max_height_m,
        newton_iterations: s.newton_iterations,
    }
}

/// Print the failed cases and the summary line; an error if any case hit
/// an unexpected error.
fn report(
    index: &SweepIndex,
    out_dir: &Path,
    stem: &str,
    start: Instant,
    quiet: bool,
) -> Result<(), Failure> {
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
            out_dir.join(format!("{stem}.csv")).display()
        );
    }
    if index.counts.error > 0 {
        return Err(Failure::Other(format!(
            "{} of {} cases failed with an error (see {})",
            index.counts.error,
            index.cases.len(),
            out_dir.join(format!("{stem}.csv")).display()
        )));
    }
    Ok(())
}

/// `rodflow sweep --merge DIR`: join the shard indexes into `index.csv/json`.
fn merge(dir: &Path, force: bool, quiet: bool) -> Result<(), Failure> {
    let index = merge_shards(dir).map_err(|e| Failure::Input(e.to_string()))?;
    if !force {
        if let Some(existing) = index_paths(dir, "index").into_iter().find(|p| p.exists()) {
            return Err(Failure::Other(format!(
                "{} exists; use --force to overwrite it",
                existing.display()
            )));
        }
    }
    write_index(dir, "index", &index)
        .map_err(|e| Failure::Other(format!("cannot write the index in {}: {e}", dir.display())))?;
    if !quiet {
        println!(
            "sweep {}: merged {}, wrote {}",
            index.sweep,
            index.counts.sentence(),
            dir.join("index.csv").display()
        );
    }
    Ok(())
}
