//! A recorded run's `/steady`: solved beside the integration, it is the
//! steady solve made after the run.

use rodflow::history::{self, Monitor};
use rodflow::transient::StepInfo;
use rodflow::{solution, solve, Problem, Scenario};
use std::path::Path;

fn paper_case(cells: usize) -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut scenario = Scenario::from_path(&path).expect("shipped scenario");
    scenario.numerics.cells = cells;
    scenario
}

/// After a steady ending the history holds the profiles and the error
/// estimate of `solution::solve` with `solve::estimate`, value for value:
/// the thread that solved them beside the run changes nothing.
#[test]
fn steady_solved_beside_the_run_is_the_solve_after_it() {
    let scenario = paper_case(100);
    let problem = Problem::of(&scenario).expect("problem");
    let run = history::run_in_memory(&scenario, &problem, true, &mut ()).expect("run");
    assert_eq!(run.outcome.ending, rodflow::transient::Ending::Steady);
    let mut solved = solution::solve(problem.layer().expect("layer"), &scenario).expect("solve");
    assert_eq!(solve::estimate(&scenario, &mut solved), None);
    let recorded = run.history.steady().expect("/steady after a steady ending");
    assert!(recorded.error_estimate.is_some());
    // Compared through `Debug`, which prints every number to round trip
    // (and NaN, the steady check's time, as itself).
    assert_eq!(format!("{recorded:?}"), format!("{:?}", solved.profiles));
}

/// Stops the run at its first step.
struct StopAtOnce;

impl Monitor for StopAtOnce {
    fn step(&mut self, _info: &StepInfo) {}
    fn stop_requested(&self) -> bool {
        true
    }
}

/// A run that does not end steady records no `/steady`, though its solve
/// was started beside it; the run returns at once.
#[test]
fn an_interrupted_run_records_no_steady_solution() {
    let scenario = paper_case(100);
    let problem = Problem::of(&scenario).expect("problem");
    let run = history::run_in_memory(&scenario, &problem, true, &mut StopAtOnce).expect("run");
    assert_eq!(run.outcome.ending, rodflow::transient::Ending::Interrupted);
    assert!(run.history.steady().is_none());
}
