//! Steady solve of `scenarios/paper/alpha-0.01_nu-0.05.json` (docs/model.md Sec. 8)
//! at 400 cells, single thread. Baselines in the same process: the same
//! scenario at 100 cells (the scaling with cells), and with `α = 0` on the
//! same grid (the homogeneous model: what the coupling through orientational
//! diffusion costs). Beside them, on the 400-cell paper case: the
//! sensitivities to one parameter and to two (`rodflow::sensitivity`),
//! which start from the converged solution.

use criterion::{criterion_group, criterion_main, Criterion};
use rodflow::Scenario;
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let base = Scenario::from_path(&path).expect("shipped scenario");
    let variant = |cells: usize, alpha_bar: f64| {
        let mut s = base.clone();
        s.numerics.cells = cells;
        s.orientation.as_mut().unwrap().alpha_bar = Some(alpha_bar);
        rodflow::problem::layer(&s).expect("valid")
    };
    let mut group = c.benchmark_group("steady_solve");
    for (label, problem) in [
        ("paper_alpha-0.01_nu-0.05/400", variant(400, 0.01)),
        ("paper_alpha-0.01_nu-0.05/100", variant(100, 0.01)),
        ("homogeneous_alpha-0/400", variant(400, 0.0)),
    ] {
        let options = steady::NewtonOptions {
            tolerance: base.numerics.newton_tolerance,
            max_iterations: base.numerics.max_newton_iterations,
        };
        group.bench_function(label, |b| {
            b.iter(|| steady::solve(black_box(&problem), &options).expect("flows"))
        });
    }
    let mut s = base.clone();
    s.numerics.cells = 400;
    let layer = rodflow::problem::layer(&s).expect("valid");
    let options = rodflow::settings::newton_options(&s);
    let solution = steady::solve(&layer, &options).expect("flows");
    for (label, parameters) in [
        (
            "sensitivity_alpha_bar/400",
            vec!["orientation.alpha_bar".to_owned()],
        ),
        (
            "sensitivity_alpha_bar_nu_bar/400",
            vec![
                "orientation.alpha_bar".to_owned(),
                "orientation.nu_bar_s".to_owned(),
            ],
        ),
    ] {
        group.bench_function(label, |b| {
            b.iter(|| {
                rodflow::sensitivity::sensitivities(
                    black_box(&s),
                    &solution.orientation,
                    0.0,
                    &parameters,
                )
                .expect("sensitivities")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
