//! End-to-end tests of the `rodflow` binary: output file layout, `--force`,
//! exit codes and messages for invalid input and for scenarios without a
//! steady flow, and `rodflow check`.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{hidden_in, rodflow, string_attr, temp_dir};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn paper(name: &str) -> PathBuf {
    repo().join("scenarios/paper").join(name)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn paper_value() -> Value {
    let text = std::fs::read_to_string(paper("alpha-0.01_nu-0.05.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Write `text` as a scenario file `name` in `dir`.
fn scenario_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The paper scenario with `pointer` set to `value`, written to `dir`.
fn edited(dir: &Path, pointer: &str, value: Value) -> PathBuf {
    let mut v = paper_value();
    *v.pointer_mut(pointer).expect("field exists") = value;
    scenario_file(dir, "edited.json", &v.to_string())
}

#[test]
fn steady_writes_the_documented_layout() {
    let dir = temp_dir("layout");
    let out_path = dir.join("paper.h5");
    let scenario = paper("alpha-0.01_nu-0.json");
    let out = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let summary = stdout(&out);
    for word in [
        "surface velocity",
        "m/s",
        "bulk theta",
        "a_3",
        "zeta",
        "Newton iterations",
        "ms",
        "paper.h5",
    ] {
        assert!(summary.contains(word), "summary lacks {word}: {summary}");
    }
    assert_eq!(summary.lines().count(), 1, "{summary}");

    let file = hdf5::File::open(&out_path).unwrap();
    assert_eq!(string_attr(&file, "status"), "steady");
    assert!(!string_attr(&file, "rodflow_version").is_empty());
    let stored = rodflow::Scenario::from_json_str(&string_attr(&file, "scenario")).unwrap();
    assert_eq!(stored, rodflow::Scenario::from_path(&scenario).unwrap());

    let g = file.group("steady").unwrap();
    let n = 401;
    for (name, shape, units) in [
        ("y", vec![n], "m"),
        ("y_bar", vec![n], "1"),
        ("v", vec![n], "m/s"),
        ("p", vec![n], "Pa"),
        ("A", vec![n, 3, 3], "1"),
        ("theta", vec![n], "degree"),
        ("nematic_order", vec![n], "1"),
        ("ordering", vec![n], "1"),
        ("eigenvalues", vec![n, 3], "1"),
    ] {
        let ds = g.dataset(name).unwrap();
        assert_eq!(ds.shape(), shape, "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), "y", "{name}");
        assert!(!string_attr(&ds, "long_name").is_empty(), "{name}");
    }
    let read = |name: &str| -> Vec<f64> { g.dataset(name).unwrap().read_raw().unwrap() };
    let (y, y_bar, v, p) = (read("y"), read("y_bar"), read("v"), read("p"));
    assert_eq!((y[0], y_bar[0], y_bar[n - 1]), (0.0, 0.0, 1.0));
    assert!((y[n - 1] - 0.19).abs() < 1e-12);
    assert_eq!(v[0], 0.0, "no slip");
    assert!(
        v.windows(2).all(|w| w[1] > w[0]),
        "velocity increases upward"
    );
    assert!(p[0] > 0.0 && p[n - 1].abs() < 1e-12);
    // ν̄ = 0: the bed takes the flat tensor, whose two largest eigenvalues
    // coincide, so θ is NaN there and finite in the flow.
    let (theta, a) = (read("theta"), read("A"));
    assert!(theta[0].is_nan() && theta[n / 2].is_finite());
    assert_eq!(&a[..9], &[0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
    for node in a.chunks(9) {
        assert!(
            (node[0] + node[4] + node[8] - 1.0).abs() < 1e-12,
            "unit trace"
        );
    }

    // The admissibility check: the Dirichlet flat bed has the eigenvalue 0
    // exactly at y = 0, the trace holds to round-off.
    let attr = |name: &str| -> f64 { g.attr(name).unwrap().read_scalar().unwrap() };
    assert_eq!(
        (attr("eigenvalue_min"), attr("eigenvalue_min_y_m")),
        (0.0, 0.0)
    );
    assert!(attr("trace_error_max") < 1e-14);
    assert_eq!(attr("admissibility_tolerance"), 1e-9);

    // The error estimate (on by default): on the summary line and as
    // attributes, the same numbers. The bed is held at A_s: its a_3 has no
    // discretisation error.
    let error = attr("surface_velocity_m_s_error");
    assert_eq!(attr("surface_velocity_m_s"), v[n - 1]);
    assert!(
        error.abs() > 0.0 && error.abs() < 1e-5 * v[n - 1],
        "{error}"
    );
    assert!(
        summary.contains(&format!("m/s ± {:.0e}", error.abs())),
        "{summary}"
    );
    assert_eq!(attr("bed_a3_error"), 0.0);
    assert!(attr("theta_max_deg_error").abs() < 1e-3);
    let coarse: u64 = g
        .attr("error_estimate_coarse_cells")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(coarse, 200);
    assert!(string_attr(&g, "error_estimate_method").starts_with("Richardson"));

    // Without it: no second solve, no attributes, no ±. (The file is
    // closed first: rodflow never replaces a file a reader holds.)
    drop((g, file));
    let out = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
            "--force",
            "--no-error-estimate",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(!stdout(&out).contains('±'), "{}", stdout(&out));
    let file = hdf5::File::open(&out_path).unwrap();
    let g = file.group("steady").unwrap();
    assert!(g.attr("surface_velocity_m_s_error").is_err());
    assert!(g.attr("eigenvalue_min").is_ok(), "the check is always made");
    drop((g, file));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn force_quiet_and_default_output_path() {
    let dir = temp_dir("force");
    let scenario = paper("alpha-0.01_nu-0.05.json");
    let s = scenario.to_str().unwrap();
    // Default output: <scenario stem>.h5 in the working directory.
    let first = rodflow(&["steady", s, "--quiet"], &dir);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    assert!(first.stdout.is_empty(), "--quiet prints nothing");
    let out_path = dir.join("alpha-0.01_nu-0.05.h5");
    assert!(out_path.exists());
    std::fs::write(&out_path, b"not overwritten").unwrap();

    let again = rodflow(&["steady", s], &dir);
    assert_eq!(again.status.code(), Some(1), "{}", stderr(&again));
    let msg = stderr(&again);
    assert!(
        msg.starts_with("rodflow: error:") && msg.contains("exists") && msg.contains("--force"),
        "{msg}"
    );
    assert_eq!(std::fs::read(&out_path).unwrap(), b"not overwritten");

    let forced = rodflow(&["steady", s, "--force"], &dir);
    assert_eq!(forced.status.code(), Some(0), "{}", stderr(&forced));
    hdf5::File::open(&out_path)
        .unwrap()
        .group("steady")
        .unwrap();
    assert_eq!(
        hidden_in(&dir),
        Vec::<String>::new(),
        "no staging file left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Run `rodflow steady` on `scenario`, expect exit 2, no output file, and a
/// message naming `field`; return the message.
fn expect_invalid(dir: &Path, scenario: &Path, field: &str) -> String {
    let out_path = dir.join("never.h5");
    let out = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
        ],
        dir,
    );
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{msg}");
    assert!(msg.starts_with("rodflow: error:"), "{msg}");
    assert!(msg.contains(field), "message should name {field}: {msg}");
    assert!(!out_path.exists());
    msg
}

#[test]
fn invalid_input_exits_2_naming_the_field() {
    let dir = temp_dir("invalid");
    let text = std::fs::read_to_string(paper("alpha-0.01_nu-0.05.json")).unwrap();

    let malformed = scenario_file(&dir, "malformed.json", &text[..text.len() / 2]);
    let msg = expect_invalid(&dir, &malformed, "line");
    assert!(msg.contains("malformed") && msg.contains("column"), "{msg}");

    let mut v = paper_value();
    v["orientation"]["alpha_typo"] = json!(0.01);
    let unknown = scenario_file(&dir, "unknown.json", &v.to_string());
    let msg = expect_invalid(&dir, &unknown, "orientation.alpha_typo");
    assert!(msg.contains("unknown field"), "{msg}");

    let msg = expect_invalid(
        &dir,
        &edited(&dir, "/grains/diameter_m", json!(-0.0019)),
        "grains.diameter_m",
    );
    assert!(msg.contains("-0.0019") && msg.contains("> 0"), "{msg}");

    let nan = scenario_file(
        &dir,
        "nan.json",
        &text.replace("\"slope_deg\": 30", "\"slope_deg\": \"NaN\""),
    );
    expect_invalid(&dir, &nan, "geometry.slope_deg");
    let inf = scenario_file(
        &dir,
        "inf.json",
        &text.replace("\"slope_deg\": 30", "\"slope_deg\": 1e999"),
    );
    expect_invalid(&dir, &inf, "geometry.slope_deg");

    let msg = expect_invalid(
        &dir,
        &edited(&dir, "/orientation/nu_bar_s", json!(-0.05)),
        "orientation.nu_bar_s",
    );
    assert!(msg.contains(">= 0"), "{msg}");
    let msg = expect_invalid(
        &dir,
        &edited(&dir, "/orientation/alpha_bar", json!(-0.01)),
        "orientation.alpha_bar",
    );
    assert!(
        msg.contains("orientation.alpha_bar = -0.01: must be >= 0"),
        "{msg}"
    );
    expect_invalid(
        &dir,
        &edited(&dir, "/geometry/height_diameters", json!(0)),
        "geometry.height_diameters",
    );
    expect_invalid(
        &dir,
        &dir.join("does-not-exist.json"),
        "does-not-exist.json",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usage_errors_exit_2() {
    let dir = temp_dir("usage");
    for args in [
        &[][..],
        &["steady"][..],
        &["frobnicate"][..],
        &["steady", "x.json", "--bogus"][..],
    ] {
        let out = rodflow(args, &dir);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--write-interval` takes a wall time in seconds from 0 to 1e9: anything
/// else exits 2, naming the option and its range, before a file is made.
#[test]
fn a_bad_write_interval_exits_2_naming_the_option() {
    let dir = temp_dir("interval");
    let scenario = scenario_file(&dir, "paper.json", &paper_value().to_string());
    let out_path = dir.join("interval.h5");
    for bad in ["-1", "nan", "inf", "1e400", "1e30", "soon"] {
        let out = rodflow(
            &[
                "run",
                scenario.to_str().unwrap(),
                "-o",
                out_path.to_str().unwrap(),
                "--write-interval",
                bad,
            ],
            &dir,
        );
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--write-interval"), "{bad}: {err}");
        if bad != "soon" {
            assert!(err.contains("from 0 to 1e9"), "{bad}: {err}");
        }
        assert!(!out_path.exists(), "{bad}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Run a slope with no steady flow: exit 3, no file, the height named.
fn expect_no_flow(slope_deg: f64, word: &str) {
    let dir = temp_dir("noflow");
    let scenario = edited(&dir, "/geometry/slope_deg", json!(slope_deg));
    let out_path = dir.join("noflow.h5");
    let out = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
        ],
        &dir,
    );
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "{msg}");
    assert!(
        msg.starts_with("rodflow: error: no steady flow: at y = "),
        "{msg}"
    );
    assert!(msg.contains(" m (y/h = "), "{msg}");
    assert!(msg.contains(word), "{msg}");
    assert!(!out_path.exists());
    let entries = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(entries, 1, "only the scenario file is left");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gentle_slope_is_static_exit_3() {
    // The paper's grains flow down to about 1° in the bulk and 2.2° at a flat
    // bed (`rodflow check`), so 3° still flows; 0.5° is static everywhere.
    expect_no_flow(0.5, "static");
}

#[test]
fn steep_slope_runs_away_exit_3() {
    expect_no_flow(80.0, "accelerates");
}

#[test]
fn check_prints_shape_coefficients_and_window() {
    let dir = temp_dir("check");
    let out = rodflow(
        &["check", paper("alpha-0.01_nu-0.05.json").to_str().unwrap()],
        &dir,
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    for word in [
        "lambda = 0.8",
        "psi = 0.25",
        "alpha = 3.61",
        "m^2",
        "nu = 9.5",
        "h = 1.9",
        "theta =",
        "a_3 =",
        "zeta =",
        "flow window",
    ] {
        assert!(text.contains(word), "check output lacks {word}: {text}");
    }
    assert!(!text.contains("r_g"), "no length given, no r_g: {text}");
    // The window brackets 30° and the bulk runaway found by `steady` at 80°.
    let window = text.lines().find(|l| l.contains("flow window")).unwrap();
    let numbers: Vec<f64> = window
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(
        numbers.len() >= 2 && numbers[0] < 3.0 && numbers[1] > 30.0 && numbers[1] < 80.0,
        "{window}"
    );

    let mut v = paper_value();
    let grains = v["grains"].as_object_mut().unwrap();
    grains.remove("lambda");
    grains.remove("psi");
    grains.insert("length_m".into(), json!(3.5 * 0.0019));
    let rods = scenario_file(&dir, "rods.json", &v.to_string());
    let out = rodflow(&["check", rods.to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("r_g = 0.555556") && text.contains("lambda = 0.798646"),
        "{text}"
    );
    let bad = edited(&dir, "/orientation/alpha_bar", json!(-1));
    assert_eq!(
        rodflow(&["check", bad.to_str().unwrap()], &dir)
            .status
            .code(),
        Some(2)
    );
    // Rods without randomisation tumble: a valid scenario without a bulk
    // orientation, which `check` says and `steady` diagnoses (exit 3).
    let tumbling = edited(&dir, "/grains/psi", json!(0.0));
    let out = rodflow(&["check", tumbling.to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("bulk orientation: none"),
        "{}",
        stdout(&out)
    );
    let out = rodflow(
        &["steady", tumbling.to_str().unwrap(), "-o", "tumbling.h5"],
        &dir,
    );
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("tumble"), "{}", stderr(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bagnold_scenario_matches_the_exact_profile() {
    let dir = temp_dir("bagnold");
    let scenario = repo().join("scenarios/bagnold.json");
    let out_path = dir.join("bagnold.h5");
    let out = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let s = rodflow::Scenario::from_path(&scenario).unwrap();
    let d = s.derived().unwrap();
    let rodflow::rheology::Friction::Power(law) = d.rheology.friction else {
        panic!("power law");
    };
    let (g, gamma, rho, rho_s, dia, h) = (
        d.gravity_m_s2,
        d.slope_rad,
        d.bulk_density_kg_m3,
        d.rheology.solid_density,
        d.rheology.diameter,
        d.height_m,
    );
    // docs/model.md Sec. 5.
    let i0 = (std::f64::consts::SQRT_2 * gamma.unwrap().tan() - law.mu_s) / law.mu_1;
    let k =
        2.0 / 3.0 * std::f64::consts::SQRT_2 * i0 * (rho * g * gamma.unwrap().cos() / rho_s).sqrt()
            / dia;
    let exact = |y: f64| k * (h.powf(1.5) - (h - y).powf(1.5));
    let file = hdf5::File::open(&out_path).unwrap();
    let group = file.group("steady").unwrap();
    let y: Vec<f64> = group.dataset("y").unwrap().read_raw().unwrap();
    let v: Vec<f64> = group.dataset("v").unwrap().read_raw().unwrap();
    let surface = exact(h);
    let worst = y
        .iter()
        .zip(&v)
        .map(|(&y, &v)| (v - exact(y)).abs() / surface)
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-4,
        "largest error {worst:.3e} of the surface velocity"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The rest of the bad-input list of the hard-cases issue, through the CLI:
/// wrong types, missing fields, out-of-range angles, and an explicit bed
/// tensor that is not unit-trace or not positive semi-definite. The bed
/// tensor is given by its six components (xx, yy, zz, xy, xz, yz), so it is
/// symmetric by construction; a 3×3 nested array is not a form rodflow
/// reads and is refused as a mistyped field.
#[test]
fn more_invalid_input_exits_2_naming_the_field() {
    let dir = temp_dir("invalid-more");
    let msg = expect_invalid(
        &dir,
        &edited(&dir, "/geometry/slope_deg", json!("thirty")),
        "geometry.slope_deg",
    );
    assert!(msg.contains("invalid type"), "{msg}");
    let mut v = paper_value();
    v["grains"].as_object_mut().unwrap().remove("diameter_m");
    let missing = scenario_file(&dir, "missing.json", &v.to_string());
    let msg = expect_invalid(&dir, &missing, "grains.diameter_m");
    assert!(
        msg.contains("missing") && msg.contains("needs the grain diameter"),
        "{msg}"
    );
    for slope in [-5.0, 90.0, 120.0] {
        let msg = expect_invalid(
            &dir,
            &edited(&dir, "/geometry/slope_deg", json!(slope)),
            "geometry.slope_deg",
        );
        assert!(msg.contains(&format!("{slope}")), "{msg}");
    }
    let msg = expect_invalid(
        &dir,
        &edited(
            &dir,
            "/orientation/bed",
            json!({"xx": 0.5, "yy": 0.5, "zz": 0.5}),
        ),
        "orientation.bed",
    );
    assert!(msg.contains("trace"), "{msg}");
    let msg = expect_invalid(
        &dir,
        &edited(
            &dir,
            "/orientation/bed",
            json!({"xx": 0.5, "yy": 0.5, "zz": 0.0, "xy": 0.6}),
        ),
        "orientation.bed",
    );
    assert!(msg.contains("eigenvalue"), "{msg}");
    expect_invalid(
        &dir,
        &edited(
            &dir,
            "/orientation/bed",
            json!([[0.6, 0.1, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.2]]),
        ),
        "orientation.bed",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The drives over time: `rodflow check` accepts a valid one (exit 0) and
/// refuses each bad one with exit 2 and the field's name; `rodflow steady`
/// refuses a valid one (exit 2: no steady state of its own).
#[test]
fn drive_schedules_are_checked_and_refused_by_the_steady_solver() {
    let dir = temp_dir("invalid-drives");
    let check = |v: &Value, name: &str| {
        let path = scenario_file(&dir, name, &v.to_string());
        let out = rodflow(&["check", path.to_str().unwrap()], &dir);
        (out.status.code(), stderr(&out), path)
    };
    let slope_table = |values: Value| {
        let mut v = paper_value();
        let g = v["geometry"].as_object_mut().unwrap();
        g.remove("slope_deg");
        g.insert(
            "slope_deg_schedule".into(),
            json!({"times_s": [0, 100, 100], "values": values}),
        );
        v
    };
    let (code, msg, valid) = check(&slope_table(json!([30, 30, 31])), "slope.json");
    assert_eq!(code, Some(0), "{msg}");
    let msg = expect_invalid(&dir, &valid, "geometry.slope_deg_schedule");
    assert!(msg.contains("no steady state of its own"), "{msg}");
    // The run: steady at the new slope, with the error estimate of its loads.
    let mut v = slope_table(json!([30, 30, 31]));
    v["numerics"] = json!({"cells": 100});
    let path = scenario_file(&dir, "step.json", &v.to_string());
    let out = dir.join("step.h5");
    let o = rodflow(
        &["run", path.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        line.starts_with("steady at t = ") && line.contains(" ± "),
        "{line}"
    );
    assert!(!stderr(&o).contains("no error estimate"), "{}", stderr(&o));
    for (v, field) in [
        (
            slope_table(json!([30, 30, 95])),
            "geometry.slope_deg_schedule.values",
        ),
        (slope_table(json!([30, 30])), "geometry.slope_deg_schedule"),
        (
            {
                let mut v = paper_value();
                v["geometry"]["drive_scale_schedule"] = json!({"times_s": [1], "values": [2]});
                v
            },
            "geometry.drive_scale_schedule",
        ),
        (
            {
                let mut v = slope_table(json!([30, 30, 31]));
                v["geometry"]["slope_deg"] = json!(30);
                v
            },
            "geometry.slope_deg_schedule",
        ),
    ] {
        let (code, msg, _) = check(&v, "bad.json");
        assert_eq!(code, Some(2), "{msg}");
        assert!(msg.contains(field), "message should name {field}: {msg}");
    }
    let reversal = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/scenes/couette-shear-reversal.json"),
    )
    .unwrap();
    let mut v: Value = serde_json::from_str(&reversal).unwrap();
    v["geometry"]["drive_scale_schedule"] = json!({"times_s": [20, 10], "values": [1, -1]});
    let (code, msg, _) = check(&v, "bad.json");
    assert_eq!(code, Some(2), "{msg}");
    assert!(
        msg.contains("geometry.drive_scale_schedule") && msg.contains("decrease"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--sensitivities`: one group per parameter under `/steady/sensitivities`
/// with the field's units per the parameter's; the surface velocity's
/// derivative matches two solves at slopes ±0.01° around the paper's 30°
/// (their difference quotient is exact to O(0.01²) of the curvature: 1e-4
/// relative here). An unknown parameter is refused with exit 2.
#[test]
fn sensitivities_are_written_with_units() {
    let dir = temp_dir("sensitivities");
    let out = dir.join("s.h5");
    let scenario = paper("alpha-0.01_nu-0.05.json");
    let o = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--no-error-estimate",
            "--sensitivities",
            "geometry.slope_deg,orientation.alpha_bar",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = hdf5::File::open(&out).unwrap();
    let g = file
        .group("steady/sensitivities/geometry.slope_deg")
        .unwrap();
    assert_eq!(string_attr(&g, "parameter_units"), "degree");
    let value: f64 = g.attr("value").unwrap().read_scalar().unwrap();
    assert_eq!(value, 30.0);
    for (name, units) in [
        ("v", "m/s/degree"),
        ("p", "Pa/degree"),
        ("A", "1/degree"),
        ("theta", "degree/degree"),
        ("nematic_order", "1/degree"),
        ("ordering", "1/degree"),
    ] {
        let ds = g.dataset(name).unwrap();
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
    }
    let dv: Vec<f64> = g.dataset("v").unwrap().read_raw().unwrap();
    let a = file
        .group("steady/sensitivities/orientation.alpha_bar")
        .unwrap();
    assert_eq!(string_attr(&a.dataset("v").unwrap(), "units"), "m/s");
    drop((g, a, file));

    let surface = |slope: f64| -> f64 {
        let s = edited(&dir, "/geometry/slope_deg", json!(slope));
        let o = rodflow(
            &[
                "steady",
                s.to_str().unwrap(),
                "-o",
                "fd.h5",
                "--force",
                "--no-error-estimate",
            ],
            &dir,
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let f = hdf5::File::open(dir.join("fd.h5")).unwrap();
        let v: Vec<f64> = f.dataset("steady/v").unwrap().read_raw().unwrap();
        *v.last().unwrap()
    };
    let fd = (surface(30.01) - surface(29.99)) / 0.02;
    let exact = *dv.last().unwrap();
    assert!((exact - fd).abs() < 1e-4 * fd.abs(), "{exact} vs {fd}");

    let o = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            "x.h5",
            "--sensitivities",
            "numerics.cells",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`numerics.cells` is not one of"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("x.h5").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `rodflow fit` on the shipped worked example (scenarios/fit: synthetic
/// data of the dense case at ᾱ = 0.004, ν̄ = 0.03 with noise of 1e-3,
/// scripts/make_fit_example.py): the report and the fitted scenario, the
/// truth within the reported 2σ; a bad fit file exits 2 naming the field,
/// a start without steady flow exits 3.
#[test]
fn fit_writes_the_report_and_the_fitted_scenario() {
    let dir = temp_dir("fit");
    let fit_file = repo().join("scenarios/fit/fit.json");
    let out = rodflow(&["fit", fit_file.to_str().unwrap(), "-o", "out"], &dir);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let printed = stdout(&out);
    assert!(printed.starts_with("fit: converged, chi2 "), "{printed}");
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/fit.json")).unwrap()).unwrap();
    assert_eq!(report["status"], "converged");
    assert_eq!(report["dof"], 55);
    for (k, truth) in [0.004, 0.03].iter().enumerate() {
        let p = &report["parameters"][k];
        let (v, s) = (p["value"].as_f64().unwrap(), p["sigma"].as_f64().unwrap());
        assert!((v - truth).abs() < 2.0 * s, "{}: {v} ± {s}", p["name"]);
        assert!(printed.contains(p["name"].as_str().unwrap()));
    }
    let scans = report["profile_likelihood"].as_array().unwrap();
    assert_eq!(scans.len(), 2);
    for scan in scans {
        let interval = scan["interval_68"].as_array().unwrap();
        assert!(interval.iter().all(|x| x.is_f64()), "{scan}");
    }
    let h5 = hdf5::File::open(dir.join("out/fit.h5")).unwrap();
    assert_eq!(string_attr(&h5, "status"), "converged");
    assert_eq!(h5.dataset("data_0/y").unwrap().shape(), vec![57]);
    drop(h5);
    let best = rodflow::Scenario::from_path(&dir.join("out/best.json")).unwrap();
    assert_eq!(
        best.number_at("orientation.alpha_bar"),
        report["parameters"][0]["value"].as_f64()
    );
    // Existing outputs need --force.
    let again = rodflow(&["fit", fit_file.to_str().unwrap(), "-o", "out"], &dir);
    assert_eq!(again.status.code(), Some(1));
    assert!(stderr(&again).contains("--force"));

    let bad = scenario_file(
        &dir,
        "bad.json",
        &format!(
            r#"{{"scenario": "{}", "parameters": {{}}, "data": [{{"file": "x.csv"}}]}}"#,
            paper("alpha-0.01_nu-0.05.json").display()
        ),
    );
    let out = rodflow(&["fit", bad.to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("parameters: at least one parameter"),
        "{}",
        stderr(&out)
    );

    std::fs::write(
        dir.join("p.csv"),
        "y_bar,quantity,value,sigma\n0.5,v,0.01,0.001\n",
    )
    .unwrap();
    let flat = scenario_file(
        &dir,
        "flat.json",
        &format!(
            r#"{{"scenario": "{}", "data": [{{"file": "p.csv"}}],
                "parameters": {{"geometry.slope_deg": {{"initial": 1, "min": 0.5, "max": 60}}}}}}"#,
            paper("alpha-0.01_nu-0.05.json").display()
        ),
    );
    let out = rodflow(&["fit", flat.to_str().unwrap(), "-o", "flat"], &dir);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("no steady flow at the initial parameters"));
    std::fs::remove_dir_all(&dir).unwrap();
}
