//! The ladders of the study: steady solves on a ladder of grids, transient
//! runs on a ladder of grids and tolerances, and their errors split by
//! source.
//!
//! Errors are relative to the magnitude of the reference value:
//!
//! - steady: against the Richardson extrapolation (order 2) of the two
//!   finest grids;
//! - transient end state: against the same steady reference (the transient's
//!   steady end solves the steady solver's discrete equations up to `O(ε²)`
//!   and the stopping tolerance, so its grid error is the steady one);
//! - transient snapshot at a fixed time: against the Richardson extrapolation
//!   of the two finest grids run at the reference tolerance.
//!
//! On a grid `N` at tolerance `r`, the *grid error* is that of the run on `N`
//! at the reference tolerance, the *time error* is `|q(N, r) − q(N, r_ref)|`,
//! and the *total error* is `|q(N, r) − q_ref|`.

use crate::quantities::{Quantities, COUNT, NAMES};
use model::Layer;
use rodflow::Scenario;
use serde::Serialize;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};
use transient::{Ending, Observer, Snapshot, StepInfo, StepState, TransientOptions};

/// What to run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyConfig {
    /// Grids (cells) of the steady ladder, each twice the previous one.
    pub steady_cells: Vec<usize>,
    /// Grids (cells) of the transient ladder, each twice the previous one.
    pub transient_cells: Vec<usize>,
    /// Relative tolerances of the transient ladder.
    pub rtols: Vec<f64>,
    /// The tight tolerance of the reference runs on each grid.
    pub reference_rtol: f64,
    /// `atol = min(atol of the scenario, atol_per_rtol · rtol)` (m/s for
    /// velocities, 1 for `A`): the scenario's absolute tolerance, tightened
    /// with the relative one so that the relative control decides at every
    /// tolerance. (Loosening it instead is costly: with `atol` above about
    /// `ε · Δy` the Newton iteration stumbles over the regularised yield
    /// kink; measured in docs/accuracy.md.)
    pub atol_per_rtol: f64,
    /// Fixed times (s) of the mid-run snapshots.
    pub snapshot_times: Vec<f64>,
    /// Runs shorter than this are repeated (up to [`StudyConfig::max_repeats`]
    /// times) and the median wall time kept.
    pub repeat_below_s: f64,
    /// Cap on the repeats of a short run.
    pub max_repeats: usize,
    /// Each steady solve is repeated until this much wall time (s) is spent
    /// on its grid (at most 100 times), and the median kept.
    pub steady_repeat_s: f64,
    /// Wall-time budget of one transient run (s): a run still going after
    /// it is stopped and reported as over budget (no end state).
    pub run_budget_s: f64,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            steady_cells: (0..8).map(|k| 25 << k).collect(),
            transient_cells: (0..6).map(|k| 25 << k).collect(),
            rtols: vec![1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9],
            reference_rtol: 1e-10,
            atol_per_rtol: 1e-3,
            snapshot_times: vec![10.0, 100.0],
            repeat_below_s: 0.05,
            max_repeats: 5,
            steady_repeat_s: 0.2,
            run_budget_s: 2.0,
        }
    }
}

/// One steady solve.
#[derive(Clone, Debug, Serialize)]
pub struct SteadyRun {
    /// Cells.
    pub cells: usize,
    /// The measured quantities, in the order of [`NAMES`].
    pub values: [f64; COUNT],
    /// Newton iterations.
    pub iterations: usize,
    /// Median wall time of the solve (s).
    pub wall_s: f64,
}

/// One transient run from rest.
#[derive(Clone, Debug, Serialize)]
pub struct TransientRun {
    /// Cells.
    pub cells: usize,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// How the run ended (`steady`, `t_end`, `over_budget`, ...); only a
    /// steady end has end-state quantities.
    pub ending: String,
    /// Time of the end state (s).
    pub end_time_s: f64,
    /// The quantities at each snapshot time of the config (NaN if the run
    /// ended before), in the order of [`NAMES`].
    pub snapshots: Vec<[f64; COUNT]>,
    /// The quantities of the end state.
    pub end: [f64; COUNT],
    /// Accepted steps.
    pub steps: usize,
    /// Factorisations of `I − hγJ`.
    pub factorisations: usize,
    /// Jacobian assemblies.
    pub jacobian_evaluations: usize,
    /// Right-hand sides (diffsol's and the driver's).
    pub rhs_evaluations: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Median wall time of the run (s).
    pub wall_s: f64,
}

/// The errors of one quantity of one run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Errors {
    /// The reference value.
    pub reference: f64,
    /// Relative grid error (the reference-tolerance run on the same grid).
    pub grid: f64,
    /// Relative time-stepping error (against the reference-tolerance run on
    /// the same grid); 0 for a steady solve.
    pub time: f64,
    /// Relative total error.
    pub total: f64,
}

impl Errors {
    /// `"grid"` or `"time"`: the larger source.
    pub fn dominant(&self) -> &'static str {
        if self.time > self.grid {
            "time"
        } else {
            "grid"
        }
    }
}

/// Relative error of `value` against `reference`.
pub fn relative(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / reference.abs()
}

/// Richardson extrapolation of order `p` from a grid and its refinement.
pub fn richardson(coarse: f64, fine: f64, p: f64) -> f64 {
    fine + (fine - coarse) / (2f64.powf(p) - 1.0)
}

/// Observed orders `log2(e_k / e_{k+1})` of a sequence of errors on grids
/// that double.
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Reference-free observed orders from three successive grids:
/// `log2(|q_N − q_2N| / |q_2N − q_4N|)`.
pub fn difference_orders(values: &[f64]) -> Vec<f64> {
    values
        .windows(3)
        .map(|w| ((w[0] - w[1]).abs() / (w[1] - w[2]).abs()).log2())
        .collect()
}

/// Least-squares slope of `log y` against `log x` over the finite positive
/// pairs; NaN with fewer than two.
pub fn loglog_slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The scenario with its grid set to `cells`.
pub fn with_cells(scenario: &Scenario, cells: usize) -> Result<Layer, String> {
    let mut s = scenario.clone();
    s.numerics.cells = cells;
    rodflow::problem::layer(&s).map_err(|e| e.to_string())
}

/// Median of a sample (sorted in place).
fn median(sample: &mut [Duration]) -> f64 {
    sample.sort();
    sample[sample.len() / 2].as_secs_f64()
}

/// The median of a sample of seconds (the upper one of an even count, as
/// [`median`]).
pub(crate) fn median_seconds(sample: &[f64]) -> f64 {
    let mut sorted = sample.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

/// Solve the steady problem on each grid of the ladder.
pub fn steady_ladder(scenario: &Scenario, config: &StudyConfig) -> Result<Vec<SteadyRun>, String> {
    let options = rodflow::settings::newton_options(scenario);
    config
        .steady_cells
        .iter()
        .map(|&cells| {
            let problem = with_cells(scenario, cells)?;
            let mut times = Vec::new();
            let mut solution = None;
            let mut spent = 0.0;
            while times.is_empty() || (spent < config.steady_repeat_s && times.len() < 100) {
                let start = Instant::now();
                let s = steady::solve(&problem, &options).map_err(|e| e.to_string())?;
                let t = start.elapsed();
                spent += t.as_secs_f64();
                times.push(t);
                solution = Some(s);
            }
            let s = solution.expect("solved at least once");
            let q = Quantities::of(problem.grid().nodes(), &s.velocity, &s.orientation);
            Ok(SteadyRun {
                cells,
                values: q.values(),
                iterations: s.iterations,
                wall_s: median(&mut times),
            })
        })
        .collect()
}

/// The transient options of the scenario at tolerance `rtol`, with the
/// study's snapshot times.
pub fn transient_options(scenario: &Scenario, config: &StudyConfig, rtol: f64) -> TransientOptions {
    TransientOptions {
        rtol,
        atol: scenario.transient.atol.min(config.atol_per_rtol * rtol),
        snapshot_times: config.snapshot_times.clone(),
        ..rodflow::settings::transient_options(scenario)
    }
}

/// Keeps every snapshot and stops the run once its wall-time budget is spent.
struct Collector {
    snapshots: Vec<Snapshot>,
    start: Instant,
    /// `None`: no budget, so no per-step callback (its cost stays out of the timing).
    budget: Option<Duration>,
    over_budget: bool,
}

impl Observer for Collector {
    fn snapshot(&mut self, snapshot: &Snapshot, _: &StepInfo) -> ControlFlow<()> {
        self.snapshots.push(snapshot.clone());
        ControlFlow::Continue(())
    }

    fn step(&mut self, _: &StepState<'_>, _: &StepInfo) -> ControlFlow<()> {
        if self.budget.is_some_and(|b| self.start.elapsed() > b) {
            self.over_budget = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    fn wants_steps(&self) -> bool {
        self.budget.is_some()
    }
}

/// Run the transient once from rest, within a wall-time budget (s): all
/// snapshots delivered (the final state last), the ending, the counters and
/// whether the budget stopped the run. An infinite budget asks for no
/// per-step callback at all.
pub fn run_once(
    problem: &Layer,
    options: &TransientOptions,
    budget_s: f64,
) -> Result<(Vec<Snapshot>, Ending, transient::RunStats, bool), String> {
    let mut observer = Collector {
        snapshots: Vec::new(),
        start: Instant::now(),
        budget: budget_s
            .is_finite()
            .then(|| Duration::from_secs_f64(budget_s)),
        over_budget: false,
    };
    let (_, ending, stats) =
        transient::run(problem, None, options, &mut observer).map_err(|e| e.to_string())?;
    Ok((observer.snapshots, ending, stats, observer.over_budget))
}

/// Name of an ending, as in the HDF5 `status` attribute.
pub fn ending_name(ending: &Ending) -> String {
    match ending {
        Ending::Steady => "steady".into(),
        Ending::TEnd => "t_end".into(),
        Ending::Interrupted => "interrupted".into(),
        Ending::Diagnosis(d) => format!("diagnosis: {d}"),
    }
}

/// One transient run of the ladder, repeated while short.
pub fn transient_run(
    scenario: &Scenario,
    config: &StudyConfig,
    cells: usize,
    rtol: f64,
) -> Result<TransientRun, String> {
    let problem = with_cells(scenario, cells)?;
    let options = transient_options(scenario, config, rtol);
    let mut times = Vec::new();
    let mut spent = 0.0;
    let mut last = None;
    while times.is_empty() || (spent < config.repeat_below_s && times.len() < config.max_repeats) {
        let (snapshots, ending, stats, over) = run_once(&problem, &options, config.run_budget_s)?;
        spent += stats.wall_time.as_secs_f64();
        times.push(stats.wall_time);
        last = Some((snapshots, ending, stats, over));
        if over {
            break;
        }
    }
    let (snapshots, ending, stats, over_budget) = last.expect("ran at least once");
    let nodes = problem.grid().nodes();
    let measure = |s: &Snapshot| Quantities::of(nodes, &s.velocity, &s.orientation).values();
    let fin = snapshots.last().ok_or("the run delivered no final state")?;
    let at = config
        .snapshot_times
        .iter()
        .map(|&t| {
            snapshots[..snapshots.len() - 1]
                .iter()
                .find(|s| s.time == t)
                .map_or([f64::NAN; COUNT], measure)
        })
        .collect();
    Ok(TransientRun {
        cells,
        rtol,
        atol: options.atol,
        ending: if over_budget {
            "over_budget".into()
        } else {
            ending_name(&ending)
        },
        end_time_s: fin.time,
        snapshots: at,
        end: if ending == Ending::Steady {
            measure(fin)
        } else {
            [f64::NAN; COUNT]
        },
        steps: stats.steps,
        factorisations: stats.factorisations,
        jacobian_evaluations: stats.jacobian_evaluations,
        rhs_evaluations: stats.rhs_evaluations + stats.monitor_evaluations,
        newton_iterations: stats.newton_iterations,
        wall_s: median(&mut times),
    })
}

/// Convergence of one quantity over the steady ladder.
#[derive(Clone, Debug, Serialize)]
pub struct SteadyConvergence {
    /// The quantity (one of [`NAMES`]).
    pub quantity: String,
    /// Richardson (order 2) reference from the two finest grids.
    pub reference: f64,
    /// Relative error of each grid of the ladder.
    pub errors: Vec<f64>,
    /// Observed orders between successive grids (from `errors`).
    pub orders: Vec<f64>,
    /// Reference-free observed orders from successive differences.
    pub difference_orders: Vec<f64>,
}

/// The convergence of every quantity over the steady ladder.
pub fn steady_convergence(runs: &[SteadyRun]) -> Vec<SteadyConvergence> {
    (0..COUNT)
        .map(|k| {
            let values: Vec<f64> = runs.iter().map(|r| r.values[k]).collect();
            let m = values.len();
            let reference = richardson(values[m - 2], values[m - 1], 2.0);
            let errors: Vec<f64> = values.iter().map(|&q| relative(q, reference)).collect();
            SteadyConvergence {
                quantity: NAMES[k].into(),
                reference,
                orders: orders(&errors),
                difference_orders: difference_orders(&values),
                errors,
            }
        })
        .collect()
}

/// The transient ladder: every grid at every tolerance, plus the reference
/// tolerance, in the order grids × (tolerances, reference).
pub fn transient_ladder(
    scenario: &Scenario,
    config: &StudyConfig,
    mut progress: impl FnMut(&TransientRun),
) -> Result<Vec<TransientRun>, String> {
    let mut runs = Vec::new();
    for &cells in &config.transient_cells {
        for &rtol in config.rtols.iter().chain([&config.reference_rtol]) {
            let run = transient_run(scenario, config, cells, rtol)?;
            progress(&run);
            runs.push(run);
        }
    }
    Ok(runs)
}

/// Where in a run a quantity is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum At {
    /// At the `k`-th snapshot time of the config.
    Snapshot(usize),
    /// At the end state.
    End,
}

impl At {
    /// The quantities of `run` at this point.
    pub fn of(self, run: &TransientRun) -> &[f64; COUNT] {
        match self {
            At::Snapshot(k) => &run.snapshots[k],
            At::End => &run.end,
        }
    }

    /// A label: the time in seconds or `end`.
    pub fn label(self, config: &StudyConfig) -> String {
        match self {
            At::Snapshot(k) => format!("t={}s", config.snapshot_times[k]),
            At::End => "end".into(),
        }
    }
}

/// Every point at which the study reads the transient.
pub fn points(config: &StudyConfig) -> Vec<At> {
    (0..config.snapshot_times.len())
        .map(At::Snapshot)
        .chain([At::End])
        .collect()
}

/// References of the transient quantities at `at`: for the end state the
/// steady references, for a snapshot the Richardson extrapolation of the two
/// finest reference-tolerance runs.
pub fn transient_reference(
    runs: &[TransientRun],
    config: &StudyConfig,
    steady: &[SteadyConvergence],
    at: At,
) -> [f64; COUNT] {
    let mut refs = [f64::NAN; COUNT];
    for (k, r) in refs.iter_mut().enumerate() {
        *r = match at {
            At::End => steady[k].reference,
            At::Snapshot(_) => {
                let fine: Vec<f64> = runs
                    .iter()
                    .filter(|r| r.rtol == config.reference_rtol)
                    .map(|r| at.of(r)[k])
                    .collect();
                let m = fine.len();
                if m >= 2 {
                    richardson(fine[m - 2], fine[m - 1], 2.0)
                } else {
                    fine[m - 1]
                }
            }
        };
    }
    refs
}

/// The errors of quantity `k` of `run` at `at`.
pub fn transient_errors(
    run: &TransientRun,
    runs: &[TransientRun],
    config: &StudyConfig,
    reference: &[f64; COUNT],
    at: At,
    k: usize,
) -> Errors {
    let tight = runs
        .iter()
        .find(|r| r.cells == run.cells && r.rtol == config.reference_rtol)
        .expect("every grid has a reference run");
    let q = at.of(run)[k];
    let q_tight = at.of(tight)[k];
    let reference = reference[k];
    Errors {
        reference,
        grid: relative(q_tight, reference),
        time: (q - q_tight).abs() / reference.abs(),
        total: relative(q, reference),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn richardson_removes_a_second_order_error() {
        let q = |n: f64| 3.0 + 5.0 / (n * n);
        assert!((richardson(q(100.0), q(200.0), 2.0) - 3.0).abs() < 1e-14);
        let o = orders(&[4.0, 1.0, 0.25]);
        assert!(o.iter().all(|p| (p - 2.0).abs() < 1e-12));
        let d = difference_orders(&[q(100.0), q(200.0), q(400.0)]);
        assert!((d[0] - 2.0).abs() < 1e-9);
    }

    #[test]
    fn loglog_slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = (1..6)
            .map(|k| (k as f64, 7.0 * (k as f64).powf(-1.5)))
            .collect();
        assert!((loglog_slope(&pts) + 1.5).abs() < 1e-12);
        assert!(loglog_slope(&[(1.0, 0.0), (2.0, 1.0)]).is_nan());
    }
}
