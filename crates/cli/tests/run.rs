//! End-to-end tests of `rodflow run`: the `/transient` layout and status
//! values, `/steady` after a steady ending, resuming (after an interrupt and
//! after SIGKILL), SIGINT/SIGTERM, refusals of files that cannot be resumed,
//! and the runaway diagnosis.
//!
//! Tolerance for comparing end states (resumed vs uninterrupted run, and the
//! transient end state vs the steady solver's `/steady`): 1e-5 in `A` and in
//! `v` relative to its maximum, i.e. 10 × `transient.steady_tolerance`. Both
//! runs stop once the scaled time derivative (the change of `A` per unit of
//! local strain, of `v` per `g sin γ`) is below 1e-6, so each end state lies
//! within O(1e-6) of the same fixed point; the integration tolerances
//! (rtol 1e-6, atol 1e-9) and the regularisation (O(ε²) = 1e-10) are
//! smaller still. Measured: 3e-8 (resume) and 1e-7 (steady) at 50 cells.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

mod common;
use common::{hidden_in, read, string_attr, temp_dir, text, BIN};

/// See the crate documentation.
const END_STATE_TOL: f64 = 1e-5;

/// The paper scenario (steady at ~500 s) on `cells` cells, edited by `edit`,
/// written to `dir/name`.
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

fn rodflow(args: &[&Path], extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.arg("run").args(args).args(extra);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("rodflow runs")
}

/// One test at a time: a child process inherits the HDF5 files another
/// test thread holds open (HDF5 opens them without close-on-exec), and
/// with them their locks, so a parallel test's `rodflow` could find a file
/// "in use" that its own test has closed.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The last row of a `[T, ...]` dataset.
fn last_row(file: &hdf5::File, name: &str) -> Vec<f64> {
    let ds = file.dataset(name).unwrap();
    let all: Vec<f64> = ds.read_raw().unwrap();
    let per_row = all.len() / ds.shape()[0];
    all[all.len() - per_row..].to_vec()
}

/// Largest difference of `a` and `b`, relative to the largest `|b|` (or
/// absolute, for `relative = false`).
fn distance(a: &[f64], b: &[f64], relative: bool) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = if relative {
        b.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    } else {
        1.0
    };
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn steady_run_writes_the_documented_layout() {
    let _serial = serial();
    let dir = temp_dir("layout");
    let requested = [0.01, 0.1, 1.0, 10.0, 100.0];
    let s = scenario(&dir, "paper.json", 50, |v| {
        v["transient"] = json!({ "snapshot_times_s": requested });
    });
    let out = dir.join("run.h5");
    let o = rodflow(&[&s, Path::new("-o"), &out], &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // stderr is a pipe, not a terminal: no progress bar, nothing at all.
    assert_eq!(text(&o.stderr), "");
    let summary = text(&o.stdout);
    assert_eq!(summary.lines().count(), 1, "{summary}");
    for word in [
        "steady at t = ",
        "surface velocity",
        "bulk theta",
        "bulk a_3",
        "steps",
        "Jacobian evaluations",
        "factorisations",
        "run.h5",
    ] {
        assert!(summary.contains(word), "summary lacks {word}: {summary}");
    }

    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "steady");
    let stored = rodflow::Scenario::from_json_str(&string_attr(&f, "scenario")).unwrap();
    assert_eq!(stored, rodflow::Scenario::from_path(&s).unwrap());
    for name in ["steps", "jacobian_evaluations", "factorisations"] {
        let n: u64 = f.attr(name).unwrap().read_scalar().unwrap();
        assert!(n > 0, "{name}");
    }
    // Steady by its own scaled rate, not at a floor of round-off.
    let settled: u8 = f.attr("settled").unwrap().read_scalar().unwrap();
    assert_eq!(settled, 0);
    // The admissibility check of the snapshots and of /steady: the flat
    // Dirichlet-free bed keeps every eigenvalue in (0, 1), the trace is
    // exact by construction (in-plane unknowns), p = 0 at the surface.
    // Tolerance 10 (atol + rtol) = 1.00001e-5 for the transient, 10 × the
    // Newton tolerance floored at 1e-9 for the steady solver.
    for (group, tolerance) in [("transient", 10.0 * (1e-9 + 1e-6)), ("steady", 1e-9)] {
        let g = f.group(group).unwrap();
        let attr = |name: &str| -> f64 { g.attr(name).unwrap().read_scalar().unwrap() };
        assert!((attr("admissibility_tolerance") - tolerance).abs() < 1e-15 * tolerance);
        assert!(attr("trace_error_max") <= 1e-14, "{group}");
        let (low, high) = (attr("eigenvalue_min"), attr("eigenvalue_max"));
        assert!(low > 0.0 && low < 1.0 / 3.0, "{group}: {low}");
        assert!(high > 1.0 / 3.0 && high < 1.0, "{group}: {high}");
        assert_eq!(attr("pressure_min_pa"), 0.0, "{group}");
        assert_eq!(
            attr("pressure_min_y_m"),
            *read(&f, "steady/y").last().unwrap()
        );
    }
    // The error estimate of the steady end state (on by default).
    let steady = f.group("steady").unwrap();
    let error: f64 = steady
        .attr("surface_velocity_m_s_error")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert!(
        summary.contains(&format!("m/s ± {:.0e}", error.abs())),
        "{summary}"
    );
    drop(steady);
    let n = 51;
    let time = read(&f, "transient/time");
    let t_count = time.len();
    // The requested times, then the steady state.
    assert_eq!(&time[..5], &requested);
    assert_eq!(t_count, 6);
    assert!(time[5] > 100.0 && time[5] < 2000.0, "{time:?}");
    for (name, shape, units, coordinates) in [
        ("y", vec![n], "m", "y"),
        ("y_bar", vec![n], "1", "y"),
        ("time", vec![t_count], "s", "time"),
        ("v", vec![t_count, n], "m/s", "time y"),
        ("p", vec![t_count, n], "Pa", "time y"),
        ("A", vec![t_count, n, 3, 3], "1", "time y"),
        ("theta", vec![t_count, n], "degree", "time y"),
        ("nematic_order", vec![t_count, n], "1", "time y"),
        ("ordering", vec![t_count, n], "1", "time y"),
    ] {
        let ds = f.dataset(&format!("transient/{name}")).unwrap();
        assert_eq!(ds.shape(), shape, "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), coordinates, "{name}");
        assert!(!string_attr(&ds, "long_name").is_empty(), "{name}");
    }
    let steps = f.group("transient/steps").unwrap();
    let step_count = steps.dataset("time").unwrap().shape()[0];
    let accepted: u64 = f.attr("steps").unwrap().read_scalar().unwrap();
    assert_eq!(step_count as u64, accepted, "one record per accepted step");
    for (name, units) in [
        ("time", "s"),
        ("step_size", "s"),
        ("residual", "1"),
        ("surface_velocity", "m/s"),
        ("boundary_layer_thickness", "m"),
        ("theta_max_height", "m"),
        ("theta_max", "degree"),
    ] {
        let ds = steps.dataset(name).unwrap();
        assert_eq!(ds.shape(), [step_count], "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), "time", "{name}");
    }
    let step_time = read(&f, "transient/steps/time");
    assert!(step_time.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(*step_time.last().unwrap(), time[5]);
    let residual = read(&f, "transient/steps/residual");
    assert!(
        *residual.last().unwrap() < 1e-6,
        "steady below the tolerance"
    );
    let h = 100.0 * 0.0019;
    let blt = read(&f, "transient/steps/boundary_layer_thickness");
    assert!(blt.iter().all(|&b| (0.0..=h).contains(&b)));
    assert!(
        *blt.last().unwrap() > 0.0,
        "the flat bed leaves a boundary layer"
    );

    // /steady from the steady solver, beside the history, equal to its end.
    for (name, relative) in [("v", true), ("A", false)] {
        let d = distance(
            &last_row(&f, &format!("transient/{name}")),
            &read(&f, &format!("steady/{name}")),
            relative,
        );
        assert!(d < END_STATE_TOL, "{name}: {d:e}");
    }
    // The pressure follows from the closure with the regularised node rate,
    // which differs from the steady solver's near the free surface, where
    // the rate vanishes: compared to 1e-3 of its maximum.
    let dp = distance(&last_row(&f, "transient/p"), &read(&f, "steady/p"), true);
    assert!(dp < 1e-3, "p: {dp:e}");
    // Every handle closed: a reader's HDF5 lock would block the overwrite.
    drop((steps, f));

    // No overwriting without --force.
    let o = rodflow(&[&s, Path::new("-o"), &out], &[], &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("--force"), "{}", text(&o.stderr));
    let o = rodflow(&[&s, Path::new("-o"), &out], &["--force", "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        (text(&o.stdout), text(&o.stderr)),
        (String::new(), String::new())
    );
}

#[test]
fn t_end_and_diagnosis_endings() {
    let _serial = serial();
    let dir = temp_dir("endings");
    let s = scenario(&dir, "short.json", 50, |v| {
        v["transient"] = json!({ "t_end_s": 0.5 })
    });
    let out = dir.join("short.h5");
    let o = rodflow(&[&s, Path::new("-o"), &out], &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("reached t_end = 0.5000 s"));
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "t_end");
    assert_eq!(*read(&f, "transient/time").last().unwrap(), 0.5);
    assert!(!f.link_exists("steady"));
    drop(f);
    // Resuming a run that is over is refused.
    let o = rodflow(&[&s], &["--resume", out.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("is over (status t_end)"),
        "{}",
        text(&o.stderr)
    );

    // A runaway slope: no steady flow, exit 3, the diagnosis in the file.
    let s = scenario(&dir, "steep.json", 50, |v| {
        v["geometry"]["slope_deg"] = json!(80)
    });
    let out = dir.join("steep.h5");
    let o = rodflow(&[&s, Path::new("-o"), &out], &[], &[]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("no steady flow: at y = ") && err.contains("y/h = "),
        "{err}"
    );
    assert!(text(&o.stdout).starts_with("diagnosis at t = "));
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "diagnosis");
    let diagnosis = string_attr(&f, "diagnosis");
    assert!(
        diagnosis.contains("accelerates") && diagnosis.contains("y/h"),
        "{diagnosis}"
    );
}

#[test]
fn resumed_run_ends_as_the_uninterrupted_one() {
    let _serial = serial();
    let dir = temp_dir("resume");
    let s = scenario(&dir, "paper.json", 50, |_| {});
    let whole = dir.join("whole.h5");
    let o = rodflow(&[&s, Path::new("-o"), &whole], &["-q"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));

    let parts = dir.join("parts.h5");
    let o = rodflow(
        &[&s, Path::new("-o"), &parts],
        &[],
        &[("RODFLOW_STOP_AFTER_SNAPSHOTS", "40")],
    );
    assert_eq!(o.status.code(), Some(130), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("interrupted at t = "));
    assert!(text(&o.stderr).contains("--resume"), "{}", text(&o.stderr));
    let f = hdf5::File::open(&parts).unwrap();
    assert_eq!(string_attr(&f, "status"), "interrupted");
    let interrupted_at = *read(&f, "transient/time").last().unwrap();
    assert!(interrupted_at < 10.0, "{interrupted_at}");
    drop(f);

    let o = rodflow(&[&s], &["--resume", parts.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("steady at t = "));
    let (a, b) = (
        hdf5::File::open(&whole).unwrap(),
        hdf5::File::open(&parts).unwrap(),
    );
    assert_eq!(string_attr(&b, "status"), "steady");
    let time = read(&b, "transient/time");
    assert!(time.windows(2).all(|w| w[1] > w[0]), "{time:?}");
    assert!(time.contains(&interrupted_at));
    let step_time = read(&b, "transient/steps/time");
    assert!(step_time.windows(2).all(|w| w[1] > w[0]));
    for (name, relative) in [("v", true), ("A", false)] {
        let d = distance(
            &last_row(&b, &format!("transient/{name}")),
            &last_row(&a, &format!("transient/{name}")),
            relative,
        );
        assert!(d < END_STATE_TOL, "{name}: {d:e}");
    }
}

#[test]
fn files_that_cannot_be_resumed_are_refused() {
    let _serial = serial();
    let dir = temp_dir("refuse");
    let s = scenario(&dir, "paper.json", 50, |_| {});
    let resume = |file: &Path, scenario: &Path| {
        let o = rodflow(&[scenario], &["--resume", file.to_str().unwrap()], &[]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        let err = text(&o.stderr);
        assert!(!err.contains("panicked"), "{err}");
        err
    };
    let missing = dir.join("missing.h5");
    assert!(resume(&missing, &s).contains("no such file"));

    let garbage = dir.join("garbage.h5");
    let bytes: Vec<u8> = (0u32..4096)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(&garbage, bytes).unwrap();
    let err = resume(&garbage, &s);
    assert!(err.contains("not a readable HDF5 file"), "{err}");

    let foreign = dir.join("foreign.h5");
    {
        let f = hdf5::File::create(&foreign).unwrap();
        f.new_dataset::<f64>().shape([4]).create("x").unwrap();
    }
    let err = resume(&foreign, &s);
    assert!(
        err.contains("not a time history written by `rodflow run`"),
        "{err}"
    );

    // A steady file is not a transient one either.
    let steady = dir.join("steady.h5");
    let o = Command::new(BIN)
        .args([
            "steady",
            s.to_str().unwrap(),
            "-o",
            steady.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(resume(&steady, &s).contains("no group /transient"));

    // Another scenario.
    let out = dir.join("run.h5");
    let o = rodflow(
        &[&s, Path::new("-o"), &out],
        &[],
        &[("RODFLOW_STOP_AFTER_SNAPSHOTS", "5")],
    );
    assert_eq!(o.status.code(), Some(130));
    let other = scenario(&dir, "other.json", 50, |v| {
        v["geometry"]["slope_deg"] = json!(31)
    });
    let err = resume(&out, &other);
    assert!(
        err.contains(
            "different scenario (geometry.slope_deg: 30.0 in the file, 31.0 in the scenario)"
        ),
        "{err}"
    );
}

/// Cells of the runs the signal tests spawn: about a second to steady state.
const SPAWNED_CELLS: usize = 4000;

/// Wall time between the spawned runs' writes (s): their first blocks are
/// in the file well before they end.
const SPAWNED_WRITE_INTERVAL: &str = "0.1";

/// Spawn a run of a [`SPAWNED_CELLS`]-cell scenario, writing its history
/// every [`SPAWNED_WRITE_INTERVAL`], and wait until its file holds at least
/// `snapshots` snapshots. No wall-clock
/// limit: the wait ends on what the run does (its file grows, or the
/// process ends), however loaded the machine is.
// The child is returned to the caller, which waits for it (clippy cannot see that).
#[allow(clippy::zombie_processes)]
fn spawn_and_wait(dir: &Path, snapshots: usize) -> (Child, PathBuf, PathBuf) {
    let s = scenario(dir, "fine.json", SPAWNED_CELLS, |_| {});
    let out = dir.join("fine.h5");
    let mut child = Command::new(BIN)
        .args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--write-interval", SPAWNED_WRITE_INTERVAL])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        // The writer holds HDF5's file lock; read without taking it. A read
        // may meet a half-written append: try again.
        let count = hdf5::File::with_options()
            .with_fapl(|p| p.file_locking(false))
            .open(&out)
            .and_then(|f| f.dataset("transient/time"))
            .map(|d| d.shape()[0])
            .unwrap_or(0);
        if count >= snapshots {
            return (child, s, out);
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before {snapshots} snapshots were in {}",
                out.display()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn send(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn sigint_and_sigterm_interrupt_cleanly() {
    let _serial = serial();
    for (signal, code, name) in [("-INT", 130, "SIGINT"), ("-TERM", 143, "SIGTERM")] {
        let dir = temp_dir("signal");
        let (child, _, out) = spawn_and_wait(&dir, 3);
        send(&child, signal);
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{name}: {}", text(&o.stderr));
        assert!(text(&o.stdout).starts_with("interrupted at t = "), "{name}");
        assert!(text(&o.stderr).contains(&format!("interrupted by {name}")));
        let f = hdf5::File::open(&out).unwrap();
        assert_eq!(string_attr(&f, "status"), "interrupted", "{name}");
        let steps: u64 = f.attr("steps").unwrap().read_scalar().unwrap();
        assert!(steps > 0);
        // Interrupted well before the steady state (~500 s).
        assert!(*read(&f, "transient/time").last().unwrap() < 100.0);
    }
}

#[test]
fn sigkill_leaves_a_readable_file_that_resumes() {
    let _serial = serial();
    let dir = temp_dir("kill");
    let (mut child, s, out) = spawn_and_wait(&dir, 3);
    send(&child, "-KILL");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), None, "killed by the signal");

    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "running");
    let time = read(&f, "transient/time");
    let t_count = time.len();
    assert!(t_count >= 3);
    assert!(time.windows(2).all(|w| w[1] > w[0]));
    let nodes = SPAWNED_CELLS + 1;
    for (name, per_row) in [("v", nodes), ("p", nodes), ("A", nodes * 9)] {
        let ds = f.dataset(&format!("transient/{name}")).unwrap();
        assert!(ds.shape()[0] >= t_count, "{name}");
        let values: Vec<f64> = ds.read_raw().unwrap();
        assert!(
            values[..t_count * per_row].iter().all(|x| x.is_finite()),
            "{name}"
        );
    }
    drop(f);

    let o = rodflow(&[&s], &["--resume", out.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "steady");
    let time = read(&f, "transient/time");
    assert!(time.len() > t_count && time.windows(2).all(|w| w[1] > w[0]));
    assert!(f.link_exists("steady"));
}

/// A run killed while it creates its file (the first few tens of ms) leaves
/// no file under the final name, or one that opens: the layout is made
/// under a hidden staging name and renamed when complete. Killed at every
/// 2 ms from 0 to 100 ms after the spawn, the creation window (12–20 ms
/// on an idle host, 25–42 ms under load) is hit several times; a file
/// created under its final name failed to open after 14 of 93 such kills.
#[test]
fn a_run_killed_while_it_creates_its_file_leaves_none_or_a_readable_one() {
    let _serial = serial();
    let dir = temp_dir("kill-early");
    let s = scenario(&dir, "s.json", 1000, |_| {});
    let mut published = 0;
    for ms in (0..=100).step_by(2) {
        let out = dir.join(format!("early-{ms}.h5"));
        let mut child = Command::new(BIN)
            .args([
                "run",
                s.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "-q",
            ])
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(ms));
        let _ = child.kill();
        child.wait().unwrap();
        if out.exists() {
            let f = hdf5::File::open(&out)
                .unwrap_or_else(|e| panic!("killed after {ms} ms, {}: {e}", out.display()));
            assert_eq!(string_attr(&f, "status"), "running", "{ms} ms");
            assert!(f.dataset("transient/time").is_ok(), "{ms} ms");
            published += 1;
        }
    }
    // The later kills find the file made (a run takes ~0.3 s).
    assert!(published > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `rodflow SUBCOMMAND args…` (for the commands other than `run`).
fn rodflow_command(subcommand: &str, args: &[&str]) -> Output {
    Command::new(BIN)
        .arg(subcommand)
        .args(args)
        .output()
        .expect("rodflow runs")
}

/// The refusal of an output that another process holds: exit 1, the file
/// named and said to be in use.
fn assert_in_use(o: &Output, out: &Path, what: &str) {
    assert_eq!(o.status.code(), Some(1), "{what}: {}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!(
            "output file {} is in use by another process",
            out.display()
        )),
        "{what}: {err}"
    );
}

#[test]
fn a_second_writer_is_refused_and_the_running_run_ends_intact() {
    let _serial = serial();
    let dir = temp_dir("second-writer");
    let (child, s, out) = spawn_and_wait(&dir, 2);
    let (scen, file) = (s.to_str().unwrap(), out.to_str().unwrap());
    // Each refusal comes before the file is touched: HDF5 would have
    // truncated it before finding the lock.
    assert_in_use(
        &rodflow_command("run", &[scen, "-o", file, "--force", "--quiet"]),
        &out,
        "run --force",
    );
    assert_in_use(
        &rodflow_command("run", &[scen, "--resume", file, "--quiet"]),
        &out,
        "run --resume",
    );
    assert_in_use(
        &rodflow_command("steady", &[scen, "-o", file, "--force", "--quiet"]),
        &out,
        "steady --force",
    );
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).starts_with("steady at t = "),
        "{}",
        text(&o.stdout)
    );
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "steady");
    let time = read(&f, "transient/time");
    assert!(time.len() >= 2 && time.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(read(&f, "steady/v").len(), SPAWNED_CELLS + 1);
}

#[test]
fn a_file_open_in_a_reader_is_never_replaced() {
    let _serial = serial();
    let dir = temp_dir("reader");
    let s = scenario(&dir, "small.json", 20, |_| {});
    let out = dir.join("small.h5");
    let (scen, file) = (s.to_str().unwrap(), out.to_str().unwrap());
    let o = rodflow_command("steady", &[scen, "-o", file, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let before = std::fs::read(&out).unwrap();
    {
        // A reader, as h5py or a notebook holds it: HDF5's shared lock.
        let reader = hdf5::File::open(&out).unwrap();
        assert_in_use(
            &rodflow_command("steady", &[scen, "-o", file, "--force", "--quiet"]),
            &out,
            "steady --force",
        );
        assert_in_use(
            &rodflow_command("run", &[scen, "-o", file, "--force", "--quiet"]),
            &out,
            "run --force",
        );
        assert_eq!(
            std::fs::read(&out).unwrap(),
            before,
            "the file is untouched"
        );
        assert_eq!(read(&reader, "steady/v").len(), 21);
    }
    // Once the reader has closed it, --force replaces it.
    let o = rodflow_command("run", &[scen, "-o", file, "--force", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "steady");
}

/// A state that is not an orientation tensor is never continued as a
/// result: a run stopped after 5 snapshots, its last snapshot edited to a
/// tensor with the eigenvalue −0.05 at node 10 (trace kept), is refused on
/// `--resume` with a diagnosis naming the height and the time, and the file
/// says so.
#[test]
fn an_inadmissible_state_ends_the_run_with_a_diagnosis() {
    let _serial = serial();
    let dir = temp_dir("inadmissible");
    let s = scenario(&dir, "paper.json", 50, |_| {});
    let out = dir.join("run.h5");
    let o = rodflow(
        &[&s, Path::new("-o"), &out],
        &[],
        &[("RODFLOW_STOP_AFTER_SNAPSHOTS", "5")],
    );
    assert_eq!(o.status.code(), Some(130), "{}", text(&o.stderr));
    let (t_last, y_10) = {
        let f = hdf5::File::open_rw(&out).unwrap();
        let a = f.dataset("transient/A").unwrap();
        let mut values: Vec<f64> = a.read_raw().unwrap();
        let rows = a.shape()[0];
        // Row-major (time, y, i, j): A_yy of node 10 in the last row, moved
        // into A_xx so that the trace stays 1.
        let at = |i: usize, j: usize| (rows - 1) * 51 * 9 + 10 * 9 + 3 * i + j;
        let yy = values[at(1, 1)];
        values[at(1, 1)] = -0.05;
        values[at(0, 0)] += yy + 0.05;
        a.write_raw(&values).unwrap();
        (
            *read(&f, "transient/time").last().unwrap(),
            read(&f, "transient/y")[10],
        )
    };
    let o = rodflow(&[&s], &["--resume", out.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    let expected = format!(
        "the smallest eigenvalue of A is -5.000e-2 (allowed ≥ −1.0e-5) at y = {y_10:.4e} m, \
         t = {t_last:.4e} s"
    );
    assert!(err.contains("not a state of the model"), "{err}");
    assert!(err.contains(&expected), "{err}\nexpected: {expected}");
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(string_attr(&f, "status"), "diagnosis");
    assert!(string_attr(&f, "diagnosis").contains(&expected));
    assert!(!f.link_exists("steady"));
}

#[test]
fn a_file_that_cannot_be_made_is_the_error_of_the_run() {
    let _serial = serial();
    let dir = temp_dir("unmade");
    // With `--force` onto a directory that is not empty, the checks of the
    // name pass and only the rename that publishes the layout fails, on
    // the thread that makes it while the run starts.
    let out = dir.join("out.h5");
    std::fs::create_dir_all(out.join("inside")).unwrap();
    let flowing = scenario(&dir, "flowing.json", 50, |_| {});
    // A run that fails on its own at once: the integrator cannot take a
    // step at rtol 1e-16, before the layout's thread is done.
    let failing = scenario(&dir, "failing.json", 50, |v| {
        v["transient"] = json!({ "rtol": 1e-16, "atol": 1e-20 });
    });
    let alone = rodflow(
        &[&failing, Path::new("-o"), &dir.join("alone.h5")],
        &["-q"],
        &[],
    );
    assert_eq!(alone.status.code(), Some(1), "{}", text(&alone.stderr));
    assert!(text(&alone.stderr).contains("transient run failed"));
    for s in [&flowing, &failing] {
        let o = rodflow(&[s, Path::new("-o"), &out], &["--force", "-q"], &[]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
        let err = text(&o.stderr);
        assert!(
            err.starts_with("rodflow: error: cannot write output file")
                && err.contains("out.h5")
                && err.contains("Is a directory"),
            "{}: {err}",
            s.display()
        );
        assert_eq!(err.matches("cannot write").count(), 1, "said once: {err}");
        assert!(out.join("inside").is_dir(), "the directory is untouched");
        assert_eq!(hidden_in(&dir), Vec::<String>::new());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn both_kernel_paths_write_the_same_bits() {
    // The block solver's AVX2 compilation and the baseline one compute the
    // same operations in the same order (README, "Performance"): the whole
    // history, every snapshot and step row, must be the same to the bit.
    // On a CPU without AVX2 both runs take the baseline and agree trivially
    // (and so do they in a build for one CPU, `-C target-cpu`, where both
    // paths are compiled for it).
    let _serial = serial();
    let dir = temp_dir("kernels");
    let s = scenario(&dir, "paper.json", 60, |_| {});
    let (wide, baseline) = (dir.join("wide.h5"), dir.join("baseline.h5"));
    for (out, forced) in [(&wide, false), (&baseline, true)] {
        let mut cmd = Command::new(BIN);
        cmd.arg("run").arg(&s).arg("-o").arg(out);
        cmd.args(["-q", "--no-error-estimate"]);
        // The first run takes the path of the CPU, whatever this test's
        // environment says.
        match forced {
            true => cmd.env("RODFLOW_KERNELS", "baseline"),
            false => cmd.env_remove("RODFLOW_KERNELS"),
        };
        let o = cmd.output().expect("rodflow runs");
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    #[cfg(target_arch = "x86_64")]
    if !std::arch::is_x86_feature_detected!("avx2") {
        eprintln!("no AVX2 on this CPU: both runs took the baseline path");
    }
    let (a, b) = (
        hdf5::File::open(&wide).unwrap(),
        hdf5::File::open(&baseline).unwrap(),
    );
    assert_eq!(string_attr(&a, "status"), "steady");
    for name in [
        "transient/time",
        "transient/v",
        "transient/A",
        "transient/p",
        "transient/steps/time",
        "transient/steps/step_size",
        "transient/steps/residual",
        "transient/steps/theta_max",
    ] {
        let bits =
            |f: &hdf5::File| -> Vec<u64> { read(f, name).iter().map(|x| x.to_bits()).collect() };
        let (x, y) = (bits(&a), bits(&b));
        assert!(!x.is_empty(), "{name} is empty");
        assert_eq!(x, y, "{name}");
    }
}
