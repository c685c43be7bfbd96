//! `rodflow-study scaling`: the medians of the criterion benchmarks of
//! `benches/solvers.rs` and the exponent of time against cells.

use crate::study::loglog_slope;
use std::fmt::Write as _;
use std::path::Path;

/// The benchmark groups of `benches/solvers.rs`, with what each measures.
pub const GROUPS: [(&str, &str); 4] = [
    ("study_steady_solve", "steady solve"),
    ("study_transient_rhs", "transient right side"),
    ("study_transient_jacobian", "Jacobian assembly"),
    ("study_transient_run", "transient run, rest to steady"),
];

/// Median (s) of one benchmark, from criterion's `new/estimates.json`.
pub fn median(criterion_dir: &Path, group: &str, cells: usize) -> Option<f64> {
    let path = criterion_dir
        .join(group)
        .join(cells.to_string())
        .join("new/estimates.json");
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64().map(|ns| ns * 1e-9)
}

/// A Markdown table of the medians at `cells`, the per-cell cost relative to
/// the smallest grid, and the fitted exponent, per group.
pub fn table(criterion_dir: &Path, cells: &[usize]) -> String {
    let mut s = String::from("| benchmark |");
    for n in cells {
        let _ = write!(s, " {n} cells |");
    }
    let _ = writeln!(
        s,
        " time per cell vs {} cells | exponent |\n|---|{}---|---|",
        cells[0],
        "---|".repeat(cells.len())
    );
    for (group, what) in GROUPS {
        let m: Vec<Option<f64>> = cells
            .iter()
            .map(|&n| median(criterion_dir, group, n))
            .collect();
        let _ = write!(s, "| {what} |");
        for t in &m {
            let _ = match t {
                Some(t) => write!(s, " {} |", duration(*t)),
                None => write!(s, " – |"),
            };
        }
        let per_cell: Vec<String> = cells
            .iter()
            .zip(&m)
            .filter_map(|(&n, t)| {
                let (t0, t) = (m[0]?, (*t)?);
                Some(format!("{:.2}", (t / n as f64) / (t0 / cells[0] as f64)))
            })
            .collect();
        let pts: Vec<(f64, f64)> = cells
            .iter()
            .zip(&m)
            .filter_map(|(&n, t)| t.map(|t| (n as f64, t)))
            .collect();
        let _ = writeln!(s, " {} | {:.2} |", per_cell.join(", "), loglog_slope(&pts));
    }
    s
}

fn duration(seconds: f64) -> String {
    if seconds < 1e-3 {
        format!("{:.1} µs", seconds * 1e6)
    } else if seconds < 1.0 {
        format!("{:.2} ms", seconds * 1e3)
    } else {
        format!("{seconds:.2} s")
    }
}
