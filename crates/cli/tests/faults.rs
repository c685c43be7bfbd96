//! Faults while writing results: a file-size limit hit mid-run (`ulimit -f`,
//! standing in for a full disk), an output directory that cannot be written
//! and a static slope reported at t_end. Each ends with a clear error and a
//! non-zero exit code; what was written before the fault stays readable,
//! and nothing half-written appears under the final name.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{string_attr, temp_dir, text, BIN};

/// The paper scenario on `cells` cells, edited, written to `dir/name`.
fn scenario(dir: &Path, name: &str, cells: usize, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let paper =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(paper).unwrap()).unwrap();
    v["numerics"] = json!({ "cells": cells });
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

/// `rodflow ARGS` under `ulimit -f BLOCKS` (sh's 512-byte blocks).
fn limited(blocks: u64, args: &[&str]) -> Output {
    let mut command = format!("ulimit -f {blocks}; exec {BIN}");
    for a in args {
        command.push_str(&format!(" '{a}'"));
    }
    Command::new("sh")
        .arg("-c")
        .arg(command)
        .output()
        .expect("sh runs")
}

#[test]
fn file_size_limit_mid_run_keeps_the_snapshots_before_it() {
    let dir = temp_dir("ulimit");
    let s = scenario(&dir, "s.json", 50, |_| {});
    let out = dir.join("out.h5");
    // 1024 blocks = 512 KiB: the layout and ~30 of the ~70 snapshots fit.
    let o = limited(
        1024,
        &[
            "run",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ],
    );
    let err = text(&o.stderr);
    println!("{err}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rodflow: error: cannot grow output file")
            && err.contains("File too large")
            && err.contains("file-size limit"),
        "{err}"
    );
    let f = hdf5::File::open(&out).expect("the file stays readable");
    let time: Vec<f64> = f.dataset("transient/time").unwrap().read_raw().unwrap();
    let v = f.dataset("transient/v").unwrap();
    let velocity: Vec<f64> = v.read_raw().unwrap();
    println!(
        "{} snapshots readable, last t = {:?}",
        time.len(),
        time.last()
    );
    assert!(time.len() > 5, "{} snapshots", time.len());
    assert_eq!(v.shape(), vec![time.len(), 51]);
    assert!(time.windows(2).all(|w| w[1] > w[0]));
    assert!(velocity.iter().all(|x| x.is_finite()));
    assert_eq!(string_attr(&f, "status"), "failed");
    assert!(string_attr(&f, "error").contains("File too large"));
    drop(f);

    // The steady solver's file is written whole or not at all: a 4000-cell
    // result (~1 MB) under a 64 KiB limit leaves nothing behind.
    let s = scenario(&dir, "fine.json", 4000, |_| {});
    let out = dir.join("steady.h5");
    let o = limited(
        128,
        &["steady", s.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rodflow: error: cannot write HDF5 file"),
        "{err}"
    );
    // HDF5's message names the file the user gave, not its staging name.
    assert!(!err.contains(".creating"), "{err}");
    assert!(!out.exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".h5") && n != "out.h5")
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Check the outcome of a run under a file-size limit: either it ended
/// (exit 0, its file whole, a row for every step), or it failed with the limit named (exit 1)
/// and left no file or a readable one, status `failed`, its times
/// increasing and its fields finite up to them.
fn outcome_is_clean(o: &Output, out: &Path, case: &str) {
    let err = text(&o.stderr);
    match o.status.code() {
        Some(0) => {}
        Some(1) => assert!(err.contains("File too large"), "{case}: {err}"),
        other => panic!("{case}: exit {other:?}: {err}"),
    }
    if !out.exists() {
        assert_eq!(
            o.status.code(),
            Some(1),
            "{case}: no file after a clean end"
        );
        return;
    }
    let f = hdf5::File::open(out).unwrap_or_else(|e| panic!("{case}: unreadable: {e}: {err}"));
    let status = string_attr(&f, "status");
    if o.status.code() == Some(1) {
        assert_eq!(status, "failed", "{case}");
    } else {
        assert!(status == "steady" || status == "t_end", "{case}: {status}");
        // Every step's row is there.
        let steps: u64 = f.attr("steps").unwrap().read_scalar().unwrap();
        let rows = f.dataset("transient/steps/time").unwrap().shape()[0];
        assert_eq!(rows as u64, steps, "{case}");
    }
    let time: Vec<f64> = f.dataset("transient/time").unwrap().read_raw().unwrap();
    assert!(time.windows(2).all(|w| w[1] > w[0]), "{case}");
    let a = f.dataset("transient/A").unwrap();
    let values: Vec<f64> = a.read_raw().unwrap();
    let per_row: usize = a.shape()[1..].iter().product();
    assert!(
        values[..time.len() * per_row].iter().all(|x| x.is_finite()),
        "{case}"
    );
}

/// A file-size limit anywhere in a run never leaves an unreadable file, nor
/// a run that ends "well" having lost its rows: swept over the limits where
/// the layout, the blocks of snapshots, the step rows and the end writes
/// meet it, for a layer (one block of ~70 snapshots of 51 nodes) and for a
/// homogeneous scene (one node, 5000 snapshots, where the chunks' index
/// outweighs the numbers). Before the reserve counted the index and the
/// step chunks, a limit of 972 blocks left the layer's file unreadable,
/// and 350 and 600–700 the scene's.
#[test]
fn file_size_limits_swept_leave_readable_files() {
    let dir = temp_dir("ulimit-sweep");
    let layer = scenario(&dir, "layer.json", 50, |_| {});
    let shear = {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/scenes/homogeneous-simple-shear.json");
        let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let t_end = v["transient"]["t_end_s"].as_f64().unwrap_or(2000.0);
        let times: Vec<f64> = (1..=5000).map(|k| t_end * k as f64 / 5000.0).collect();
        v["transient"]["snapshot_times_s"] = json!(times);
        let path = dir.join("shear.json");
        std::fs::write(&path, v.to_string()).unwrap();
        path
    };
    let out = dir.join("out.h5");
    let cases = (900..=1100)
        .step_by(8)
        .map(|blocks| (&layer, blocks))
        .chain((300..=800).step_by(50).map(|blocks| (&shear, blocks)));
    for (s, blocks) in cases {
        let _ = std::fs::remove_file(&out);
        let o = limited(
            blocks,
            &[
                "run",
                s.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--quiet",
            ],
        );
        outcome_is_clean(&o, &out, &format!("{} at {blocks} blocks", s.display()));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// With `--force`, an old file stays until the new one is whole: a run whose
/// new file cannot even be made (its layout and first disk space past a
/// file-size limit) fails and leaves the old file as it was.
#[test]
fn a_forced_run_that_cannot_make_its_file_keeps_the_old_one() {
    let dir = temp_dir("ulimit-force");
    let s = scenario(&dir, "fine.json", 4000, |_| {});
    let out = dir.join("old.h5");
    std::fs::write(&out, "precious").unwrap();
    let o = limited(
        1000,
        &[
            "run",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--force",
            "--quiet",
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "old.h5" && n != "fine.json")
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Output paths that cannot be written. The tests run as root, for whom a
/// `chmod 555` directory is still writable; instead: a path below a regular
/// file (not a directory, for anyone) and a path in /proc (no regular files
/// can be created there, even by root).
#[test]
fn unwritable_output_paths_are_refused_with_nothing_written() {
    let dir = temp_dir("unwritable");
    let s = scenario(&dir, "s.json", 50, |_| {});
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let below_file = file.join("out.h5");
    let in_proc = PathBuf::from(format!("/proc/rodflow-{}.h5", std::process::id()));
    for command in ["steady", "run"] {
        // What the message must say, and the path it must name.
        for (out, expect, named) in [
            (&below_file, "is not a directory", &file),
            (&in_proc, "cannot write output file", &in_proc),
        ] {
            let o = Command::new(BIN)
                .args([command, s.to_str().unwrap(), "-o", out.to_str().unwrap()])
                .output()
                .unwrap();
            let err = text(&o.stderr);
            println!("{command} -o {}: {err}", out.display());
            assert_eq!(o.status.code(), Some(1), "{err}");
            assert!(
                err.starts_with("rodflow: error:") && err.contains(expect),
                "{err}"
            );
            // A path the user gave, not the hidden file it is made under.
            assert!(err.contains(named.to_str().unwrap()), "{err}");
            assert!(!err.contains(".creating"), "{err}");
            assert!(!out.exists());
        }
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A static slope creeps at the regularisation's rates and would reach the
/// driver's steady test only after ~1e7 s; at the default t_end (2000 s)
/// `rodflow run` applies the steady diagnosis to the final orientation: exit
/// 3, the height named, `status = diagnosis`.
#[test]
fn static_slope_at_t_end_is_a_diagnosis() {
    let dir = temp_dir("static");
    for slope in [1.0, 1.7] {
        let s = scenario(&dir, "gentle.json", 50, |v| {
            v["geometry"]["slope_deg"] = json!(slope);
            v["orientation"]["nu_bar_s"] = json!(0);
        });
        let out = dir.join(format!("gentle-{slope}.h5"));
        let o = Command::new(BIN)
            .args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap()])
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(3), "{slope}°: {err}");
        assert!(
            err.contains("no steady flow: at y = ")
                && err.contains("y/h = ")
                && err.contains("static"),
            "{err}"
        );
        let f = hdf5::File::open(&out).unwrap();
        assert_eq!(string_attr(&f, "status"), "diagnosis");
        assert!(string_attr(&f, "diagnosis").contains("static"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unknown_kernel_path_is_refused() {
    // RODFLOW_KERNELS takes `auto` or `baseline` (README, "Performance").
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/alpha-0.01_nu-0.05.json");
    let o = Command::new(BIN)
        .arg("check")
        .arg(&scenario)
        .env("RODFLOW_KERNELS", "avx512")
        .output()
        .expect("rodflow runs");
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("RODFLOW_KERNELS = \"avx512\": must be one of auto, baseline"),
        "{err}"
    );
    for value in ["auto", "baseline"] {
        let o = Command::new(BIN)
            .arg("check")
            .arg(&scenario)
            .env("RODFLOW_KERNELS", value)
            .output()
            .expect("rodflow runs");
        assert_eq!(o.status.code(), Some(0), "{value}: {}", text(&o.stderr));
    }
}
