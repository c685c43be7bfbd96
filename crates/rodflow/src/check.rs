//! `rodflow check`: validate a scenario and print the numbers derived from it,
//! the bulk orientation and the window of slopes where a steady flow exists.

use crate::{load, Failure};
use orientation::WallCondition;
use orientation::{invariants, SymTensor};
use rheology::{ShearDiagnosis, ShearRheology};
use rodflow_io::scenario::{Derived, Effects, HomogeneousScene, Scene};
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
    let scene = scenario.scene().map_err(input)?;
    println!("scenario {} is valid", path.display());
    if let Some(name) = &scenario.name {
        println!("  name: {name}");
    }
    let problem = match scene {
        Scene::Homogeneous(h) => {
            print_homogeneous(&h);
            return Ok(());
        }
        Scene::Layer(l) => l,
    };
    let d = scenario.derived().map_err(input)?;
    print_derived(&d, scenario.geometry.slope_deg);
    let sys = transient::system::System::new(&problem, scenario.transient.regularisation_per_s);
    println!(
        "  physics: {}; transient unknowns: {}, Jacobian non-zeros: {}",
        describe_effects(&d.effects),
        sys.len(),
        sys.jacobian_nonzeros()
    );
    if !d.effects.orientation {
        return Ok(());
    }
    let bulk = steady::bulk_orientation(&problem).map_err(|e| Failure::Other(e.to_string()))?;
    let inv = invariants(&bulk);
    println!(
        "  bulk orientation (homogeneous equilibrium): theta = {:.4} deg, a_3 = {:.6}, zeta = {:.6}",
        inv.theta.to_degrees(),
        inv.nematic_order,
        inv.ordering
    );
    // The slope as given (the radians of `Derived` would print 29.999999999999996).
    if let Some(slope_deg) = scenario.geometry.slope_deg {
        print_window(&d, slope_deg, &bulk);
    }
    Ok(())
}

/// The effects in words.
fn describe_effects(e: &Effects) -> String {
    let mut parts = vec![if e.orientation {
        "orientation evolves".to_owned()
    } else {
        "no orientation".to_owned()
    }];
    if e.orientation {
        parts.push(match e.wall_condition {
            Some(w) => format!("diffusion with {w:?} walls"),
            None => "no diffusion".to_owned(),
        });
    }
    parts.push(match e.stress {
        Some(s) => format!("{s:?} stress, velocity from momentum"),
        None => "prescribed velocity".to_owned(),
    });
    parts.join(", ").to_lowercase()
}

fn print_homogeneous(h: &HomogeneousScene) {
    println!("  homogeneous scene (no space): the orientation law alone");
    let l = &h.velocity_gradient;
    for i in 0..3 {
        println!(
            "  L[{i}] = [{:e}, {:e}, {:e}] 1/s",
            l[(i, 0)],
            l[(i, 1)],
            l[(i, 2)]
        );
    }
    if let Some(r_g) = h.shape_factor {
        println!("  r_g = {r_g:.6} (shape factor (l - d)/(l + d))");
    }
    println!("  lambda = {:.6}, psi = {:.6}", h.shape.lambda, h.shape.psi);
    let inv = invariants(&h.initial_orientation);
    println!(
        "  initial orientation: a_3 = {:.6}, zeta = {:.6}; `rodflow steady` integrates to the \
         equilibrium, `rodflow run` records the history",
        inv.nematic_order, inv.ordering
    );
}

fn print_derived(d: &Derived, slope_deg: Option<f64>) {
    let geometry = match slope_deg {
        Some(slope) => format!("incline, slope = {slope} deg"),
        None => "couette".to_owned(),
    };
    println!(
        "  {geometry}: h = {:.6e} m ({:.6} grain diameters), g = {} m/s^2",
        d.height_m,
        d.height_m / d.diameter_m,
        d.gravity_m_s2
    );
    if let Some(r_g) = d.shape_factor {
        println!("  r_g = {r_g:.6} (shape factor (l - d)/(l + d))");
    }
    println!("  lambda = {:.6}, psi = {:.6}", d.shape.lambda, d.shape.psi);
    println!(
        "  alpha = {:.6e} m^2 (alpha/h^2 = {:.6})",
        d.alpha_m2,
        d.alpha_m2 / (d.height_m * d.height_m),
    );
    for (name, wall) in [("bed", &d.bed), ("top", &d.top)] {
        println!("  {name}: {}", describe_wall(wall, d.height_m));
    }
}

fn describe_wall(wall: &WallCondition, h: f64) -> String {
    let tensor = |a: &SymTensor| {
        let c = &a.0;
        format!(
            "xx = {}, yy = {}, zz = {}, xy = {}, xz = {}, yz = {}",
            c[0], c[1], c[2], c[3], c[4], c[5]
        )
    };
    match wall {
        WallCondition::Fixed(a) => format!("A = A_s (Dirichlet), A_s: {}", tensor(a)),
        WallCondition::Jump { nu, wall } => format!(
            "jump condition, nu = {nu:.6e} m s (nu/h = {:.6} s), A_s: {}",
            nu / h,
            tensor(wall)
        ),
        WallCondition::ZeroFlux => "zero orientational flux".to_owned(),
    }
}

fn print_window(d: &Derived, slope_deg: f64, bulk: &SymTensor) {
    let here = regime(&d.rheology, slope_deg.to_radians(), bulk);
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
