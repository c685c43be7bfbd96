//! Solve the paper's incline case for its steady flow and print the summary.
//!
//! Shows the library's steady path: [`rodflow::load`] reads and validates a
//! scenario file, [`rodflow::problem::layer`] builds the layer on the grid of
//! its `numerics` section (400 cells), and [`rodflow::solution::solve`] runs
//! Newton on the orientation problem and derives the summary numbers. Nothing
//! is written; [`rodflow::solution::write`] would write the HDF5 file.
//!
//! Run it from anywhere in the workspace:
//!
//! ```sh
//! cargo run --release -p rodflow --example steady
//! ```

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The shipped scenarios sit at the workspace root, two levels above this crate.
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let scenario = rodflow::load(&path)?;
    let layer = rodflow::problem::layer(&scenario)?;
    let solved = rodflow::solution::solve(&layer, &scenario)?;

    let s = &solved.summary;
    println!("{}", scenario.name.as_deref().unwrap_or("scenario"));
    println!("  layer height          {:.4} m", layer.height());
    println!("  cells                 {}", layer.grid().cells());
    println!("  surface velocity      {:.6} m/s", s.surface_velocity_m_s);
    println!("  bulk θ                {:.4} degree", s.bulk_theta_deg);
    println!("  bulk a_3              {:.6}", s.bulk_a3);
    println!(
        "  boundary layer        {:.4} m",
        s.boundary_layer_thickness_m
    );
    println!(
        "  Newton                {} iterations, {:.2} ms",
        s.newton_iterations, s.solve_ms
    );
    Ok(())
}
