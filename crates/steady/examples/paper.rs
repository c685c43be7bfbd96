use model::Incline;
use orientation::{invariants, GrainShape, Grid, SymTensor, WallCondition};
use rheology::{Anisotropy, Friction, PowerLaw, ShearRheology};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (abar, nubar, cells, rho) = (args[0], args[1], args[2] as usize, args[3]);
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
    let t = std::time::Instant::now();
    let s = steady::solve(&p, &Default::default());
    let el = t.elapsed();
    match s {
        Ok(s) => {
            println!(
                "iters {} update {:.2e} time {:?}",
                s.iterations, s.last_update, el
            );
            for (i, y) in p
                .grid()
                .nodes()
                .iter()
                .enumerate()
                .step_by((cells / 20).max(1))
            {
                let inv = invariants(&s.orientation[i]);
                println!(
                    "{:.4} v={:.5e} p={:.4e} th={:.3} a3={:.4} z={:.4} tr-1={:.1e} A={:?}",
                    y / h,
                    s.velocity[i],
                    s.pressure[i],
                    inv.theta.to_degrees(),
                    inv.nematic_order,
                    inv.ordering,
                    s.orientation[i].trace() - 1.0,
                    s.orientation[i].0.as_slice()
                );
            }
        }
        Err(e) => println!("error: {e}"),
    }
}
