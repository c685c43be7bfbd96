//! The `geometry` section: what shears the grains (an incline, a plane
//! Couette cell, an annular cell or a homogeneous flow), and the checks of
//! its fields: the fields of the other kinds refused, the layer's height, an
//! incline's slope, a Couette cell's top wall, an annular cell's inner
//! cylinder, a homogeneous flow's velocity gradient and start.

use super::orientation_spec::Bed;
use super::validate::{absent, exactly_one, finite, in_open, invalid, positive, Check, Either};
use model::schedule::TimeTable;
use model::{CouetteDrive, Drive, DriveTarget};
use nalgebra::Matrix3;
use orientation::SymTensor;
use serde::{Deserialize, Serialize};

/// `geometry`: what shears the grains. The fields that apply depend on `kind`;
/// the others must be absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// `incline` (default), `couette`, `chute` or `homogeneous`.
    #[serde(default)]
    pub kind: GeometryKind,
    /// Layer height `h` (m): an incline's depth, a Couette cell's gap (alias
    /// `gap_m`), a chute's width `W` (alias `width_m`); exactly one of this
    /// and `height_diameters`.
    #[serde(
        default,
        alias = "gap_m",
        alias = "width_m",
        skip_serializing_if = "Option::is_none"
    )]
    pub height_m: Option<f64>,
    /// Layer height in grain diameters, `h/d` (aliases `gap_diameters`,
    /// `width_diameters`).
    #[serde(
        default,
        alias = "gap_diameters",
        alias = "width_diameters",
        skip_serializing_if = "Option::is_none"
    )]
    pub height_diameters: Option<f64>,
    /// Incline: slope angle `γ` (degrees), `0 < γ < 90`; exactly one of
    /// this and `slope_deg_schedule`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_deg: Option<f64>,
    /// Incline, `rodflow run` only: the slope over time (degrees, each in
    /// `(0, 90)`; docs/model.md Sec. 6.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_deg_schedule: Option<ScheduleSpec>,
    /// Couette: normal stress `P` on the top wall (Pa), `> 0`; chute: the
    /// normal stress on both walls; annular: the confining normal stress on
    /// the outer wall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stress_pa: Option<f64>,
    /// Annular: the inner cylinder's radius `R_i` (m), `> 0`; the outer one
    /// is `R_i` plus the gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_radius_m: Option<f64>,
    /// Annular: the inner cylinder's surface speed `U` (m/s), `> 0`; exactly
    /// one of this and `inner_wall_shear_stress_pa`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_wall_speed_m_s: Option<f64>,
    /// Annular: the shear stress `τ_i` the inner cylinder exerts on the
    /// grains (Pa), `> 0`: a torque per unit height `2π R_i² τ_i`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_wall_shear_stress_pa: Option<f64>,
    /// Couette: speed of the top wall `U` (m/s), `> 0`; exactly one of this
    /// and `top_wall_shear_stress_pa`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_wall_speed_m_s: Option<f64>,
    /// Couette: shear stress on the top wall `τ` (Pa), `> 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_wall_shear_stress_pa: Option<f64>,
    /// Couette (annular: the inner cylinder), `rodflow run` only: the top
    /// wall's drive (its speed or its shear stress) over time, as a dimensionless factor `s(t)` of the
    /// given value (`−1` reverses it, `0` stops it; docs/model.md Sec. 6.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_scale_schedule: Option<ScheduleSpec>,
    /// Homogeneous: a named flow (with `rate_per_s`); exactly one of this and
    /// `velocity_gradient_per_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<NamedFlowSpec>,
    /// Homogeneous: the rate of the named flow (1/s), `> 0`: `L_xy` of the
    /// simple shear, the stretching rate `∂v_x/∂x` of the extensions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_per_s: Option<f64>,
    /// Homogeneous: the velocity gradient `L_ij = ∂v_i/∂x_j` (1/s), rows `i`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_gradient_per_s: Option<[[f64; 3]; 3]>,
    /// Homogeneous: the orientation at `t = 0` (default `"isotropic"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_orientation: Option<Bed>,
    /// Homogeneous, `rodflow run` only: the velocity gradient's scale over
    /// time, `L(t) = s(t) L` (a shear start-up, stop or reversal;
    /// docs/model.md Sec. 6.1). Without it, `s = 1`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_scale_schedule: Option<ScheduleSpec>,
}

/// A value over time: linear between the points, constant before the
/// first and after the last; a time given twice is a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSpec {
    /// The times (s), `>= 0`, not decreasing, none more than twice.
    pub times_s: Vec<f64>,
    /// The value at each time.
    pub values: Vec<f64>,
}

impl ScheduleSpec {
    /// The table, or the error naming `field` and the rule that fails.
    pub fn table(&self, field: &str) -> Check<TimeTable> {
        TimeTable::new(self.times_s.clone(), self.values.clone()).map_err(|rule| {
            invalid(
                field,
                format!("times_s {:?}, values {:?}", self.times_s, self.values),
                rule,
            )
        })
    }
}

/// `geometry.kind`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeometryKind {
    /// Gravity down a slope, a free surface on top (Sec. 4 of the paper).
    #[default]
    Incline,
    /// Plane shear between a fixed bottom wall and a moving top wall, gravity off.
    Couette,
    /// Grains falling under gravity between two vertical walls at rest
    /// (docs/model.md Sec. 12).
    Chute,
    /// Shear between a turning inner cylinder and a fixed outer one, gravity
    /// off (docs/model.md Sec. 13).
    Annular,
    /// No space: the orientation law alone in a constant velocity gradient.
    Homogeneous,
}

impl GeometryKind {
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            GeometryKind::Incline => "incline",
            GeometryKind::Couette => "couette",
            GeometryKind::Chute => "chute",
            GeometryKind::Annular => "annular",
            GeometryKind::Homogeneous => "homogeneous",
        }
    }
}

/// `geometry.flow`: a named homogeneous flow (stretching along `x`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedFlowSpec {
    /// `L = γ̇ i⊗j` (`v = γ̇ y i`).
    SimpleShear,
    /// `L = ε̇ diag(1, −1, 0)`.
    PlanarExtension,
    /// `L = ε̇ diag(1, −1/2, −1/2)`.
    UniaxialExtension,
}

impl NamedFlowSpec {
    /// The velocity gradient at `rate` (1/s).
    pub fn velocity_gradient(self, rate: f64) -> Matrix3<f64> {
        match self {
            NamedFlowSpec::SimpleShear => orientation::unit_simple_shear() * rate,
            NamedFlowSpec::PlanarExtension => Matrix3::from_diagonal(&[rate, -rate, 0.0].into()),
            NamedFlowSpec::UniaxialExtension => {
                Matrix3::from_diagonal(&[rate, -0.5 * rate, -0.5 * rate].into())
            }
        }
    }
}

/// A moving wall's drive: exactly one of its speed (m/s) and its shear
/// stress (Pa), each `> 0`, given as (field, value).
fn driven_wall(speed: (&str, Option<f64>), stress: (&str, Option<f64>)) -> Check<CouetteDrive> {
    Ok(match exactly_one(speed, stress)? {
        Either::First(u) => CouetteDrive::Speed(positive(speed.0, u)?),
        Either::Second(t) => CouetteDrive::ShearStress(positive(stress.0, t)?),
    })
}

impl Geometry {
    /// A Couette cell's top wall: its normal stress (Pa) and its drive.
    pub(super) fn couette_loads(&self) -> Check<(f64, CouetteDrive)> {
        let p =
            self.normal_stress("a Couette cell needs the normal stress on its top wall, > 0")?;
        let drive = driven_wall(
            ("geometry.top_wall_speed_m_s", self.top_wall_speed_m_s),
            (
                "geometry.top_wall_shear_stress_pa",
                self.top_wall_shear_stress_pa,
            ),
        )?;
        Ok((p, drive))
    }

    /// A chute's normal stress on its walls `P` (Pa), `> 0`.
    pub(super) fn chute_normal_stress(&self) -> Check<f64> {
        self.normal_stress("a chute needs the normal stress on its walls, > 0")
    }

    /// `geometry.normal_stress_pa` (Pa), `> 0`; `missing` says why it is needed.
    fn normal_stress(&self, missing: &str) -> Check<f64> {
        let p = self
            .normal_stress_pa
            .ok_or_else(|| invalid("geometry.normal_stress_pa", "missing", missing))?;
        positive("geometry.normal_stress_pa", p)
    }

    /// An annular cell's loads: the inner radius `R_i` (m), the confining
    /// normal stress `P` (Pa) and the inner cylinder's drive.
    pub(super) fn annular_loads(&self, gap: f64) -> Check<(f64, f64, CouetteDrive)> {
        let radius = self.inner_radius_m.ok_or_else(|| {
            invalid(
                "geometry.inner_radius_m",
                "missing",
                "an annular cell needs the inner cylinder's radius, > 0",
            )
        })?;
        let radius = positive("geometry.inner_radius_m", radius)?;
        // The cell's curvature h/R_i: beyond 1e6 the outer radius R_i + h
        // rounds away the gap's resolution.
        if gap / radius > 1e6 {
            return Err(invalid(
                "geometry.inner_radius_m",
                radius.to_string(),
                format!("must be at least 1e-6 of the gap ({gap} m)"),
            ));
        }
        let p = self.normal_stress(
            "an annular cell needs the confining normal stress on its outer wall, > 0",
        )?;
        let drive = driven_wall(
            ("geometry.inner_wall_speed_m_s", self.inner_wall_speed_m_s),
            (
                "geometry.inner_wall_shear_stress_pa",
                self.inner_wall_shear_stress_pa,
            ),
        )?;
        Ok((radius, p, drive))
    }

    /// The layer height `h` (m), given in metres or in grain diameters
    /// `diameter` (m).
    pub(super) fn height(&self, diameter: f64) -> Check<f64> {
        let given = exactly_one(
            ("geometry.height_m", self.height_m),
            ("geometry.height_diameters", self.height_diameters),
        )?;
        match given {
            Either::First(h) => positive("geometry.height_m", h),
            Either::Second(n) => Ok(positive("geometry.height_diameters", n)? * diameter),
        }
    }

    /// Refuse the fields of the other kinds.
    pub(super) fn check_fields(&self, kind: GeometryKind) -> Check<()> {
        let why = format!("not a field of a {} geometry", kind.name());
        if kind != GeometryKind::Incline {
            absent("geometry.slope_deg", &self.slope_deg, &why)?;
            absent(
                "geometry.slope_deg_schedule",
                &self.slope_deg_schedule,
                &why,
            )?;
        }
        if !matches!(
            kind,
            GeometryKind::Couette | GeometryKind::Chute | GeometryKind::Annular
        ) {
            absent("geometry.normal_stress_pa", &self.normal_stress_pa, &why)?;
        }
        if kind != GeometryKind::Annular {
            absent("geometry.inner_radius_m", &self.inner_radius_m, &why)?;
            absent(
                "geometry.inner_wall_speed_m_s",
                &self.inner_wall_speed_m_s,
                &why,
            )?;
            absent(
                "geometry.inner_wall_shear_stress_pa",
                &self.inner_wall_shear_stress_pa,
                &why,
            )?;
        }
        if kind != GeometryKind::Couette {
            absent(
                "geometry.top_wall_speed_m_s",
                &self.top_wall_speed_m_s,
                &why,
            )?;
            absent(
                "geometry.top_wall_shear_stress_pa",
                &self.top_wall_shear_stress_pa,
                &why,
            )?;
        }
        if kind != GeometryKind::Couette && kind != GeometryKind::Annular {
            absent(
                "geometry.drive_scale_schedule",
                &self.drive_scale_schedule,
                &why,
            )?;
        }
        if kind != GeometryKind::Homogeneous {
            absent("geometry.flow", &self.flow, &why)?;
            absent("geometry.rate_per_s", &self.rate_per_s, &why)?;
            absent(
                "geometry.velocity_gradient_per_s",
                &self.velocity_gradient_per_s,
                &why,
            )?;
            absent(
                "geometry.initial_orientation",
                &self.initial_orientation,
                &why,
            )?;
            absent(
                "geometry.rate_scale_schedule",
                &self.rate_scale_schedule,
                &why,
            )?;
        } else {
            absent("geometry.height_m", &self.height_m, &why)?;
            absent("geometry.height_diameters", &self.height_diameters, &why)?;
        }
        Ok(())
    }

    /// An incline's slope `γ` (rad), given in degrees in `(0, 90)`, and its
    /// change in time if it has one: the slope at `t = 0` is then the
    /// table's first value.
    pub(super) fn slope_rad(&self) -> Check<(f64, Option<Drive>)> {
        match (self.slope_deg, &self.slope_deg_schedule) {
            (Some(slope), None) => Ok((
                in_open("geometry.slope_deg", slope, 0.0, 90.0)?.to_radians(),
                None,
            )),
            (None, Some(spec)) => {
                let field = "geometry.slope_deg_schedule";
                let degrees = spec.table(field)?;
                for &v in degrees.values() {
                    in_open(&format!("{field}.values"), v, 0.0, 90.0)?;
                }
                let radians: Vec<f64> = spec.values.iter().map(|v| v.to_radians()).collect();
                let table = TimeTable::new(spec.times_s.clone(), radians)
                    .expect("the degrees made a table");
                let slope = table.at(0.0);
                let drive = Drive {
                    target: DriveTarget::Slope,
                    table,
                };
                Ok((slope, Some(drive)))
            }
            (None, None) => Err(invalid(
                "geometry.slope_deg",
                "missing",
                "an incline needs its slope, in (0, 90) degrees (or geometry.slope_deg_schedule)",
            )),
            (Some(slope), Some(_)) => Err(invalid(
                "geometry.slope_deg_schedule",
                format!("given with slope_deg = {slope}"),
                "geometry.slope_deg is also given: give exactly one",
            )),
        }
    }

    /// A Couette cell's drive over time, if it has one.
    pub(super) fn wall_drive(&self) -> Check<Option<Drive>> {
        self.drive_scale_schedule
            .as_ref()
            .map(|spec| {
                Ok(Drive {
                    target: DriveTarget::WallScale,
                    table: spec.table("geometry.drive_scale_schedule")?,
                })
            })
            .transpose()
    }

    /// A homogeneous flow's velocity gradient `L` (1/s): a named flow at its
    /// rate, or `L` in full, finite, traceless (the flow is incompressible)
    /// and not zero.
    pub(super) fn velocity_gradient(&self) -> Check<Matrix3<f64>> {
        match (self.flow, self.velocity_gradient_per_s) {
            (Some(flow), None) => {
                let rate = self.rate_per_s.ok_or_else(|| {
                    invalid("geometry.rate_per_s", "missing", "a named flow needs its rate, > 0")
                })?;
                Ok(flow.velocity_gradient(positive("geometry.rate_per_s", rate)?))
            }
            (None, Some(m)) => {
                absent("geometry.rate_per_s", &self.rate_per_s, "the velocity gradient is given in full")?;
                for (i, row) in m.iter().enumerate() {
                    for (j, &x) in row.iter().enumerate() {
                        finite(&format!("geometry.velocity_gradient_per_s[{i}][{j}]"), x)?;
                    }
                }
                let l = Matrix3::from_fn(|i, j| m[i][j]);
                if l.trace().abs() > 1e-9 * l.amax().max(f64::MIN_POSITIVE) {
                    return Err(invalid(
                        "geometry.velocity_gradient_per_s",
                        format!("{m:?}"),
                        format!(
                            "must be traceless (the flow is incompressible), but tr L = {:e} 1/s",
                            l.trace()
                        ),
                    ));
                }
                if l.amax() == 0.0 {
                    return Err(invalid(
                        "geometry.velocity_gradient_per_s",
                        format!("{m:?}"),
                        "must not be zero: nothing would move",
                    ));
                }
                Ok(l)
            }
            (None, None) => Err(invalid(
                "geometry.flow",
                "missing",
                "give exactly one of geometry.flow (with rate_per_s) or geometry.velocity_gradient_per_s",
            )),
            (Some(f), Some(_)) => Err(invalid(
                "geometry.velocity_gradient_per_s",
                format!("{f:?}"),
                "geometry.flow is also given: give exactly one",
            )),
        }
    }

    /// A homogeneous flow's orientation at `t = 0` (isotropic when absent).
    pub(super) fn initial_tensor(&self) -> Check<SymTensor> {
        match &self.initial_orientation {
            Some(b) => b.checked_at("geometry.initial_orientation"),
            None => Ok(SymTensor::isotropic()),
        }
    }
}
