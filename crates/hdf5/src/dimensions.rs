//! netCDF-4 dimensions as HDF5 dimension scales (docs/output.md,
//! "Dimensions"): a small safe wrapper of the HDF5 high-level library's
//! `H5DSset_scale` and `H5DSattach_scale` (libhdf5_hl, linked through
//! hdf5-metno-sys's `hl` feature), and the dimensions every group shares.
//!
//! netCDF-4 reads an HDF5 file as a netCDF file when every dimension is a
//! dimension scale: a 1-D dataset named like the dimension (a coordinate
//! variable, e.g. `y` with the heights), or, for a dimension without values,
//! a dataset whose scale `NAME` starts with [`NOT_A_VARIABLE`]. The library
//! writes the attributes `CLASS`, `NAME`, `REFERENCE_LIST` and
//! `DIMENSION_LIST` that the format defines; writing them by hand would need
//! object references, which hdf5-metno 0.15 cannot write into attributes.

use crate::described::{Data, Value, Variable};
use hdf5::{Dataset, Extent, Group, SimpleExtents};
use hdf5_sys::h5::{herr_t, htri_t};
use hdf5_sys::h5i::hid_t;
use std::ffi::{c_char, c_uint, CString};

extern "C" {
    fn H5DSset_scale(dsid: hid_t, dimname: *const c_char) -> herr_t;
    fn H5DSattach_scale(did: hid_t, dsid: hid_t, idx: c_uint) -> herr_t;
    fn H5DSis_attached(did: hid_t, dsid: hid_t, idx: c_uint) -> htri_t;
    fn H5DSis_scale(did: hid_t) -> htri_t;
}

/// The scale `NAME` by which netCDF-4 (and h5netcdf) recognise a dimension
/// that has no coordinate variable.
pub const NOT_A_VARIABLE: &str = "This is a netCDF dimension but not a netCDF variable.";

/// Dimension of the tensor's rows (`A[.., i, j]`), labelled `x`, `y`, `z`.
pub const ROW: &str = "i";
/// Dimension of the tensor's columns.
pub const COLUMN: &str = "j";
/// Dimension of the eigenvalues of `A`, ascending.
pub const EIGENVALUE: &str = "eigenvalue_index";
/// Dimension of the rows of `/transient/steps` (one per recorded step).
pub const STEP: &str = "step";

/// Labels of the tensor axes, in the order of `A`'s rows and columns.
const AXES: [&str; 3] = ["x", "y", "z"];

/// Make `dataset` a dimension scale: `name` is the dimension's name (for a
/// coordinate variable, the dataset's own name).
pub fn set_scale(dataset: &Dataset, name: &str) -> hdf5::Result<()> {
    let c_name = CString::new(name).map_err(|e| hdf5::Error::from(e.to_string()))?;
    // SAFETY: `dataset` holds a valid dataset id for the duration of the
    // call and `c_name` is a NUL-terminated string; hdf5's lock serialises
    // the call with every other HDF5 call of the process.
    let status = hdf5::sync::sync(|| unsafe { H5DSset_scale(dataset.id(), c_name.as_ptr()) });
    if status < 0 {
        return Err(hdf5::Error::from(format!(
            "cannot make {} a dimension scale",
            dataset.name()
        )));
    }
    Ok(())
}

/// Attach the scales named `dimensions` (datasets of `group`, one per
/// dimension of `dataset`, in order) to `dataset`.
pub fn attach(group: &Group, dataset: &Dataset, dimensions: &[&str]) -> hdf5::Result<()> {
    attach_scales(&[group], dataset, dimensions)
}

/// Attach the scales named `dimensions` to `dataset`, each looked up in the
/// first of `scopes` (innermost first) that holds it.
pub fn attach_scales(
    scopes: &[&Group],
    dataset: &Dataset,
    dimensions: &[&str],
) -> hdf5::Result<()> {
    if dimensions.len() != dataset.ndim() {
        return Err(hdf5::Error::from(format!(
            "{} has {} dimensions, given {dimensions:?}",
            dataset.name(),
            dataset.ndim()
        )));
    }
    for (index, name) in dimensions.iter().enumerate() {
        let scope = scopes.iter().find(|g| g.link_exists(name)).ok_or_else(|| {
            hdf5::Error::from(format!("no dimension scale {name} for {}", dataset.name()))
        })?;
        let scale = scope.dataset(name)?;
        // SAFETY: both ids are valid open datasets for the call, `index` is
        // below the dataset's rank (checked above); hdf5's lock serialises it.
        let status = hdf5::sync::sync(|| unsafe {
            H5DSattach_scale(dataset.id(), scale.id(), index as c_uint)
        });
        if status < 0 {
            return Err(hdf5::Error::from(format!(
                "cannot attach dimension {name} to dimension {index} of {}",
                dataset.name()
            )));
        }
    }
    Ok(())
}

/// A dimension without a coordinate variable: an unwritten `i32` dataset
/// of `length` (extendable without limit if `unlimited`, chunked by
/// `chunk` rows), made a scale netCDF reads as a bare dimension.
pub fn bare_dimension(
    group: &Group,
    name: &str,
    length: usize,
    unlimited: bool,
    chunk: usize,
) -> hdf5::Result<Dataset> {
    let builder = group.new_dataset::<i32>();
    let dataset = if unlimited {
        builder
            .chunk([chunk])
            .shape(SimpleExtents::from_vec(vec![Extent::resizable(length)]))
            .create(name)?
    } else {
        builder.shape([length]).create(name)?
    };
    set_scale(&dataset, NOT_A_VARIABLE)?;
    Ok(dataset)
}

/// The coordinates of the tensor dimensions `i` and `j` (labels `x`, `y`,
/// `z`), and, if `eigenvalues`, of the eigenvalue index (integers 0, 1, 2,
/// smallest first).
pub fn tensor_coordinates(eigenvalues: bool) -> Vec<Variable> {
    let text = |s: &str| Value::Text(s.to_owned());
    let axis = |name: &str, long_name: &str| Variable {
        name: name.to_owned(),
        dimensions: vec![name.to_owned()],
        shape: vec![AXES.len()],
        data: Data::Text(AXES.iter().map(|a| (*a).to_owned()).collect()),
        attributes: vec![("long_name".to_owned(), text(long_name))],
    };
    let mut coordinates = vec![
        axis(
            ROW,
            "row of the orientation tensor: axis x (down-slope), y (normal to the bed) or z (across)",
        ),
        axis(
            COLUMN,
            "column of the orientation tensor: axis x (down-slope), y (normal to the bed) or z (across)",
        ),
    ];
    if eigenvalues {
        coordinates.push(Variable {
            name: EIGENVALUE.to_owned(),
            dimensions: vec![EIGENVALUE.to_owned()],
            shape: vec![3],
            data: Data::Integer(vec![0, 1, 2]),
            attributes: vec![
                (
                    "long_name".to_owned(),
                    text("index of the eigenvalues of A, ascending (0 the smallest, 2 the largest, a_3)"),
                ),
                ("units".to_owned(), text("1")),
            ],
        });
    }
    coordinates
}

/// Attach its dimensions to every dataset of `table` (name, dimensions in
/// order) that `group` holds; a scene without a field has no dataset for it.
pub fn attach_present(group: &Group, table: &[(&str, &[&str])]) -> hdf5::Result<()> {
    for (name, dimensions) in table {
        if group.link_exists(name) {
            attach(group, &group.dataset(name)?, dimensions)?;
        }
    }
    Ok(())
}

/// Whether `dataset` is a dimension scale (for checks of a file).
pub fn is_scale(dataset: &Dataset) -> hdf5::Result<bool> {
    // SAFETY: a valid dataset id for the call, under hdf5's lock.
    let answer = hdf5::sync::sync(|| unsafe { H5DSis_scale(dataset.id()) });
    tri_state(answer, || {
        format!("cannot tell whether {} is a scale", dataset.name())
    })
}

/// Whether `scale` is attached to dimension `index` of `dataset` (for checks
/// of a file).
pub fn is_attached(dataset: &Dataset, scale: &Dataset, index: usize) -> hdf5::Result<bool> {
    if index >= dataset.ndim() {
        return Ok(false);
    }
    // SAFETY: valid dataset ids and an index below the rank, under hdf5's lock.
    let answer =
        hdf5::sync::sync(|| unsafe { H5DSis_attached(dataset.id(), scale.id(), index as c_uint) });
    tri_state(answer, || {
        format!(
            "cannot tell whether {} is attached to {}",
            scale.name(),
            dataset.name()
        )
    })
}

/// An HDF5 `htri_t` as a result.
fn tri_state(answer: htri_t, what: impl FnOnce() -> String) -> hdf5::Result<bool> {
    if answer < 0 {
        Err(hdf5::Error::from(what()))
    } else {
        Ok(answer > 0)
    }
}
