//! `rodflow run`: integrate a scenario in time (the library's
//! [`rodflow::history::run`]) with a progress bar, and turn how it ended into
//! the exit code.
//!
//! SIGINT and SIGTERM stop the run cleanly: the monitor asks the run to stop
//! at the next step, the file gets `status = interrupted`, and the exit code
//! is 130 (SIGINT) or 143 (SIGTERM), as for a shell's child killed by the
//! signal. A second signal ends the process at once; the file is still valid
//! up to its last flush.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rodflow::accuracy::with_error;
use rodflow::hdf5::Fields;
use rodflow::history::{Monitor, RunOutcome, RunRequest};
use rodflow::orientation::invariants;
use rodflow::transient::{Ending, StepInfo};
use rodflow::{load, significant, Failure, Problem};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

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
    /// Estimate the discretisation error of the steady end state.
    pub error_estimate: bool,
    /// Wall time between two writes of the history (s) [default: the
    /// library's].
    pub write_interval_s: Option<f64>,
}

/// Run `rodflow run`: the exit code of a run that ended (0, or 130/143
/// after a signal, which is reported on stderr), else the failure.
pub fn run(args: Args) -> Result<ExitCode, Failure> {
    let scenario = load(&args.scenario)?;
    let problem = Problem::of(&scenario).map_err(|e| Failure::scenario(&args.scenario, e))?;
    let request = RunRequest {
        output: args.output.clone(),
        force: args.force,
        resume: args.resume.clone(),
        stop_after_snapshots: stop_after_snapshots()?,
        error_estimate: args.error_estimate,
        write_interval: args.write_interval_s.map(write_interval).transpose()?,
    };
    let signal = install_signal_flags()?;
    let mut monitor = Cli {
        quiet: args.quiet,
        progress: None,
        signal: &signal,
    };
    let outcome =
        rodflow::history::run(&scenario, &problem, &args.scenario, &request, &mut monitor);
    if let Some(progress) = &monitor.progress {
        progress.finish();
    }
    let outcome = outcome?;
    for warning in &outcome.warnings {
        eprintln!("rodflow: warning: {warning}");
    }
    let free_surface = problem
        .layer()
        .is_none_or(|l| l.top_boundary() == rodflow::model::TopBoundary::FreeSurface);
    report(&args, &outcome, &signal, free_surface)
}

/// Print the summary line and what the ending means; the exit code.
fn report(
    args: &Args,
    outcome: &RunOutcome,
    signal: &AtomicUsize,
    free_surface: bool,
) -> Result<ExitCode, Failure> {
    let t = significant(outcome.fin.time);
    let path = &outcome.path;
    let (how, result, note) = match &outcome.ending {
        Ending::Steady => (format!("steady at t = {t} s"), Ok(ExitCode::SUCCESS), None),
        Ending::TEnd => (
            format!("reached t_end = {t} s"),
            Ok(ExitCode::SUCCESS),
            None,
        ),
        Ending::Interrupted => {
            let code = match signal.load(Ordering::SeqCst) {
                c if c == EXIT_SIGTERM as usize => EXIT_SIGTERM,
                _ => EXIT_SIGINT,
            };
            let name = if code == EXIT_SIGTERM {
                "SIGTERM"
            } else {
                "SIGINT"
            };
            // Not an error, but not a success either: said on stderr even
            // with --quiet, once the status is written.
            let note = format!(
                "rodflow: interrupted by {name} at t = {t} s; {} holds the history so far; \
                 continue with `rodflow run {} --resume {}`",
                path.display(),
                args.scenario.display(),
                path.display()
            );
            (
                format!("interrupted at t = {t} s"),
                Ok(ExitCode::from(code)),
                Some(note),
            )
        }
        Ending::Diagnosis(located) => (
            format!("diagnosis at t = {t} s"),
            Err(Failure::Diagnosis(
                outcome
                    .diagnosis
                    .clone()
                    .unwrap_or_else(|| rodflow::Diagnosis::located(located, None)),
            )),
            None,
        ),
    };
    if !args.quiet {
        println!(
            "{}",
            summary_line(&how, outcome, outcome.fields, free_surface)
        );
    }
    if let Some(note) = note {
        eprintln!("{note}");
    }
    result
}

/// "steady at t = … s: surface velocity …, bulk theta …, …, wrote OUT.h5".
/// The bulk values are the final state's at the free surface, outside the
/// bed's boundary layer. A layer between two walls (a Couette, annular cell
/// or a chute) has its top node inside a wall's boundary layer: it reports
/// the values at mid-gap instead, labelled so.
fn summary_line(how: &str, outcome: &RunOutcome, fields: Fields, free_surface: bool) -> String {
    let (fin, stats, out) = (&outcome.fin, &outcome.stats, &outcome.path);
    let mut parts = Vec::new();
    let estimate = outcome.error_estimate.as_ref();
    let (node, place) = if free_surface {
        (fin.velocity.len().max(1) - 1, "bulk")
    } else {
        (fin.velocity.len() / 2, "mid-gap")
    };
    if let Some(&v) = fin.velocity.get(node).filter(|_| fields.velocity) {
        if free_surface {
            let error = estimate.and_then(|e| e.top_velocity_error());
            parts.push(format!("surface velocity {}", with_error(v, "m/s", error)));
        } else {
            parts.push(format!("mid-gap velocity {v:.4e} m/s"));
        }
    }
    if let Some(i) = fin
        .orientation
        .get(node.min(fin.orientation.len().max(1) - 1))
        .filter(|_| fields.orientation)
        .map(invariants)
    {
        parts.push(format!(
            "{place} theta {:.3} deg, {place} a_3 {:.4}",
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

/// The longest `--write-interval` (s): about 30 years.
const WRITE_INTERVAL_MAX_S: f64 = 1e9;

/// `--write-interval SECONDS` as a duration: a wall time from 0 to
/// [`WRITE_INTERVAL_MAX_S`].
fn write_interval(seconds: f64) -> Result<Duration, Failure> {
    if !(0.0..=WRITE_INTERVAL_MAX_S).contains(&seconds) {
        return Err(Failure::Input(format!(
            "--write-interval = {seconds}: must be a wall time in seconds, from 0 to \
             {WRITE_INTERVAL_MAX_S:e}"
        )));
    }
    Ok(Duration::from_secs_f64(seconds))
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

/// The command line's monitor: draws the progress bar and stops the run on
/// a signal.
struct Cli<'a> {
    quiet: bool,
    progress: Option<Progress>,
    signal: &'a AtomicUsize,
}

impl Monitor for Cli<'_> {
    fn start(&mut self, t_start: f64, t_end: f64) {
        self.progress = Some(Progress::new(self.quiet, t_start, t_end));
    }

    fn step(&mut self, info: &StepInfo) {
        if let Some(progress) = &mut self.progress {
            progress.update(info);
        }
    }

    fn stop_requested(&self) -> bool {
        self.signal.load(Ordering::SeqCst) != 0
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
