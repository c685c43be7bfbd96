//! The layout of `/transient` (docs/output.md): the node series and the
//! step columns as tables of what each dataset is and how a record fills
//! it, the creation of the empty layout, appending rows to extendable
//! datasets, and reading a file's layout back to resume from.
//!
//! Creating, appending, checking and truncating all walk the same tables,
//! so they agree on every dataset's name, shape and attributes.

use super::records::{
    Field, Fields, RunStatistics, RunStatus, SnapshotFields, StepRecord, StoredSnapshot,
};
use crate::attributes::{
    annotate, height_coordinates, root_attributes, row_major_matrices, string_attr,
    write_attributes, Quantity, VELOCITY_LONG_NAME,
};
use crate::described::{Attribute, Value, Variable};
use crate::dimensions::{
    attach, attach_present, bare_dimension, set_scale, tensor_coordinates, COLUMN, ROW, STEP,
};
use crate::render::write_variable;
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Extent, Group, Hyperslab, Location, Selection, SimpleExtents, SliceOrIndex};
use ndarray::{ArrayViewD, IxDyn};
use orientation::{Invariants, SymTensor};

/// Rows per chunk of the per-step datasets (a few KiB per chunk).
pub(super) const STEP_CHUNK: usize = 512;

/// Rows per chunk of the snapshot times (8 KiB): the chunk exists from the
/// first snapshot on, so appending a time changes only the dataset's
/// extent, never its chunk index (see `TransientFile::append_snapshot`).
const TIME_CHUNK: usize = 1024;

/// Name of the group holding the time history.
pub const TRANSIENT_GROUP: &str = "transient";

/// Name of the subgroup of [`TRANSIENT_GROUP`] holding the per-step records.
pub const STEPS_GROUP: &str = "steps";

/// A node series `[T, n, tail...]` of `/transient`, and how a snapshot gives
/// its row.
pub(super) struct NodeSeries {
    /// The dataset's name and CF-style attributes.
    pub(super) quantity: Quantity<'static>,
    /// The dimensions of one node's value (`[3, 3]` for `A`, none for a
    /// number).
    pub(super) tail: &'static [usize],
    /// The row of one snapshot, flat and row-major, from its fields and the
    /// invariants of its orientation.
    pub(super) row: fn(&SnapshotFields, &[Invariants]) -> Vec<f64>,
    /// Which field the series shows: absent fields have no series.
    field: Field,
    /// Its netCDF dimensions, in order: `time`, `y`, then those of the tail.
    pub(super) dimensions: &'static [&'static str],
}

/// The node series a run with `fields` records, in the order of
/// [`NODE_SERIES`].
pub(super) fn recorded_series(fields: Fields) -> impl Iterator<Item = &'static NodeSeries> {
    NODE_SERIES.iter().filter(move |s| fields.has(s.field))
}

/// The snapshot times `[T]`, the coordinate of every node series.
pub(super) const TIME: Quantity<'static> = Quantity {
    name: "time",
    units: "s",
    long_name: "time since the start from rest",
    coordinates: "time",
};

/// Coordinates of the node series: time and node height.
const TIME_Y: &str = "time y";

/// Every node series of `/transient`, in the order they are created and
/// appended.
const NODE_SERIES: [NodeSeries; 6] = [
    NodeSeries {
        quantity: Quantity {
            name: "v",
            units: "m/s",
            long_name: VELOCITY_LONG_NAME,
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |s, _| s.velocity_m_s.to_vec(),
        field: Field::Velocity,
        dimensions: &[TIME.name, "y"],
    },
    NodeSeries {
        quantity: Quantity {
            name: "p",
            units: "Pa",
            long_name: "pressure",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |s, _| s.pressure_pa.to_vec(),
        field: Field::Velocity,
        dimensions: &[TIME.name, "y"],
    },
    NodeSeries {
        quantity: Quantity {
            name: "A",
            units: "1",
            long_name: "orientation tensor",
            coordinates: TIME_Y,
        },
        tail: &[3, 3],
        row: |s, _| row_major_matrices(s.orientation),
        field: Field::Orientation,
        dimensions: &[TIME.name, "y", ROW, COLUMN],
    },
    NodeSeries {
        quantity: Quantity {
            name: "theta",
            units: "degree",
            long_name: "angle of the principal direction a_3 to the incline",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.theta.to_degrees()).collect(),
        field: Field::Orientation,
        dimensions: &[TIME.name, "y"],
    },
    NodeSeries {
        quantity: Quantity {
            name: "nematic_order",
            units: "1",
            long_name: "nematic order a_3 (largest eigenvalue of A)",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.nematic_order).collect(),
        field: Field::Orientation,
        dimensions: &[TIME.name, "y"],
    },
    NodeSeries {
        quantity: Quantity {
            name: "ordering",
            units: "1",
            long_name: "ordering zeta",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.ordering).collect(),
        field: Field::Orientation,
        dimensions: &[TIME.name, "y"],
    },
];

/// A column of `/transient/steps` and how a record gives its value.
pub(super) struct StepColumn {
    /// The dataset's name and CF-style attributes.
    pub(super) quantity: Quantity<'static>,
    /// The column's value in a record.
    pub(super) value: fn(&StepRecord) -> f64,
}

/// The columns of `/transient/steps`, one `[steps]` dataset each.
pub(super) const STEP_COLUMNS: [StepColumn; 7] = [
    StepColumn {
        quantity: Quantity {
            name: "time",
            units: "s",
            long_name: "time at the end of the step",
            coordinates: "time",
        },
        value: |r| r.time_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "step_size",
            units: "s",
            long_name: "size of the next step",
            coordinates: "time",
        },
        value: |r| r.step_size_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "residual",
            units: "1",
            long_name: "scaled time derivative (steady below transient.steady_tolerance)",
            coordinates: "time",
        },
        value: |r| r.residual,
    },
    StepColumn {
        quantity: Quantity {
            name: "surface_velocity",
            units: "m/s",
            long_name: "velocity of the free surface",
            coordinates: "time",
        },
        value: |r| r.surface_velocity_m_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "boundary_layer_thickness",
            units: "m",
            long_name:
                "largest height where a_3 differs from its free-surface value by more than 1%",
            coordinates: "time",
        },
        value: |r| r.orientation.boundary_layer_thickness_m,
    },
    StepColumn {
        quantity: Quantity {
            name: "theta_max_height",
            units: "m",
            long_name: "height of the largest theta",
            coordinates: "time",
        },
        value: |r| r.orientation.theta_max_height_m,
    },
    StepColumn {
        quantity: Quantity {
            name: "theta_max",
            units: "degree",
            long_name: "largest theta over the nodes where it is defined",
            coordinates: "time",
        },
        value: |r| r.orientation.theta_max_deg,
    },
];

/// An error unless the snapshot `s` has `n` values of every field in
/// `fields` and none of the others.
pub(super) fn check_snapshot(
    s: &SnapshotFields,
    fields: Fields,
    n: usize,
) -> Result<(), crate::OutputError> {
    for (name, len, present) in [
        ("velocity", s.velocity_m_s.len(), fields.velocity),
        ("pressure", s.pressure_pa.len(), fields.velocity),
        ("orientation", s.orientation.len(), fields.orientation),
    ] {
        if len != if present { n } else { 0 } {
            return Err(crate::OutputError::Shape(format!(
                "snapshot {name} has {len} entries, expected {n}"
            )));
        }
    }
    Ok(())
}

/// The root attributes of a run's work counters.
pub(super) fn statistics_attributes(stats: &RunStatistics) -> Vec<Attribute> {
    let count = |name: &str, k: u64| (name.to_owned(), Value::Count(k));
    vec![
        count("steps", stats.steps),
        count("jacobian_evaluations", stats.jacobian_evaluations),
        count("factorisations", stats.factorisations),
        ("settled".to_owned(), Value::Flag(stats.settled)),
        ("wall_time_s".to_owned(), Value::Real(stats.wall_time_s)),
    ]
}

/// The part of `/transient` a run does not append to: the group's
/// attributes (`height_m`, or `coordinates` for a single point) and the
/// node coordinates `y`, `y_bar` and the tensor axes.
pub(super) fn fixed_part(heights_m: &[f64], fields: Fields) -> (Vec<Attribute>, Vec<Variable>) {
    let (height, mut variables) = height_coordinates(heights_m);
    if fields.orientation {
        variables.extend(tensor_coordinates(false));
    }
    (vec![height], variables)
}

/// The root attributes and the empty `/transient` group.
pub(super) fn create_layout(
    file: &hdf5::File,
    scenario_json: &str,
    heights_m: &[f64],
    fields: Fields,
) -> hdf5::Result<()> {
    root_attributes(file, scenario_json, RunStatus::Running.name())?;
    let group = file.create_group(TRANSIENT_GROUP)?;
    let (attributes, fixed) = fixed_part(heights_m, fields);
    write_attributes(&group, &attributes)?;
    for variable in &fixed {
        write_variable(&group, variable)?;
    }
    attach_present(&group, &[("y_bar", &["y"])])?;
    let n = heights_m.len();
    let time = extendable(&group, &TIME, &[], TIME_CHUNK)?;
    set_scale(&time, TIME.name)?;
    for series in recorded_series(fields) {
        let tail: Vec<usize> = std::iter::once(n)
            .chain(series.tail.iter().copied())
            .collect();
        let ds = extendable(&group, &series.quantity, &tail, 1)?;
        attach(&group, &ds, series.dimensions)?;
    }
    let steps = group.create_group(STEPS_GROUP)?;
    bare_dimension(&steps, STEP, 0, true, STEP_CHUNK)?;
    for column in &STEP_COLUMNS {
        let ds = extendable(&steps, &column.quantity, &[], STEP_CHUNK)?;
        attach(&steps, &ds, &[STEP])?;
    }
    Ok(())
}

/// An empty `f64` dataset `[0.., tail...]`, chunked by `chunk_rows` rows,
/// with its CF-style attributes.
fn extendable(
    group: &Group,
    quantity: &Quantity,
    tail: &[usize],
    chunk_rows: usize,
) -> hdf5::Result<Dataset> {
    let extents: Vec<Extent> = std::iter::once(Extent::resizable(0))
        .chain(tail.iter().map(|&d| Extent::fixed(d)))
        .collect();
    let chunk: Vec<usize> = std::iter::once(chunk_rows)
        .chain(tail.iter().copied())
        .collect();
    let dataset = group
        .new_dataset::<f64>()
        .chunk(chunk)
        .shape(SimpleExtents::from_vec(extents))
        .create(quantity.name)?;
    annotate(&dataset, quantity)?;
    Ok(dataset)
}

/// Write `data` (row-major, `rows × prod(tail)` values) as rows `start..`
/// of `ds`, growing it to `start + rows` rows.
pub(super) fn append_rows(
    ds: &Dataset,
    start: usize,
    data: &[f64],
    tail: &[usize],
) -> hdf5::Result<()> {
    let per_row: usize = tail.iter().product();
    let rows = data.len() / per_row.max(1);
    let shape: Vec<usize> = std::iter::once(rows).chain(tail.iter().copied()).collect();
    let mut full = shape.clone();
    full[0] = start + rows;
    ds.resize(full)?;
    let view = ArrayViewD::from_shape(IxDyn(&shape), data)
        .map_err(|e| hdf5::Error::from(format!("row shape: {e}")))?;
    ds.write_slice(view, rows_selection(start, rows, tail.len()))
}

/// Rows `start..start + rows` of a dataset with `tail_dims` further dimensions.
fn rows_selection(start: usize, rows: usize, tail_dims: usize) -> Selection {
    let slices: Vec<SliceOrIndex> = std::iter::once(SliceOrIndex::from(start..start + rows))
        .chain((0..tail_dims).map(|_| SliceOrIndex::from(..)))
        .collect();
    Selection::from(Hyperslab::from(slices))
}

/// Set the length of the `step` dimension of `/transient/steps` to `rows`
/// (files written before the dimension scales have no such dimension:
/// nothing to do).
pub(super) fn resize_steps(steps: &Group, rows: usize) -> hdf5::Result<()> {
    if steps.link_exists(STEP) {
        steps.dataset(STEP)?.resize([rows])?;
    }
    Ok(())
}

/// Row `k` of `ds` as a flat vector.
fn read_row(ds: &Dataset, k: usize) -> hdf5::Result<Vec<f64>> {
    let tail_dims = ds.ndim().saturating_sub(1);
    let row = ds.read_slice::<f64, _, IxDyn>(rows_selection(k, 1, tail_dims))?;
    Ok(row.iter().copied().collect())
}

/// What a file's `/transient` holds, checked against the expected grid.
pub(super) struct Layout {
    /// Complete snapshots: the shortest of the snapshot series.
    pub(super) snapshots: usize,
}

impl Layout {
    /// Check `group` against the node heights `heights_m` and the series of
    /// `fields`, and count its complete snapshots; the error says what does
    /// not fit.
    pub(super) fn read(group: &Group, heights_m: &[f64], fields: Fields) -> Result<Layout, String> {
        let n = heights_m.len();
        let dataset = |g: &Group, name: &str| {
            g.dataset(name)
                .map_err(|_| format!("no dataset {}/{name}", g.name()))
        };
        let y: Vec<f64> = dataset(group, "y")?
            .read_raw()
            .map_err(|e| format!("cannot read {}/y: {e}", group.name()))?;
        let h = heights_m[n - 1];
        if y.len() != n
            || y.iter()
                .zip(heights_m)
                .any(|(a, b)| (a - b).abs() > 1e-9 * h)
        {
            return Err(format!(
                "its {} node heights are not the scenario's {n}",
                y.len()
            ));
        }
        let mut snapshots = usize::MAX;
        let series = std::iter::once((TIME.name, &[][..]))
            .chain(recorded_series(fields).map(|s| (s.quantity.name, s.tail)));
        for (name, tail) in series {
            let shape = dataset(group, name)?.shape();
            let expected: Vec<usize> = if name == TIME.name {
                vec![]
            } else {
                std::iter::once(n).chain(tail.iter().copied()).collect()
            };
            if shape.is_empty() || shape[1..] != expected[..] {
                return Err(format!(
                    "{}/{name} has shape {shape:?}, expected [T] + {expected:?}",
                    group.name()
                ));
            }
            snapshots = snapshots.min(shape[0]);
        }
        let steps = group
            .group(STEPS_GROUP)
            .map_err(|_| format!("no group {}/{STEPS_GROUP}", group.name()))?;
        for column in &STEP_COLUMNS {
            let shape = dataset(&steps, column.quantity.name)?.shape();
            if shape.len() != 1 {
                return Err(format!(
                    "{}/{} has shape {shape:?}, expected [steps]",
                    steps.name(),
                    column.quantity.name
                ));
            }
        }
        Ok(Layout { snapshots })
    }

    /// The last complete snapshot, checked for finite values.
    pub(super) fn last_snapshot(
        &self,
        group: &Group,
        fields: Fields,
    ) -> Result<Option<StoredSnapshot>, String> {
        let Some(k) = self.snapshots.checked_sub(1) else {
            return Ok(None);
        };
        let row = |name: &str| {
            group
                .dataset(name)
                .and_then(|ds| read_row(&ds, k))
                .map_err(|e| format!("cannot read snapshot {k} of {}/{name}: {e}", group.name()))
        };
        let time_s = row(TIME.name)?[0];
        let optional = |present: bool, name: &str| if present { row(name) } else { Ok(Vec::new()) };
        let velocity_m_s = optional(fields.velocity, "v")?;
        let pressure_pa = optional(fields.velocity, "p")?;
        let matrices = optional(fields.orientation, "A")?;
        let orientation: Vec<SymTensor> = matrices
            .chunks_exact(9)
            .map(|m| SymTensor::from_matrix(&nalgebra::Matrix3::from_row_slice(m)))
            .collect();
        let finite = |values: &[f64]| values.iter().all(|x| x.is_finite());
        if !(time_s.is_finite() && finite(&velocity_m_s) && finite(&matrices)) {
            return Err(format!(
                "its last snapshot (number {k}, t = {time_s} s) has non-finite values"
            ));
        }
        Ok(Some(StoredSnapshot {
            time_s,
            velocity_m_s,
            pressure_pa,
            orientation,
        }))
    }
}

/// A string attribute of `location`, if it exists and is a string.
pub(super) fn read_string_attr(location: &Location, name: &str) -> Option<String> {
    let attr = location.attr(name).ok()?;
    attr.read_scalar::<VarLenUnicode>()
        .ok()
        .map(|v| v.as_str().to_owned())
}

/// Write a string attribute, replacing an existing one.
pub(super) fn set_string_attr(location: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    remove_attr(location, name)?;
    string_attr(location, name, value)
}

/// Delete an attribute if it exists.
pub(super) fn remove_attr(location: &Location, name: &str) -> hdf5::Result<()> {
    if location.attr_names()?.iter().any(|a| a == name) {
        location.delete_attr(name)?;
    }
    Ok(())
}
