//! Integrate the paper's incline case from rest and watch it with an observer.
//!
//! Shows [`rodflow::transient::run`] driven directly, without a file: the
//! scenario is put on 100 cells and given one snapshot per decade of time,
//! and a closure `FnMut(&Snapshot, &StepInfo) -> ControlFlow<()>` (every such
//! closure is a [`rodflow::transient::Observer`]) prints the time and the
//! surface velocity at every snapshot. The final state always arrives as
//! the last snapshot. Returning `ControlFlow::Break(())` would stop the run.
//! To record the history in an HDF5 file, use [`rodflow::history::run`].
//!
//! ```sh
//! cargo run --release -p rodflow --example transient_observer
//! ```

use rodflow::transient::{Snapshot, StepInfo};
use std::ops::ControlFlow;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut scenario = rodflow::load(&path)?;
    scenario.numerics.cells = 100;
    scenario.transient.snapshot_times_s = Some((-3..=3).map(|k| 10f64.powi(k)).collect());
    scenario.validate()?;

    let layer = rodflow::problem::layer(&scenario)?;
    let options = rodflow::settings::transient_options(&scenario);
    let mut print = |snapshot: &Snapshot, info: &StepInfo| {
        let surface = snapshot.velocity.last().copied().unwrap_or(f64::NAN);
        println!(
            "t = {:10.4e} s   surface velocity {:.6e} m/s   ({} steps)",
            snapshot.time, surface, info.steps
        );
        ControlFlow::Continue(())
    };
    let (fin, ending, stats) = rodflow::transient::run(&layer, None, &options, &mut print)?;
    println!(
        "ended {ending:?} at t = {:.1} s after {} steps ({} unknowns, {:.1} ms)",
        fin.time,
        stats.steps,
        stats.unknowns,
        stats.wall_time.as_secs_f64() * 1e3
    );
    Ok(())
}
