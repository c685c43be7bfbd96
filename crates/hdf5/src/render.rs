//! A description ([`Described`]) written into an HDF5 file: attributes,
//! datasets, and coordinates as dimension scales attached to every variable.

use crate::attributes::write_attributes;
use crate::described::{Data, Described, Variable};
use crate::dimensions::{attach_scales, set_scale};
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Group};

/// Create the group `described` in `parent` and fill it: attributes,
/// variables with their attributes, coordinates made dimension scales and
/// attached to every variable of the group and its subgroups.
pub fn write_group(parent: &Group, described: &Described) -> hdf5::Result<Group> {
    write_within(parent, described, &[])
}

/// [`write_group`], with the groups holding the enclosing coordinates.
fn write_within(parent: &Group, described: &Described, outer: &[&Group]) -> hdf5::Result<Group> {
    let group = parent.create_group(&described.name)?;
    write_attributes(&group, &described.attributes)?;
    let written = described
        .variables
        .iter()
        .map(|v| write_variable(&group, v))
        .collect::<hdf5::Result<Vec<_>>>()?;
    let mut scopes = vec![&group];
    scopes.extend_from_slice(outer);
    for (variable, dataset) in described.variables.iter().zip(&written) {
        if !variable.is_coordinate() {
            let dims: Vec<&str> = variable.dimensions.iter().map(String::as_str).collect();
            attach_scales(&scopes, dataset, &dims)?;
        }
    }
    for sub in &described.groups {
        write_within(&group, sub, &scopes)?;
    }
    Ok(group)
}

/// Write a whole text dataset. HDF5 converts variable-length strings
/// through a background buffer that it allocates zeroed at its default
/// size of 1 MiB for every write; a few of these cost a short run more
/// than its integration, so the transfer asks for a buffer of the
/// labels' own size.
fn write_text(dataset: &Dataset, labels: &[VarLenUnicode]) -> hdf5::Result<()> {
    use hdf5_sys::h5d::H5Dwrite;
    use hdf5_sys::h5p::{H5Pclose, H5Pcreate, H5Pset_buffer, H5P_CLS_DATASET_XFER};
    use hdf5_sys::h5s::H5S_ALL;
    let memory = hdf5::Datatype::from_type::<VarLenUnicode>()?;
    let bytes = std::mem::size_of_val(labels).max(64);
    let status = hdf5::sync::sync(|| unsafe {
        let transfer = H5Pcreate(*H5P_CLS_DATASET_XFER);
        if transfer < 0 {
            return -1;
        }
        let mut status = H5Pset_buffer(transfer, bytes, std::ptr::null_mut(), std::ptr::null_mut());
        if status >= 0 {
            status = H5Dwrite(
                dataset.id(),
                memory.id(),
                H5S_ALL,
                H5S_ALL,
                transfer,
                labels.as_ptr().cast(),
            );
        }
        H5Pclose(transfer);
        status
    });
    if status < 0 {
        return Err(hdf5::Error::from(format!(
            "cannot write the labels of {}",
            dataset.name()
        )));
    }
    Ok(())
}

/// Write one variable into `group` as a fixed-size dataset with its
/// attributes; a coordinate becomes the dimension scale of its name.
pub fn write_variable(group: &Group, variable: &Variable) -> hdf5::Result<Dataset> {
    let shape = variable.shape.as_slice();
    let name = variable.name.as_str();
    let dataset = match &variable.data {
        Data::Real(v) => {
            let d = group.new_dataset::<f64>().shape(shape).create(name)?;
            d.write_raw(v)?;
            d
        }
        Data::Integer(v) => {
            let d = group.new_dataset::<i32>().shape(shape).create(name)?;
            d.write_raw(v)?;
            d
        }
        Data::Text(v) => {
            let labels = v
                .iter()
                .map(|s| s.parse::<VarLenUnicode>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| hdf5::Error::from(format!("{name}: {e}")))?;
            let d = group
                .new_dataset::<VarLenUnicode>()
                .shape(shape)
                .create(name)?;
            write_text(&d, &labels)?;
            d
        }
    };
    write_attributes(&dataset, &variable.attributes)?;
    if variable.is_coordinate() {
        set_scale(&dataset, name)?;
    }
    Ok(dataset)
}
