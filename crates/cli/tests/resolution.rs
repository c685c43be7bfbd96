//! The resolution check of the bed's boundary layer, end to end: a thin
//! layer (ᾱ = 1e-5) on too coarse a grid makes `rodflow steady`, `run` and
//! `sweep` warn on stderr with the cells in the layer and the cells needed,
//! and the file records `boundary_layer_thickness_m`, `boundary_layer_cells`
//! and `under_resolved`; on a fine grid there is no warning and
//! `under_resolved = 0`. The threshold (8 cells) is measured in
//! `tests/hard_cases.rs` and `docs/hard-cases.md`.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{temp_dir, text, BIN};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The paper scenario with ᾱ = 1e-5 on `cells` cells, written to `dir`.
fn thin_layer(dir: &Path, cells: usize) -> PathBuf {
    let paper = repo().join("scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(paper).unwrap()).unwrap();
    v["orientation"]["alpha_bar"] = json!(1e-5);
    v["numerics"] = json!({ "cells": cells });
    let path = dir.join(format!("thin-{cells}.json"));
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

fn rodflow(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("rodflow runs")
}

/// The three resolution attributes of a file: (δ, cells, under_resolved).
fn attributes(path: &Path) -> (f64, u64, u8) {
    let file = hdf5::File::open(path).unwrap();
    (
        file.attr("boundary_layer_thickness_m")
            .unwrap()
            .read_scalar()
            .unwrap(),
        file.attr("boundary_layer_cells")
            .unwrap()
            .read_scalar()
            .unwrap(),
        file.attr("under_resolved").unwrap().read_scalar().unwrap(),
    )
}

/// The warning line of `stderr`, if any.
fn warning(stderr: &str) -> Option<&str> {
    stderr
        .lines()
        .find(|l| l.contains("rodflow: warning:") && l.contains("boundary layer"))
}

/// Check a warning for `cells` cells in the layer.
fn check_warning(line: &str, cells: u64) {
    assert!(
        line.contains(&format!("holds only {cells} cells"))
            && line.contains("at least 8 are needed for second-order accuracy")
            && line.contains("numerics.cells"),
        "{line}"
    );
}

#[test]
fn steady_warns_on_a_coarse_grid_only() {
    let dir = temp_dir("steady");
    for (cells, coarse) in [(50, true), (800, false)] {
        let out = dir.join(format!("thin-{cells}.h5"));
        let o = rodflow(&[
            "steady",
            thin_layer(&dir, cells).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let stderr = text(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        let (delta, layer_cells, under) = attributes(&out);
        println!("{cells} cells: δ = {delta:.3e} m, {layer_cells} cells in the layer; {stderr}");
        assert!(delta > 0.0 && delta < 0.02 * 0.19, "δ = {delta}");
        assert_eq!(under, u8::from(coarse));
        match warning(&stderr) {
            Some(line) => {
                assert!(coarse, "{line}");
                check_warning(line, layer_cells);
                assert!(line.contains(&format!("{delta:.3e} m")), "{line}");
            }
            None => assert!(!coarse, "no warning at {cells} cells: {stderr}"),
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn transient_run_warns_on_a_coarse_grid_only() {
    let dir = temp_dir("run");
    for (cells, coarse) in [(50, true), (800, false)] {
        let out = dir.join(format!("thin-{cells}.h5"));
        let o = rodflow(&[
            "run",
            thin_layer(&dir, cells).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let stderr = text(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        let (_, layer_cells, under) = attributes(&out);
        assert_eq!(under, u8::from(coarse), "{cells} cells: {stderr}");
        match warning(&stderr) {
            Some(line) => {
                assert!(coarse, "{line}");
                check_warning(line, layer_cells);
            }
            None => assert!(!coarse, "no warning at {cells} cells: {stderr}"),
        }
        if !coarse {
            break;
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_warns_per_case_and_records_it_in_the_index() {
    let dir = temp_dir("sweep");
    let sweep = dir.join("sweep.json");
    let base = thin_layer(&dir, 50);
    std::fs::write(
        &sweep,
        json!({
            "name": "thin",
            "base": base.file_name().unwrap().to_str().unwrap(),
            "solver": "steady",
            "vary": { "numerics.cells": [50, 800] }
        })
        .to_string(),
    )
    .unwrap();
    let out = dir.join("out");
    let o = rodflow(&[
        "sweep",
        sweep.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let stderr = text(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("boundary layer"))
        .collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    let cases = index["cases"].as_array().unwrap();
    let messages: Vec<&str> = cases
        .iter()
        .map(|c| c["message"].as_str().unwrap())
        .collect();
    assert!(messages[0].contains("holds only"), "{messages:?}");
    assert_eq!(messages[1], "", "{messages:?}");
    for (case, under) in cases.iter().zip([1, 0]) {
        let file = out.join(case["file"].as_str().unwrap());
        assert_eq!(attributes(&file).2, under, "{}", file.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
