//! The inputs of a fit: the fit file (JSON) and its data files (CSV), read
//! and checked with errors that name the field or the line.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A fitted parameter's start and bounds.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// The starting value.
    pub initial: f64,
    /// The smallest value allowed.
    pub min: f64,
    /// The largest value allowed.
    pub max: f64,
}

/// One data set: a CSV file and the scenario overrides it was measured at.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DataSpec {
    /// The CSV file, relative to the fit file.
    pub file: PathBuf,
    /// Scenario fields of this data set, by dotted path.
    #[serde(default)]
    pub overrides: BTreeMap<String, f64>,
}

/// A fit file (docs/calibration.md).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FitFile {
    /// The base scenario, relative to the fit file.
    pub scenario: PathBuf,
    /// The fitted parameters by dotted path, in alphabetical order.
    pub parameters: BTreeMap<String, Bounds>,
    /// The data sets.
    pub data: Vec<DataSpec>,
    /// Scale the parameters' σ by the reduced χ² (when the data's σ are
    /// known only up to a factor); default false.
    #[serde(default)]
    pub scale_sigma_by_reduced_chi2: bool,
}

/// The quantities a data file may hold, in the units of the HDF5 output.
pub const QUANTITIES: [&str; 9] = [
    "v",
    "p",
    "theta",
    "nematic_order",
    "ordering",
    "A_xx",
    "A_yy",
    "A_xy",
    "A_zz",
];

/// Where a data point sits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Height {
    /// Metres above the bed.
    Metres(f64),
    /// A fraction of the layer height.
    Fraction(f64),
}

/// One measured value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Its height.
    pub height: Height,
    /// Index into [`QUANTITIES`].
    pub quantity: usize,
    /// The value.
    pub value: f64,
    /// Its standard uncertainty (`> 0`).
    pub sigma: f64,
}

impl FitFile {
    /// Read and check the fit file at `path`.
    pub fn read(path: &Path) -> Result<FitFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut de = serde_json::Deserializer::from_str(&text);
        let file: FitFile = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| format!("{}: {}: {}", path.display(), e.path(), e.inner()))?;
        if file.parameters.is_empty() {
            return Err(format!(
                "{}: parameters: at least one parameter",
                path.display()
            ));
        }
        if file.data.is_empty() {
            return Err(format!("{}: data: at least one data set", path.display()));
        }
        for (name, b) in &file.parameters {
            let ok = b.min.is_finite()
                && b.max.is_finite()
                && b.initial.is_finite()
                && b.min < b.initial
                && b.initial < b.max;
            if !ok {
                return Err(format!(
                    "{}: parameters.{name}: need finite min < initial < max, got min = {}, \
                     initial = {}, max = {}",
                    path.display(),
                    b.min,
                    b.initial,
                    b.max
                ));
            }
        }
        Ok(file)
    }
}

/// Read the data file at `path`: the header `y_m,quantity,value,sigma` (or
/// `y_bar,…`), then one point per line; blank lines are skipped.
pub fn read_points(path: &Path) -> Result<Vec<Point>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines().enumerate();
    let at = |k: usize, m: String| format!("{} line {}: {m}", path.display(), k + 1);
    let (k, header) = lines.next().ok_or_else(|| at(0, "empty file".to_owned()))?;
    let fraction = match header.trim() {
        "y_m,quantity,value,sigma" => false,
        "y_bar,quantity,value,sigma" => true,
        other => {
            return Err(at(
                k,
                format!("header `{other}`: expected `y_m,quantity,value,sigma` or `y_bar,quantity,value,sigma`"),
            ))
        }
    };
    let mut points = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != 4 {
            return Err(at(k, format!("{} fields, expected 4", cells.len())));
        }
        let number = |i: usize, name: &str| -> Result<f64, String> {
            cells[i]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| at(k, format!("{name} `{}` is not a finite number", cells[i])))
        };
        let y = number(0, if fraction { "y_bar" } else { "y_m" })?;
        let quantity = QUANTITIES
            .iter()
            .position(|q| *q == cells[1])
            .ok_or_else(|| {
                at(
                    k,
                    format!(
                        "quantity `{}` is not one of {}",
                        cells[1],
                        QUANTITIES.join(", ")
                    ),
                )
            })?;
        let value = number(2, "value")?;
        let sigma = number(3, "sigma")?;
        if sigma <= 0.0 {
            return Err(at(k, format!("sigma = {sigma}: must be > 0")));
        }
        let in_range = if fraction {
            (0.0..=1.0).contains(&y)
        } else {
            y >= 0.0
        };
        if !in_range {
            return Err(at(
                k,
                format!("height {y} is outside the layer (y_bar in [0, 1], y_m >= 0)"),
            ));
        }
        points.push(Point {
            height: if fraction {
                Height::Fraction(y)
            } else {
                Height::Metres(y)
            },
            quantity,
            value,
            sigma,
        });
    }
    if points.is_empty() {
        return Err(format!("{}: no data points", path.display()));
    }
    Ok(points)
}
