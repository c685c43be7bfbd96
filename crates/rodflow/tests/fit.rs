//! `rodflow::fit` on synthetic data: profiles made by rodflow at known
//! parameters on a finer grid (1600 cells) and fitted on 800.
//!
//! The two grids' profiles differ by the discretisation error of the
//! coarser, about 3e-8 of `v` and `a_3` at 800 cells (a quarter of the
//! 400-cell error in docs/accuracy.md). On 400 cells that bias alone moved
//! the fitted ᾱ and ν̄ by 1.2e-4 relative (0.03 σ at σ = 1e-4 of the data);
//! on 800 it must stay below 1e-4.

use rodflow::fit::{fit, Problem, Status};
use rodflow::problem::layer;
use rodflow::solution::solve;
use rodflow::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn shipped(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    rodflow::load(&path).expect("shipped scenario")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rodflow-fit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Profiles of `truth` on 1600 cells at `y_bar` = 0.05, 0.10, …, 0.95 as a
/// data file: `v`, `nematic_order` and `theta`, each with σ = `relative`
/// of its largest value, plus `noise` (a function of the point's index)
/// times σ.
fn synthetic(truth: &Scenario, relative: f64, noise: &dyn Fn(usize) -> f64) -> String {
    let mut fine = truth.clone();
    fine.numerics.cells = 1600;
    let solved = solve(&layer(&fine).unwrap(), &fine).unwrap();
    let p = &solved.profiles;
    let h = *p.heights_m.last().unwrap();
    let inv: Vec<_> = p.orientation.iter().map(orientation::invariants).collect();
    let fields: [(&str, Vec<f64>); 3] = [
        ("v", p.velocity_m_s.clone()),
        (
            "nematic_order",
            inv.iter().map(|i| i.nematic_order).collect(),
        ),
        ("theta", inv.iter().map(|i| i.theta.to_degrees()).collect()),
    ];
    let mut csv = "y_bar,quantity,value,sigma\n".to_owned();
    let mut k = 0;
    for (name, values) in &fields {
        let sigma = relative * values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for step in 1..20 {
            let y_bar = step as f64 * 0.05;
            let y = y_bar * h;
            let j = p
                .heights_m
                .partition_point(|&hh| hh <= y)
                .clamp(1, p.heights_m.len() - 1);
            let (y0, y1) = (p.heights_m[j - 1], p.heights_m[j]);
            let w = (y - y0) / (y1 - y0);
            let value = values[j - 1] * (1.0 - w) + values[j] * w + noise(k) * sigma;
            writeln!(csv, "{y_bar},{name},{value:.17e},{sigma:.6e}").unwrap();
            k += 1;
        }
    }
    csv
}

fn write_fit(dir: &Path, base: &Scenario, csv: &str, parameters: &str) -> PathBuf {
    std::fs::write(dir.join("base.json"), base.to_json()).unwrap();
    std::fs::write(dir.join("profile.csv"), csv).unwrap();
    let fit = format!(
        r#"{{"scenario": "base.json", "parameters": {{{parameters}}},
            "data": [{{"file": "profile.csv"}}]}}"#
    );
    let path = dir.join("fit.json");
    std::fs::write(&path, fit).unwrap();
    path
}

#[test]
fn noise_free_synthetic_data_give_the_parameters_back() {
    let dir = temp_dir("exact");
    let mut base = shipped("paper-dense/alpha-0.01_nu-0.05.json");
    base.numerics.cells = 800;
    let truth = base
        .with_number("orientation.alpha_bar", 0.004)
        .unwrap()
        .with_number("orientation.nu_bar_s", 0.03)
        .unwrap();
    let path = write_fit(
        &dir,
        &base,
        &synthetic(&truth, 1e-4, &|_| 0.0),
        r#""orientation.alpha_bar": {"initial": 0.01, "min": 1e-5, "max": 0.1},
           "orientation.nu_bar_s": {"initial": 0.05, "min": 1e-4, "max": 1}"#,
    );
    let problem = Problem::read(&path).unwrap();
    let f = fit(&problem).unwrap();
    println!(
        "{:?}: {:?} ± {:?}, χ² = {:.3e}, {} iterations, {} solves, {:.3} s",
        f.status, f.values, f.sigmas, f.chi2, f.iterations, f.solves, f.wall_time_s
    );
    assert_eq!(f.status, Status::Converged);
    for (got, want) in f.values.iter().zip([0.004, 0.03]) {
        assert!((got - want).abs() < 1e-4 * want, "{got} vs {want}");
    }
    assert!(f.sigmas.iter().all(|s| s.is_finite() && *s > 0.0));
    // The profile likelihood: χ² re-fitted along each parameter. Near the
    // optimum the model is close to linear in ᾱ and ν̄ here, so χ² + 1 is
    // crossed about one σ of the covariance away on either side.
    let scans = rodflow::fit::profile::scans(&problem, &f).unwrap();
    assert_eq!(scans.len(), 2);
    for (k, scan) in scans.iter().enumerate() {
        let [lo, hi] = scan.interval;
        println!(
            "{}: 68 % interval [{lo:.6e}, {hi:.6e}], σ {:.3e}",
            scan.parameter, f.sigmas[k]
        );
        for half in [f.values[k] - lo, hi - f.values[k]] {
            assert!(
                (half / f.sigmas[k] - 1.0).abs() < 0.2,
                "{}: {half:e}",
                scan.parameter
            );
        }
        assert!(scan.chi2.iter().all(|&c| c >= f.chi2 * (1.0 - 1e-9)));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Gaussian noise, independent across seeds and points: splitmix64 of
/// (seed, point, draw) for two uniforms, then Box–Muller.
fn gaussian(seed: u64) -> impl Fn(usize) -> f64 {
    fn splitmix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    move |k: usize| {
        let uniform = |draw: u64| {
            let z = splitmix(splitmix(seed) ^ splitmix((k as u64) << 1 | draw));
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let (u1, u2) = (uniform(0).max(1e-300), uniform(1));
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Seeded noise of σ = 1e-3 of each field, 12 draws. Each fitted value's
/// distance from the truth in its own reported σ, `z`, is a standard normal
/// variable if the σ are right: of the 24 `z`, at most 4 may exceed 2 (for
/// a binomial of 24 trials at p = 0.0455 five or more has probability
/// 0.5 %), and none 4. The reported σ must also lie within a factor 1.5 of
/// the spread of the fitted values over the draws (for 12 draws the sample
/// standard deviation itself scatters by about ±20 %).
#[test]
fn noisy_data_are_fitted_within_the_reported_uncertainty() {
    let dir = temp_dir("noisy");
    let base = shipped("paper-dense/alpha-0.01_nu-0.05.json");
    let truth = base
        .with_number("orientation.alpha_bar", 0.004)
        .unwrap()
        .with_number("orientation.nu_bar_s", 0.03)
        .unwrap();
    let want = [0.004, 0.03];
    let mut fitted: Vec<[f64; 2]> = Vec::new();
    let mut sigma = [0.0; 2];
    let mut z = Vec::new();
    for seed in 1..=12u64 {
        let path = write_fit(
            &dir,
            &base,
            &synthetic(&truth, 1e-3, &gaussian(seed)),
            r#""orientation.alpha_bar": {"initial": 0.01, "min": 1e-5, "max": 0.1},
               "orientation.nu_bar_s": {"initial": 0.05, "min": 1e-4, "max": 1}"#,
        );
        let f = fit(&Problem::read(&path).unwrap()).unwrap();
        assert_eq!(f.status, Status::Converged, "seed {seed}");
        for ((v, s), w) in f.values.iter().zip(&f.sigmas).zip(want) {
            z.push((v - w) / s);
        }
        sigma = [f.sigmas[0], f.sigmas[1]];
        fitted.push([f.values[0], f.values[1]]);
    }
    let beyond_two = z.iter().filter(|z| z.abs() > 2.0).count();
    println!("z = {z:.2?}: {beyond_two} of {} beyond 2", z.len());
    assert!(beyond_two <= 4 && z.iter().all(|z| z.abs() < 4.0), "{z:?}");
    for k in 0..2 {
        let mean = fitted.iter().map(|v| v[k]).sum::<f64>() / fitted.len() as f64;
        let spread = (fitted.iter().map(|v| (v[k] - mean).powi(2)).sum::<f64>()
            / (fitted.len() - 1) as f64)
            .sqrt();
        println!(
            "parameter {k}: reported σ {:.3e}, spread over draws {spread:.3e}",
            sigma[k]
        );
        assert!(
            sigma[k] / spread < 1.5 && spread / sigma[k] < 1.5,
            "σ {:e} against spread {spread:e}",
            sigma[k]
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// At the printed density (ρ = 0.1 kg/m³) the jump coefficient barely moves
/// the velocity: from velocity data at 1 % the fit of ᾱ and ν̄ must say
/// that ν̄ is not determined (its σ exceeds its value) rather than print a
/// precise number.
#[test]
fn an_undetermined_jump_coefficient_is_not_identifiable() {
    let dir = temp_dir("unidentifiable");
    let base = shipped("paper/alpha-0.01_nu-0.05.json");
    let csv: String = synthetic(&base, 1e-2, &gaussian(7))
        .lines()
        .filter(|l| l.starts_with("y_bar") || l.contains(",v,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let path = write_fit(
        &dir,
        &base,
        &csv,
        r#""orientation.alpha_bar": {"initial": 0.02, "min": 1e-5, "max": 0.1},
           "orientation.nu_bar_s": {"initial": 0.1, "min": 1e-4, "max": 10}"#,
    );
    let f = fit(&Problem::read(&path).unwrap()).unwrap();
    println!(
        "{:?}: {:?} ± {:?}, correlation {:?}",
        f.status, f.values, f.sigmas, f.correlation
    );
    assert_eq!(f.status, Status::NotIdentifiable);
    assert!(f.sigmas[1] > f.values[1], "{:?}", f.sigmas);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_fit_and_data_files_are_refused_by_field_and_line() {
    let dir = temp_dir("bad");
    let base = shipped("paper/alpha-0.01_nu-0.05.json");
    let good = r#""orientation.alpha_bar": {"initial": 0.02, "min": 1e-5, "max": 0.1}"#;
    let refused = |path: &Path| match Problem::read(path) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    };
    let path = write_fit(
        &dir,
        &base,
        "y_bar,quantity,value,sigma\n0.5,v,1,0.1\n",
        good,
    );
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\"data\"", "\"dta\"");
    std::fs::write(&path, text).unwrap();
    assert!(
        refused(&path).contains("unknown field `dta`"),
        "{}",
        refused(&path)
    );

    let path = write_fit(
        &dir,
        &base,
        "y_bar,quantity,value,sigma\n",
        r#""orientation.alpha_bar": {"initial": 0.2, "min": 1e-5, "max": 0.1}"#,
    );
    assert!(refused(&path)
        .contains("parameters.orientation.alpha_bar: need finite min < initial < max"));
    for (csv, says) in [
        (
            "y,quantity,value,sigma\n",
            "line 1: header `y,quantity,value,sigma`",
        ),
        (
            "y_bar,quantity,value,sigma\n0.5,v,1,0.1\n0.6,speed,1,0.1\n",
            "line 3: quantity `speed`",
        ),
        (
            "y_bar,quantity,value,sigma\n0.5,v,1,0\n",
            "line 2: sigma = 0: must be > 0",
        ),
        (
            "y_bar,quantity,value,sigma\n1.5,v,1,0.1\n",
            "line 2: height 1.5 is outside the layer",
        ),
        (
            "y_bar,quantity,value,sigma\n0.5,v,one,0.1\n",
            "line 2: value `one` is not a finite number",
        ),
        (
            "y_bar,quantity,value,sigma\n0.5,v,1\n",
            "line 2: 3 fields, expected 4",
        ),
    ] {
        let path = write_fit(&dir, &base, csv, good);
        let e = refused(&path);
        assert!(e.contains(says), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A start with no steady flow (a slope of 1°: the layer is static,
/// docs/hard-cases.md) is a diagnosis that says the fit cannot start
/// there, never a crash.
#[test]
fn a_start_without_steady_flow_is_a_diagnosis() {
    let dir = temp_dir("static");
    let base = shipped("paper/alpha-0.01_nu-0.05.json");
    let path = write_fit(
        &dir,
        &base,
        "y_bar,quantity,value,sigma\n0.5,v,0.01,0.001\n",
        r#""geometry.slope_deg": {"initial": 1, "min": 0.5, "max": 60}"#,
    );
    match fit(&Problem::read(&path).unwrap()) {
        Err(rodflow::Failure::Diagnosis(d)) => {
            assert_eq!(d.kind, rodflow::DiagnosisKind::Static);
            assert!(
                d.message
                    .contains("no steady flow at the initial parameters"),
                "{}",
                d.message
            )
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two data sets at different slopes (each with its `overrides`) share the
/// fitted parameters: noise-free profiles at 28° and 32° give ᾱ and ν̄
/// back to 1e-4, as one set does.
#[test]
fn data_sets_at_several_slopes_share_the_parameters() {
    let dir = temp_dir("slopes");
    let mut base = shipped("paper-dense/alpha-0.01_nu-0.05.json");
    base.numerics.cells = 800;
    std::fs::write(dir.join("base.json"), base.to_json()).unwrap();
    for slope in [28.0, 32.0] {
        let truth = base
            .with_number("geometry.slope_deg", slope)
            .unwrap()
            .with_number("orientation.alpha_bar", 0.004)
            .unwrap()
            .with_number("orientation.nu_bar_s", 0.03)
            .unwrap();
        std::fs::write(
            dir.join(format!("at-{slope}.csv")),
            synthetic(&truth, 1e-4, &|_| 0.0),
        )
        .unwrap();
    }
    let path = dir.join("fit.json");
    std::fs::write(
        &path,
        r#"{"scenario": "base.json",
            "parameters": {"orientation.alpha_bar": {"initial": 0.01, "min": 1e-5, "max": 0.1},
                           "orientation.nu_bar_s": {"initial": 0.05, "min": 1e-4, "max": 1}},
            "data": [{"file": "at-28.csv", "overrides": {"geometry.slope_deg": 28}},
                     {"file": "at-32.csv", "overrides": {"geometry.slope_deg": 32}}]}"#,
    )
    .unwrap();
    let problem = Problem::read(&path).unwrap();
    assert_eq!(problem.data.len(), 2);
    let f = fit(&problem).unwrap();
    println!(
        "{:?}: {:?} ± {:?}, {} solves",
        f.status, f.values, f.sigmas, f.solves
    );
    assert_eq!(f.status, Status::Converged);
    assert_eq!(f.dof, 2 * 57 - 2);
    for (got, want) in f.values.iter().zip([0.004, 0.03]) {
        assert!((got - want).abs() < 1e-4 * want, "{got} vs {want}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The line search backs off from parameters with no steady flow: from a
/// slope of 22° towards data made at 70°, near the top of the flow window
/// (1.04°–76.9°, `rodflow check`), the first steps overshoot into slopes
/// that run away. Each is a rejected step, and the fit still reaches 70°
/// (same grid, no noise: to 1e-9).
#[test]
fn steps_into_slopes_without_steady_flow_are_rejected_not_fatal() {
    let dir = temp_dir("runaway");
    let mut base = shipped("paper/alpha-0.01_nu-0.05.json");
    base.numerics.cells = 100;
    let truth = base.with_number("geometry.slope_deg", 70.0).unwrap();
    let solved = solve(&layer(&truth).unwrap(), &truth).unwrap();
    let v = &solved.profiles.velocity_m_s;
    let (top, mid) = (v[v.len() - 1], v[v.len() / 2]);
    let csv = format!(
        "y_bar,quantity,value,sigma\n1.0,v,{top:.17e},{:e}\n0.5,v,{mid:.17e},{:e}\n",
        1e-4 * top,
        1e-4 * top
    );
    let path = write_fit(
        &dir,
        &base.with_number("geometry.slope_deg", 22.0).unwrap(),
        &csv,
        r#""geometry.slope_deg": {"initial": 22, "min": 1, "max": 89}"#,
    );
    let f = fit(&Problem::read(&path).unwrap()).unwrap();
    println!(
        "{:?}: {:?}, {} steps without steady flow rejected",
        f.status, f.values, f.no_flow_steps
    );
    assert_eq!(f.status, Status::Converged);
    assert!(f.no_flow_steps > 0);
    assert!((f.values[0] - 70.0).abs() < 1e-9 * 70.0, "{}", f.values[0]);
    std::fs::remove_dir_all(&dir).unwrap();
}
