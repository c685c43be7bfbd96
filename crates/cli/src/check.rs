//! `rodflow check`: validate a scenario and print the numbers derived from it,
//! the bulk orientation and the window of slopes where a steady flow exists.

use rodflow::check::{report, AnnularReport, Regime};
use rodflow::load;
use rodflow::orientation::WallCondition;
use rodflow::orientation::{invariants, SymTensor};
use rodflow::scenario::scenario::{Derived, Effects, GeometryKind, HomogeneousScene};
use rodflow::{Failure, Problem};
use std::path::Path;

/// Run `rodflow check` on a scenario file.
pub fn run(path: &Path) -> Result<(), Failure> {
    let scenario = load(path)?;
    let input = |e| Failure::scenario(path, e);
    let scene = Problem::of(&scenario).map_err(input)?;
    println!("scenario {} is valid", path.display());
    if let Some(name) = &scenario.name {
        println!("  name: {name}");
    }
    if let Problem::Homogeneous(h) = scene {
        print_homogeneous(&h);
        return Ok(());
    }
    let Some(report) = report(&scenario)? else {
        return Ok(());
    };
    let d = &report.derived;
    print_derived(d, report.slope_deg);
    if let Some(a) = &report.annular {
        print_annular(a);
    }
    println!(
        "  physics: {}; transient unknowns: {}, Jacobian non-zeros: {}",
        describe_effects(&d.effects),
        report.unknowns,
        report.jacobian_nonzeros
    );
    if let Some(drive) = &d.drive {
        println!(
            "  drive: {drive}; `rodflow run` only, steady only after t = {} s{}",
            drive.table.last_change(),
            if report.annular.is_some() {
                " (the annular numbers are for the loads from then on)"
            } else {
                ""
            }
        );
    }
    if let Some(plug) = report.plug {
        println!(
            "  plug ({} orientation): stress ratio below {:.6}, |y - W/2| < {:.6e} m \
             (width {:.4} grain diameters){}",
            if report.bulk.is_some() {
                "bulk"
            } else {
                "isotropic"
            },
            plug.yield_stress_ratio,
            plug.half_width_m,
            2.0 * plug.half_width_m / d.diameter_m,
            if plug.jammed {
                ": it fills the chute, nothing flows"
            } else {
                ""
            }
        );
    }
    let Some(bulk) = report.bulk else {
        if let Some(why) = &report.no_bulk {
            println!(
                "  bulk orientation: none ({why}); `rodflow steady` reports it as a \
                 diagnosis, `rodflow run` follows the orientation in time"
            );
        }
        return Ok(());
    };
    let inv = invariants(&bulk);
    println!(
        "  bulk orientation (homogeneous equilibrium): theta = {:.4} deg, a_3 = {:.6}, zeta = {:.6}",
        inv.theta.to_degrees(),
        inv.nematic_order,
        inv.ordering
    );
    // A slope that changes in time: the window for the slope it starts at.
    // (Rounded to 1e-9 deg: its radians in `derived` come back as 29.999999999999996.)
    let slope_deg = report.slope_deg.or(d
        .slope_rad
        .map(|gamma| (gamma.to_degrees() * 1e9).round() / 1e9));
    if let (Some(slope_deg), Some(window)) = (slope_deg, report.window) {
        print_window(slope_deg, window);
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
    let geometry = match (slope_deg, d.slope_rad) {
        (Some(slope), _) => format!("incline, slope = {slope} deg"),
        // A slope that changes in time: the one the layer starts at.
        (None, Some(slope)) => format!("incline, slope at t = 0 = {:.6} deg", slope.to_degrees()),
        (None, None) => d.kind.name().to_owned(),
    };
    // Gravity acts only on an incline and in a chute.
    let gravity = match d.kind {
        GeometryKind::Incline | GeometryKind::Chute => format!(", g = {} m/s^2", d.gravity_m_s2),
        _ => String::new(),
    };
    println!(
        "  {geometry}: h = {:.6e} m ({:.6} grain diameters){gravity}",
        d.height_m,
        d.height_m / d.diameter_m,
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

fn print_annular(a: &AnnularReport) {
    println!(
        "  annular cell: R_i = {:.6e} m, R_o = {:.6e} m (h/R_i = {:.6}); bed = outer wall, top = inner wall",
        a.inner_radius_m,
        a.outer_radius_m,
        (a.outer_radius_m - a.inner_radius_m) / a.inner_radius_m
    );
    let flows = |r: f64| {
        if r > a.outer_radius_m {
            "the whole gap flows"
        } else if r <= a.inner_radius_m {
            "the whole gap is static"
        } else {
            "static outside it"
        }
    };
    if let Some(tau) = a.inner_shear_stress_isotropic_pa {
        println!("  inner wall stress tau_i (isotropic stress, at the wall speed): {tau:.6e} Pa");
    }
    if let Some(r) = a.yield_radius_isotropic_m {
        println!(
            "  yield radius r_c (isotropic stress): {r:.6e} m, {}",
            flows(r)
        );
    }
    if let Some(r) = a.yield_radius_bulk_m {
        println!(
            "  yield radius r_c (bulk orientation): {r:.6e} m, {}",
            flows(r)
        );
    }
    if let Some(ce) = a.centripetal_number {
        println!(
            "  centripetal number Ce = {ce:.3e} (the neglected centripetal load, relative to P, is below it)"
        );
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

fn print_window(slope_deg: f64, (window, here): (Option<(f64, f64)>, Regime)) {
    let verdict = match here {
        Regime::Flowing => "flows",
        Regime::Static => "static (too gentle)",
        Regime::Runaway => "runaway (too steep)",
    };
    match window {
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
