//! Steady result files: the `/steady` group (layout: docs/output.md).
//!
//! A steady file is written under a staging name in the target directory
//! (`publish.rs`) and renamed into place only when complete, so a failed
//! run never leaves a (partial) result file; an existing file is kept
//! unless `force` is set.

use crate::attributes::*;
use crate::described::{Attribute, Described, Value, Variable};
use crate::dimensions::{tensor_coordinates, COLUMN, EIGENVALUE, ROW};
use crate::in_use::read_back;
use crate::publish::write_atomically;
use crate::render::write_group;
use crate::OutputError;
use model::accuracy::ErrorEstimate;
use model::admissibility::Checked;
use model::measures::BoundaryLayer;
use model::StaticZone;
use orientation::{invariants, SymTensor};
use std::path::Path;

/// A steady solution, in plain arrays, as written to `/steady`.
///
/// A field a scene does not have is an empty array and its datasets are not
/// written: no orientation when `physics.orientation` is off; only the
/// orientation (at a single point, `y = [0]`) for a homogeneous scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyProfiles {
    /// `incline`, `couette`, `chute` or `homogeneous` (the `/steady` attribute `geometry`).
    pub geometry: String,
    /// Node heights `y` above the bed (m), from 0 to `h`; `[0]` for a homogeneous scene.
    pub heights_m: Vec<f64>,
    /// An annular cell's outer radius `R_o` (m): the nodes' radii are
    /// `r = R_o − y` (the variable `r`, docs/model.md Sec. 13.1).
    pub outer_radius_m: Option<f64>,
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
    /// The static zone (a chute's plug), if the geometry admits one: its
    /// edges and width, and how its orientation was obtained, as
    /// attributes of `/steady`.
    pub static_zone: Option<StaticZone>,
}

/// How the steady solver obtains the orientation inside a static zone,
/// the `/steady` attribute `static_zone_orientation`.
pub const STATIC_ZONE_ORIENTATION: &str =
    "linear in y between the static zone's edge nodes (d2A/dy2 = 0, docs/model.md Eq. (12.8)), \
     and uniform at its edge node's value where it reaches a wall (dA/dy = 0 there: the wall's \
     jump flux vanishes with the rate, docs/model.md Eq. (13.10)): with no shear there the \
     equations leave it undetermined; a transient run keeps instead the orientation the grains \
     had when they stopped";

/// The attributes of a static zone: its first start, last end and total
/// width (m), the count of its nodes and how its orientation was obtained;
/// `static_zone_width_m = 0` and no edges when the zone is empty.
fn static_zone_attributes(zone: &StaticZone) -> Vec<Attribute> {
    let mut list = Vec::new();
    if let (Some(first), Some(last)) = (zone.intervals().first(), zone.intervals().last()) {
        list.push(("static_zone_start_m".to_owned(), Value::Real(first.0)));
        list.push(("static_zone_end_m".to_owned(), Value::Real(last.1)));
    }
    list.push(("static_zone_width_m".to_owned(), Value::Real(zone.width())));
    list.push((
        "static_zone_nodes".to_owned(),
        Value::Count(zone.static_nodes().len() as u64),
    ));
    list.push(text("static_zone_orientation", STATIC_ZONE_ORIENTATION));
    list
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
    // Checks that the arrays fit together.
    let described = describe_steady_file(scenario_json, profiles, layer)?;
    let n = profiles.heights_m.len();
    write_atomically(path, force, |file| {
        write_attributes(file, &described.attributes)?;
        described
            .groups
            .iter()
            .try_for_each(|g| write_group(file, g).map(|_| ()))
    })?;
    read_back(path, "steady", "steady", HEIGHTS, n)
}

/// A steady file as data: the root attributes (the scenario, the version,
/// `status = "steady"`, the boundary layer's resolution if given) and the
/// `/steady` group; an error if the profiles do not fit together, as for
/// [`write_steady`].
pub fn describe_steady_file(
    scenario_json: &str,
    profiles: &SteadyProfiles,
    layer: Option<&BoundaryLayer>,
) -> Result<Described, OutputError> {
    profiles.check()?;
    let mut root = Described::named("/");
    root.attributes = root_attribute_list(scenario_json, "steady");
    if let Some(layer) = layer {
        root.attributes.extend(boundary_layer_attributes(layer));
    }
    root.groups.push(profiles.describe());
    Ok(root)
}
/// Write the `/steady` group of `profiles` into an open file, at `path`
/// for the errors (used by the transient writer after a steady ending so
/// that the steady solver's result sits beside the time history).
pub fn write_steady_group(
    file: &hdf5::File,
    path: &Path,
    profiles: &SteadyProfiles,
) -> Result<(), OutputError> {
    profiles.check()?;
    profiles
        .write_group(file)
        .map_err(|source| OutputError::Hdf5 {
            path: path.to_owned(),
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
    /// The group `/steady/sensitivities/<parameter>`, whose variables have
    /// the dimensions of `/steady`.
    fn describe(&self, n: usize) -> Described {
        // UDUNITS spelling of the field's units per the parameter's. Units
        // divide left to right, so a compound parameter unit goes in
        // parentheses (`m/s` per `m/s` is `m/s/(m/s)`, not `m/s/m/s`).
        let per = |units: &str| {
            let p = match self.parameter_units.as_str() {
                p if p.contains('/') || p.contains(' ') => format!("({p})"),
                p => p.to_owned(),
            };
            match (units, p.as_str()) {
                (u, "1") => u.to_owned(),
                ("1", p) => format!("1/{p}"),
                (u, p) => format!("{u}/{p}"),
            }
        };
        let mut group = Described::named(&self.parameter);
        group.attributes = vec![
            text("parameter", &self.parameter),
            text("parameter_units", &self.parameter_units),
            ("value".to_owned(), Value::Real(self.value)),
        ];
        let matrices = row_major_matrices(&self.orientation);
        let series: [(&str, &str, &str, &[f64]); 6] = [
            ("v", "m/s", "velocity", &self.velocity),
            ("p", "Pa", "pressure", &self.pressure),
            ("A", "1", "orientation tensor", &matrices),
            ("theta", "degree", "angle theta of a_3", &self.theta_deg),
            (
                "nematic_order",
                "1",
                "nematic order a_3",
                &self.nematic_order,
            ),
            ("ordering", "1", "ordering zeta", &self.ordering),
        ];
        for (name, units, what, data) in series {
            if data.is_empty() {
                continue;
            }
            let long_name = format!(
                "derivative of the {what} with respect to {}",
                self.parameter
            );
            let quantity = Quantity {
                name,
                units: &per(units),
                long_name: &long_name,
                coordinates: HEIGHTS,
            };
            group.variables.push(if name == "A" {
                tensor_variable(&quantity, data, n)
            } else {
                node_variable(&quantity, data)
            });
        }
        group
    }
}

/// A text attribute.
fn text(name: &str, value: &str) -> Attribute {
    (name.to_owned(), Value::Text(value.to_owned()))
}

/// A variable over the nodes (or faces) `[coordinates]` of `quantity`.
fn node_variable(quantity: &Quantity, data: &[f64]) -> Variable {
    real_variable(
        quantity,
        &[quantity.coordinates],
        vec![data.len()],
        data.to_vec(),
    )
}

/// A tensor over the nodes `[y, i, j]`.
fn tensor_variable(quantity: &Quantity, data: &[f64], n: usize) -> Variable {
    real_variable(
        quantity,
        &[HEIGHTS, ROW, COLUMN],
        vec![n, 3, 3],
        data.to_vec(),
    )
}

const HEIGHTS: &str = "y";
const FACE_HEIGHTS: &str = "y_face";

impl SteadyProfiles {
    /// Node count, after checking that all arrays fit together.
    pub fn check(&self) -> Result<usize, OutputError> {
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
        write_group(parent, &self.describe()).map(|_| ())
    }

    /// The `/steady` group as data (docs/output.md): what [`write_steady`]
    /// writes. The arrays must fit together ([`Self::check`], which
    /// [`describe_steady_file`] and every writer call first).
    pub(crate) fn describe(&self) -> Described {
        let n = self.heights_m.len();
        let mut group = Described::named("steady");
        let (height, coordinates) = height_coordinates(&self.heights_m);
        let attributes = &mut group.attributes;
        attributes.push(text("geometry", &self.geometry));
        attributes.push(height);
        if let Some(outer) = self.outer_radius_m {
            let gap = self.heights_m[n - 1];
            attributes.push(("outer_radius_m".to_owned(), Value::Real(outer)));
            attributes.push(("inner_radius_m".to_owned(), Value::Real(outer - gap)));
        }
        if let Some(tau) = self.top_shear_stress_pa {
            attributes.push(("top_shear_stress_pa".to_owned(), Value::Real(tau)));
        }
        attributes.push((
            "newton_iterations".to_owned(),
            Value::Count(self.iterations as u64),
        ));
        if let Some(zone) = &self.static_zone {
            attributes.extend(static_zone_attributes(zone));
            // An annular cell's yield radius, Eq. (13.9), where it has a static zone.
            if let Some(r) = self
                .outer_radius_m
                .and_then(|outer| model::annular::yield_radius_of(zone, outer))
            {
                attributes.push(("yield_radius_m".to_owned(), Value::Real(r)));
            }
        }
        if let Some(checked) = &self.admissibility {
            attributes.extend(admissibility_attributes(&checked.worst, checked.tolerance));
        }
        if let Some(estimate) = &self.error_estimate {
            let names: Vec<String> = attributes.iter().map(|(n, _)| n.clone()).collect();
            let has = |name: &str| names.iter().any(|a| a == name);
            attributes.extend(error_estimate_attributes(estimate, has));
        }
        attributes.push((
            "newton_last_update".to_owned(),
            Value::Real(self.last_update),
        ));
        let node = |name, units, long_name| Quantity {
            name,
            units,
            long_name,
            coordinates: HEIGHTS,
        };
        let variables = &mut group.variables;
        variables.extend(coordinates);
        if let Some(outer) = self.outer_radius_m {
            let radii: Vec<f64> = self.heights_m.iter().map(|y| outer - y).collect();
            variables.push(node_variable(
                &node("r", "m", "radius, r = R_o - y (annular cell)"),
                &radii,
            ));
        }
        if !self.velocity_m_s.is_empty() {
            variables.push(node_variable(
                &node("v", "m/s", VELOCITY_LONG_NAME),
                &self.velocity_m_s,
            ));
        }
        if !self.pressure_pa.is_empty() {
            variables.push(node_variable(
                &node("p", "Pa", "pressure"),
                &self.pressure_pa,
            ));
        }
        if !self.orientation.is_empty() {
            self.describe_orientation(variables, n);
        }
        if !self.shear_rate_per_s.is_empty() {
            self.describe_faces(variables);
        }
        if !self.orientation.is_empty() {
            variables.extend(tensor_coordinates(true));
        }
        if !self.sensitivities.is_empty() {
            let mut all = Described::named("sensitivities");
            all.groups = self.sensitivities.iter().map(|s| s.describe(n)).collect();
            group.groups.push(all);
        }
        group
    }

    /// The face variables of `/steady`.
    fn describe_faces(&self, variables: &mut Vec<Variable>) {
        let face = |name, units, long_name| Quantity {
            name,
            units,
            long_name,
            coordinates: FACE_HEIGHTS,
        };
        variables.push(node_variable(
            &face("y_face", "m", "height above the bed of the cell faces"),
            &self.face_heights_m,
        ));
        variables.push(node_variable(
            &face("shear_rate", "1/s", "shear rate dv/dy at the faces"),
            &self.shear_rate_per_s,
        ));
        variables.push(node_variable(
            &face("inertia_number", "1", "inertia number I at the faces"),
            &self.inertia_number,
        ));
    }

    /// The orientation variables of `/steady`.
    fn describe_orientation(&self, variables: &mut Vec<Variable>, n: usize) {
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
        variables.push(tensor_variable(
            &node("A", "1", "orientation tensor"),
            &matrices,
            n,
        ));
        variables.push(node_variable(
            &node(
                "theta",
                "degree",
                "angle of the principal direction a_3 to the incline",
            ),
            &theta,
        ));
        variables.push(node_variable(
            &node(
                "nematic_order",
                "1",
                "nematic order a_3 (largest eigenvalue of A)",
            ),
            &nematic,
        ));
        variables.push(node_variable(
            &node("ordering", "1", "ordering zeta"),
            &ordering,
        ));
        variables.push(real_variable(
            &node("eigenvalues", "1", "eigenvalues of A, ascending"),
            &[HEIGHTS, EIGENVALUE],
            vec![n, 3],
            eigen,
        ));
    }
}
