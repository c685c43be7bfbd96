//! The study's results: the analysis of the ladders (orders, error sources,
//! the recommendation), and their files: `table.csv`, `table.json`,
//! `summary.md`, the SVG plots and their data (`plots.json`).

use crate::peer::PeerComparison;
use crate::quantities::{COUNT, NAMES, UNITS};
use crate::study::{
    difference_orders, loglog_slope, orders, points, steady_convergence, transient_errors,
    transient_reference, At, Errors, SteadyConvergence, SteadyRun, StudyConfig, TransientRun,
};
use crate::svg::{loglog, render, Plot, Series};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Where and under which conditions the study ran.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    /// CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Logical CPUs available.
    pub cpus: usize,
    /// `/proc/loadavg` (1, 5, 15 min) before the study.
    pub load_before: String,
    /// `/proc/loadavg` after the study.
    pub load_after: String,
    /// `git describe --always --dirty` of the working tree, if in a repository.
    pub revision: String,
}

impl Machine {
    /// The CPU and the load now (`load_after` left empty).
    pub fn probe() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            cpu,
            cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
            load_before: load(),
            load_after: String::new(),
            revision: std::process::Command::new("git")
                .args(["describe", "--always", "--dirty"])
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
                .unwrap_or_else(|| "unknown".into()),
        }
    }
}

/// The 1, 5 and 15 minute load averages.
pub fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|t| t.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// Observed orders of one quantity at one point of the transient.
#[derive(Clone, Debug, Serialize)]
pub struct TransientOrders {
    /// The quantity.
    pub quantity: String,
    /// `t=…s` or `end`.
    pub at: String,
    /// Grid errors of the reference-tolerance runs, per grid.
    pub grid_errors: Vec<f64>,
    /// Orders between successive grids, from the grid errors.
    pub grid_orders: Vec<f64>,
    /// Reference-free orders from successive differences.
    pub grid_difference_orders: Vec<f64>,
    /// Per grid: the slope `p` of `log(time error)` against `log(rtol)`.
    pub time_orders: Vec<f64>,
}

/// A recommended setting.
#[derive(Clone, Debug, Serialize)]
pub struct Recommendation {
    /// What it is for.
    pub goal: String,
    /// Cells.
    pub cells: usize,
    /// Relative tolerance (transient only).
    pub rtol: Option<f64>,
    /// The error it reaches.
    pub error: f64,
    /// Its wall time (s).
    pub wall_s: f64,
}

/// Everything the study found, as written to `table.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The scenario file.
    pub scenario: String,
    /// The scenario's name.
    pub name: Option<String>,
    /// Machine and load.
    pub machine: Machine,
    /// The ladders.
    pub config: StudyConfig,
    /// The steady solves.
    pub steady_runs: Vec<SteadyRun>,
    /// Their convergence, per quantity.
    pub steady_convergence: Vec<SteadyConvergence>,
    /// Least-squares order over the whole steady ladder, per quantity.
    pub steady_fitted_orders: Vec<f64>,
    /// Exponent of the steady solve time against cells (log-log fit).
    pub steady_time_exponent: f64,
    /// The transient runs.
    pub transient_runs: Vec<TransientRun>,
    /// Per point and quantity: the reference values.
    pub transient_references: Vec<(String, [f64; COUNT])>,
    /// Observed orders of the transient.
    pub transient_orders: Vec<TransientOrders>,
    /// Largest `|q_end(N, r_ref) − q_steady(N)| / |q|` over the grids, per
    /// quantity: the transient's end state against the steady solution on
    /// the same grid.
    pub end_vs_steady: [f64; COUNT],
    /// The peer comparison, if it ran.
    pub peer: Option<PeerComparison>,
    /// Why the peer did not run.
    pub peer_error: Option<String>,
    /// The cheapest settings for given accuracies of the surface velocity.
    pub recommendations: Vec<Recommendation>,
    /// Wall time of the whole study (s).
    pub study_wall_s: f64,
}

impl Report {
    /// Analyse the ladders.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: &str,
        name: Option<String>,
        machine: Machine,
        config: StudyConfig,
        steady_runs: Vec<SteadyRun>,
        transient_runs: Vec<TransientRun>,
        peer: Result<PeerComparison, String>,
        study_wall_s: f64,
    ) -> Self {
        let conv = steady_convergence(&steady_runs);
        let cells: Vec<f64> = steady_runs.iter().map(|r| r.cells as f64).collect();
        let steady_fitted_orders = conv
            .iter()
            .map(|c| {
                -loglog_slope(
                    &cells
                        .iter()
                        .zip(&c.errors)
                        .take(cells.len() - 1)
                        .map(|(&n, &e)| (n, e))
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        // The time exponent from the grids of at least 100 cells (below, fixed costs dominate).
        let steady_time_exponent = loglog_slope(
            &steady_runs
                .iter()
                .filter(|r| r.cells >= 100)
                .map(|r| (r.cells as f64, r.wall_s))
                .collect::<Vec<_>>(),
        );
        let mut transient_references = Vec::new();
        let mut transient_orders = Vec::new();
        for at in points(&config) {
            let reference = transient_reference(&transient_runs, &config, &conv, at);
            transient_references.push((at.label(&config), reference));
            for (k, name) in NAMES.iter().enumerate() {
                let tight: Vec<&TransientRun> = transient_runs
                    .iter()
                    .filter(|r| r.rtol == config.reference_rtol)
                    .collect();
                let grid_errors: Vec<f64> = tight
                    .iter()
                    .map(|r| transient_errors(r, &transient_runs, &config, &reference, at, k).grid)
                    .collect();
                let values: Vec<f64> = tight.iter().map(|r| at.of(r)[k]).collect();
                let time_orders = config
                    .transient_cells
                    .iter()
                    .map(|&n| {
                        let pts: Vec<(f64, f64)> = transient_runs
                            .iter()
                            .filter(|r| r.cells == n && r.rtol != config.reference_rtol)
                            .map(|r| {
                                let e = transient_errors(
                                    r,
                                    &transient_runs,
                                    &config,
                                    &reference,
                                    at,
                                    k,
                                );
                                (r.rtol, e.time)
                            })
                            .collect();
                        loglog_slope(&pts)
                    })
                    .collect();
                transient_orders.push(TransientOrders {
                    quantity: (*name).into(),
                    at: at.label(&config),
                    grid_orders: orders(&grid_errors),
                    grid_difference_orders: difference_orders(&values),
                    grid_errors,
                    time_orders,
                });
            }
        }
        let mut end_vs_steady = [0.0f64; COUNT];
        for r in transient_runs
            .iter()
            .filter(|r| r.rtol == config.reference_rtol)
        {
            if let Some(s) = steady_runs.iter().find(|s| s.cells == r.cells) {
                for (k, d) in end_vs_steady.iter_mut().enumerate() {
                    *d = d.max((r.end[k] - s.values[k]).abs() / s.values[k].abs());
                }
            }
        }
        let (peer, peer_error) = match peer {
            Ok(p) => (Some(p), None),
            Err(e) => (None, Some(e)),
        };
        let mut report = Report {
            scenario: scenario.into(),
            name,
            machine,
            config,
            steady_runs,
            steady_convergence: conv,
            steady_fitted_orders,
            steady_time_exponent,
            transient_runs,
            transient_references,
            transient_orders,
            end_vs_steady,
            peer,
            peer_error,
            recommendations: Vec::new(),
            study_wall_s,
        };
        report.recommendations = report.recommend();
        report
    }

    fn reference(&self, at: At) -> [f64; COUNT] {
        let label = at.label(&self.config);
        self.transient_references
            .iter()
            .find(|(l, _)| *l == label)
            .map(|(_, r)| *r)
            .expect("a reference for every point")
    }

    /// The errors of quantity `k` of a transient run at `at`.
    pub fn errors(&self, run: &TransientRun, at: At, k: usize) -> Errors {
        transient_errors(
            run,
            &self.transient_runs,
            &self.config,
            &self.reference(at),
            at,
            k,
        )
    }

    /// The cheapest settings reaching 1e-3 and 1e-4 on the surface velocity.
    fn recommend(&self) -> Vec<Recommendation> {
        let mut out = Vec::new();
        let conv = &self.steady_convergence[0];
        for target in [1e-3, 1e-4] {
            if let Some((r, e)) = self
                .steady_runs
                .iter()
                .zip(&conv.errors)
                .find(|(_, &e)| e < target)
            {
                out.push(Recommendation {
                    goal: format!("steady surface velocity to {target:e}"),
                    cells: r.cells,
                    rtol: None,
                    error: *e,
                    wall_s: r.wall_s,
                });
            }
            let snaps: Vec<At> = points(&self.config)
                .into_iter()
                .filter(|a| *a != At::End)
                .collect();
            for (goal, ats) in [
                (
                    format!("transient end-state surface velocity to {target:e}"),
                    vec![At::End],
                ),
                (
                    format!(
                        "transient surface velocity to {target:e} at the end and at t = {:?} s",
                        self.config.snapshot_times
                    ),
                    points(&self.config),
                ),
            ] {
                let _ = &snaps;
                let best = self
                    .transient_runs
                    .iter()
                    .filter(|r| r.rtol != self.config.reference_rtol)
                    .filter_map(|r| {
                        let e = ats
                            .iter()
                            .map(|&at| self.errors(r, at, 0).total)
                            .fold(0.0, f64::max);
                        (e < target).then_some((r, e))
                    })
                    .min_by(|a, b| a.0.wall_s.total_cmp(&b.0.wall_s));
                if let Some((r, e)) = best {
                    out.push(Recommendation {
                        goal,
                        cells: r.cells,
                        rtol: Some(r.rtol),
                        error: e,
                        wall_s: r.wall_s,
                    });
                }
            }
        }
        out
    }

    /// `table.csv`: one row per run, point and quantity.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "solver,cells,rtol,atol,at,quantity,unit,value,reference,grid_error,time_error,total_error,dominant,ending,steps,factorisations,jacobian_evaluations,rhs_evaluations,wall_s\n",
        );
        for (run, c) in self.steady_runs.iter().enumerate() {
            for (k, conv) in self.steady_convergence.iter().enumerate() {
                let r = &self.steady_runs[run];
                let e = conv.errors[run];
                let _ = writeln!(
                    s,
                    "steady,{},,,steady,{},{},{:e},{:e},{:e},0,{:e},grid,converged,{},,,,{:e}",
                    c.cells,
                    NAMES[k],
                    UNITS[k],
                    r.values[k],
                    conv.reference,
                    e,
                    e,
                    r.iterations,
                    r.wall_s
                );
            }
        }
        for run in &self.transient_runs {
            for at in points(&self.config) {
                for k in 0..COUNT {
                    let e = self.errors(run, at, k);
                    let _ = writeln!(
                        s,
                        "transient,{},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{:e}",
                        run.cells,
                        run.rtol,
                        run.atol,
                        at.label(&self.config),
                        NAMES[k],
                        UNITS[k],
                        at.of(run)[k],
                        e.reference,
                        e.grid,
                        e.time,
                        e.total,
                        e.dominant(),
                        run.ending,
                        run.steps,
                        run.factorisations,
                        run.jacobian_evaluations,
                        run.rhs_evaluations,
                        run.wall_s
                    );
                }
            }
        }
        s
    }

    /// The plots, as (file name, plot).
    pub fn plots(&self) -> Vec<(String, Plot)> {
        let mut plots = Vec::new();
        // Steady convergence of every quantity, with a slope-2 guide.
        let cells: Vec<f64> = self.steady_runs.iter().map(|r| r.cells as f64).collect();
        let m = cells.len() - 1; // the finest grid's error is the Richardson step
        let mut series: Vec<Series> = self
            .steady_convergence
            .iter()
            .map(|c| {
                Series::new(
                    c.quantity.clone(),
                    cells
                        .iter()
                        .copied()
                        .zip(c.errors.iter().copied())
                        .take(m)
                        .collect(),
                )
            })
            .collect();
        let e0 = self.steady_convergence[0].errors[0];
        series.push(Series::guide(
            "order 2",
            vec![
                (cells[0], e0),
                (cells[m - 1], e0 * (cells[0] / cells[m - 1]).powi(2)),
            ],
        ));
        plots.push((
            "steady_convergence.svg".into(),
            loglog(
                "steady: relative error against the Richardson reference",
                "cells",
                "relative error",
                &series,
            ),
        ));
        let last = if self.config.snapshot_times.is_empty() {
            At::End
        } else {
            At::Snapshot(self.config.snapshot_times.len() - 1)
        };
        let label = last.label(&self.config);
        let tolerances: Vec<f64> = self.config.rtols.clone();
        let runs = |pred: &dyn Fn(&TransientRun) -> bool| -> Vec<(f64, f64)> {
            self.transient_runs
                .iter()
                .filter(|r| pred(r))
                .map(|r| (r.wall_s, self.errors(r, last, 0).total))
                .collect()
        };
        for (file, at) in [
            ("work_precision_grids.svg".to_string(), last),
            ("work_precision_grids_end.svg".to_string(), At::End),
        ] {
            let label = at.label(&self.config);
            let mut series: Vec<Series> = self
                .config
                .transient_cells
                .iter()
                .map(|&n| {
                    Series::new(
                        format!("{n} cells"),
                        self.transient_runs
                            .iter()
                            .filter(|r| r.cells == n && r.rtol != self.config.reference_rtol)
                            .map(|r| (r.wall_s, self.errors(r, at, 0).total))
                            .collect(),
                    )
                })
                .collect();
            if at == At::End {
                series.push(Series::new(
                    "steady solver",
                    self.steady_runs
                        .iter()
                        .zip(&self.steady_convergence[0].errors)
                        .take(m)
                        .map(|(r, &e)| (r.wall_s, e))
                        .collect(),
                ));
            }
            plots.push((
                file,
                loglog(
                    &format!("surface velocity at {label}: error against wall time, per grid (rtol along a line)"),
                    "wall time (s)",
                    "relative error",
                    &series,
                ),
            ));
        }
        let series: Vec<Series> = tolerances
            .iter()
            .map(|&rtol| Series::new(format!("rtol {rtol:e}"), runs(&|r| r.rtol == rtol)))
            .collect();
        plots.push((
            "work_precision_rtols.svg".into(),
            loglog(
                &format!("surface velocity at {label}: error against wall time, per tolerance (grid along a line)"),
                "wall time (s)",
                "relative error",
                &series,
            ),
        ));
        // The two error sources separately.
        let series: Vec<Series> = self
            .config
            .transient_cells
            .iter()
            .map(|&n| {
                Series::new(
                    format!("{n} cells"),
                    self.transient_runs
                        .iter()
                        .filter(|r| r.cells == n && r.rtol != self.config.reference_rtol)
                        .map(|r| (r.rtol, self.errors(r, last, 0).time))
                        .collect(),
                )
            })
            .collect();
        plots.push((
            "time_error.svg".into(),
            loglog(
                &format!("surface velocity at {label}: time-stepping error against rtol"),
                "rtol",
                "relative time-stepping error",
                &series,
            ),
        ));
        let series: Vec<Series> = points(&self.config)
            .into_iter()
            .map(|at| {
                let o = self
                    .transient_orders
                    .iter()
                    .find(|o| o.quantity == NAMES[0] && o.at == at.label(&self.config))
                    .expect("orders for every point");
                Series::new(
                    format!("at {}", at.label(&self.config)),
                    self.config
                        .transient_cells
                        .iter()
                        .map(|&n| n as f64)
                        .zip(o.grid_errors.iter().copied())
                        .collect(),
                )
            })
            .collect();
        plots.push((
            "grid_error.svg".into(),
            loglog(
                "surface velocity: transient grid error (reference tolerance) against cells",
                "cells",
                "relative grid error",
                &series,
            ),
        ));
        plots
    }

    /// A Markdown summary of the tables (what `docs/accuracy.md` quotes).
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        let _ = writeln!(
            s,
            "### {}\n\n`{}`; {} ({} logical CPUs), load average before {} / after {}; revision {}; the whole study took {:.1} s.\n",
            self.name.as_deref().unwrap_or("scenario"),
            self.scenario,
            self.machine.cpu,
            self.machine.cpus,
            self.machine.load_before,
            self.machine.load_after,
            self.machine.revision,
            self.study_wall_s
        );
        // Steady.
        let _ = writeln!(s, "#### Steady solver\n\nRelative error against the Richardson extrapolation (order 2) of the two finest grids; the finest grid's own error is that extrapolation step. Wall time: median of repeated solves.\n");
        let _ = write!(s, "| cells | wall (ms) | Newton |");
        for n in NAMES {
            let _ = write!(s, " {n} |");
        }
        let _ = writeln!(s, "\n|---|---|---|{}", "---|".repeat(COUNT));
        for (i, r) in self.steady_runs.iter().enumerate() {
            let _ = write!(
                s,
                "| {} | {:.3} | {} |",
                r.cells,
                r.wall_s * 1e3,
                r.iterations
            );
            for conv in &self.steady_convergence {
                let _ = write!(s, " {:.2e} |", conv.errors[i]);
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "\n| quantity | reference | orders between successive grids | reference-free orders (successive differences) | fitted order (whole ladder) |\n|---|---|---|---|---|");
        for (conv, fit) in self
            .steady_convergence
            .iter()
            .zip(&self.steady_fitted_orders)
        {
            let _ = writeln!(
                s,
                "| {} | {:.10e} | {} | {} | {:.3} |",
                conv.quantity,
                conv.reference,
                fmt_list(&conv.orders[..conv.orders.len() - 1], 2),
                fmt_list(&conv.difference_orders, 2),
                fit
            );
        }
        let _ = writeln!(
            s,
            "\nSolve time against cells (log-log fit, 100 cells and up): exponent {:.2}.\n",
            self.steady_time_exponent
        );
        // Transient.
        let _ = writeln!(s, "#### Transient driver\n\nFrom rest, `atol = min(scenario atol, {:e} · rtol)`, reference tolerance rtol = {:e} on every grid; runs over a {} s budget are stopped and marked. Grid error: the reference-tolerance run on the grid against the reference (end state: the steady Richardson value; snapshot: the Richardson extrapolation of the two finest reference-tolerance runs). Time error: against the reference-tolerance run on the same grid.\n", c.atol_per_rtol, c.reference_rtol, c.run_budget_s);
        for at in points(c) {
            let label = at.label(c);
            let _ = writeln!(s, "Surface velocity at {label}: total relative error, with the dominant source (g = grid, t = time stepping)\n");
            let _ = write!(s, "| cells |");
            for r in &c.rtols {
                let _ = write!(s, " rtol {r:e} |");
            }
            let _ = writeln!(
                s,
                " grid error |\n|---|{}---|",
                "---|".repeat(c.rtols.len())
            );
            for &n in &c.transient_cells {
                let _ = write!(s, "| {n} |");
                for &rtol in &c.rtols {
                    match self.run(n, rtol) {
                        Some(r) if !at.of(r)[0].is_nan() => {
                            let e = self.errors(r, at, 0);
                            let _ = write!(s, " {:.1e} {} |", e.total, &e.dominant()[..1]);
                        }
                        Some(r) => {
                            let _ = write!(s, " {} |", r.ending);
                        }
                        None => {
                            let _ = write!(s, " – |");
                        }
                    }
                }
                let tight = self.run(n, c.reference_rtol).expect("reference run");
                let _ = writeln!(s, " {:.1e} |", self.errors(tight, at, 0).grid);
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "Cost: wall time in ms / accepted steps / factorisations\n"
        );
        let _ = write!(s, "| cells |");
        for r in c.rtols.iter().chain([&c.reference_rtol]) {
            let _ = write!(s, " rtol {r:e} |");
        }
        let _ = writeln!(s, "\n|---|{}", "---|".repeat(c.rtols.len() + 1));
        for &n in &c.transient_cells {
            let _ = write!(s, "| {n} |");
            for &rtol in c.rtols.iter().chain([&c.reference_rtol]) {
                match self.run(n, rtol) {
                    Some(r) => {
                        let mark = if r.ending == "over_budget" {
                            " (over budget)"
                        } else {
                            ""
                        };
                        let _ = write!(
                            s,
                            " {:.1} / {} / {}{mark} |",
                            r.wall_s * 1e3,
                            r.steps,
                            r.factorisations
                        );
                    }
                    None => {
                        let _ = write!(s, " – |");
                    }
                }
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "\nObserved orders. Grid: between successive grids at the reference tolerance (reference-free, from successive differences, in brackets). Time: the slope of log(time error) against log(rtol) on each grid ({}).\n", fmt_cells(&c.transient_cells));
        let _ = writeln!(s, "| quantity | at | grid orders | (difference orders) | time orders p per grid |\n|---|---|---|---|---|");
        for o in &self.transient_orders {
            let _ = writeln!(
                s,
                "| {} | {} | {} | ({}) | {} |",
                o.quantity,
                o.at,
                fmt_list(&o.grid_orders, 2),
                fmt_list(&o.grid_difference_orders, 2),
                fmt_list(&o.time_orders, 2)
            );
        }
        let _ = writeln!(s, "\nTransient end state (reference tolerance) against the steady solution on the same grid, largest relative difference over the grids:");
        for (k, d) in self.end_vs_steady.iter().enumerate() {
            let _ = write!(
                s,
                " {} {:.1e}{}",
                NAMES[k],
                d,
                if k + 1 < COUNT { ";" } else { ".\n" }
            );
        }
        // Peer.
        let _ = writeln!(s, "\n#### scipy peer\n");
        match (&self.peer, &self.peer_error) {
            (Some(p), _) => {
                let pc = &p.config;
                let rounds: Vec<String> =
                    p.round_ratios.iter().map(|r| format!("{r:.1}")).collect();
                let _ = writeln!(s, "Both from rest to t = {} s (no steady stop), {} cells, rtol {:e}, atol {:e}. scipy `solve_ivp(method=\"BDF\", jac_sparsity=…)`: {:.3} s (median of {}; {} right sides, {} Jacobians, {} LU); rodflow: {:.1} ms (median of {}; {} steps, {} factorisations). {} paired rounds (one peer run, then {} of rodflow): ratios {}. **Ratio {:.1}× (median of the rounds).**\n", pc.t_end, pc.cells, pc.rtol, pc.atol, p.peer_wall_s, pc.peer_runs, p.peer_rhs_evaluations, p.peer_jacobians, p.peer_lu, p.rodflow_wall_s * 1e3, pc.peer_runs * pc.rodflow_runs, p.rodflow_steps, p.rodflow_factorisations, pc.peer_runs, pc.rodflow_runs, rounds.join(", "), p.ratio);
                let _ = writeln!(
                    s,
                    "| t (s) | max \\|Δv\\| / v_surface | max \\|ΔA\\| |\n|---|---|---|"
                );
                for d in &p.differences {
                    let _ = writeln!(
                        s,
                        "| {} | {:.2e} | {:.2e} |",
                        d.time_s, d.velocity, d.orientation
                    );
                }
            }
            (None, Some(e)) => {
                let _ = writeln!(s, "Not run: {e}");
            }
            (None, None) => {
                let _ = writeln!(s, "Not run.");
            }
        }
        let _ = writeln!(s, "\n#### Recommendation (cheapest setting measured)\n");
        for r in &self.recommendations {
            let _ = writeln!(
                s,
                "- {}: {} cells{}; error {:.1e}; {:.2} ms here.",
                r.goal,
                r.cells,
                r.rtol.map_or(String::new(), |t| format!(", rtol {t:e}")),
                r.error,
                r.wall_s * 1e3
            );
        }
        s
    }

    fn run(&self, cells: usize, rtol: f64) -> Option<&TransientRun> {
        self.transient_runs
            .iter()
            .find(|r| r.cells == cells && r.rtol == rtol)
    }

    /// Write `table.csv`, `table.json`, `summary.md` and the plots into `dir`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("table.csv"), self.csv())?;
        let json = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(dir.join("table.json"), json)?;
        std::fs::write(dir.join("summary.md"), self.summary())?;
        let plots = self.plots();
        for (name, plot) in &plots {
            std::fs::write(dir.join(name), render(plot))?;
        }
        let specs: Vec<serde_json::Value> = plots
            .iter()
            .map(|(name, plot)| serde_json::json!({ "file": name, "plot": plot }))
            .collect();
        let json = serde_json::to_string_pretty(&specs).map_err(std::io::Error::other)?;
        std::fs::write(dir.join("plots.json"), json)?;
        Ok(())
    }
}

fn fmt_list(values: &[f64], digits: usize) -> String {
    values
        .iter()
        .map(|v| format!("{v:.digits$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_cells(cells: &[usize]) -> String {
    cells
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
