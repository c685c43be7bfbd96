//! What `rodflow check` reports beyond the scenario's numbers: the regime
//! of the bulk at a slope, the window of slopes that flow, an annular
//! cell's yield radius and centripetal number, and the size of the
//! transient system.

use model::Layer;
use orientation::SymTensor;
use rheology::FrictionLaw;
use rheology::{ShearDiagnosis, ShearRheology};
use rodflow_scenario::Scenario;

/// What the steady inversion gives at a slope, for a fixed orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// The demanded friction is at or below the static friction.
    Static,
    /// A steady flowing state exists.
    Flowing,
    /// No friction balances gravity: the layer accelerates.
    Runaway,
}

impl Regime {
    /// `static`, `flowing` or `runaway`.
    pub fn name(self) -> &'static str {
        match self {
            Regime::Static => "static",
            Regime::Flowing => "flowing",
            Regime::Runaway => "runaway",
        }
    }
}

/// The regime at slope `gamma` (rad) for orientation `a`.
pub fn regime(rheology: &ShearRheology, gamma: f64, a: &SymTensor) -> Regime {
    match rheology.steady_friction(gamma.tan(), a) {
        Ok(_) => Regime::Flowing,
        Err(ShearDiagnosis::Static { .. }) => Regime::Static,
        Err(ShearDiagnosis::Runaway { .. }) => Regime::Runaway,
    }
}

/// The open range of slopes (rad) where a steady flow exists for the
/// orientation `a`, or `None` if there is none. Sampled on 0.1° steps, then
/// each edge refined by bisection; an end that reaches 0 or 90° is returned as
/// that bound.
pub fn flow_window(rheology: &ShearRheology, a: &SymTensor) -> Option<(f64, f64)> {
    const SAMPLES: usize = 900;
    let right_angle = std::f64::consts::FRAC_PI_2;
    let at = |k: usize| right_angle * k as f64 / SAMPLES as f64;
    let flows = |g: f64| regime(rheology, g, a) == Regime::Flowing;
    let first = (1..SAMPLES).find(|&k| flows(at(k)))?;
    let last = (first..SAMPLES).take_while(|&k| flows(at(k))).last()?;
    let lower = if first == 1 && flows(at(1) * 1e-6) {
        0.0
    } else {
        edge(&flows, at(first - 1).max(at(1) * 1e-6), at(first))
    };
    let upper = if last == SAMPLES - 1 {
        right_angle
    } else {
        edge(&flows, at(last + 1), at(last))
    };
    Some((lower, upper))
}

/// Bisection between `outside` (no flow) and `inside` (flow).
fn edge(flows: &impl Fn(f64) -> bool, mut outside: f64, mut inside: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (outside + inside);
        if flows(mid) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    0.5 * (outside + inside)
}

/// The transient system of a layer: its unknowns and Jacobian non-zeros.
pub fn transient_size(layer: &Layer, scenario: &Scenario) -> (usize, usize) {
    let sys = transient::system::System::new(layer, scenario.transient.regularisation_per_s);
    (sys.len(), sys.jacobian_nonzeros())
}

/// The numbers `rodflow check` reports for a layer scenario, computed once
/// for every front end (the CLI prints them, Python returns them).
#[derive(Clone, Debug)]
pub struct Report {
    /// The scenario's numbers in SI units.
    pub derived: rodflow_scenario::scenario::Derived,
    /// The slope as the scenario gives it (degree; its radians in
    /// `derived` would print 29.999999999999996), for an incline.
    pub slope_deg: Option<f64>,
    /// Unknowns of the transient system.
    pub unknowns: usize,
    /// Non-zeros of its Jacobian.
    pub jacobian_nonzeros: usize,
    /// The bulk orientation (the homogeneous equilibrium of the layer's
    /// shear), if the orientation evolves.
    pub bulk: Option<SymTensor>,
    /// Why there is no bulk orientation although the orientation evolves
    /// (the homogeneous law has no equilibrium in simple shear: rods
    /// without randomisation tumble).
    pub no_bulk: Option<String>,
    /// The open range of slopes (rad) where the bulk flows steadily, and
    /// the regime at the scenario's slope, for an incline with orientation.
    pub window: Option<(Option<(f64, f64)>, Regime)>,
    /// A chute's plug at the bulk orientation (the isotropic one when the
    /// orientation is off).
    pub plug: Option<Plug>,
    /// An annular cell's derived numbers.
    pub annular: Option<AnnularReport>,
}

/// A chute's plug for a uniform orientation (docs/model.md Eq. (12.7)):
/// where `|σ_xy| = ρ g |W/2 − y|` is below `t_c P`, `t_c` the yield stress
/// ratio ([`ShearRheology::yield_stress_ratio`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plug {
    /// The yield stress ratio `t_c` (1).
    pub yield_stress_ratio: f64,
    /// Half-width `t_c P/(ρ g)` (m), at most `W/2`.
    pub half_width_m: f64,
    /// Whether the plug fills the chute (`t_c P ≥ ρ g W/2`): no flow.
    pub jammed: bool,
}

/// The plug of a chute of width `width` (m), wall stress `p` (Pa), weight
/// `rho_g` (N/m³) for orientation `a`; `None` if it never yields.
pub fn plug(
    rheology: &ShearRheology,
    a: &SymTensor,
    width: f64,
    p: f64,
    rho_g: f64,
) -> Option<Plug> {
    let t = rheology.yield_stress_ratio(a)?;
    let half = t * p / rho_g;
    Some(Plug {
        yield_stress_ratio: t,
        half_width_m: half.min(0.5 * width),
        jammed: half >= 0.5 * width,
    })
}

/// The derived numbers of an annular cell (docs/model.md Sec. 13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnnularReport {
    /// Inner radius `R_i` (m).
    pub inner_radius_m: f64,
    /// Outer radius `R_o = R_i + h` (m).
    pub outer_radius_m: f64,
    /// The radius (m) where the isotropic friction `√2 τ_i R_i²/(r² φ P)`
    /// falls to `μ_s`, Eq. (13.9) (`∞` for `μ_s = 0`). The whole gap flows if
    /// it lies beyond `R_o`. Driven at a speed, `τ_i` is the isotropic
    /// steady solution's ([`AnnularReport::inner_shear_stress_isotropic_pa`]).
    pub yield_radius_isotropic_m: Option<f64>,
    /// For a cell driven at a speed: the inner wall's shear stress `τ_i`
    /// (Pa) of the isotropic steady solution (`η = 0`, no orientation) on
    /// the scenario's grid, which turns the inner cylinder at its speed; `None`
    /// if that solve fails (then no isotropic yield radius either).
    pub inner_shear_stress_isotropic_pa: Option<f64>,
    /// The same for the bulk orientation: where the stress ratio falls to
    /// `T_c = μ_s S/(1 − μ_s c)` of the bulk's factors (Sec. 4.3), if the
    /// orientation evolves and `1 − μ_s c > 0`.
    pub yield_radius_bulk_m: Option<f64>,
    /// For a cell driven at a speed: the centripetal number (13.8), the
    /// bound on the relative error of the neglected centripetal load.
    pub centripetal_number: Option<f64>,
}

/// The annular numbers of a layer, if it is an annular cell.
pub fn annular_report(layer: &Layer, bulk: Option<&SymTensor>) -> Option<AnnularReport> {
    let model::Geometry::Annular {
        inner_radius,
        normal_stress,
        drive,
    } = layer.geometry
    else {
        return None;
    };
    let outer = inner_radius + layer.height();
    let rheo = &layer.rheology;
    let mu_s = rheo.friction.static_friction();
    let iso;
    let (mut at_bulk, mut ce, mut tau_iso) = (None, None, None);
    let yield_radius = |tau: f64| {
        model::annular::yield_radius(inner_radius, tau, normal_stress, rheo.anisotropy.phi, mu_s)
    };
    match drive {
        model::CouetteDrive::ShearStress(tau) => {
            iso = Some(yield_radius(tau));
            at_bulk = bulk.and_then(|a| {
                let (s, _) = rheo.shear_factor(std::f64::consts::FRAC_1_SQRT_2, a);
                let (c, _) = rheo.normal_factor(std::f64::consts::FRAC_1_SQRT_2, a);
                let t_c = mu_s * s / (1.0 - mu_s * c);
                (1.0 - mu_s * c > 0.0 && s > 0.0).then(|| {
                    if t_c == 0.0 {
                        f64::INFINITY
                    } else {
                        inner_radius * (tau / (normal_stress * t_c)).sqrt()
                    }
                })
            });
        }
        model::CouetteDrive::Speed(u) => {
            tau_iso = isotropic_inner_shear_stress(layer);
            iso = tau_iso.map(yield_radius);
            ce = Some(model::annular::centripetal_number(
                layer.bulk_density,
                u,
                inner_radius,
                outer,
                normal_stress,
            ));
        }
    }
    Some(AnnularReport {
        inner_radius_m: inner_radius,
        outer_radius_m: outer,
        yield_radius_isotropic_m: iso,
        yield_radius_bulk_m: at_bulk,
        inner_shear_stress_isotropic_pa: tau_iso,
        centripetal_number: ce,
    })
}

/// The inner wall's shear stress (Pa) of the isotropic steady solution of
/// an annular cell driven at a speed: `η = 0` with the orientation off, so
/// the velocity is the isotropic inversion integrated over the faces (its
/// static zone included, docs/model.md Sec. 13.6) and the secant on `τ_i`
/// is the only iteration. `None` if it fails.
fn isotropic_inner_shear_stress(layer: &Layer) -> Option<f64> {
    let iso = layer
        .at_time(0.0)
        .with_physics(model::Physics {
            orientation: false,
            velocity: model::VelocityField::Momentum,
        })
        .ok()?;
    steady::solve(&iso, &steady::NewtonOptions::default())
        .ok()?
        .top_shear_stress
}

/// The [`Report`] of a layer scenario; `None` for a homogeneous scene.
pub fn report(scenario: &Scenario) -> Result<Option<Report>, crate::Failure> {
    use crate::Failure;
    let input = |e: rodflow_scenario::ScenarioError| Failure::Input(e.to_string());
    let layer = match crate::Problem::of(scenario).map_err(input)? {
        crate::Problem::Homogeneous(_) => return Ok(None),
        crate::Problem::Layer(l) => l,
    };
    let derived = scenario.derived().map_err(input)?;
    let (unknowns, jacobian_nonzeros) = transient_size(&layer, scenario);
    let (bulk, no_bulk) = if derived.effects.orientation {
        match steady::bulk_orientation(&layer) {
            Ok(bulk) => (Some(bulk), None),
            Err(e) => (None, Some(e.to_string())),
        }
    } else {
        (None, None)
    };
    let window = match (bulk, derived.slope_rad) {
        (Some(bulk), Some(gamma)) => Some((
            flow_window(&derived.rheology, &bulk),
            regime(&derived.rheology, gamma, &bulk),
        )),
        _ => None,
    };
    let plug = derived.chute_normal_stress_pa.and_then(|p| {
        let a = bulk.unwrap_or_else(SymTensor::isotropic);
        let rho_g = derived.bulk_density_kg_m3 * derived.gravity_m_s2;
        plug(&derived.rheology, &a, derived.height_m, p, rho_g)
    });
    // A drive's derived numbers are those of its loads after the table's
    // last time, where a run can become steady (docs/model.md Sec. 6.1).
    let end_loads = match &layer.drive {
        Some(d) => layer.at_time(d.table.last_change()),
        None => (*layer).clone(),
    };
    let annular = annular_report(&end_loads, bulk.as_ref());
    Ok(Some(Report {
        plug,
        annular,
        derived,
        slope_deg: scenario.geometry.slope_deg,
        unknowns,
        jacobian_nonzeros,
        bulk,
        no_bulk,
        window,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rheology::{Anisotropy, Friction, JopLaw, PowerLaw};
    use std::f64::consts::SQRT_2;

    fn isotropic(friction: Friction) -> ShearRheology {
        ShearRheology {
            friction,
            anisotropy: Anisotropy { phi: 1.0, eta: 0.0 },
            diameter: 1e-3,
            solid_density: 2500.0,
        }
    }

    #[test]
    fn isotropic_window_is_exact() {
        // η = 0: μ = √2 tan γ, so the layer flows for tan γ > μ_s/√2 and,
        // with a saturating law, for tan γ < μ_2/√2.
        let a = SymTensor::isotropic();
        let power = isotropic(Friction::Power(PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0,
        }));
        let (lo, hi) = flow_window(&power, &a).unwrap();
        assert!((lo - (0.1 / SQRT_2).atan()).abs() < 1e-12, "{lo}");
        assert_eq!(hi, std::f64::consts::FRAC_PI_2);
        let jop = isotropic(Friction::Jop(JopLaw {
            mu_s: 0.38,
            mu_2: 0.64,
            i_0: 0.28,
        }));
        let (lo, hi) = flow_window(&jop, &a).unwrap();
        assert!((lo - (0.38 / SQRT_2).atan()).abs() < 1e-12, "{lo}");
        assert!((hi - (0.64 / SQRT_2).atan()).abs() < 1e-12, "{hi}");
        assert_eq!(regime(&jop, 0.5 * (lo + hi), &a), Regime::Flowing);
        assert_eq!(regime(&jop, 0.9 * lo, &a), Regime::Static);
        assert_eq!(regime(&jop, 1.1 * hi, &a), Regime::Runaway);
    }

    #[test]
    fn no_window_when_no_friction_balances_gravity() {
        // η (A_xx + A_yy) < −1 with A_xy = 0: S < 0 and c = 0, so no slope
        // has a steady state.
        let never = ShearRheology {
            anisotropy: Anisotropy {
                phi: 1.0,
                eta: -2.0,
            },
            ..isotropic(Friction::Power(PowerLaw {
                mu_s: 0.1,
                mu_1: 100.0,
                beta: 1.0,
            }))
        };
        let a = SymTensor::from_components([0.6, 0.3, 0.1, 0.0, 0.0, 0.0]);
        assert_eq!(flow_window(&never, &a), None);
        assert_eq!(regime(&never, 0.5, &a), Regime::Runaway);
    }
}
