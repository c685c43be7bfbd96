//! The orientation law alone: a homogeneous simple shear to its equilibrium.
//!
//! Shows a scenario built from JSON text in code
//! ([`rodflow::Scenario::from_json_str`], the same schema as the files, see
//! docs/scenes.md), its homogeneous scene (velocity gradient, grain shape,
//! initial orientation), and
//! [`rodflow::transient::homogeneous::run_homogeneous`], which integrates
//! `dA/dt = P(A, L)` from isotropy until `A` stops changing. It prints the
//! equilibrium's angle θ to the flow direction and its nematic order a_3:
//! the bulk orientation of an incline with `α = 0`.
//!
//! ```sh
//! cargo run --release -p rodflow --example homogeneous
//! ```

use rodflow::orientation::{invariants, HomogeneousFlow};
use rodflow::transient::homogeneous::run_homogeneous;
use rodflow::transient::{Ending, Snapshot, StepInfo};
use std::ops::ControlFlow;

/// Simple shear `L = γ̇ i⊗j` at 1/s, the paper's grain shape.
const SCENE: &str = r#"{
    "geometry": { "kind": "homogeneous", "flow": "simple_shear", "rate_per_s": 1.0 },
    "grains": { "lambda": 0.8, "psi": 0.25 },
    "transient": { "rtol": 1e-8, "atol": 1e-11, "t_end_s": 200 }
}"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = rodflow::Scenario::from_json_str(SCENE)?;
    let scene = scenario.homogeneous()?;
    let flow = HomogeneousFlow::new(scene.velocity_gradient, scene.shape)?;
    let options = rodflow::settings::transient_options(&scenario);
    let mut quiet = |_: &Snapshot, _: &StepInfo| ControlFlow::Continue(());
    let start = Some((0.0, scene.initial_orientation));
    let (fin, ending, stats) = run_homogeneous(&flow, start, &options, &mut quiet)?;
    if ending != Ending::Steady {
        return Err(format!("no equilibrium by t = {} s: {ending:?}", options.t_end).into());
    }

    let equilibrium = invariants(&fin.orientation[0]);
    println!(
        "equilibrium reached at t = {:.2} s ({} steps)",
        fin.time, stats.steps
    );
    println!("  θ    {:.4} degree", equilibrium.theta.to_degrees());
    println!("  a_3  {:.6}", equilibrium.nematic_order);
    Ok(())
}
