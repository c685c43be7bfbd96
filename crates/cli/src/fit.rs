//! `rodflow fit`: calibrate scenario parameters against measured profiles
//! ([`rodflow::fit`]), print the table and write `fit.json` and `best.json`.

use rodflow::fit::{fit, refuse_existing, write, Fit, Problem};
use rodflow::Failure;
use std::path::{Path, PathBuf};

/// Run `rodflow fit` on the fit file `path`.
pub fn run(path: &Path, output: Option<PathBuf>, force: bool, quiet: bool) -> Result<(), Failure> {
    let problem = Problem::read(path)?;
    let dir = output.unwrap_or_else(|| {
        PathBuf::from(
            path.file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "fit".into()),
        )
    });
    // Fail before the fit, not after it.
    refuse_existing(&dir, force)?;
    let result = fit(&problem)?;
    write(&dir, &problem, &result, force)?;
    if !quiet {
        print!("{}", table(&result, &dir));
    }
    Ok(())
}

/// The printed report.
fn table(f: &Fit, dir: &Path) -> String {
    let mut out = format!(
        "fit: {}, chi2 {:.4e} for {} degrees of freedom, {} iterations, {} solves, {:.3} s\n",
        f.status.name(),
        f.chi2,
        f.dof,
        f.iterations,
        f.solves,
        f.wall_time_s
    );
    let width = f.names.iter().map(|n| n.len()).max().unwrap_or(9).max(9);
    out.push_str(&format!(
        "  {:width$}  {:>14}  {:>12}\n",
        "parameter", "value", "sigma"
    ));
    for ((name, v), s) in f.names.iter().zip(&f.values).zip(&f.sigmas) {
        out.push_str(&format!("  {name:width$}  {v:>14.6e}  {s:>12.3e}\n"));
    }
    if f.names.len() > 1 {
        out.push_str("  correlation:\n");
        for row in &f.correlation {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:>7.3}")).collect();
            out.push_str(&format!("    {}\n", cells.join(" ")));
        }
    }
    out.push_str(&format!(
        "wrote {} and {}\n",
        dir.join("fit.json").display(),
        dir.join("best.json").display()
    ));
    out
}
