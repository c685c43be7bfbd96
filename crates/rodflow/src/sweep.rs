//! A sweep's cases run in parallel with the steady solver, one HDF5 file per
//! case plus an index (`index.csv`, `index.json`), and the merge of a sharded
//! sweep's indexes. Schema and layout: docs/figures.md.

use crate::solution::Solved;
use crate::solve::{steady, SteadyRequest, SteadyResult};
use crate::Failure;
use model::accuracy::{BED_A3, THETA_MAX};
use rodflow_scenario::sweep::{
    index_paths, merge_shards, write_index, Case, CaseResults, CaseStatus, Counts, IndexRow, Shard,
    Solver, Sweep, SweepIndex,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// A sweep ready to run: its cases (of this shard), where they go, and the
/// index's file stem.
#[derive(Debug)]
pub struct Plan<'s> {
    /// The sweep.
    pub sweep: &'s Sweep,
    /// The cases this run solves (all, or one shard's).
    pub cases: Vec<&'s Case>,
    /// The shard, if the sweep is split.
    pub shard: Option<Shard>,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Index file stem: `index`, or the shard's.
    pub stem: String,
    /// Overwrite existing case files and indexes.
    pub force: bool,
    /// Estimate each case's discretisation error, as `rodflow steady` does
    /// (default true).
    pub error_estimate: bool,
}

impl<'s> Plan<'s> {
    /// The plan of `sweep` (read from `sweep_path`) into `output` [default:
    /// the sweep file's stem, in the working directory]. The directory is
    /// created; without `force`, an existing case file or index is refused
    /// before any case is solved.
    pub fn new(
        sweep: &'s Sweep,
        sweep_path: &Path,
        output: Option<PathBuf>,
        shard: Option<Shard>,
        force: bool,
    ) -> Result<Plan<'s>, Failure> {
        let out_dir = output.unwrap_or_else(|| {
            PathBuf::from(sweep_path.file_stem().unwrap_or_else(|| "sweep".as_ref()))
        });
        let cases: Vec<&Case> = sweep
            .cases
            .iter()
            .filter(|c| shard.is_none_or(|s| s.selects(c.index)))
            .collect();
        let stem = shard.map_or_else(|| "index".to_owned(), |s| s.index_stem());
        std::fs::create_dir_all(&out_dir).map_err(|e| {
            Failure::Other(format!(
                "cannot create output directory {}: {e}",
                out_dir.display()
            ))
        })?;
        if !force {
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
        Ok(Plan {
            sweep,
            cases,
            shard,
            out_dir,
            stem,
            force,
            error_estimate: true,
        })
    }

    /// The index's CSV file.
    pub fn index_csv(&self) -> PathBuf {
        self.out_dir.join(format!("{}.csv", self.stem))
    }

    /// Solve and write every case in parallel over the machine's cores,
    /// calling `on_case` as each finishes, then write the index.
    pub fn run(&self, on_case: &(dyn Fn(&IndexRow) + Sync)) -> Result<SweepIndex, Failure> {
        let rows = run_cases(
            &self.cases,
            self.sweep.file.solver,
            &self.out_dir,
            self.force,
            self.error_estimate,
            on_case,
        );
        let sweep = self.sweep;
        let index = SweepIndex {
            sweep: sweep.name.clone(),
            sweep_file: sweep.path.display().to_string(),
            base: sweep.base_path.display().to_string(),
            solver: sweep.file.solver,
            vary: sweep.file.vary.0.iter().map(|(k, _)| k.clone()).collect(),
            cases_total: sweep.cases.len(),
            shard: self.shard,
            counts: Counts::of(&rows),
            cases: rows,
        };
        write_index(&self.out_dir, &self.stem, &index).map_err(|e| {
            Failure::Other(format!(
                "cannot write the sweep index in {}: {e}",
                self.out_dir.display()
            ))
        })?;
        Ok(index)
    }
}

/// The HDF5 file of a case.
fn case_file(dir: &Path, case: &Case) -> PathBuf {
    dir.join(format!("{}.h5", case.name))
}

/// Solve and write every case, in parallel over the machine's cores; the
/// rows come back in case order.
fn run_cases(
    cases: &[&Case],
    solver: Solver,
    out_dir: &Path,
    force: bool,
    error_estimate: bool,
    on_case: &(dyn Fn(&IndexRow) + Sync),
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
                let row = run_case(case, solver, out_dir, force, error_estimate);
                on_case(&row);
                if let Ok(mut slots) = slots.lock() {
                    slots[k] = Some(row);
                }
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
fn run_case(
    case: &Case,
    solver: Solver,
    out_dir: &Path,
    force: bool,
    error_estimate: bool,
) -> IndexRow {
    let start = Instant::now();
    let outcome = match solver {
        Solver::Steady => solve_steady(case, out_dir, force, error_estimate),
    };
    // Whole microseconds: finer digits are noise.
    let wall_time_ms = (start.elapsed().as_secs_f64() * 1e6).round() / 1e3;
    match outcome {
        Ok((solved, file, warnings)) => IndexRow {
            index: case.index,
            name: case.name.clone(),
            overrides: case.override_map(),
            status: CaseStatus::Ok,
            // An under-resolved boundary layer, a failed error estimate.
            message: warnings.join("; "),
            results: Some(results(&solved)),
            wall_time_ms,
            file: Some(file),
        },
        Err(Failure::Diagnosis(d)) => {
            failed_row(case, CaseStatus::Diagnosis, d.message, wall_time_ms)
        }
        Err(other) => failed_row(
            case,
            CaseStatus::Error,
            other.message().to_owned(),
            wall_time_ms,
        ),
    }
}

/// The steady run of one case, through the code path of `rodflow steady`
/// (with its error estimate if `error_estimate`); the solution, the file
/// name relative to `out_dir` and the warnings.
fn solve_steady(
    case: &Case,
    out_dir: &Path,
    force: bool,
    error_estimate: bool,
) -> Result<(Solved, String, Vec<String>), Failure> {
    let problem = crate::Problem::of(&case.scenario).map_err(|e| Failure::Input(e.to_string()))?;
    let request = SteadyRequest {
        error_estimate,
        sensitivities: Vec::new(),
    };
    let SteadyResult { solved, warnings } = steady(&case.scenario, &problem, &request)?;
    let path = case_file(out_dir, case);
    crate::solution::write(&path, &case.scenario, &solved, force)?;
    Ok((solved, format!("{}.h5", case.name), warnings))
}

/// The row of a case that failed.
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

/// The index columns of a solution: its summary and estimated errors.
fn results(solved: &Solved) -> CaseResults {
    let s = &solved.summary;
    let estimate = solved.profiles.error_estimate.as_ref();
    let error = |name| estimate.and_then(|e| e.error_of(name)).unwrap_or(f64::NAN);
    CaseResults {
        surface_velocity_m_s_error: estimate
            .and_then(|e| e.top_velocity_error())
            .unwrap_or(f64::NAN),
        bed_a3_error: error(BED_A3),
        theta_max_deg_error: error(THETA_MAX),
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

/// Join the shard indexes in `dir` into `index.csv/json`; without `force`
/// an existing index is refused.
pub fn merge(dir: &Path, force: bool) -> Result<SweepIndex, Failure> {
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
    Ok(index)
}
