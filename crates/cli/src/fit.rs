//! `rodflow fit`: calibrate scenario parameters against measured profiles
//! ([`rodflow::fit`]), print the table and write `fit.json`, `best.json` and
//! `fit.h5`.

use rodflow::fit::profile::Scan;
use rodflow::fit::{calibrate, Fit};
use rodflow::Failure;
use std::path::{Path, PathBuf};

/// Run `rodflow fit` on the fit file `path`.
pub fn run(path: &Path, output: Option<PathBuf>, force: bool, quiet: bool) -> Result<(), Failure> {
    let dir = output.unwrap_or_else(|| {
        PathBuf::from(
            path.file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "fit".into()),
        )
    });
    let done = calibrate(path, Some(&dir), force)?;
    if !quiet {
        print!("{}", table(&done.fit, &done.scans, &dir));
    }
    Ok(())
}

/// The printed report.
fn table(f: &Fit, scans: &[Scan], dir: &Path) -> String {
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
        "  {:width$}  {:>14}  {:>12}  {:>27}\n",
        "parameter", "value", "sigma", "profile-likelihood 68 %"
    ));
    for ((name, v), s) in f.names.iter().zip(&f.values).zip(&f.sigmas) {
        let interval = scans
            .iter()
            .find(|scan| &scan.parameter == name)
            .map_or(String::from("-"), |scan| {
                format!("[{:.4e}, {:.4e}]", scan.interval[0], scan.interval[1])
            });
        out.push_str(&format!(
            "  {name:width$}  {v:>14.6e}  {s:>12.3e}  {interval:>27}\n"
        ));
    }
    if f.names.len() > 1 {
        out.push_str("  correlation:\n");
        for row in &f.correlation {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:>7.3}")).collect();
            out.push_str(&format!("    {}\n", cells.join(" ")));
        }
    }
    out.push_str(&format!(
        "wrote {}, {} and {}\n",
        dir.join("fit.json").display(),
        dir.join("best.json").display(),
        dir.join("fit.h5").display()
    ));
    out
}
