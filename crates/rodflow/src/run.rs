//! `rodflow run`: integrate a scenario in time with the transient driver,
//! from rest or from the last snapshot of a file (`--resume`), recording the
//! history in `/transient` as it goes (see `docs/output.md`).
//!
//! SIGINT and SIGTERM stop the run cleanly: the observer breaks at the next
//! step, the driver delivers the final state, the file gets
//! `status = interrupted`, and the exit code is 130 (SIGINT) or 143 (SIGTERM),
//! as for a shell's child killed by the signal. A second signal ends the
//! process at once; the file is still valid up to its last flush.

use crate::steady_run::{self, diagnosis_sentence, significant};
use crate::{load, Failure};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use model::Layer;
use orientation::{invariants, HomogeneousFlow, SymTensor};
use rodflow_io::scenario::Scene;
use rodflow_io::transient_output::orientation_measures;
use rodflow_io::Fields;
use rodflow_io::{
    ResumeError, RunStatistics, RunStatus, Scenario, SnapshotFields, StepRecord, TransientFile,
};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use transient::homogeneous::run_homogeneous;
use transient::{
    Ending, RunStats, Snapshot, StepInfo, StepState, TransientError, TransientOptions,
};

/// Exit code of a run stopped by SIGINT (128 + 2).
pub const EXIT_SIGINT: u8 = 130;
/// Exit code of a run stopped by SIGTERM (128 + 15).
pub const EXIT_SIGTERM: u8 = 143;

/// Test hook: stop (as if by SIGINT) once this many snapshots were written.
/// Lets the tests interrupt a run at a reproducible point.
pub const STOP_AFTER_SNAPSHOTS_VAR: &str = "RODFLOW_STOP_AFTER_SNAPSHOTS";

/// The progress bar is redrawn at most this often.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// Positions of the progress bar (a log scale of simulated time).
const PROGRESS_LENGTH: u64 = 1000;

/// Earliest time on the progress bar's log scale (s).
const PROGRESS_T_MIN: f64 = 1e-6;

/// The arguments of `rodflow run`.
#[derive(Debug)]
pub struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Output file (default as for `rodflow steady`).
    pub output: Option<PathBuf>,
    /// Overwrite an existing output file.
    pub force: bool,
    /// No progress bar, no summary line.
    pub quiet: bool,
    /// Continue the run in this file instead of starting from rest.
    pub resume: Option<PathBuf>,
}

/// Run `rodflow run`: the exit code of a run that ended (0, or 130/143
/// after a signal, which is reported on stderr), else the failure.
pub fn run(args: Args) -> Result<ExitCode, Failure> {
    let scenario = load(&args.scenario)?;
    let input = |e: String| Failure::Input(format!("{}: {e}", args.scenario.display()));
    let scene = scenario.scene().map_err(|e| input(e.to_string()))?;
    let stop_after = stop_after_snapshots()?;
    let (heights, fields) = match &scene {
        Scene::Layer(p) => (
            p.grid().nodes().to_vec(),
            Fields {
                velocity: true,
                orientation: p.physics.orientation,
            },
        ),
        Scene::Homogeneous(_) => (
            vec![0.0],
            Fields {
                velocity: false,
                orientation: true,
            },
        ),
    };
    let json = scenario.to_json();
    let (mut file, initial) = match &args.resume {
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
            let out = steady_run::output_path(&args.scenario, args.output.clone(), &scenario);
            let file = TransientFile::create_with(&out, &json, &heights, fields, args.force)
                .map_err(|e| Failure::Other(e.to_string()))?;
            (file, None)
        }
    };
    let stop = install_signal_flags()?;
    let t_start = initial.as_ref().map_or(0.0, |s| s.time);
    let options = options(&scenario);
    let mut recorder = Recorder {
        file: &mut file,
        fields,
        heights: &heights,
        stop: &stop,
        stop_after,
        snapshots_seen: 0,
        error: None,
        progress: Progress::new(args.quiet, t_start, options.t_end),
    };
    let result = match &scene {
        Scene::Layer(problem) => transient::run(problem, initial, &options, &mut recorder),
        Scene::Homogeneous(h) => {
            let flow = HomogeneousFlow::new(h.velocity_gradient, h.shape).map_err(input)?;
            let start =
                initial.map_or((0.0, h.initial_orientation), |s| (s.time, s.orientation[0]));
            run_homogeneous(&flow, Some(start), &options, &mut recorder)
        }
    };
    recorder.progress.finish();
    let write_error = recorder.error.take();
    let outcome = match (result, write_error) {
        (_, Some(e)) => Err(Failure::Other(e.to_string())),
        (Err(e), None) => Err(solver_failure(&e)),
        (Ok(done), None) => Ok(done),
    };
    let (fin, ending, stats) = match outcome {
        Ok(done) => done,
        Err(failure) => {
            // Never leave `running` behind for a run that is over; if even
            // that write fails, the message below is all there is.
            let _ = file.set_status(&RunStatus::Failed(failure.message().to_owned()));
            let _ = file.close();
            return Err(failure);
        }
    };
    let problem = match &scene {
        Scene::Layer(p) => Some(&**p),
        Scene::Homogeneous(_) => None,
    };
    let result = finish(
        &mut file, problem, &scenario, &args, &fin, &ending, &stats, &stop,
    );
    let closed = file.close().map_err(|e| Failure::Other(e.to_string()));
    result.and_then(|code| closed.map(|()| code))
}

/// Record how the run ended, write `/steady` after a steady ending, print
/// the summary and turn the ending into the command's result (see [`run`]).
#[allow(clippy::too_many_arguments)]
fn finish(
    file: &mut TransientFile,
    problem: Option<&Layer>,
    scenario: &Scenario,
    args: &Args,
    fin: &Snapshot,
    ending: &Ending,
    stats: &RunStats,
    stop: &AtomicUsize,
) -> Result<ExitCode, Failure> {
    let write_failure = |e: rodflow_io::OutputError| Failure::Other(e.to_string());
    file.write_statistics(&RunStatistics {
        steps: stats.steps as u64,
        jacobian_evaluations: stats.jacobian_evaluations as u64,
        factorisations: stats.factorisations as u64,
        wall_time_s: stats.wall_time.as_secs_f64(),
    })
    .map_err(write_failure)?;
    // (A layer found static at t_end already ends with the diagnosis: the
    // driver checks it.)
    // The final state's boundary layer: recorded always, warned about when
    // the run produced a profile to use (not after a diagnosis).
    if let Some(problem) = problem.filter(|p| p.physics.orientation) {
        let layer = steady_run::bed_layer(problem, &fin.orientation);
        file.write_resolution(&layer).map_err(write_failure)?;
        if !matches!(ending, Ending::Diagnosis(_)) {
            if let Some(warning) = layer.warning() {
                eprintln!("rodflow: warning: {warning}");
            }
        }
    }
    let t = significant(fin.time);
    let (status, how, result, note) = match ending {
        Ending::Steady => {
            // The steady solver's own solution beside the history; a failure
            // there does not undo the transient result. (A homogeneous run's
            // end state is its equilibrium: there is no separate solver.)
            if let Some(problem) = problem {
                match steady_run::solve(problem, &scenario.numerics) {
                    Ok(solved) => file.write_steady(&solved.profiles).map_err(write_failure)?,
                    Err(e) => eprintln!(
                        "rodflow: warning: /steady not written: the steady solver failed: {}",
                        e.message()
                    ),
                }
            }
            (
                RunStatus::Steady,
                format!("steady at t = {t} s"),
                Ok(ExitCode::SUCCESS),
                None,
            )
        }
        Ending::TEnd => (
            RunStatus::TEnd,
            format!("reached t_end = {t} s"),
            Ok(ExitCode::SUCCESS),
            None,
        ),
        Ending::Interrupted => {
            let code = match stop.load(Ordering::SeqCst) {
                c if c == EXIT_SIGTERM as usize => EXIT_SIGTERM,
                _ => EXIT_SIGINT,
            };
            let signal = if code == EXIT_SIGTERM {
                "SIGTERM"
            } else {
                "SIGINT"
            };
            // Not an error, but not a success either: said on stderr even
            // with --quiet, once the status is written.
            let note = format!(
                "rodflow: interrupted by {signal} at t = {t} s; {} holds the history so far; \
                 continue with `rodflow run {} --resume {}`",
                file.path().display(),
                args.scenario.display(),
                file.path().display()
            );
            (
                RunStatus::Interrupted,
                format!("interrupted at t = {t} s"),
                Ok(ExitCode::from(code)),
                Some(note),
            )
        }
        Ending::Diagnosis(located) => {
            let sentence = match problem {
                Some(problem) => diagnosis_sentence(located, problem),
                None => located.to_string(),
            };
            (
                RunStatus::Diagnosis(sentence.clone()),
                format!("diagnosis at t = {t} s"),
                Err(Failure::Diagnosis(sentence)),
                None,
            )
        }
    };
    file.set_status(&status).map_err(write_failure)?;
    if !args.quiet {
        let fields = Fields {
            velocity: problem.is_some(),
            orientation: problem.is_none_or(|p| p.physics.orientation),
        };
        println!("{}", summary_line(&how, fin, stats, file.path(), fields));
    }
    if let Some(note) = note {
        eprintln!("{note}");
    }
    result
}

/// The driver's options from the scenario's `transient` section.
pub(crate) fn options(scenario: &Scenario) -> TransientOptions {
    let t = &scenario.transient;
    TransientOptions {
        rtol: t.rtol,
        atol: t.atol,
        regularisation: t.regularisation_per_s,
        t_end: t.t_end_s,
        steady_tolerance: t.steady_tolerance,
        snapshot_times: t.snapshot_times_s.clone().unwrap_or_default(),
        ..TransientOptions::default()
    }
}

/// "steady at t = … s: surface velocity …, bulk theta …, …, wrote OUT.h5".
/// The bulk values are the final state's at the free surface, outside the
/// bed's boundary layer.
fn summary_line(how: &str, fin: &Snapshot, stats: &RunStats, out: &Path, fields: Fields) -> String {
    let mut parts = Vec::new();
    if let Some(surface) = fin.velocity.last().filter(|_| fields.velocity) {
        parts.push(format!("surface velocity {surface:.4e} m/s"));
    }
    if let Some(i) = fin
        .orientation
        .last()
        .filter(|_| fields.orientation)
        .map(invariants)
    {
        parts.push(format!(
            "bulk theta {:.3} deg, bulk a_3 {:.4}",
            i.theta.to_degrees(),
            i.nematic_order
        ));
    }
    format!(
        "{how}: {}, {} steps, {} Jacobian evaluations, {} factorisations, {:.2} s, wrote {}",
        parts.join(", "),
        stats.steps,
        stats.jacobian_evaluations,
        stats.factorisations,
        stats.wall_time.as_secs_f64(),
        out.display()
    )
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

/// The test hook's snapshot count, if set.
fn stop_after_snapshots() -> Result<Option<usize>, Failure> {
    match std::env::var(STOP_AFTER_SNAPSHOTS_VAR) {
        Ok(v) => v.parse().map(Some).map_err(|_| {
            Failure::Input(format!(
                "{STOP_AFTER_SNAPSHOTS_VAR} = {v:?}: must be a number of snapshots"
            ))
        }),
        Err(_) => Ok(None),
    }
}

/// Catch SIGINT and SIGTERM: the returned value becomes the exit code of the
/// signal (130 or 143) when one arrives. signal-hook rather than ctrlc:
/// ctrlc runs one handler for both signals without saying which arrived, and
/// the exit code must tell them apart.
fn install_signal_flags() -> Result<Arc<AtomicUsize>, Failure> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::flag;
    let code = Arc::new(AtomicUsize::new(0));
    let seen = Arc::new(AtomicBool::new(false));
    for (signal, exit) in [(SIGINT, EXIT_SIGINT), (SIGTERM, EXIT_SIGTERM)] {
        // Actions run in the order registered: a signal that finds `seen`
        // already set (the second one) ends the process at once.
        flag::register_conditional_shutdown(signal, i32::from(exit), Arc::clone(&seen))
            .and_then(|_| flag::register_usize(signal, Arc::clone(&code), usize::from(exit)))
            .and_then(|_| flag::register(signal, Arc::clone(&seen)))
            .map_err(|e| Failure::Other(format!("cannot install the signal handlers: {e}")))?;
    }
    Ok(code)
}

/// The observer: appends snapshots and step records to the file, draws the
/// progress bar, and stops the run on a signal or a write error.
struct Recorder<'a> {
    file: &'a mut TransientFile,
    fields: Fields,
    heights: &'a [f64],
    stop: &'a AtomicUsize,
    stop_after: Option<usize>,
    snapshots_seen: usize,
    /// The first write error; the run is stopped and reported as failed.
    error: Option<rodflow_io::OutputError>,
    progress: Progress,
}

impl transient::Observer for Recorder<'_> {
    fn snapshot(&mut self, snapshot: &Snapshot, _info: &StepInfo) -> ControlFlow<()> {
        if self.error.is_some() {
            return ControlFlow::Break(());
        }
        // Only the fields the scene has (the driver fills in the others).
        let (v, p): (&[f64], &[f64]) = if self.fields.velocity {
            (&snapshot.velocity, &snapshot.pressure)
        } else {
            (&[], &[])
        };
        let fields = SnapshotFields {
            time_s: snapshot.time,
            velocity_m_s: v,
            pressure_pa: p,
            orientation: if self.fields.orientation {
                &snapshot.orientation
            } else {
                &[]
            },
        };
        if let Err(e) = self.file.append_snapshot(&fields) {
            self.error = Some(e);
            return ControlFlow::Break(());
        }
        self.snapshots_seen += 1;
        if self.stop_after.is_some_and(|k| self.snapshots_seen >= k) {
            // As a SIGINT would: stop at the next step.
            let _ = self.stop.compare_exchange(
                0,
                usize::from(EXIT_SIGINT),
                Ordering::SeqCst,
                Ordering::SeqCst,
            );
        }
        ControlFlow::Continue(())
    }

    fn step(&mut self, state: &StepState<'_>, info: &StepInfo) -> ControlFlow<()> {
        let record = StepRecord {
            time_s: info.time,
            step_size_s: info.step_size,
            residual: info.residual,
            surface_velocity_m_s: info.surface_velocity,
            orientation: orientation_measures(self.heights, state.orientation),
        };
        if let Err(e) = self.file.push_step(record) {
            self.error = Some(e);
            return ControlFlow::Break(());
        }
        self.progress.update(info);
        if self.stop.load(Ordering::SeqCst) != 0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn wants_steps(&self) -> bool {
        true
    }
}

/// A progress bar of simulated time on a log scale, on stderr only when it
/// is a terminal (indicatif hides a stderr target otherwise) and never with
/// `--quiet`.
struct Progress {
    bar: ProgressBar,
    log_start: f64,
    log_span: f64,
    last_draw: Option<Instant>,
    wall: Instant,
}

impl Progress {
    fn new(quiet: bool, t_start: f64, t_end: f64) -> Progress {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(
                Some(PROGRESS_LENGTH),
                ProgressDrawTarget::stderr_with_hz(10),
            )
        };
        // A fixed template: parsing it cannot fail; fall back to the default.
        if let Ok(style) = ProgressStyle::with_template("[{bar:20}] {msg}") {
            bar.set_style(style.progress_chars("=> "));
        }
        let log_start = t_start.max(PROGRESS_T_MIN).log10();
        Progress {
            bar,
            log_start,
            log_span: (t_end.log10() - log_start).max(f64::EPSILON),
            last_draw: None,
            wall: Instant::now(),
        }
    }

    fn update(&mut self, info: &StepInfo) {
        if self.bar.is_hidden()
            || self
                .last_draw
                .is_some_and(|t| t.elapsed() < PROGRESS_INTERVAL)
        {
            return;
        }
        self.last_draw = Some(Instant::now());
        let fraction = (info.time.max(PROGRESS_T_MIN).log10() - self.log_start) / self.log_span;
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * PROGRESS_LENGTH as f64) as u64);
        self.bar.set_message(format!(
            // Short enough for an 80-column terminal with the bar.
            "t {:.2e} s | {} steps | dt {:.1e} s | res {:.1e} | {:.1} s",
            info.time,
            info.steps,
            info.step_size,
            info.residual,
            self.wall.elapsed().as_secs_f64()
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
