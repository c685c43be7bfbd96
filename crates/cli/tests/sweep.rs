//! End-to-end tests of `rodflow sweep`: the cases' files and index agree with
//! single `rodflow steady` runs, failed cases are recorded without stopping
//! the others, invalid sweep files exit 2 naming the problem, and shards
//! partition the cases and merge back into the whole sweep's index.

use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{read, string_attr, temp_dir, text, BIN};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn paper_sweep() -> PathBuf {
    repo().join("scenarios/sweeps/paper.json")
}

fn base_scenario() -> String {
    repo()
        .join("scenarios/paper/alpha-0.01_nu-0.05.json")
        .display()
        .to_string()
}

fn run(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("rodflow runs")
}

fn sweep_file(dir: &Path, value: &Value) -> PathBuf {
    let path = dir.join("sweep.json");
    std::fs::write(&path, value.to_string()).unwrap();
    path
}

fn index(dir: &Path, stem: &str) -> Value {
    let text = std::fs::read_to_string(dir.join(format!("{stem}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn cases(index: &Value) -> Vec<Value> {
    index["cases"].as_array().unwrap().clone()
}

/// `x` printed as `{:.p$}`, to compare with the steady summary line.
fn fixed(x: &Value, p: usize) -> String {
    format!("{:.p$}", x.as_f64().unwrap())
}

#[test]
fn sweep_cases_equal_single_steady_runs() {
    let dir = temp_dir("equal");
    let out = run(
        &[
            "sweep",
            paper_sweep().to_str().unwrap(),
            "-o",
            "sw",
            "--quiet",
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty(), "--quiet prints nothing on success");
    let index = index(&dir.join("sw"), "index");
    assert_eq!(
        index["counts"],
        json!({"ok": 9, "diagnosis": 0, "error": 0})
    );
    assert_eq!(
        index["vary"],
        json!(["orientation.alpha_bar", "orientation.nu_bar_s"])
    );
    let rows = cases(&index);
    assert_eq!(rows.len(), 9);

    let csv = std::fs::read_to_string(dir.join("sw/index.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "index,name,orientation.alpha_bar,orientation.nu_bar_s,status,message,\
         surface_velocity_m_s,surface_velocity_m_s_error,bulk_theta_deg,bulk_a3,bulk_zeta,\
         boundary_layer_thickness_m,bed_a3_error,theta_max_deg,theta_max_deg_error,\
         theta_max_height_m,newton_iterations,wall_time_ms,file"
    );

    for (k, (row, line)) in rows.iter().zip(lines).enumerate() {
        let alpha = &row["overrides"]["orientation.alpha_bar"];
        let nu = &row["overrides"]["orientation.nu_bar_s"];
        // First vary entry outermost.
        assert_eq!(row["index"], json!(k));
        assert_eq!(alpha, &[json!(0.001), json!(0.005), json!(0.01)][k / 3]);
        assert_eq!(nu, &[json!(0), json!(0.02), json!(0.05)][k % 3]);
        assert_eq!(
            row["name"],
            json!(format!("alpha_bar-{alpha}_nu_bar_s-{nu}"))
        );
        assert_eq!(row["status"], "ok");
        let r = &row["results"];

        // The CSV line carries the same numbers.
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[1], row["name"]);
        assert_eq!(cells[6].parse::<f64>().unwrap(), r["surface_velocity_m_s"]);
        assert_eq!(
            cells[7].parse::<f64>().unwrap(),
            r["surface_velocity_m_s_error"]
        );
        assert_eq!(
            cells[11].parse::<f64>().unwrap(),
            r["boundary_layer_thickness_m"]
        );
        assert_eq!(cells[18], row["file"]);

        // The same scenario, run on its own.
        let scenario = repo().join(format!("scenarios/paper/alpha-{alpha}_nu-{nu}.json"));
        let single = dir.join(format!("single-{k}.h5"));
        let out = run(
            &[
                "steady",
                scenario.to_str().unwrap(),
                "-o",
                single.to_str().unwrap(),
            ],
            &dir,
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let line = text(&out.stdout);

        let swept = hdf5::File::open(dir.join("sw").join(row["file"].as_str().unwrap())).unwrap();
        let alone = hdf5::File::open(&single).unwrap();
        let steady = swept.group("steady").unwrap();
        for name in steady.member_names().unwrap() {
            if ["i", "j"].contains(&name.as_str()) {
                // The tensor's index labels ("x", "y", "z"): text, not numbers.
                let labels = |f: &hdf5::File| -> Vec<String> {
                    let ds = f.dataset(&format!("steady/{name}")).unwrap();
                    let v: Vec<hdf5::types::VarLenUnicode> = ds.read_raw().unwrap();
                    v.iter().map(|s| s.as_str().to_owned()).collect()
                };
                assert_eq!(labels(&swept), labels(&alone), "{name}");
                continue;
            }
            let (a, b) = (
                read(&swept, &format!("steady/{name}")),
                read(&alone, &format!("steady/{name}")),
            );
            let same = a.len() == b.len()
                && a.iter()
                    .zip(&b)
                    .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()));
            assert!(same, "case {k}: /steady/{name} differs from the single run");
        }
        // The error estimate of `rodflow steady`, in the file and the index.
        let estimated = |f: &hdf5::File, name: &str| -> f64 {
            f.group("steady")
                .unwrap()
                .attr(name)
                .unwrap()
                .read_scalar()
                .unwrap()
        };
        for (attribute, column) in [
            ("surface_velocity_m_s_error", "surface_velocity_m_s_error"),
            ("theta_max_deg_error", "theta_max_deg_error"),
        ] {
            let in_file = estimated(&swept, attribute);
            assert_eq!(
                in_file,
                estimated(&alone, attribute),
                "case {k}: {attribute}"
            );
            assert_eq!(r[column], in_file, "case {k}: {column}");
        }
        let case_scenario: Value = serde_json::from_str(&string_attr(&swept, "scenario")).unwrap();
        assert_eq!(&case_scenario["orientation"]["alpha_bar"], alpha);
        assert_eq!(
            case_scenario["name"],
            json!(format!("paper {}", row["name"].as_str().unwrap()))
        );

        // The index's numbers are the file's.
        let v = read(&swept, "steady/v");
        let y = read(&swept, "steady/y");
        let theta = read(&swept, "steady/theta");
        let a3 = read(&swept, "steady/nematic_order");
        assert_eq!(r["surface_velocity_m_s"], json!(v[v.len() - 1]));
        let (imax, tmax) = theta
            .iter()
            .enumerate()
            .filter(|(_, t)| t.is_finite())
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &t)| if t > b.1 { (i, t) } else { b },
            );
        assert_eq!(r["theta_max_deg"], json!(tmax));
        assert_eq!(r["theta_max_height_m"], json!(y[imax]));
        let surface = a3[a3.len() - 1];
        let layer = y
            .iter()
            .zip(&a3)
            .filter(|(_, a)| (*a - surface).abs() > 0.01 * surface)
            .map(|(y, _)| *y)
            .fold(0.0, f64::max);
        assert_eq!(r["boundary_layer_thickness_m"], json!(layer));
        assert!(layer > 0.0 && layer < y[y.len() - 1]);
        let iterations: u64 = steady
            .attr("newton_iterations")
            .unwrap()
            .read_scalar()
            .unwrap();
        assert_eq!(r["newton_iterations"], json!(iterations));
        // ... and the single run's summary line says the same.
        for expected in [
            format!("surface velocity {:.4e} m/s", v[v.len() - 1]),
            format!("bulk theta {} deg", fixed(&r["bulk_theta_deg"], 3)),
            format!("bulk a_3 {}", fixed(&r["bulk_a3"], 4)),
            format!("zeta {}", fixed(&r["bulk_zeta"], 4)),
            format!("{iterations} Newton iterations"),
        ] {
            assert!(line.contains(&expected), "{line:?} lacks {expected:?}");
        }
    }
}

#[test]
fn failed_cases_are_recorded_and_the_others_run() {
    let dir = temp_dir("failed");
    let file = sweep_file(
        &dir,
        &json!({
            "name": "slopes",
            "base": base_scenario(),
            "set": {"numerics.cells": 50},
            "vary": {"geometry.slope_deg": [30, 0.5, 80], "numerics.max_newton_iterations": [60]},
        }),
    );
    let out = run(&["sweep", file.to_str().unwrap(), "-o", "o"], &dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("3 cases: 1 ok, 2 diagnoses"), "{stdout}");
    let rows = cases(&index(&dir.join("o"), "index"));
    let status: Vec<&str> = rows.iter().map(|r| r["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["ok", "diagnosis", "diagnosis"]);
    assert!(rows[1]["message"].as_str().unwrap().contains("static"));
    assert!(rows[2]["message"].as_str().unwrap().contains("accelerates"));
    for row in &rows[1..] {
        assert!(row["message"]
            .as_str()
            .unwrap()
            .starts_with("no steady flow"));
        assert_eq!(row["file"], Value::Null);
        assert_eq!(row["results"], Value::Null);
        let name = row["name"].as_str().unwrap();
        assert!(!dir.join("o").join(format!("{name}.h5")).exists());
    }
    assert!(dir
        .join("o/slope_deg-30_max_newton_iterations-60.h5")
        .exists());
    let csv = std::fs::read_to_string(dir.join("o/index.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    assert!(csv.contains(",diagnosis,"));

    // An unexpected error (Newton cut off) is recorded too, but exits 1.
    let file = sweep_file(
        &dir,
        &json!({
            "base": base_scenario(),
            "set": {"numerics.cells": 50},
            "vary": {"numerics.max_newton_iterations": [60, 1]},
        }),
    );
    let out = run(&["sweep", file.to_str().unwrap(), "-o", "e"], &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stdout).contains("2 cases: 1 ok, 1 error"));
    assert!(text(&out.stderr).contains("max_newton_iterations-1 error"));
    let rows = cases(&index(&dir.join("e"), "index"));
    assert_eq!(rows[0]["status"], "ok");
    assert_eq!(rows[1]["status"], "error");
}

#[test]
fn invalid_sweep_files_exit_2_naming_the_problem() {
    let dir = temp_dir("invalid");
    let base = base_scenario();
    let vary = json!({"orientation.alpha_bar": [0.001]});
    let mut cases: Vec<(String, &str)> = vec![
        ("{\"base\": ".into(), "invalid sweep file"),
        (json!({"vary": vary}).to_string(), "missing field `base`"),
        (
            json!({"base": base, "vary": vary, "colour": 1}).to_string(),
            "unknown field `colour`",
        ),
        (
            json!({"base": base, "vary": {"orientation.alpha_bar": 0.1}}).to_string(),
            "in vary.orientation.alpha_bar",
        ),
        (
            json!({"base": base, "vary": {"orientation.alpha_bar": []}}).to_string(),
            "vary.orientation.alpha_bar is an empty list",
        ),
        (
            json!({"base": base, "vary": {"orientation.alpa": [1]}}).to_string(),
            "sweep case alpa-1: invalid scenario JSON in orientation.alpa: unknown field `alpa`",
        ),
        (
            json!({"base": base, "vary": {"orientation.alpha_bar": [0.01, -1]}}).to_string(),
            "sweep case alpha_bar--1: orientation.alpha_bar = -1",
        ),
        (
            json!({"base": base, "vary": {"geometry.slope_deg.x": [1]}}).to_string(),
            "`geometry.slope_deg` is not an object",
        ),
        (
            format!("{{\"base\": \"{base}\", \"vary\": {{\"a.b\": [1], \"a.b\": [2]}}}}"),
            "duplicate key `a.b`",
        ),
        (
            json!({"base": base, "vary": vary, "solver": "transient"}).to_string(),
            "unknown variant `transient`",
        ),
        (
            json!({"base": "no-such.json", "vary": vary}).to_string(),
            "no-such.json",
        ),
        (
            json!({"base": base, "vary": {"orientation.alpha_bar": [0.01, 0.01]}}).to_string(),
            "both get the name `alpha_bar-0.01`",
        ),
        (
            json!({"base": base, "vary": {"orientation..alpha_bar": [1]}}).to_string(),
            "is not a dotted field path",
        ),
    ];
    let huge: serde_json::Map<String, Value> = (0..12)
        .map(|i| (format!("a{i}.b"), json!((0..100).collect::<Vec<_>>())))
        .collect();
    cases.push((
        json!({"base": base, "vary": huge}).to_string(),
        "more than 1000000 cases",
    ));
    for (k, (content, expected)) in cases.iter().enumerate() {
        let file = dir.join(format!("bad-{k}.json"));
        std::fs::write(&file, content).unwrap();
        let out_dir = format!("out-{k}");
        let out = run(&["sweep", file.to_str().unwrap(), "-o", &out_dir], &dir);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{content}: {stderr}");
        assert!(
            stderr.contains(expected),
            "{content}: {stderr:?} lacks {expected:?}"
        );
        assert!(
            !dir.join(&out_dir).exists(),
            "an invalid sweep writes nothing"
        );
    }
    for shard in ["0/3", "4/3", "1", "a/b"] {
        let out = run(
            &["sweep", paper_sweep().to_str().unwrap(), "--shard", shard],
            &dir,
        );
        assert_eq!(out.status.code(), Some(2), "--shard {shard}");
    }
    let out = run(&["sweep"], &dir);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn existing_files_need_force() {
    let dir = temp_dir("force");
    let file = sweep_file(
        &dir,
        &json!({"base": base_scenario(), "set": {"numerics.cells": 50},
                "vary": {"orientation.alpha_bar": [0.001, 0.01]}}),
    );
    let args = ["sweep", file.to_str().unwrap(), "-o", "o", "-q"];
    assert!(run(&args, &dir).status.success());
    let again = run(&args, &dir);
    assert_eq!(again.status.code(), Some(1));
    assert!(text(&again.stderr).contains("--force"));
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(run(&forced, &dir).status.success());

    // A case file open in a reader (h5py's shared lock) is never replaced:
    // that case is an error naming the file, the other case is written.
    let held = dir.join("o/alpha_bar-0.001.h5");
    let before = std::fs::read(&held).unwrap();
    let reader = hdf5::File::open(&held).unwrap();
    let busy = run(&forced, &dir);
    assert_eq!(busy.status.code(), Some(1), "{}", text(&busy.stderr));
    assert!(
        text(&busy.stderr).contains("is in use by another process"),
        "{}",
        text(&busy.stderr)
    );
    drop(reader);
    assert_eq!(
        std::fs::read(&held).unwrap(),
        before,
        "the held file is untouched"
    );
    let rows = cases(&index(&dir.join("o"), "index"));
    let status: Vec<&str> = rows.iter().map(|r| r["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["error", "ok"]);
}

#[test]
fn shards_partition_the_cases_and_merge_into_the_whole_index() {
    let dir = temp_dir("shards");
    let sweep = paper_sweep();
    let whole = run(
        &["sweep", sweep.to_str().unwrap(), "-o", "whole", "-q"],
        &dir,
    );
    assert!(whole.status.success());
    let whole = index(&dir.join("whole"), "index");

    for n in [1usize, 3, 4] {
        let out_dir = format!("shards-{n}");
        let mut seen = BTreeSet::new();
        for i in 1..=n {
            let shard = format!("{i}/{n}");
            let out = run(
                &[
                    "sweep",
                    sweep.to_str().unwrap(),
                    "-o",
                    &out_dir,
                    "--shard",
                    &shard,
                ],
                &dir,
            );
            assert!(out.status.success(), "{}", text(&out.stderr));
            assert!(text(&out.stdout).contains(&format!("(shard {i}/{n})")));
            let part = index(&dir.join(&out_dir), &format!("index-shard-{i}-of-{n}"));
            assert_eq!(part["shard"], json!({"index": i, "count": n}));
            assert_eq!(part["cases_total"], 9);
            for row in cases(&part) {
                let k = row["index"].as_u64().unwrap() as usize;
                assert_eq!(k % n, i - 1, "case {k} in shard {i}/{n}");
                assert!(seen.insert(k), "case {k} in two shards");
            }
        }
        assert_eq!(seen, (0..9).collect(), "{n} shards cover every case once");
        let h5 = std::fs::read_dir(dir.join(&out_dir))
            .unwrap()
            .filter(|e| e.as_ref().unwrap().path().extension() == Some("h5".as_ref()))
            .count();
        assert_eq!(h5, 9);

        let merged = run(&["sweep", "--merge", &out_dir], &dir);
        assert!(merged.status.success(), "{}", text(&merged.stderr));
        let merged = index(&dir.join(&out_dir), "index");
        assert_eq!(merged["shard"], Value::Null);
        assert_eq!(merged["counts"], whole["counts"]);
        for (a, b) in cases(&merged).iter().zip(cases(&whole)) {
            for key in ["index", "name", "overrides", "status", "results", "file"] {
                assert_eq!(a[key], b[key], "merged {key}");
            }
        }
    }

    // A missing shard is an error naming what is missing.
    std::fs::remove_file(dir.join("shards-4/index-shard-2-of-4.json")).unwrap();
    let out = run(&["sweep", "--merge", "shards-4", "--force"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("expected shards 1..=4"));
}
