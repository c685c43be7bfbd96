//! `rodflow check`: validate a scenario and print the numbers derived from it,
//! the bulk orientation and the window of slopes where a steady flow exists.

use crate::{load, Failure};
use orientation::{invariants, SymTensor};
use rheology::{ShearDiagnosis, ShearRheology};
use rodflow_io::scenario::Derived;
use rodflow_io::Scenario;
use std::path::Path;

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

/// Run `rodflow check` on a scenario file.
pub fn run(path: &Path) -> Result<(), Failure> {
    let scenario = load(path)?;
    let input = |e: rodflow_io::ScenarioError| Failure::Input(format!("{}: {e}", path.display()));
    let d = scenario.derived().map_err(input)?;
    let problem = scenario.incline().map_err(input)?;
    let bulk = steady::bulk_orientation(&problem).map_err(|e| Failure::Other(e.to_string()))?;
    println!("scenario {} is valid", path.display());
    if let Some(name) = &scenario.name {
        println!("  name: {name}");
    }
    print_derived(&d, &scenario);
    let inv = invariants(&bulk);
    println!(
        "  bulk orientation (homogeneous equilibrium): theta = {:.4} deg, a_3 = {:.6}, zeta = {:.6}",
        inv.theta.to_degrees(),
        inv.nematic_order,
        inv.ordering
    );
    print_window(&d, scenario.geometry.slope_deg, &bulk);
    Ok(())
}

fn print_derived(d: &Derived, scenario: &Scenario) {
    println!(
        "  h = {:.6e} m ({:.6} grain diameters), slope = {} deg, g = {} m/s^2",
        d.height_m,
        d.height_m / scenario.grains.diameter_m,
        scenario.geometry.slope_deg,
        d.gravity_m_s2
    );
    if let Some(r_g) = d.shape_factor {
        println!("  r_g = {r_g:.6} (shape factor (l - d)/(l + d))");
    }
    println!("  lambda = {:.6}, psi = {:.6}", d.shape.lambda, d.shape.psi);
    println!(
        "  alpha = {:.6e} m^2 (alpha/h^2 = {:.6}), nu = {:.6e} m s (nu/h = {:.6} s)",
        d.alpha_m2,
        d.alpha_m2 / (d.height_m * d.height_m),
        d.nu_m_s,
        d.nu_m_s / d.height_m
    );
    let c = &d.bed.0;
    println!(
        "  bed tensor A_s: xx = {}, yy = {}, zz = {}, xy = {}, xz = {}, yz = {}",
        c[0], c[1], c[2], c[3], c[4], c[5]
    );
}

fn print_window(d: &Derived, slope_deg: f64, bulk: &SymTensor) {
    let here = regime(&d.rheology, d.slope_rad, bulk);
    let verdict = match here {
        Regime::Flowing => "flows",
        Regime::Static => "static (too gentle)",
        Regime::Runaway => "runaway (too steep)",
    };
    match flow_window(&d.rheology, bulk) {
        Some((lo, hi)) => println!(
            "  flow window (bulk orientation): {:.4} deg < slope < {:.4} deg; \
             at {slope_deg} deg the bulk {verdict}",
            lo.to_degrees(),
            hi.to_degrees(),
        ),
        None => println!(
            "  flow window (bulk orientation): none, no slope gives a steady flow; \
             at {slope_deg} deg the bulk is {verdict}"
        ),
    }
    println!(
        "  (the window is for the bulk orientation; the orientation near the bed differs \
         and can narrow it)"
    );
}
