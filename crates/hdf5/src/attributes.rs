//! The attributes and names every rodflow file shares: CF-style `units`,
//! `long_name` and `coordinates` on every dataset, the root attributes, and
//! the boundary layer's resolution (docs/output.md).

use crate::described::{Attribute, Data, Value, Variable};
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Group, Location};
use model::accuracy::{ErrorEstimate, SCHEME_ORDER};
use model::admissibility::Admissibility;
use model::measures::BoundaryLayer;
use orientation::invariants::{EIGENVALUE_GAP_TOL, IN_PLANE_TOL};
use orientation::SymTensor;

/// Version of rodflow written into every file.
pub const RODFLOW_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why `theta` is NaN where it is (written as its `comment` attribute).
pub fn theta_nan_note() -> String {
    format!(
        "NaN where theta is undefined: where the two largest eigenvalues of A coincide \
         (gap < {EIGENVALUE_GAP_TOL:e}), so a_3 is not determined, or where a_3 points \
         across the slope (a_3 parallel to k, in-plane part < {IN_PLANE_TOL:e}), as next to \
         a flat bed; theta = atan((a_3.j)/(a_3.i)) in (-90, 90] degrees elsewhere"
    )
}

/// The `long_name` of `y` (and the `coordinates` attribute of the group) of a
/// homogeneous scene.
pub const SINGLE_POINT: &str =
    "a single material point: a homogeneous scene has no space (y = 0 by convention)";
/// The `long_name` of the velocity datasets.
pub const VELOCITY_LONG_NAME: &str =
    "velocity along x (down-slope on an incline, along the walls in a Couette cell)";

/// Name, units and meaning of one dataset: its CF-style attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity<'a> {
    /// Dataset name.
    pub name: &'a str,
    /// `units` attribute (UDUNITS spelling; `"1"` for dimensionless).
    pub units: &'a str,
    /// `long_name` attribute.
    pub long_name: &'a str,
    /// `coordinates` attribute: the dataset holding this one's heights.
    pub coordinates: &'a str,
}

/// Write a string attribute (variable-length UTF-8) on a file, group or dataset.
pub fn string_attr(location: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let value: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    location
        .new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&value)
}

/// Write a numeric scalar attribute.
pub fn number_attr<T: hdf5::H5Type>(location: &Location, name: &str, value: T) -> hdf5::Result<()> {
    location.new_attr::<T>().create(name)?.write_scalar(&value)
}

/// Write `attributes` on `location`.
pub fn write_attributes(location: &Location, attributes: &[Attribute]) -> hdf5::Result<()> {
    for (name, value) in attributes {
        match value {
            Value::Real(x) => number_attr(location, name, *x)?,
            Value::Count(k) => number_attr(location, name, *k)?,
            Value::Flag(f) => number_attr(location, name, u8::from(*f))?,
            Value::Text(t) => string_attr(location, name, t)?,
        }
    }
    Ok(())
}

/// Attach the CF-style attributes of `quantity` to a dataset (for fixed and
/// extendable datasets alike).
pub fn annotate(dataset: &Dataset, quantity: &Quantity) -> hdf5::Result<()> {
    write_attributes(dataset, &quantity_attributes(quantity))
}

/// The CF-style attributes of `quantity`: `units`, `long_name`,
/// `coordinates`, and for `theta` (and its derivatives) the `comment` that
/// says where it is NaN ([`theta_nan_note`]).
pub fn quantity_attributes(quantity: &Quantity) -> Vec<Attribute> {
    let mut list = vec![
        text("units", quantity.units),
        text("long_name", quantity.long_name),
        text("coordinates", quantity.coordinates),
    ];
    if quantity.name == "theta" {
        list.push(text("comment", &theta_nan_note()));
    }
    list
}

/// A real variable with the CF-style attributes of `quantity`.
pub fn real_variable(
    quantity: &Quantity,
    dimensions: &[&str],
    shape: Vec<usize>,
    data: Vec<f64>,
) -> Variable {
    Variable {
        name: quantity.name.to_owned(),
        dimensions: dimensions.iter().map(|d| (*d).to_owned()).collect(),
        shape,
        data: Data::Real(data),
        attributes: quantity_attributes(quantity),
    }
}

/// The heights of a group with nodes (`/steady`, `/transient`): its
/// attribute `height_m` (`coordinates` for a single point) and the node
/// coordinate `y` (m), with `y_bar = y/h` where there is a layer.
pub fn height_coordinates(heights_m: &[f64]) -> (Attribute, Vec<Variable>) {
    let n = heights_m.len();
    let h = heights_m[n - 1];
    let node = |name, units, long_name, data: Vec<f64>| {
        let quantity = Quantity {
            name,
            units,
            long_name,
            coordinates: "y",
        };
        real_variable(&quantity, &["y"], vec![n], data)
    };
    if n == 1 {
        (
            text("coordinates", SINGLE_POINT),
            vec![node("y", "m", SINGLE_POINT, heights_m.to_vec())],
        )
    } else {
        (
            real("height_m", h),
            vec![
                node("y", "m", "height above the bed", heights_m.to_vec()),
                node(
                    "y_bar",
                    "1",
                    "height over layer height, y/h",
                    heights_m.iter().map(|y| y / h).collect(),
                ),
            ],
        )
    }
}

/// A fixed-size `f64` dataset of the given shape (row-major `data`) with its
/// CF-style attributes.
pub fn dataset_with_units(
    group: &Group,
    quantity: &Quantity,
    data: &[f64],
    shape: &[usize],
) -> hdf5::Result<Dataset> {
    let dataset = group
        .new_dataset::<f64>()
        .shape(shape)
        .create(quantity.name)?;
    dataset.write_raw(data)?;
    annotate(&dataset, quantity)?;
    Ok(dataset)
}

/// Root attributes shared by every kind of run.
pub fn root_attributes(file: &hdf5::File, scenario_json: &str, status: &str) -> hdf5::Result<()> {
    write_attributes(file, &root_attribute_list(scenario_json, status))
}

/// The root attributes of every result: `scenario` (its JSON text),
/// `rodflow_version` and `status`.
pub fn root_attribute_list(scenario_json: &str, status: &str) -> Vec<Attribute> {
    vec![
        text("scenario", scenario_json),
        text("rodflow_version", RODFLOW_VERSION),
        text("status", status),
    ]
}

/// A text attribute.
fn text(name: &str, value: &str) -> Attribute {
    (name.to_owned(), Value::Text(value.to_owned()))
}

/// A real attribute.
fn real(name: &str, value: f64) -> Attribute {
    (name.to_owned(), Value::Real(value))
}

/// The tensors as full 3×3 matrices, row-major, one after the other (the
/// layout of the `A` datasets).
pub fn row_major_matrices(orientation: &[SymTensor]) -> Vec<f64> {
    let mut rows = Vec::with_capacity(9 * orientation.len());
    for a in orientation {
        let m = a.to_matrix();
        for i in 0..3 {
            rows.extend([m[(i, 0)], m[(i, 1)], m[(i, 2)]]);
        }
    }
    rows
}

/// Write the root attributes `boundary_layer_thickness_m`,
/// `boundary_layer_cells` and `under_resolved` (0/1), replacing earlier ones.
pub fn write_boundary_layer(file: &hdf5::File, layer: &BoundaryLayer) -> hdf5::Result<()> {
    let existing = file.attr_names()?;
    for name in BOUNDARY_LAYER_ATTRIBUTES {
        if existing.iter().any(|a| a == name) {
            file.delete_attr(name)?;
        }
    }
    write_attributes(file, &boundary_layer_attributes(layer))
}

/// The attributes [`write_boundary_layer`] writes.
pub fn boundary_layer_attributes(layer: &BoundaryLayer) -> Vec<Attribute> {
    let [thickness, cells, under] = BOUNDARY_LAYER_ATTRIBUTES;
    vec![
        real(thickness, layer.thickness_m),
        (cells.to_owned(), Value::Count(layer.cells as u64)),
        (under.to_owned(), Value::Flag(layer.under_resolved())),
    ]
}

/// Names of the root attributes written by [`write_boundary_layer`].
pub const BOUNDARY_LAYER_ATTRIBUTES: [&str; 3] = [
    "boundary_layer_thickness_m",
    "boundary_layer_cells",
    "under_resolved",
];

/// Names of the attributes written by [`write_admissibility`], each a
/// worst value and the height (m) where it occurs (docs/output.md).
pub const ADMISSIBILITY_ATTRIBUTES: [&str; 9] = [
    "admissibility_tolerance",
    "trace_error_max",
    "trace_error_max_y_m",
    "eigenvalue_min",
    "eigenvalue_min_y_m",
    "eigenvalue_max",
    "eigenvalue_max_y_m",
    "pressure_min_pa",
    "pressure_min_y_m",
];

/// Write the worst values `worst` of a result checked against `tolerance`
/// on `location` (the `/steady` or `/transient` group), replacing earlier
/// ones. Fields the scene does not have (no pressure, no orientation) are
/// left out.
pub fn write_admissibility(
    location: &Location,
    worst: &Admissibility,
    tolerance: f64,
) -> hdf5::Result<()> {
    let existing = location.attr_names()?;
    for name in ADMISSIBILITY_ATTRIBUTES {
        if existing.iter().any(|a| a == name) {
            location.delete_attr(name)?;
        }
    }
    write_attributes(location, &admissibility_attributes(worst, tolerance))
}

/// The attributes [`write_admissibility`] writes: the tolerance, and each
/// worst value with its height where the scene has the field.
pub fn admissibility_attributes(worst: &Admissibility, tolerance: f64) -> Vec<Attribute> {
    let w = worst;
    let mut list = vec![real(ADMISSIBILITY_ATTRIBUTES[0], tolerance)];
    let pairs = [
        (1, w.trace_error),
        (3, w.eigenvalue_min),
        (5, w.eigenvalue_max),
        (7, w.pressure_min_pa),
    ];
    for (k, (value, height)) in pairs {
        if value.is_finite() && height.is_finite() {
            list.push(real(ADMISSIBILITY_ATTRIBUTES[k], value));
            list.push(real(ADMISSIBILITY_ATTRIBUTES[k + 1], height));
        }
    }
    list
}

/// The worst values stored by [`write_admissibility`] on `location`, if
/// any (to merge a resumed run's with those of its earlier sessions).
pub fn read_admissibility(location: &Location) -> Option<Admissibility> {
    let read = |k: usize| -> Option<(f64, f64)> {
        let value = location.attr(ADMISSIBILITY_ATTRIBUTES[k]).ok()?;
        let height = location.attr(ADMISSIBILITY_ATTRIBUTES[k + 1]).ok()?;
        Some((value.read_scalar().ok()?, height.read_scalar().ok()?))
    };
    location.attr(ADMISSIBILITY_ATTRIBUTES[0]).ok()?;
    let empty = Admissibility::default();
    Some(Admissibility {
        trace_error: read(1).unwrap_or(empty.trace_error),
        eigenvalue_min: read(3).unwrap_or(empty.eigenvalue_min),
        eigenvalue_max: read(5).unwrap_or(empty.eigenvalue_max),
        pressure_min_pa: read(7).unwrap_or(empty.pressure_min_pa),
        ..empty
    })
}

/// Write an error estimate on `location` (the `/steady` group): for each
/// headline `<name>` its value (unless the group has it already) and
/// `<name>_error`, the estimated error `Q_N − Q` with the value's units,
/// and how it was estimated (`error_estimate_method`,
/// `error_estimate_coarse_cells`).
pub fn write_error_estimate(location: &Location, estimate: &ErrorEstimate) -> hdf5::Result<()> {
    let existing = location.attr_names()?;
    let has = |name: &str| existing.iter().any(|a| a == name);
    write_attributes(location, &error_estimate_attributes(estimate, has))
}

/// The attributes [`write_error_estimate`] writes on a group that already
/// has the attributes for which `has` is true.
pub fn error_estimate_attributes(
    estimate: &ErrorEstimate,
    has: impl Fn(&str) -> bool,
) -> Vec<Attribute> {
    let mut list = vec![
        text(
            "error_estimate_method",
            &format!(
                "Richardson extrapolation, order {SCHEME_ORDER}, from this grid ({} cells) and {} \
             cells: <name>_error = (Q_coarse - Q_fine)/(r^2 - 1), r = {:.4}, estimates \
             the discretisation error Q_fine - Q_exact of <name> on this grid, in its units",
                estimate.cells,
                estimate.coarse_cells,
                estimate.cells as f64 / estimate.coarse_cells as f64
            ),
        ),
        (
            "error_estimate_coarse_cells".to_owned(),
            Value::Count(estimate.coarse_cells as u64),
        ),
    ];
    for q in &estimate.quantities {
        let h = &q.headline;
        if !has(h.name) {
            list.push(real(h.name, h.value));
        }
        if q.error.is_finite() {
            list.push(real(&format!("{}_error", h.name), q.error));
        }
    }
    list
}
