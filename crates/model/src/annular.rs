//! The annular shear cell's loads and kinematics (docs/model.md Sec. 13): the
//! gap between a turning inner cylinder of radius `R_i` and a fixed outer
//! one `R_o = R_i + h`, on a grid that runs inward from the outer wall,
//! `y = R_o − r` ([`orientation::Cylinder`]).
//!
//! The orientation and the rheology see the simple shear of rate
//! `v'_s = −r d(v/r)/dr = r dω/dy` in the layer's slots `x = e_θ`, `y = −e_r`
//! (Eq. 13.2), so a [`crate::Layer`] reuses every discrete relation of the
//! plane cell; what differs is here: the wall stress falls as `r⁻²`
//! (Eq. 13.7), and the velocity is `r ω` with `ω` integrated over the faces.

use crate::StaticZone;
use orientation::Cylinder;

/// `σ_xy(r) = τ_i R_i²/r²` (Pa), Eq. (13.7): the steady shear stress at
/// radius `r` (m) for the inner wall's stress `τ_i` (Pa).
pub fn shear_stress(inner_radius: f64, r: f64, inner_shear_stress: f64) -> f64 {
    let ratio = inner_radius / r;
    inner_shear_stress * ratio * ratio
}

/// Node velocities `v_i = r_i ω_i` (m/s) of face rates `v'_s` (1/s), from the
/// outer wall's velocity `v_0` (m/s): `ω_{i+1} = ω_i + v'_{s,i+1/2}
/// Δ_{i+1/2}/r_{i+1/2}` (the midpoint rule for `dω/dy = v'_s/r`, Sec. 13.7).
pub fn velocity_from_shear(
    cylinder: &Cylinder,
    widths: &[f64],
    outer_velocity: f64,
    shear: &[f64],
) -> Vec<f64> {
    let radii = cylinder.node_radii();
    let mut omega = outer_velocity / radii[0];
    let mut v = Vec::with_capacity(shear.len() + 1);
    v.push(outer_velocity);
    for (f, (s, w)) in shear.iter().zip(widths).enumerate() {
        omega += s * w / cylinder.face_radii()[f];
        v.push(radii[f + 1] * omega);
    }
    v
}

/// Face rates `v'_s = r_{i+1/2} (ω_{i+1} − ω_i)/Δ_{i+1/2}` (1/s) of node
/// velocities (m/s), the inverse of [`velocity_from_shear`]. A rigid
/// rotation `v = Ω r` has none.
pub fn shear_from_velocity(cylinder: &Cylinder, widths: &[f64], v: &[f64]) -> Vec<f64> {
    let radii = cylinder.node_radii();
    v.windows(2)
        .zip(widths)
        .enumerate()
        .map(|(f, (p, w))| cylinder.face_radii()[f] * (p[1] / radii[f + 1] - p[0] / radii[f]) / w)
        .collect()
}

/// The yield radius of the isotropic law (m), `r_c = R_i (√2 τ_i/(φ μ_s P))^½`,
/// where the friction `μ = √2 σ_xy/(φ P)` falls to `μ_s` (Sec. 13.6); `∞`
/// for `μ_s = 0`. The gap flows throughout when `r_c > R_o`.
pub fn yield_radius(
    inner_radius: f64,
    inner_shear_stress: f64,
    normal_stress: f64,
    phi: f64,
    mu_s: f64,
) -> f64 {
    if mu_s <= 0.0 {
        return f64::INFINITY;
    }
    inner_radius
        * (std::f64::consts::SQRT_2 * inner_shear_stress / (phi * mu_s * normal_stress)).sqrt()
}

/// The yield radius `r_c` (m) of a steady state's static zone, Eq. (13.9):
/// `R_o − y_c` with `y_c` the edge of the static zone nearest the inner
/// cylinder (the largest end of its intervals, the grid running inward from
/// the outer wall at `R_o`, m); `None` when the whole gap flows.
pub fn yield_radius_of(zone: &StaticZone, outer_radius: f64) -> Option<f64> {
    zone.intervals()
        .iter()
        .map(|&(_, end)| end)
        .reduce(f64::max)
        .map(|y| outer_radius - y)
}

/// The centripetal number `Ce = ρ U² (R_o² − R_i²)/(2 R_i² P)` (1), Eq. (13.8):
/// a bound on the relative change of the radial load that the neglected
/// centripetal term would make.
pub fn centripetal_number(
    bulk_density: f64,
    inner_speed: f64,
    inner_radius: f64,
    outer_radius: f64,
    normal_stress: f64,
) -> f64 {
    bulk_density
        * inner_speed
        * inner_speed
        * (outer_radius * outer_radius - inner_radius * inner_radius)
        / (2.0 * inner_radius * inner_radius * normal_stress)
}
