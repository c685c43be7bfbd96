//! Steady result files: the `/steady` group (layout: docs/output.md).
//!
//! A steady file is written under a temporary name in the target directory
//! and renamed into place only when complete, so a failed run never leaves a
//! (partial) result file; an existing file is kept unless `force` is set.

use crate::attributes::*;
use crate::in_use::{read_back, refuse_if_in_use};
use crate::OutputError;
use model::accuracy::ErrorEstimate;
use model::admissibility::Checked;
use model::measures::BoundaryLayer;
use orientation::{invariants, SymTensor};
use std::path::{Path, PathBuf};

/// A steady solution, in plain arrays, as written to `/steady`.
///
/// A field a scene does not have is an empty array and its datasets are not
/// written: no orientation when `physics.orientation` is off; only the
/// orientation (at a single point, `y = [0]`) for a homogeneous scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyProfiles {
    /// `incline`, `couette` or `homogeneous` (the `/steady` attribute `geometry`).
    pub geometry: String,
    /// Node heights `y` above the bed (m), from 0 to `h`; `[0]` for a homogeneous scene.
    pub heights_m: Vec<f64>,
    /// Velocity `v` at the nodes (m/s).
    pub velocity_m_s: Vec<f64>,
    /// Pressure `p` at the nodes (Pa).
    pub pressure_pa: Vec<f64>,
    /// Orientation tensor `A` at the nodes.
    pub orientation: Vec<SymTensor>,
    /// Face heights, halfway between nodes (m).
    pub face_heights_m: Vec<f64>,
    /// Shear rate `v' = ∂v/∂y` at the faces (1/s).
    pub shear_rate_per_s: Vec<f64>,
    /// Inertia number `I` at the faces.
    pub inertia_number: Vec<f64>,
    /// Shear stress on the top of the layer (Pa), where the momentum balance
    /// was solved (the `/steady` attribute `top_shear_stress_pa`).
    pub top_shear_stress_pa: Option<f64>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// The worst values of the admissibility check (written as attributes
    /// of `/steady`), if the result was checked.
    pub admissibility: Option<Checked>,
    /// The estimated discretisation error of the headline numbers (written
    /// as attributes of `/steady`), if estimated.
    pub error_estimate: Option<ErrorEstimate>,
    /// Derivatives of the profiles with respect to parameters (written to
    /// `/steady/sensitivities/<parameter>`), if asked for.
    pub sensitivities: Vec<SensitivityProfiles>,
    /// Largest Newton update of the last iteration.
    pub last_update: f64,
}

/// Write a steady result to `path`: the root attributes (`scenario_json`,
/// the version, `status = "steady"`, and the boundary layer's resolution if
/// given) and the `/steady` group. The file appears only when complete and
/// is read back once in place; an existing file is an error unless `force`,
/// and a file another process holds open is never replaced
/// ([`OutputError::InUse`]).
pub fn write_steady(
    path: &Path,
    scenario_json: &str,
    profiles: &SteadyProfiles,
    layer: Option<&BoundaryLayer>,
    force: bool,
) -> Result<(), OutputError> {
    let n = profiles.check()?;
    write_atomically(path, force, |file| {
        root_attributes(file, scenario_json, "steady")?;
        if let Some(layer) = layer {
            write_boundary_layer(file, layer)?;
        }
        profiles.write_group(file)
    })?;
    read_back(path, "steady", "steady", HEIGHTS, n)
}
/// Write the `/steady` group of `profiles` into an open file (used by
/// [`write_steady`], and by the transient writer after a steady ending so
/// that the steady solver's result sits beside the time history).
pub fn write_steady_group(file: &hdf5::File, profiles: &SteadyProfiles) -> Result<(), OutputError> {
    profiles.check()?;
    profiles
        .write_group(file)
        .map_err(|source| OutputError::Hdf5 {
            path: PathBuf::from(file.filename()),
            source,
        })
}

/// The derivatives of the steady node profiles with respect to one scalar
/// scenario parameter, each in the profile's units per the parameter's.
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivityProfiles {
    /// The parameter's dotted path in the scenario, e.g. `orientation.alpha_bar`.
    pub parameter: String,
    /// The parameter's units (UDUNITS spelling, `"1"` dimensionless).
    pub parameter_units: String,
    /// The parameter's value.
    pub value: f64,
    /// `dv/dθ` at the nodes.
    pub velocity: Vec<f64>,
    /// `dp/dθ` at the nodes.
    pub pressure: Vec<f64>,
    /// `dA/dθ` at the nodes (symmetric, traceless).
    pub orientation: Vec<SymTensor>,
    /// `dθ_A/dθ` of the angle in degrees (NaN where the angle is undefined).
    pub theta_deg: Vec<f64>,
    /// `da_3/dθ`.
    pub nematic_order: Vec<f64>,
    /// `dζ/dθ`.
    pub ordering: Vec<f64>,
}

impl SensitivityProfiles {
    /// Write `/steady/sensitivities/<parameter>` into `steady` (the group
    /// holding the dimension scale `y`).
    fn write(
        &self,
        sensitivities: &hdf5::Group,
        steady: &hdf5::Group,
        n: usize,
    ) -> hdf5::Result<()> {
        use crate::dimensions::attach;
        let group = sensitivities.create_group(&self.parameter)?;
        string_attr(&group, "parameter", &self.parameter)?;
        string_attr(&group, "parameter_units", &self.parameter_units)?;
        number_attr(&group, "value", self.value)?;
        // UDUNITS spelling of the field's units per the parameter's.
        let per = |units: &str| match (units, self.parameter_units.as_str()) {
            (u, "1") => u.to_owned(),
            ("1", p) => format!("1/{p}"),
            (u, p) => format!("{u}/{p}"),
        };
        let matrices = row_major_matrices(&self.orientation);
        let series = [
            ("v", "m/s", "velocity", &self.velocity, vec![n]),
            ("p", "Pa", "pressure", &self.pressure, vec![n]),
            ("A", "1", "orientation tensor", &matrices, vec![n, 3, 3]),
            (
                "theta",
                "degree",
                "angle theta of a_3",
                &self.theta_deg,
                vec![n],
            ),
            (
                "nematic_order",
                "1",
                "nematic order a_3",
                &self.nematic_order,
                vec![n],
            ),
            ("ordering", "1", "ordering zeta", &self.ordering, vec![n]),
        ];
        for (name, units, what, data, shape) in series {
            if data.is_empty() {
                continue;
            }
            let long_name = format!(
                "derivative of the {what} with respect to {}",
                self.parameter
            );
            let ds = dataset_with_units(
                &group,
                &Quantity {
                    name,
                    units: &per(units),
                    long_name: &long_name,
                    coordinates: HEIGHTS,
                },
                data,
                &shape,
            )?;
            let dims: &[&str] = if shape.len() == 3 {
                &[HEIGHTS, crate::dimensions::ROW, crate::dimensions::COLUMN]
            } else {
                &[HEIGHTS]
            };
            attach(steady, &ds, dims)?;
        }
        Ok(())
    }
}

const HEIGHTS: &str = "y";
const FACE_HEIGHTS: &str = "y_face";

impl SteadyProfiles {
    /// Node count, after checking that all arrays fit together.
    pub(crate) fn check(&self) -> Result<usize, OutputError> {
        let n = self.heights_m.len();
        let node_arrays = [
            ("velocity_m_s", self.velocity_m_s.len()),
            ("pressure_pa", self.pressure_pa.len()),
            ("orientation", self.orientation.len()),
        ];
        let face_arrays = [
            ("face_heights_m", self.face_heights_m.len()),
            ("shear_rate_per_s", self.shear_rate_per_s.len()),
            ("inertia_number", self.inertia_number.len()),
        ];
        let single_point = n == 1 && self.orientation.len() == 1;
        if n < 2 && !single_point {
            return Err(OutputError::Shape(format!(
                "{n} heights, need at least 2 (or a single point with an orientation)"
            )));
        }
        // An absent field is an empty array.
        let expect = |arrays: &[(&str, usize)], len: usize| {
            arrays.iter().try_for_each(|&(name, l)| {
                if l == len || l == 0 {
                    Ok(())
                } else {
                    Err(OutputError::Shape(format!(
                        "{name} has {l} entries, expected {len}"
                    )))
                }
            })
        };
        expect(&node_arrays, n)?;
        expect(&face_arrays, n - 1)?;
        Ok(n)
    }

    /// Create `/steady` in `file` and fill it (after [`Self::check`]).
    pub(crate) fn write_group(&self, parent: &hdf5::Group) -> hdf5::Result<()> {
        let group = &parent.create_group("steady")?;
        let n = self.heights_m.len();
        let h = self.heights_m[n - 1];
        string_attr(group, "geometry", &self.geometry)?;
        if n > 1 {
            number_attr(group, "height_m", h)?;
        } else {
            string_attr(group, "coordinates", SINGLE_POINT)?;
        }
        if let Some(tau) = self.top_shear_stress_pa {
            number_attr(group, "top_shear_stress_pa", tau)?;
        }
        number_attr(group, "newton_iterations", self.iterations as u64)?;
        if let Some(checked) = &self.admissibility {
            write_admissibility(group, &checked.worst, checked.tolerance)?;
        }
        if let Some(estimate) = &self.error_estimate {
            write_error_estimate(group, estimate)?;
        }
        number_attr(group, "newton_last_update", self.last_update)?;
        let node = |name, units, long_name| Quantity {
            name,
            units,
            long_name,
            coordinates: HEIGHTS,
        };
        let y_bar: Vec<f64> = self.heights_m.iter().map(|y| y / h).collect();

        let one = [n];
        if n == 1 {
            dataset_with_units(group, &node("y", "m", SINGLE_POINT), &self.heights_m, &one)?;
        } else {
            dataset_with_units(
                group,
                &node("y", "m", "height above the bed"),
                &self.heights_m,
                &one,
            )?;
            dataset_with_units(
                group,
                &node("y_bar", "1", "height over layer height, y/h"),
                &y_bar,
                &one,
            )?;
        }
        if !self.velocity_m_s.is_empty() {
            dataset_with_units(
                group,
                &node("v", "m/s", VELOCITY_LONG_NAME),
                &self.velocity_m_s,
                &one,
            )?;
        }
        if !self.pressure_pa.is_empty() {
            dataset_with_units(group, &node("p", "Pa", "pressure"), &self.pressure_pa, &one)?;
        }
        if !self.orientation.is_empty() {
            self.write_orientation(group, n)?;
        }
        if !self.shear_rate_per_s.is_empty() {
            self.write_faces(group, n)?;
        }
        write_dimensions(group, !self.orientation.is_empty())?;
        if !self.sensitivities.is_empty() {
            let all = group.create_group("sensitivities")?;
            for sensitivity in &self.sensitivities {
                sensitivity.write(&all, group, n)?;
            }
        }
        Ok(())
    }

    /// The face datasets of `/steady`.
    fn write_faces(&self, group: &hdf5::Group, n: usize) -> hdf5::Result<()> {
        let face = |name, units, long_name| Quantity {
            name,
            units,
            long_name,
            coordinates: FACE_HEIGHTS,
        };
        let faces = [n - 1];
        dataset_with_units(
            group,
            &face("y_face", "m", "height above the bed of the cell faces"),
            &self.face_heights_m,
            &faces,
        )?;
        dataset_with_units(
            group,
            &face("shear_rate", "1/s", "shear rate dv/dy at the faces"),
            &self.shear_rate_per_s,
            &faces,
        )?;
        dataset_with_units(
            group,
            &face("inertia_number", "1", "inertia number I at the faces"),
            &self.inertia_number,
            &faces,
        )?;
        Ok(())
    }

    /// The orientation datasets of `/steady`.
    fn write_orientation(&self, group: &hdf5::Group, n: usize) -> hdf5::Result<()> {
        let node = |name, units, long_name| Quantity {
            name,
            units,
            long_name,
            coordinates: HEIGHTS,
        };
        let inv: Vec<_> = self.orientation.iter().map(invariants).collect();
        let matrices = row_major_matrices(&self.orientation);
        let theta: Vec<f64> = inv.iter().map(|i| i.theta.to_degrees()).collect();
        let nematic: Vec<f64> = inv.iter().map(|i| i.nematic_order).collect();
        let ordering: Vec<f64> = inv.iter().map(|i| i.ordering).collect();
        let eigen: Vec<f64> = inv.iter().flat_map(|i| i.eigenvalues).collect();
        let one = [n];
        dataset_with_units(
            group,
            &node("A", "1", "orientation tensor"),
            &matrices,
            &[n, 3, 3],
        )?;
        let theta_ds = dataset_with_units(
            group,
            &node(
                "theta",
                "degree",
                "angle of the principal direction a_3 to the incline",
            ),
            &theta,
            &one,
        )?;
        string_attr(&theta_ds, "comment", &theta_nan_note())?;
        dataset_with_units(
            group,
            &node(
                "nematic_order",
                "1",
                "nematic order a_3 (largest eigenvalue of A)",
            ),
            &nematic,
            &one,
        )?;
        dataset_with_units(
            group,
            &node("ordering", "1", "ordering zeta"),
            &ordering,
            &one,
        )?;
        dataset_with_units(
            group,
            &node("eigenvalues", "1", "eigenvalues of A, ascending"),
            &eigen,
            &[n, 3],
        )?;
        Ok(())
    }
}

/// Make `y` and `y_face` (where present) the dimension scales of `/steady`,
/// add the tensor dimensions if it has an orientation, and attach every
/// dataset's dimensions in order (docs/output.md, "Dimensions").
fn write_dimensions(group: &hdf5::Group, orientation: bool) -> hdf5::Result<()> {
    use crate::dimensions::{
        attach_present, set_scale, tensor_dimensions, COLUMN, EIGENVALUE, ROW,
    };
    set_scale(&group.dataset(HEIGHTS)?, HEIGHTS)?;
    if group.link_exists(FACE_HEIGHTS) {
        set_scale(&group.dataset(FACE_HEIGHTS)?, FACE_HEIGHTS)?;
    }
    if orientation {
        tensor_dimensions(group, true)?;
    }
    let node: &[&str] = &[HEIGHTS];
    let face: &[&str] = &[FACE_HEIGHTS];
    attach_present(
        group,
        &[
            ("y_bar", node),
            ("v", node),
            ("p", node),
            ("A", &[HEIGHTS, ROW, COLUMN]),
            ("theta", node),
            ("nematic_order", node),
            ("ordering", node),
            ("eigenvalues", &[HEIGHTS, EIGENVALUE]),
            ("shear_rate", face),
            ("inertia_number", face),
        ],
    )
}

/// Create `path` through a temporary file filled by `fill`; publish it only
/// if `fill` succeeded.
pub(crate) fn write_atomically(
    path: &Path,
    force: bool,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), OutputError> {
    if !force && path.exists() {
        return Err(OutputError::Exists(path.to_owned()));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(OutputError::NoDirectory(dir));
    }
    let hdf5_error = |source| OutputError::Hdf5 {
        path: path.to_owned(),
        source,
    };
    // Replacing a file another process holds open would pull it from under
    // that process: refuse, before and after the (short) solve's write.
    if force {
        refuse_if_in_use(path)?;
    }
    let (tmp, file) = create_temporary(path).map_err(hdf5_error)?;
    let filled = fill(&file).and_then(|()| file.close());
    let published = filled
        .map_err(hdf5_error)
        .and_then(|()| {
            if force {
                refuse_if_in_use(path)
            } else {
                Ok(())
            }
        })
        .and_then(|()| publish(&tmp, path, force));
    if published.is_err() {
        // Best effort: the temporary file is ours and incomplete.
        let _ = std::fs::remove_file(&tmp);
    }
    published
}

/// A new file next to `path`: `<path>.tmp`, or `<path>.<pid>.<k>.tmp` if
/// that name is taken (e.g. by a concurrent run).
fn create_temporary(path: &Path) -> hdf5::Result<(PathBuf, hdf5::File)> {
    let base = path.as_os_str().to_owned();
    let candidates = std::iter::once(".tmp".to_owned())
        .chain((0..100).map(|k| format!(".{}.{k}.tmp", std::process::id())));
    let mut last = None;
    for suffix in candidates {
        let mut name = base.clone();
        name.push(&suffix);
        let tmp = PathBuf::from(name);
        match hdf5::File::create_excl(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| hdf5::Error::from("no temporary file name available")))
}

/// Move the finished temporary file to `path`: without `force` through a
/// hard link, which fails atomically if `path` appeared meanwhile.
fn publish(tmp: &Path, path: &Path, force: bool) -> Result<(), OutputError> {
    let io_error = |source| OutputError::Io {
        path: path.to_owned(),
        source,
    };
    if force {
        return std::fs::rename(tmp, path).map_err(io_error);
    }
    match std::fs::hard_link(tmp, path) {
        Ok(()) => std::fs::remove_file(tmp).map_err(io_error),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            Err(OutputError::Exists(path.to_owned()))
        }
        // No hard links on this file system: check, then rename.
        Err(_) if path.exists() => Err(OutputError::Exists(path.to_owned())),
        Err(_) => std::fs::rename(tmp, path).map_err(io_error),
    }
}
