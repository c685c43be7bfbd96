//! Sensitivities of a steady solution to scalar scenario parameters
//! (docs/model.md Sec. 11.5): the derivatives of `v`, `p`, `A`, `θ`, `a_3`
//! and `ζ` at every node with respect to, e.g., `orientation.alpha_bar`.
//!
//! At the converged solution `R(A; θ) = 0`, so `dA/dθ = −J⁻¹ ∂R/∂θ` (the
//! implicit function theorem) with `J` the exact Jacobian Newton converged
//! with: one block-tridiagonal solve per parameter, no new Newton solve.
//! `∂R/∂θ` is a central difference of the residual at the fixed solution
//! (a smooth function of `θ`, differenced with the relative step
//! [`RELATIVE_STEP`]; truncation `O(step²)`, round-off `O(ε_mach/step)`),
//! and the fields that follow from `A` (`v`, `p`, the invariants) are
//! differenced along `(θ, A) ± step (1, dA/dθ)`. A Couette cell driven at a
//! speed `U` has its wall stress `τ` as one more unknown, fixed by
//! `v(h) = U`: `dτ/dθ = (dU/dθ − ∂v_h/∂θ)/(∂v_h/∂τ)` from the same pieces.

use crate::problem::layer;
use crate::Failure;
use model::Layer;
use orientation::{invariants, Sym6, SymTensor};
use rodflow_hdf5::SensitivityProfiles;
use rodflow_scenario::Scenario;
use steady::sensitivity::{fields, residual, Jacobian};
use steady::SteadyError;

/// Relative step of the parameter's central differences (of the residual
/// and of the fields, never of the solver).
pub const RELATIVE_STEP: f64 = 1e-5;

/// The parameters a sensitivity may be taken to, with their units.
pub const PARAMETERS: [(&str, &str); 17] = [
    ("orientation.alpha_bar", "1"),
    ("orientation.nu_bar_s", "s"),
    ("grains.lambda", "1"),
    ("grains.psi", "1"),
    ("grains.diameter_m", "m"),
    ("rheology.eta", "1"),
    ("rheology.phi", "1"),
    ("rheology.friction.mu_s", "1"),
    ("rheology.friction.mu_1", "1"),
    ("rheology.bulk_density_kg_m3", "kg/m3"),
    ("geometry.slope_deg", "degree"),
    ("geometry.normal_stress_pa", "Pa"),
    ("geometry.top_wall_speed_m_s", "m/s"),
    ("geometry.top_wall_shear_stress_pa", "Pa"),
    ("geometry.inner_radius_m", "m"),
    ("geometry.inner_wall_speed_m_s", "m/s"),
    ("geometry.inner_wall_shear_stress_pa", "Pa"),
];

/// The sensitivities of `scenario`'s steady solution (orientation `a`,
/// top shear stress `tau` in Pa: 0 on an incline, the wall's in a Couette
/// cell, found by the solver where the wall is driven at a speed) to each
/// of `parameters` (dotted paths of [`PARAMETERS`]).
pub fn sensitivities(
    scenario: &Scenario,
    a: &[SymTensor],
    tau: f64,
    parameters: &[String],
) -> Result<Vec<SensitivityProfiles>, Failure> {
    let base = layer(scenario).map_err(|e| Failure::Input(e.to_string()))?;
    if !base.physics.orientation || !base.solves_momentum() {
        return Err(Failure::Input(
            "sensitivities need a scene that solves both the orientation and the momentum \
             balance (physics.orientation on, physics.velocity = momentum)"
                .to_owned(),
        ));
    }
    if let model::Geometry::Annular { .. } = base.geometry {
        // A yield radius inside the gap moves with every parameter too.
        let zone = base.steady_faces(a, tau).map(|f| f.static_zone);
        if zone.map_or(true, |z| !z.is_empty()) {
            return Err(Failure::Input(
                "sensitivities are not available for an annular cell with a static zone \
                 (a yield radius inside the gap): its yield radius moves with every parameter"
                    .to_owned(),
            ));
        }
    } else if base.admits_static_zone() {
        // Its wall stress follows the second wall's slip law and its plug's
        // edges move with the parameters: neither is differentiated here.
        return Err(Failure::Input(
            "sensitivities are not available for a chute (geometry.kind = \"chute\"): \
             its wall stress and its plug's edges move with every parameter"
                .to_owned(),
        ));
    }
    if let Some((k, p)) = parameters
        .iter()
        .enumerate()
        .find(|(k, p)| parameters[..*k].contains(p))
    {
        return Err(Failure::Input(format!(
            "sensitivities: `{p}` is asked for twice (entries {} and {})",
            parameters.iter().position(|q| q == p).unwrap_or(0) + 1,
            k + 1
        )));
    }
    // One factorisation of the base Jacobian serves every parameter.
    let jacobian = Jacobian::at(&base, a, tau).map_err(steady_failure)?;
    parameters
        .iter()
        .map(|p| sensitivity(scenario, (&base, &jacobian), a, tau, p))
        .collect()
}

fn steady_failure(e: SteadyError) -> Failure {
    Failure::Other(format!("sensitivities: {e}"))
}

/// A partial derivative of the solution: `dA` and the node fields' derivatives.
struct Partial {
    orientation: Vec<Sym6>,
    velocity: Vec<f64>,
    pressure: Vec<f64>,
}

impl Partial {
    /// `self += k other`: the chain rule through another unknown.
    fn add_scaled(&mut self, other: &Partial, k: f64) {
        for (t, o) in self.orientation.iter_mut().zip(&other.orientation) {
            *t += o * k;
        }
        for (t, o) in self
            .velocity
            .iter_mut()
            .chain(self.pressure.iter_mut())
            .zip(other.velocity.iter().chain(&other.pressure))
        {
            *t += o * k;
        }
    }
}

/// The derivative of the solution along a change of the problem from
/// `minus` to `plus` over `2 step` (layers and top stresses at `θ ∓ step`)
/// at the fixed orientation `a`, solved with the Jacobian of the base
/// problem at `a`.
fn partial(
    jacobian: &Jacobian,
    a: &[SymTensor],
    (minus, tau_minus): (&Layer, f64),
    (plus, tau_plus): (&Layer, f64),
    step: f64,
) -> Result<Partial, Failure> {
    let r_plus = residual(plus, a, tau_plus).map_err(steady_failure)?;
    let r_minus = residual(minus, a, tau_minus).map_err(steady_failure)?;
    let rhs: Vec<Sym6> = r_plus
        .iter()
        .zip(&r_minus)
        .map(|(p, m)| -(p - m) / (2.0 * step))
        .collect();
    let da = jacobian.solve(rhs);
    let shifted = |sign: f64| -> Vec<SymTensor> {
        a.iter()
            .zip(&da)
            .map(|(ai, d)| SymTensor(ai.0 + d * (sign * step)))
            .collect()
    };
    let f_plus = fields(plus, &shifted(1.0), tau_plus).map_err(steady_failure)?;
    let f_minus = fields(minus, &shifted(-1.0), tau_minus).map_err(steady_failure)?;
    let diff = |p: &[f64], m: &[f64]| -> Vec<f64> {
        p.iter()
            .zip(m)
            .map(|(p, m)| (p - m) / (2.0 * step))
            .collect()
    };
    Ok(Partial {
        orientation: da,
        velocity: diff(&f_plus.velocity, &f_minus.velocity),
        pressure: diff(&f_plus.pressure, &f_minus.pressure),
    })
}

/// The sensitivity to one parameter.
fn sensitivity(
    scenario: &Scenario,
    (base, jacobian): (&Layer, &Jacobian),
    a: &[SymTensor],
    tau: f64,
    parameter: &str,
) -> Result<SensitivityProfiles, Failure> {
    let Some(&(_, units)) = PARAMETERS.iter().find(|(p, _)| *p == parameter) else {
        let known: Vec<&str> = PARAMETERS.iter().map(|(p, _)| *p).collect();
        return Err(Failure::Input(format!(
            "sensitivities: `{parameter}` is not one of {}",
            known.join(", ")
        )));
    };
    let value = scenario.number_at(parameter).ok_or_else(|| {
        Failure::Input(format!(
            "sensitivities: the scenario does not set `{parameter}` to a number"
        ))
    })?;
    let step = RELATIVE_STEP * value.abs().max(f64::MIN_POSITIVE.sqrt());
    let perturbed = |sign: f64| -> Result<Layer, Failure> {
        let s = scenario
            .with_number(parameter, value + sign * step)
            .map_err(|e| {
                Failure::Input(format!(
                    "sensitivities: `{parameter}` cannot be varied around {value} \
                 (a central difference needs both sides): {e}"
                ))
            })?;
        layer(&s).map_err(|e| Failure::Input(e.to_string()))
    };
    let (minus, plus) = (perturbed(-1.0)?, perturbed(1.0)?);
    if plus.orientation.fixed_value(0).is_some() != base.orientation.fixed_value(0).is_some() {
        return Err(Failure::Input(format!(
            "sensitivities: `{parameter}` = {value} switches the wall condition \
             (ν̄ = 0 is the Dirichlet wall): no derivative there"
        )));
    }
    let stress = |l: &Layer| l.top_shear_stress().unwrap_or(tau);
    let mut total = partial(
        jacobian,
        a,
        (&minus, stress(&minus)),
        (&plus, stress(&plus)),
        step,
    )?;
    if let Some(speed) = base.top_speed() {
        // v(h) = U: the wall stress moves with the parameter.
        let tau_step = RELATIVE_STEP * tau;
        let by_tau = partial(
            jacobian,
            a,
            (base, tau - tau_step),
            (base, tau + tau_step),
            tau_step,
        )?;
        let speed_rate =
            (plus.top_speed().unwrap_or(speed) - minus.top_speed().unwrap_or(speed)) / (2.0 * step);
        let top = |p: &Partial| *p.velocity.last().expect("nodes");
        let dtau = (speed_rate - top(&total)) / top(&by_tau);
        total.add_scaled(&by_tau, dtau);
    }
    // The invariants along the total derivative.
    let along = |sign: f64| -> Vec<orientation::Invariants> {
        a.iter()
            .zip(&total.orientation)
            .map(|(ai, d)| invariants(&SymTensor(ai.0 + d * (sign * step))))
            .collect()
    };
    let (ip, im) = (along(1.0), along(-1.0));
    let d = |f: &dyn Fn(&orientation::Invariants) -> f64| -> Vec<f64> {
        ip.iter()
            .zip(&im)
            .map(|(p, m)| (f(p) - f(m)) / (2.0 * step))
            .collect()
    };
    Ok(SensitivityProfiles {
        parameter: parameter.to_owned(),
        parameter_units: units.to_owned(),
        value,
        velocity: total.velocity,
        pressure: total.pressure,
        orientation: total.orientation.into_iter().map(SymTensor).collect(),
        theta_deg: d(&|i| i.theta.to_degrees()),
        nematic_order: d(&|i| i.nematic_order),
        ordering: d(&|i| i.ordering),
    })
}
