//! Fuzz target: scenario parsing, validation and the steady solve.
//!
//! Properties: no input panics; a scenario that validates also builds its
//! problem; the steady solve (on a small grid) either fails with an error or
//! returns finite fields with unit trace.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rodflow_scenario::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(mut scenario) = Scenario::from_json_str(text) else { return };
    // Keep each run fast: the grid size does not change what is validated.
    scenario.numerics.cells = scenario.numerics.cells.min(24);
    let problem = rodflow::problem::layer(&scenario).expect("a validated scenario builds its problem");
    if let Ok(solution) = steady::solve(&problem, &steady::NewtonOptions::default()) {
        assert!(solution.velocity.iter().chain(&solution.pressure).all(|x| x.is_finite()));
        for a in &solution.orientation {
            assert!(a.0.iter().all(|x| x.is_finite()));
            assert!((a.trace() - 1.0).abs() < 1e-9, "trace {}", a.trace());
        }
    }
});
