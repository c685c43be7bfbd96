//! The HDF5 file of a calibration, `fit.h5` (docs/calibration.md): the
//! fitted profiles of each data set, its points, the model there and the
//! residuals.

use crate::attributes::*;
use crate::in_use::read_back;
use crate::publish::write_atomically;
use crate::steady::SteadyProfiles;
use crate::OutputError;
use std::path::Path;

/// One data set of a fit, as written to `fit.h5`: the fitted steady
/// profiles and the data points with the model and the residuals there.
#[derive(Clone, Debug, PartialEq)]
pub struct FitRecord {
    /// The data file.
    pub file: String,
    /// The fitted profiles of the data set's scenario.
    pub profiles: SteadyProfiles,
    /// The points' heights (m).
    pub y_m: Vec<f64>,
    /// The points' quantities (names of the `/steady` datasets, or `A_xy` …).
    pub quantity: Vec<String>,
    /// The measured values.
    pub value: Vec<f64>,
    /// Their standard uncertainties.
    pub sigma: Vec<f64>,
    /// The fitted model at the points.
    pub model: Vec<f64>,
}

/// Write `fit.h5` (docs/calibration.md): root attributes `scenario` (the
/// fitted scenario), `status` and `report` (the `fit.json` text); one group
/// `/data_<k>` per data set with its fitted `/steady` profiles and the
/// datasets `y`, `quantity`, `value`, `sigma`, `model` and
/// `weighted_residual` of its points. Written atomically, like a steady
/// file.
pub fn write_fit(
    path: &Path,
    scenario_json: &str,
    status: &str,
    report_json: &str,
    records: &[FitRecord],
    force: bool,
) -> Result<(), OutputError> {
    for r in records {
        r.profiles.check()?;
    }
    write_atomically(path, force, |file| {
        root_attributes(file, scenario_json, status)?;
        string_attr(file, "report", report_json)?;
        for (k, r) in records.iter().enumerate() {
            let group = file.create_group(&format!("data_{k}"))?;
            string_attr(&group, "file", &r.file)?;
            r.profiles.write_group(&group)?;
            let n = [r.y_m.len()];
            let point = |name, units, long_name| Quantity {
                name,
                units,
                long_name,
                coordinates: "y",
            };
            dataset_with_units(
                &group,
                &point("y", "m", "height of the data point"),
                &r.y_m,
                &n,
            )?;
            let names: Vec<hdf5::types::VarLenUnicode> = r
                .quantity
                .iter()
                .map(|q| q.parse().expect("quantity names are plain ASCII"))
                .collect();
            group
                .new_dataset_builder()
                .with_data(&names)
                .create("quantity")?;
            dataset_with_units(
                &group,
                &point(
                    "value",
                    "various",
                    "measured value, in the units of its quantity",
                ),
                &r.value,
                &n,
            )?;
            dataset_with_units(
                &group,
                &point("sigma", "various", "standard uncertainty of the value"),
                &r.sigma,
                &n,
            )?;
            dataset_with_units(
                &group,
                &point("model", "various", "fitted model at the point"),
                &r.model,
                &n,
            )?;
            let residual: Vec<f64> = r
                .model
                .iter()
                .zip(&r.value)
                .zip(&r.sigma)
                .map(|((m, v), s)| (m - v) / s)
                .collect();
            dataset_with_units(
                &group,
                &point("weighted_residual", "1", "(model - value)/sigma"),
                &residual,
                &n,
            )?;
        }
        Ok(())
    })?;
    match records.first() {
        Some(r) => read_back(path, status, "data_0", "y", r.y_m.len()),
        None => Ok(()),
    }
}
