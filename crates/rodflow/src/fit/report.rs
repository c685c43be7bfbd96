//! What a fit writes: `fit.json` (the report), `best.json` (the fitted
//! scenario) and `fit.h5` (the fitted profiles, the data, the residuals).

use super::input::QUANTITIES;
use super::{profile, Fit, Problem};
use crate::Failure;
use rodflow_hdf5::{write_fit, FitRecord};
use std::path::{Path, PathBuf};

impl Fit {
    /// The report as JSON (`fit.json`), with the profile-likelihood `scans`.
    pub fn to_json(&self, problem: &Problem, scans: &[profile::Scan]) -> serde_json::Value {
        let parameters: Vec<serde_json::Value> = self
            .names
            .iter()
            .zip(&self.values)
            .zip(&self.sigmas)
            .zip(&problem.parameters)
            .map(|(((name, v), s), (_, b))| {
                serde_json::json!({
                    "name": name, "value": v, "sigma": finite(*s),
                    "min": b.min, "max": b.max, "initial": b.initial,
                })
            })
            .collect();
        let correlation: Vec<Vec<serde_json::Value>> = self
            .correlation
            .iter()
            .map(|r| r.iter().map(|&c| finite(c)).collect())
            .collect();
        let data: Vec<serde_json::Value> = problem
            .data
            .iter()
            .zip(&self.residuals)
            .map(|(set, res)| {
                serde_json::json!({
                    "file": set.file.display().to_string(),
                    "points": set.points.len(),
                    "model": res.iter().map(|r| r.0).collect::<Vec<_>>(),
                    "weighted_residual": res.iter().map(|r| r.1).collect::<Vec<_>>(),
                })
            })
            .collect();
        serde_json::json!({
            "status": self.status.name(),
            "parameters": parameters,
            "correlation": correlation,
            "chi2": self.chi2,
            "dof": self.dof,
            "reduced_chi2": if self.dof > 0 { finite(self.chi2 / self.dof as f64) } else { serde_json::Value::Null },
            "sigma_scaled_by_reduced_chi2": problem.scale_sigma,
            "iterations": self.iterations,
            "solves": self.solves,
            "no_flow_steps": self.no_flow_steps,
            "wall_time_s": self.wall_time_s,
            "data": data,
            "profile_likelihood": scans.iter().map(|scan| serde_json::json!({
                "parameter": scan.parameter,
                "values": scan.values,
                "chi2": scan.chi2.iter().map(|&c| finite(c)).collect::<Vec<_>>(),
                "interval_68": scan.interval.iter().map(|&c| finite(c)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        })
    }
}

/// The files [`write`] makes in `dir`: `fit.json` (the report),
/// `best.json` (the fitted scenario, ready for `rodflow run`) and `fit.h5`
/// (the fitted profiles, the data and the residuals).
pub fn output_files(dir: &Path) -> [PathBuf; 3] {
    [
        dir.join("fit.json"),
        dir.join("best.json"),
        dir.join("fit.h5"),
    ]
}

/// An error if one of the [`output_files`] of `dir` exists and not `force`.
pub fn refuse_existing(dir: &Path, force: bool) -> Result<(), Failure> {
    match output_files(dir).iter().find(|f| f.exists()) {
        Some(existing) if !force => Err(Failure::Other(format!(
            "output file {} exists; use --force to overwrite it",
            existing.display()
        ))),
        _ => Ok(()),
    }
}

/// Write the report and the fitted scenario into `dir` (created if
/// missing); existing files are an error unless `force`.
pub fn write(
    dir: &Path,
    problem: &Problem,
    fit: &Fit,
    scans: &[profile::Scan],
    force: bool,
) -> Result<[PathBuf; 3], Failure> {
    refuse_existing(dir, force)?;
    let files = output_files(dir);
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Other(format!("cannot create {}: {e}", dir.display())))?;
    let report = serde_json::to_string_pretty(&fit.to_json(problem, scans))
        .expect("a JSON value serialises");
    let records: Vec<FitRecord> = problem
        .data
        .iter()
        .enumerate()
        .map(|(k, set)| FitRecord {
            file: set.file.display().to_string(),
            profiles: fit.profiles[k].clone(),
            y_m: fit.heights[k].clone(),
            quantity: set
                .points
                .iter()
                .map(|p| QUANTITIES[p.quantity].to_owned())
                .collect(),
            value: set.points.iter().map(|p| p.value).collect(),
            sigma: set.points.iter().map(|p| p.sigma).collect(),
            model: fit.residuals[k].iter().map(|r| r.0).collect(),
        })
        .collect();
    write_fit(
        &files[2],
        &fit.best.to_json(),
        fit.status.name(),
        &report,
        &records,
        true,
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    for (file, text) in files.iter().zip([report, fit.best.to_json()]) {
        std::fs::write(file, text + "\n")
            .map_err(|e| Failure::Other(format!("cannot write {}: {e}", file.display())))?;
    }
    Ok(files)
}

/// A number as JSON, `null` where it is not finite.
fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// A calibration as `rodflow fit` runs it: the problem, the fit and the
/// profile-likelihood scans.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The fit file's problem.
    pub problem: Problem,
    /// The fit.
    pub fit: Fit,
    /// The profile-likelihood scan of each parameter.
    pub scans: Vec<profile::Scan>,
}

/// `rodflow fit` for every front end: read the fit file at `path`, refuse
/// existing output files in `output` before the fit (unless `force`), fit,
/// scan each parameter, and write the three files into `output` if given.
pub fn calibrate(path: &Path, output: Option<&Path>, force: bool) -> Result<Calibration, Failure> {
    let problem = Problem::read(path)?;
    if let Some(dir) = output {
        refuse_existing(dir, force)?;
    }
    let fit = super::fit(&problem)?;
    let scans = profile::scans(&problem, &fit)?;
    if let Some(dir) = output {
        write(dir, &problem, &fit, &scans, force)?;
    }
    Ok(Calibration {
        problem,
        fit,
        scans,
    })
}
