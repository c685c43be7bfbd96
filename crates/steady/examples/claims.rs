//! Print the measures behind MODEL.md Sec. 8's claims for the nine cases.
#[path = "../tests/common/mod.rs"]
mod common;
use common::{Case, H};
use orientation::invariants;

fn main() {
    for rho in [0.1, 1500.0] {
        println!("rho = {rho}");
        for ab in [0.001, 0.005, 0.01] {
            for nb in [0.0, 0.02, 0.05] {
                let case = Case {
                    bulk_density: rho,
                    ..Case::paper(ab, nb, 400)
                };
                let p = case.build();
                let s = steady::solve(&p, &Default::default()).unwrap();
                let y = p.grid().nodes();
                let inv: Vec<_> = s.orientation.iter().map(invariants).collect();
                let n = y.len() - 1;
                let bulk = inv[n];
                let layer = y
                    .iter()
                    .zip(&inv)
                    .filter(|(_, i)| {
                        (i.nematic_order - bulk.nematic_order).abs() > 0.01 * bulk.nematic_order
                    })
                    .map(|(y, _)| *y)
                    .fold(0.0, f64::max)
                    / H;
                let (imax, thmax) = inv
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| !i.theta.is_nan())
                    .map(|(k, i)| (k, i.theta.to_degrees()))
                    .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
                let zmin = inv
                    .iter()
                    .enumerate()
                    .map(|(k, i)| (k, i.ordering))
                    .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
                let a3min = inv
                    .iter()
                    .enumerate()
                    .map(|(k, i)| (k, i.nematic_order))
                    .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
                let bed_dev = (s.orientation[0].0 - orientation::SymTensor::flat_bed().0).amax();
                let p0 = s.pressure[0];
                let pdev = y
                    .iter()
                    .zip(&s.pressure)
                    .map(|(&yy, &pp)| (pp - p0 * (1.0 - yy / H)).abs())
                    .fold(0.0, f64::max)
                    / p0;
                let mono_a3 = inv
                    .windows(2)
                    .all(|w| w[1].nematic_order >= w[0].nematic_order - 1e-12);
                println!("ab {ab:5} nb {nb:4}: layer {layer:.3} thmax {thmax:.3} at {:.3} bulk th {:.3} | a3 bed {:.4} min@{} bulk {:.4} mono {mono_a3} | zeta min {:.4} at {:.3} bed {:.4} bulk {:.4} | bed-As {bed_dev:.2e} | vs {:.5e} | pdev {pdev:.4e} | minEig {:.2e} D0 {:.3e}",
                    y[imax] / H, bulk.theta.to_degrees(), inv[0].nematic_order, a3min.0, bulk.nematic_order, zmin.1, y[zmin.0] / H, inv[0].ordering, bulk.ordering, s.velocity[n], inv.iter().map(|i| i.eigenvalues[0]).fold(1.0, f64::min), s.shear_rate[0] / 2f64.sqrt());
            }
        }
    }
}
