//! Steady solve of the paper case `alpha-0.01_nu-0.05` (MODEL.md Sec. 8),
//! single thread. Baselines in the same process: the same case on a quarter
//! of the grid (scaling with cells), and the homogeneous problem (α = 0) on
//! the same grid (what the coupling through diffusion costs).

#[path = "../tests/common/mod.rs"]
mod common;

use common::Case;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("steady_solve");
    for (label, case) in [
        ("paper_alpha-0.01_nu-0.05/400", Case::paper(0.01, 0.05, 400)),
        ("paper_alpha-0.01_nu-0.05/100", Case::paper(0.01, 0.05, 100)),
        ("homogeneous_alpha-0/400", Case::paper(0.0, 0.05, 400)),
    ] {
        let problem = case.build();
        let options = steady::NewtonOptions::default();
        group.bench_function(label, |b| {
            b.iter(|| steady::solve(black_box(&problem), &options).expect("flows"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
