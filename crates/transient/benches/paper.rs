//! Benchmark: the paper case (ᾱ = 0.01, ν̄ = 0.05, 200 cells, rtol = 1e-6)
//! from rest to steady state. Prints the median wall time over the runs and
//! the work counters of one run.
//!
//! `cargo bench -p transient --bench paper [-- runs]`

use model::Incline;
use orientation::{GrainShape, Grid, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};
use std::ops::ControlFlow;
use std::time::Duration;

pub fn paper(cells: usize) -> Incline {
    let d = 1.9e-3;
    let h = 100.0 * d;
    let rheology = ShearRheology {
        friction: Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }),
        anisotropy: Anisotropy {
            phi: 1.0,
            eta: -0.9,
        },
        diameter: d,
        solid_density: 2500.0,
    };
    Incline::new(
        Grid::clustered(h, cells, 0.9).expect("valid grid"),
        30f64.to_radians(),
        9.81,
        0.1,
        0.0,
        GrainShape {
            lambda: 0.8,
            psi: 0.25,
        },
        rheology,
        0.01 * h * h,
        WallCondition::jump_condition(0.05 * h, SymTensor::flat_bed()),
    )
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(11);
    let problem = paper(200);
    let options = transient::TransientOptions {
        rtol: 1e-6,
        ..Default::default()
    };
    let mut times: Vec<Duration> = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let (snapshot, ending, stats) = transient::run(&problem, None, &options, &mut |_, _| {
            ControlFlow::Continue(())
        })
        .expect("run succeeds");
        assert_eq!(ending, transient::Ending::Steady);
        times.push(stats.wall_time);
        last = Some((snapshot.time, stats));
    }
    times.sort();
    let (t_final, stats) = last.expect("at least one run");
    println!(
        "paper case, 200 cells, rtol 1e-6: median {:.2} ms over {runs} runs (min {:.2}, max {:.2}); steady at t = {t_final:.1} s",
        times[runs / 2].as_secs_f64() * 1e3,
        times[0].as_secs_f64() * 1e3,
        times[runs - 1].as_secs_f64() * 1e3,
    );
    println!("{stats:#?}");
}
