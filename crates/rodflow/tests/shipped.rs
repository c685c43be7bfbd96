//! The 19 shipped scenarios parse, validate and build, with the paper's numbers.

use rodflow::problem::layer;
use rodflow::Scenario;
use std::path::{Path, PathBuf};

const ALPHAS: [&str; 3] = ["0.001", "0.005", "0.01"];
const NUS: [&str; 3] = ["0", "0.02", "0.05"];

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn sweep(variant: &str) -> Vec<(f64, f64, Scenario)> {
    let mut out = Vec::new();
    for a in ALPHAS {
        for n in NUS {
            let path = scenarios_dir()
                .join(variant)
                .join(format!("alpha-{a}_nu-{n}.json"));
            let s =
                Scenario::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            out.push((a.parse().unwrap(), n.parse().unwrap(), s));
        }
    }
    out
}

fn check_paper_case(abar: f64, nubar: f64, s: &Scenario, density: f64) {
    let d = s.derived().unwrap();
    let h = 100.0 * 0.0019;
    assert!((d.height_m - h).abs() < 1e-15);
    assert!((d.alpha_m2 - abar * h * h).abs() < 1e-15 * h * h);
    let flat = orientation::SymTensor::flat_bed();
    match d.bed {
        orientation::WallCondition::Jump { nu, wall } => {
            assert!((nu - nubar * h).abs() < 1e-15);
            assert_eq!(wall, flat);
        }
        orientation::WallCondition::Fixed(wall) => {
            assert_eq!(nubar, 0.0);
            assert_eq!(wall, flat);
        }
        other => panic!("bed condition {other:?}"),
    }
    assert!((d.slope_rad.unwrap().to_degrees() - 30.0).abs() < 1e-12);
    assert_eq!((d.shape.lambda, d.shape.psi), (0.8, 0.25));
    assert_eq!(d.bulk_density_kg_m3, density);
    assert_eq!(
        (d.rheology.anisotropy.phi, d.rheology.anisotropy.eta),
        (1.0, -0.9)
    );
    assert_eq!(
        (d.rheology.solid_density, d.rheology.diameter),
        (2500.0, 0.0019)
    );
    assert_eq!(
        d.rheology.friction,
        rheology::Friction::Power(rheology::PowerLaw {
            mu_s: 0.1,
            mu_1: 100.0,
            beta: 1.0
        })
    );
    assert_eq!(d.slip_m_per_pa_s, 0.0);
    assert_eq!(layer(s).unwrap().grid().cells(), 400);
}

#[test]
fn paper_scenarios_parse_and_build() {
    let all = sweep("paper");
    assert_eq!(all.len(), 9);
    for (a, n, s) in &all {
        check_paper_case(*a, *n, s, 0.1);
    }
}

#[test]
fn paper_dense_scenarios_parse_and_build() {
    let all = sweep("paper-dense");
    assert_eq!(all.len(), 9);
    for (a, n, s) in &all {
        check_paper_case(*a, *n, s, 1500.0);
    }
}

#[test]
fn bagnold_scenario_is_isotropic_power_law() {
    let s = Scenario::from_path(&scenarios_dir().join("bagnold.json")).unwrap();
    let d = s.derived().unwrap();
    assert_eq!(
        (d.rheology.anisotropy.eta, d.rheology.anisotropy.phi),
        (0.0, 1.0)
    );
    let rheology::Friction::Power(law) = d.rheology.friction else {
        panic!("power law expected");
    };
    assert_eq!(law.beta, 1.0);
    // A flow exists: μ = √2 tan γ exceeds μ_s.
    assert!(std::f64::consts::SQRT_2 * d.slope_rad.unwrap().tan() > law.mu_s);
    layer(&s).unwrap();
}

#[test]
fn exactly_nineteen_shipped_scenarios() {
    let mut count = 0;
    for dir in ["", "paper", "paper-dense"] {
        for entry in std::fs::read_dir(scenarios_dir().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "json") {
                Scenario::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                count += 1;
            }
        }
    }
    assert_eq!(count, 19);
}
