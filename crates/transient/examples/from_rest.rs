//! The paper case from rest to steady state, compared with the steady solver.
//!
//! `cargo run --release -p transient --example from_rest -- [abar nubar cells rho eps rtol]`

use model::Incline;
use orientation::{GrainShape, Grid, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};
use std::ops::ControlFlow;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let get = |k: usize, d: f64| args.get(k).copied().unwrap_or(d);
    let (abar, nubar, cells, rho) = (
        get(0, 0.01),
        get(1, 0.05),
        get(2, 200.0) as usize,
        get(3, 0.1),
    );
    let eps = get(4, 1e-6);
    let rtol = get(5, 1e-6);
    let d = 1.9e-3;
    let h = 100.0 * d;
    let grid = Grid::clustered(h, cells, 0.9).unwrap();
    let rheo = ShearRheology {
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
    let p = Incline::new(
        grid,
        30f64.to_radians(),
        9.81,
        rho,
        0.0,
        GrainShape {
            lambda: 0.8,
            psi: 0.25,
        },
        rheo,
        abar * h * h,
        WallCondition::jump_condition(nubar * h, SymTensor::flat_bed()),
    );
    let options = transient::TransientOptions {
        rtol,
        regularisation: eps,
        ..Default::default()
    };
    let mut sink = |s: &transient::Snapshot, i: &transient::StepInfo| {
        println!(
            "t={:.3e} steps={} h={:.2e} res={:.2e} vs={:.5e} A_top_xy={:.5}",
            s.time,
            i.steps,
            i.step_size,
            i.residual,
            i.surface_velocity,
            s.orientation.last().unwrap().0[3]
        );
        ControlFlow::Continue(())
    };
    let (fin, ending, stats) = transient::run(&p, None, &options, &mut sink).unwrap();
    println!("{ending:?} at t = {:.4e}\n{stats:#?}", fin.time);
    let st = steady::solve(&p, &Default::default()).unwrap();
    let dv = fin
        .velocity
        .iter()
        .zip(&st.velocity)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let da = fin
        .orientation
        .iter()
        .zip(&st.orientation)
        .map(|(a, b)| (a.0 - b.0).amax())
        .fold(0.0, f64::max);
    let dp = fin
        .pressure
        .iter()
        .zip(&st.pressure)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let vmax = st.velocity.iter().cloned().fold(0.0, f64::max);
    let pmax = st.pressure.iter().cloned().fold(0.0, f64::max);
    println!(
        "max |dv|/vmax = {:.3e}, max |dA| = {:.3e}, max |dp|/pmax = {:.3e}",
        dv / vmax,
        da,
        dp / pmax
    );
}
