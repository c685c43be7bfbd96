//! A transient run of a scenario with its history recorded in `/transient`
//! as it goes: from rest, or from the last snapshot of a file (resume).
//!
//! The recorder appends every snapshot and step record to the file and stops
//! the run on a write error or when the caller's [`Monitor`] asks; the
//! outcome says how the run ended, and the file says so too.

mod steady_ahead;

use crate::failure::Diagnosis;
use crate::problem::Problem;
use crate::settings::{transient_admissibility_tolerance, transient_options};
use crate::solution::{inadmissible, output_path, resolution_warning};
use crate::Failure;
use model::accuracy::ErrorEstimate;
use model::admissibility::{Admissibility, Violation};
use model::measures::profile_measures_of;
use orientation::{HomogeneousFlow, SymTensor};
use rodflow_hdf5::{
    Fields, History, OutputError, ResumeError, RunStatistics, RunStatus, SnapshotFields,
    StepRecord, TransientFile, TransientMemory,
};
use rodflow_scenario::Scenario;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Duration;
use steady_ahead::{solve_steady, SteadyAhead};
use transient::homogeneous::run_homogeneous_driven;
use transient::{Ending, RunStats, Snapshot, StepInfo, StepState, TransientError};

/// What to run and where to write it.
#[derive(Clone, Debug, Default)]
pub struct RunRequest {
    /// Output file [default: the scenario's `output.path`, else
    /// `<scenario stem>.h5` in the working directory]; not with `resume`.
    pub output: Option<PathBuf>,
    /// Overwrite an existing output file.
    pub force: bool,
    /// Continue the run in this file from its last snapshot instead of
    /// starting from rest.
    pub resume: Option<PathBuf>,
    /// Stop (as if asked by the monitor) once this many snapshots were
    /// written: a reproducible interruption for tests.
    pub stop_after_snapshots: Option<usize>,
    /// After a steady ending, estimate the discretisation error of the
    /// steady result from a solve on half the cells
    /// ([`crate::accuracy::estimate_error`]).
    pub error_estimate: bool,
    /// Wall time between two writes of the history to the file (zero:
    /// every snapshot as it comes) [default, `None`:
    /// [`rodflow_hdf5::WRITE_INTERVAL`]]. A run killed without warning
    /// loses at most this much of its history.
    pub write_interval: Option<Duration>,
}

/// The caller's view of a run while it goes.
pub trait Monitor {
    /// Called once before the integration starts, with its initial and end
    /// times (s).
    fn start(&mut self, _t_start: f64, _t_end: f64) {}
    /// Called after every accepted step.
    fn step(&mut self, _info: &StepInfo) {}
    /// Whether the run should stop at the next step (e.g. a signal arrived).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// A monitor that watches nothing and never stops the run.
impl Monitor for () {}

/// How a run ended.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Steady, at `t_end`, interrupted, or a diagnosis.
    pub ending: Ending,
    /// The final state.
    pub fin: Snapshot,
    /// The driver's work counters.
    pub stats: RunStats,
    /// The file written.
    pub path: PathBuf,
    /// The fields the scene has.
    pub fields: Fields,
    /// The diagnosis, with its height and sentence, after a diagnosis.
    pub diagnosis: Option<Diagnosis>,
    /// Warnings for the user (an under-resolved boundary layer, a failed
    /// steady solve after a steady ending).
    pub warnings: Vec<String>,
    /// The error estimate of the steady result, after a steady ending with
    /// [`RunRequest::error_estimate`].
    pub error_estimate: Option<ErrorEstimate>,
}

/// Run `scenario` (read from `scenario_path`) in time as `request` says,
/// recording the history. A run that ended, however, is `Ok`; `Err` is a run
/// that could not start, or failed (the file then says `status = failed`).
///
/// ```no_run
/// use rodflow::history::{self, Monitor, RunRequest};
/// use rodflow::transient::StepInfo;
/// use std::path::Path;
///
/// /// Prints the surface velocity every 100 steps.
/// struct Progress;
///
/// impl Monitor for Progress {
///     fn step(&mut self, info: &StepInfo) {
///         if info.steps % 100 == 0 {
///             println!("t = {:.3e} s, v_s = {:.4e} m/s", info.time, info.surface_velocity);
///         }
///     }
/// }
///
/// let path = Path::new("scenarios/paper/alpha-0.01_nu-0.05.json");
/// let scenario = rodflow::load(path)?;
/// let problem = rodflow::Problem::of(&scenario)?;
/// let request = RunRequest {
///     output: Some("history.h5".into()),
///     force: true,
///     ..RunRequest::default()
/// };
/// // `&mut ()` is the monitor that watches nothing.
/// let outcome = history::run(&scenario, &problem, path, &request, &mut Progress)?;
/// println!("{:?} at t = {} s, written to {}", outcome.ending, outcome.fin.time, outcome.path.display());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    scenario: &Scenario,
    problem: &Problem,
    scenario_path: &Path,
    request: &RunRequest,
    monitor: &mut dyn Monitor,
) -> Result<RunOutcome, Failure> {
    let heights = problem.heights_m();
    let fields = fields_of(problem);
    let json = scenario.to_json();
    let (mut file, initial) = match &request.resume {
        Some(path) => {
            let (file, last) = TransientFile::resume_with(path, &json, &heights, fields)
                .map_err(resume_failure)?;
            let initial = last.map(|s| Snapshot {
                time: s.time_s,
                velocity: s.velocity_m_s,
                pressure: s.pressure_pa,
                // Without the orientation, the isotropic A the driver ignores.
                orientation: if fields.orientation {
                    s.orientation
                } else {
                    vec![SymTensor::isotropic(); heights.len()]
                },
            });
            (file, initial)
        }
        None => {
            let out = output_path(scenario_path, request.output.clone(), scenario);
            let file =
                TransientFile::create_in_background(&out, &json, &heights, fields, request.force)
                    .map_err(|e| Failure::Other(e.to_string()))?;
            (file, None)
        }
    };
    if let Some(interval) = request.write_interval {
        file.set_write_interval(interval);
    }
    let options = transient_options(scenario);
    let recorded = record(
        &mut file, scenario, problem, initial, &options, request, monitor,
    );
    let closed = file.close().map_err(|e| Failure::Other(e.to_string()));
    let outcome = recorded?;
    closed?;
    Ok(outcome)
}

/// A run's history kept in memory, and how the run ended.
#[derive(Clone, Debug)]
pub struct MemoryRun {
    /// How the run ended (its `path` is empty: there is no file).
    pub outcome: RunOutcome,
    /// The history, laid out as the file `rodflow run` writes.
    pub history: TransientMemory,
}

/// Run `scenario` from rest, keeping the history in memory (no file): the
/// run of [`run`], with the steady result after a steady ending (and its
/// error estimate if `error_estimate`). A run that ended, however, is `Ok`
/// (a diagnosis ending is in the outcome's `diagnosis`, as for [`run`]);
/// `Err` is a run that could not start or failed, or a state that is not
/// admissible (`Err(Failure::Diagnosis)`).
pub fn run_in_memory(
    scenario: &Scenario,
    problem: &Problem,
    error_estimate: bool,
    monitor: &mut dyn Monitor,
) -> Result<MemoryRun, Failure> {
    let heights = problem.heights_m();
    let mut history = TransientMemory::new(&scenario.to_json(), &heights, fields_of(problem));
    let options = transient_options(scenario);
    let request = RunRequest {
        error_estimate,
        ..RunRequest::default()
    };
    let outcome = record(
        &mut history,
        scenario,
        problem,
        None,
        &options,
        &request,
        monitor,
    )?;
    Ok(MemoryRun { outcome, history })
}

/// The node fields a problem's run records.
fn fields_of(problem: &Problem) -> Fields {
    match problem {
        Problem::Layer(p) => Fields {
            velocity: true,
            orientation: p.physics.orientation,
        },
        Problem::Homogeneous(_) => Fields {
            velocity: false,
            orientation: true,
        },
    }
}

/// Integrate from `initial` (rest if `None`) with `options`, recording
/// into `history` and checking every snapshot; record how the run ended.
/// On a failure the history's status says so.
fn record(
    history: &mut dyn History,
    scenario: &Scenario,
    problem: &Problem,
    initial: Option<Snapshot>,
    options: &transient::TransientOptions,
    request: &RunRequest,
    monitor: &mut dyn Monitor,
) -> Result<RunOutcome, Failure> {
    let heights = problem.heights_m();
    let fields = fields_of(problem);
    let tolerance = transient_admissibility_tolerance(scenario);
    let mut admissibility = SnapshotCheck {
        tolerance,
        worst: history.stored_admissibility().unwrap_or_default(),
        violation: None,
    };
    // A resumed state is checked like every snapshot before it is used.
    if let Some(start) = &initial {
        admissibility.see(&recorded(start, fields), &heights);
        if let Some(v) = admissibility.violation.take() {
            let diagnosis =
                inadmissible(&v).reworded(|m| format!("cannot resume: the stored state {m}"));
            let _ = history.set_status(&RunStatus::Diagnosis(diagnosis.message.clone()));
            return Err(Failure::Diagnosis(diagnosis));
        }
    }
    // `/steady` is solved beside the integration, for a steady ending (a
    // layer sheared backwards has a drive: the scenario refuses one without).
    let ahead = problem
        .layer()
        .and_then(|layer| SteadyAhead::start(layer, scenario, request.error_estimate));
    monitor.start(initial.as_ref().map_or(0.0, |s| s.time), options.t_end);
    let mut recorder = Recorder {
        history: &mut *history,
        fields,
        heights: &heights,
        monitor,
        stop_after: request.stop_after_snapshots,
        snapshots_seen: 0,
        error: None,
        admissibility,
    };
    let result = match problem {
        Problem::Layer(layer) => transient::run(layer, initial, options, &mut recorder),
        Problem::Homogeneous(h) => HomogeneousFlow::new(h.velocity_gradient, h.shape)
            .map_err(|e| TransientError::BadOption(e.to_string()))
            .and_then(|flow| {
                let start =
                    initial.map_or((0.0, h.initial_orientation), |s| (s.time, s.orientation[0]));
                run_homogeneous_driven(
                    &flow,
                    h.rate_scale.as_ref(),
                    Some(start),
                    options,
                    &mut recorder,
                )
            }),
    };
    let mut admissibility = std::mem::take(&mut recorder.admissibility);
    let violation = admissibility.violation.take();
    // An error of the history comes first, whatever the run did: a file
    // that could not be made (learnt here at the latest) holds nothing of it.
    let output_error = recorder.error.take().or(history.ready().err());
    let outcome = match (result, output_error, violation) {
        (_, Some(e), _) => Err(Failure::Other(e.to_string())),
        (_, None, Some(v)) => Err(Failure::Diagnosis(inadmissible(&v))),
        (Err(e), None, None) => Err(solver_failure(&e)),
        (Ok(done), None, None) => Ok(done),
    };
    // The worst values over the snapshots, whatever the ending.
    let written = history.write_admissibility(&admissibility.worst, tolerance);
    let ended = outcome
        .and_then(|done| {
            written.map_err(|e| Failure::Other(e.to_string()))?;
            Ok(done)
        })
        .and_then(|done| {
            finish(
                history,
                problem.layer(),
                scenario,
                done,
                fields,
                request.error_estimate,
                ahead,
            )
        });
    if let Err(failure) = &ended {
        // Never leave `running` behind for a run that is over; if even
        // that write fails, the failure's message is all there is.
        let status = match failure {
            Failure::Diagnosis(d) => RunStatus::Diagnosis(d.message.clone()),
            other => RunStatus::Failed(other.message().to_owned()),
        };
        let _ = history.set_status(&status);
    }
    ended
}

/// Record how the run ended (`done`: the final state, the ending, the work
/// counters): the counters, the final state's boundary layer, `/steady`
/// (with its error estimate if `error_estimate`) after a steady ending, and
/// the status. `ahead` is the steady solve started beside the run, if any.
fn finish(
    file: &mut dyn History,
    problem: Option<&model::Layer>,
    scenario: &Scenario,
    (fin, ending, stats): (Snapshot, Ending, RunStats),
    fields: Fields,
    error_estimate: bool,
    ahead: Option<SteadyAhead>,
) -> Result<RunOutcome, Failure> {
    let write_failure = |e: OutputError| Failure::Other(e.to_string());
    file.write_statistics(&RunStatistics {
        steps: stats.steps as u64,
        jacobian_evaluations: stats.jacobian_evaluations as u64,
        factorisations: stats.factorisations as u64,
        settled: stats.settled,
        wall_time_s: stats.wall_time.as_secs_f64(),
    })
    .map_err(write_failure)?;
    let mut warnings = Vec::new();
    // The final state's boundary layer: recorded always, warned about when
    // the run produced a profile to use (not after a diagnosis).
    if let Some(problem) = problem.filter(|p| p.physics.orientation) {
        let layer = problem.bed_layer(&fin.orientation);
        file.write_resolution(&layer).map_err(write_failure)?;
        if !matches!(ending, Ending::Diagnosis(_)) {
            warnings.extend(resolution_warning(&layer));
        }
    }
    let mut diagnosis = None;
    let mut estimate = None;
    let status = match &ending {
        Ending::Steady => {
            // The steady solver's own solution beside the history; a failure
            // there does not undo the transient result. (A homogeneous run's
            // end state is its equilibrium: there is no separate solver.)
            // A drive's loads are those of the end (constant after its last
            // time); the steady solver shears forwards only.
            let end_loads = problem.map(|p| p.at_time(fin.time));
            let backwards = end_loads.as_ref().is_some_and(|p| {
                p.top_speed().is_some_and(|u| u < 0.0)
                    || p.top_shear_stress().is_some_and(|t| t < 0.0)
            });
            if backwards {
                warnings.push(
                    "/steady not written: the drive ends reversed, and the steady solver \
                     shears forwards only (the reversed steady state is the mirror image \
                     x -> -x of the forward one: v -> -v, A_xy -> -A_xy, theta -> -theta)"
                        .to_owned(),
                );
            } else if let Some(problem) = end_loads.as_ref() {
                let (solved, estimate_warning) = ahead
                    .and_then(SteadyAhead::finish)
                    .unwrap_or_else(|| solve_steady(problem, scenario, error_estimate));
                match solved {
                    Ok(solved) => {
                        if error_estimate {
                            warnings.extend(estimate_warning);
                            estimate = solved.profiles.error_estimate.clone();
                        }
                        file.write_steady(&solved.profiles).map_err(write_failure)?
                    }
                    Err(e) => warnings.push(format!(
                        "/steady not written: the steady solver failed: {}",
                        e.message()
                    )),
                }
            }
            RunStatus::Steady
        }
        Ending::TEnd => RunStatus::TEnd,
        Ending::Interrupted => RunStatus::Interrupted,
        Ending::Diagnosis(located) => {
            let located = Diagnosis::located(located, problem);
            let status = RunStatus::Diagnosis(located.message.clone());
            diagnosis = Some(located);
            status
        }
    };
    file.set_status(&status).map_err(write_failure)?;
    Ok(RunOutcome {
        ending,
        fin,
        stats,
        path: file.path().map(Path::to_owned).unwrap_or_default(),
        fields,
        diagnosis,
        warnings,
        error_estimate: estimate,
    })
}

/// A file that cannot be resumed is invalid input, except when preparing
/// it for appending failed.
fn resume_failure(e: ResumeError) -> Failure {
    match e {
        ResumeError::Output(_) => Failure::Other(e.to_string()),
        _ => Failure::Input(e.to_string()),
    }
}

/// The driver's error as a failure: bad options or a bad initial state come
/// from the input (scenario or resumed file), anything else is the solver's.
fn solver_failure(e: &TransientError) -> Failure {
    match e {
        TransientError::Solver { .. } => Failure::Other(format!("transient run failed: {e}")),
        _ => Failure::Input(format!("transient run refused: {e}")),
    }
}

/// The observer: appends snapshots and step records to the file, and stops
/// the run when the monitor asks, after `stop_after` snapshots, or on a
/// write error.
struct Recorder<'a> {
    history: &'a mut dyn History,
    fields: Fields,
    heights: &'a [f64],
    monitor: &'a mut dyn Monitor,
    stop_after: Option<usize>,
    snapshots_seen: usize,
    /// The first write error; the run is stopped and reported as failed.
    error: Option<OutputError>,
    /// The admissibility check of every snapshot.
    admissibility: SnapshotCheck,
}

/// The admissibility check of a run's snapshots (docs/model.md Sec. 7.1):
/// the worst values so far and the first violation, which stops the run.
#[derive(Default)]
struct SnapshotCheck {
    tolerance: f64,
    worst: Admissibility,
    violation: Option<Violation>,
}

impl SnapshotCheck {
    /// Check a snapshot's recorded fields, keeping its worst values and its
    /// violation.
    fn see(&mut self, s: &SnapshotFields, heights: &[f64]) {
        let this = Admissibility::of(
            heights,
            s.velocity_m_s,
            s.pressure_pa,
            s.orientation,
            s.time_s,
        );
        self.worst.merge(&this);
        if self.violation.is_none() {
            self.violation = this.violation(self.tolerance);
        }
    }
}

/// The fields of `snapshot` that the scene has (`fields`; the driver fills
/// in the others), as recorded and checked.
fn recorded(snapshot: &Snapshot, fields: Fields) -> SnapshotFields<'_> {
    let (v, p): (&[f64], &[f64]) = if fields.velocity {
        (&snapshot.velocity, &snapshot.pressure)
    } else {
        (&[], &[])
    };
    SnapshotFields {
        time_s: snapshot.time,
        velocity_m_s: v,
        pressure_pa: p,
        orientation: if fields.orientation {
            &snapshot.orientation
        } else {
            &[]
        },
    }
}

impl transient::Observer for Recorder<'_> {
    fn snapshot(&mut self, snapshot: &Snapshot, _info: &StepInfo) -> ControlFlow<()> {
        if self.error.is_some() {
            return ControlFlow::Break(());
        }
        let fields = recorded(snapshot, self.fields);
        if let Err(e) = self.history.append_snapshot(&fields) {
            self.error = Some(e);
            return ControlFlow::Break(());
        }
        self.snapshots_seen += 1;
        // The state is in the file; a violation ends the run with a
        // diagnosis that names it, never as a result.
        self.admissibility.see(&fields, self.heights);
        if self.admissibility.violation.is_some() {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    fn step(&mut self, state: &StepState<'_>, info: &StepInfo) -> ControlFlow<()> {
        let record = StepRecord {
            time_s: info.time,
            step_size_s: info.step_size,
            residual: info.residual,
            surface_velocity_m_s: info.surface_velocity,
            orientation: profile_measures_of(self.heights, state.orientation),
        };
        if let Err(e) = self.history.push_step(record) {
            self.error = Some(e);
            return ControlFlow::Break(());
        }
        self.monitor.step(info);
        let hook = self.stop_after.is_some_and(|k| self.snapshots_seen >= k);
        if hook || self.monitor.stop_requested() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn wants_steps(&self) -> bool {
        true
    }
}
