//! Steps per decade of time for the paper case (diagnostics).
use std::ops::ControlFlow;
#[path = "../benches/paper.rs"]
#[allow(dead_code)]
mod bench;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let p = bench::paper(200);
    let options = transient::TransientOptions {
        rtol: args.first().copied().unwrap_or(1e-6),
        atol: args.get(1).copied().unwrap_or(1e-9),
        regularisation: args.get(2).copied().unwrap_or(1e-6),
        snapshot_times: (0..=30)
            .map(|k| 1e-12 * 10f64.powi(k / 2) * if k % 2 == 1 { 3.0 } else { 1.0 })
            .filter(|&t| t < 1e5)
            .collect(),
        ..Default::default()
    };
    let mut sink = |s: &transient::Snapshot, i: &transient::StepInfo| {
        println!(
            "t={:.1e} steps={} h={:.2e} res={:.2e}",
            s.time, i.steps, i.step_size, i.residual
        );
        ControlFlow::Continue(())
    };
    let (_f, e, stats) = transient::run(&p, None, &options, &mut sink).unwrap();
    println!("{e:?} {stats:?}");
}
