//! The transient writer: layout and attributes of `/transient`, appends,
//! status changes, and resuming (including the refusals).

use hdf5::types::VarLenUnicode;
use model::measures::profile_measures;
use orientation::invariants;
use orientation::SymTensor;
use rodflow_hdf5::dimensions::{is_attached, is_scale};
use rodflow_hdf5::{
    Fields, OutputError, ResumeError, RunStatistics, RunStatus, SnapshotFields, StepRecord,
    TransientFile, WRITE_INTERVAL,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn temp_path(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!(
        "rodflow-io-transient-{tag}-{}-{nanos}.h5",
        std::process::id()
    ))
}

const SCENARIO: &str = r#"{"name": "test", "transient": {"t_end_s": 10}}"#;
const N: usize = 5;

fn heights() -> Vec<f64> {
    (0..N).map(|i| 0.2 * i as f64 / (N - 1) as f64).collect()
}

/// A state at time `t`: velocity `t y`, an orientation that varies with height.
struct State {
    time: f64,
    v: Vec<f64>,
    p: Vec<f64>,
    a: Vec<SymTensor>,
}

fn state(t: f64) -> State {
    let y = heights();
    State {
        time: t,
        v: y.iter().map(|y| t * y).collect(),
        p: y.iter().map(|y| 1.0 - y).collect(),
        a: y.iter()
            .map(|y| SymTensor::from_components([0.4 + y, 0.4 - y, 0.2, 0.05, 0.0, 0.0]))
            .collect(),
    }
}

impl State {
    fn fields(&self) -> SnapshotFields<'_> {
        SnapshotFields {
            time_s: self.time,
            velocity_m_s: &self.v,
            pressure_pa: &self.p,
            orientation: &self.a,
        }
    }

    fn step(&self) -> StepRecord {
        StepRecord {
            time_s: self.time,
            step_size_s: 0.1,
            residual: 1.0 / (1.0 + self.time),
            surface_velocity_m_s: *self.v.last().unwrap(),
            orientation: profile_measures(
                &heights(),
                &self.a.iter().map(invariants).collect::<Vec<_>>(),
            ),
        }
    }
}

fn string_attr(loc: &hdf5::Location, name: &str) -> String {
    let v: VarLenUnicode = loc.attr(name).unwrap().read_scalar().unwrap();
    v.as_str().to_owned()
}

/// Write `snapshots` snapshots (at t = 1, 2, ...) with `steps_per` steps
/// before each.
fn write(path: &Path, snapshots: usize, steps_per: usize) -> TransientFile {
    write_every(path, snapshots, steps_per, WRITE_INTERVAL)
}

/// [`write`] with blocks written at most every `interval` of wall time.
fn write_every(
    path: &Path,
    snapshots: usize,
    steps_per: usize,
    interval: Duration,
) -> TransientFile {
    let mut f = TransientFile::create(path, SCENARIO, &heights(), false).unwrap();
    f.set_write_interval(interval);
    for k in 0..snapshots {
        for j in 1..=steps_per {
            let t = k as f64 + j as f64 / steps_per as f64;
            f.push_step(state(t).step()).unwrap();
        }
        f.append_snapshot(&state((k + 1) as f64).fields()).unwrap();
    }
    f
}

#[test]
fn layout_units_and_coordinates() {
    let path = temp_path("layout");
    let f = write_every(&path, 3, 60, Duration::ZERO);
    // Complete while the writer still holds the file (with no write
    // interval, flushed after each snapshot; the CLI tests read a running
    // file from another process).
    {
        let reader = hdf5::File::open(&path).unwrap();
        assert_eq!(string_attr(&reader, "status"), "running");
        assert_eq!(reader.dataset("transient/time").unwrap().shape(), [3]);
    }
    f.close().unwrap();

    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(string_attr(&file, "scenario"), SCENARIO);
    assert!(!string_attr(&file, "rodflow_version").is_empty());
    let g = file.group("transient").unwrap();
    for (name, shape, units, coordinates) in [
        ("y", vec![N], "m", "y"),
        ("y_bar", vec![N], "1", "y"),
        ("time", vec![3], "s", "time"),
        ("v", vec![3, N], "m/s", "time y"),
        ("p", vec![3, N], "Pa", "time y"),
        ("A", vec![3, N, 3, 3], "1", "time y"),
        ("theta", vec![3, N], "degree", "time y"),
        ("nematic_order", vec![3, N], "1", "time y"),
        ("ordering", vec![3, N], "1", "time y"),
    ] {
        let ds = g.dataset(name).unwrap();
        assert_eq!(ds.shape(), shape, "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), coordinates, "{name}");
        assert!(!string_attr(&ds, "long_name").is_empty(), "{name}");
        if name != "y" && name != "y_bar" {
            // Extendable along time: the fields one snapshot per chunk, the
            // times 1024 to a chunk (a new time changes only the extent, so
            // a killed flush cannot leave a time without its data).
            let rows = if name == "time" { 1024 } else { 1 };
            assert_eq!(ds.chunk().unwrap()[0], rows, "{name}");
            assert!(ds.is_resizable(), "{name}");
        }
    }
    assert!(string_attr(&g.dataset("theta").unwrap(), "comment").contains("NaN"));
    let time: Vec<f64> = g.dataset("time").unwrap().read_raw().unwrap();
    assert_eq!(time, [1.0, 2.0, 3.0]);
    let v: Vec<f64> = g.dataset("v").unwrap().read_raw().unwrap();
    assert_eq!(&v[2 * N..], &state(3.0).v[..]);
    let a: Vec<f64> = g.dataset("A").unwrap().read_raw().unwrap();
    let last = &a[2 * N * 9..];
    // Node 1 of the last snapshot, row-major: exactly the tensor given.
    assert_eq!(
        last[9..18],
        *state(3.0).a[1].to_matrix().transpose().as_slice()
    );
    assert_eq!(last[9..12], [0.45, 0.05, 0.0]);

    let steps = g.group("steps").unwrap();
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
        assert_eq!(ds.shape(), [180], "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), "time", "{name}");
        assert!(!string_attr(&ds, "long_name").is_empty(), "{name}");
    }
    let t: Vec<f64> = steps.dataset("time").unwrap().read_raw().unwrap();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    let blt: Vec<f64> = steps
        .dataset("boundary_layer_thickness")
        .unwrap()
        .read_raw()
        .unwrap();
    assert!(blt.iter().all(|&b| b > 0.0 && b < 0.2), "{blt:?}");

    // netCDF dimensions: `time` (unlimited, the snapshot times) and `y` are
    // the scales of the node series, in order; `step` counts the rows of
    // `steps`, and every column is on it.
    for scale in ["y", "time", "i", "j"] {
        assert!(is_scale(&g.dataset(scale).unwrap()).unwrap(), "{scale}");
    }
    let time_scale = g.dataset("time").unwrap();
    assert!(time_scale.is_resizable());
    for (name, dims) in [
        ("y_bar", &["y"][..]),
        ("v", &["time", "y"]),
        ("p", &["time", "y"]),
        ("A", &["time", "y", "i", "j"]),
        ("theta", &["time", "y"]),
        ("nematic_order", &["time", "y"]),
        ("ordering", &["time", "y"]),
    ] {
        let ds = g.dataset(name).unwrap();
        // Each scale on its own axis and on no other.
        for dim in dims {
            let scale = g.dataset(dim).unwrap();
            for (index, on) in dims.iter().enumerate() {
                let attached = is_attached(&ds, &scale, index).unwrap();
                assert_eq!(attached, on == dim, "{name} dimension {index}: {dim}");
            }
        }
    }
    let step = steps.dataset("step").unwrap();
    assert!(is_scale(&step).unwrap() && step.is_resizable());
    assert_eq!(step.shape(), [180]);
    for name in ["time", "residual", "theta_max"] {
        assert!(
            is_attached(&steps.dataset(name).unwrap(), &step, 0).unwrap(),
            "{name}"
        );
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn status_messages_and_statistics() {
    let path = temp_path("status");
    let mut f = write(&path, 1, 3);
    f.set_status(&RunStatus::Diagnosis("no steady flow: at y = 0 m".into()))
        .unwrap();
    f.write_statistics(&RunStatistics {
        steps: 3,
        jacobian_evaluations: 2,
        factorisations: 1,
        settled: false,
        wall_time_s: 0.5,
    })
    .unwrap();
    f.close().unwrap();
    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(string_attr(&file, "status"), "diagnosis");
    assert_eq!(
        string_attr(&file, "diagnosis"),
        "no steady flow: at y = 0 m"
    );
    let steps: u64 = file.attr("steps").unwrap().read_scalar().unwrap();
    let wall: f64 = file.attr("wall_time_s").unwrap().read_scalar().unwrap();
    assert_eq!((steps, wall), (3, 0.5));
    drop(file);

    // A diagnosed run is over; a failed one can be resumed, and its message
    // goes when it runs again.
    let e = TransientFile::resume(&path, SCENARIO, &heights()).unwrap_err();
    assert!(matches!(e, ResumeError::Finished { .. }), "{e}");
    assert!(e.to_string().contains("status diagnosis"), "{e}");
    let file = hdf5::File::open_rw(&path).unwrap();
    let status: VarLenUnicode = "failed".parse().unwrap();
    file.attr("status").unwrap().write_scalar(&status).unwrap();
    drop(file);
    let (f, last) = TransientFile::resume(&path, SCENARIO, &heights()).unwrap();
    assert_eq!(last.unwrap().time_s, 1.0);
    drop(f);
    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(string_attr(&file, "status"), "running");
    let names = file.attr_names().unwrap();
    for gone in ["diagnosis", "error", "steps", "wall_time_s"] {
        assert!(!names.iter().any(|n| n == gone), "{gone} in {names:?}");
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn resume_returns_the_last_snapshot_and_appends() {
    let path = temp_path("resume");
    let mut f = write(&path, 2, 10);
    // Steps after the last snapshot, as a killed run leaves them.
    for k in 1..=60 {
        f.push_step(state(2.0 + k as f64 * 0.01).step()).unwrap();
    }
    f.set_status(&RunStatus::Interrupted).unwrap();
    f.close().unwrap();

    let (mut f, last) = TransientFile::resume(&path, SCENARIO, &heights()).unwrap();
    let last = last.unwrap();
    let expected = state(2.0);
    assert_eq!(last.time_s, 2.0);
    assert_eq!(last.velocity_m_s, expected.v);
    assert_eq!(last.pressure_pa, expected.p);
    assert_eq!(last.orientation, expected.a);
    assert_eq!(f.snapshots(), 2);
    f.push_step(state(2.5).step()).unwrap();
    f.append_snapshot(&state(3.0).fields()).unwrap();
    f.set_status(&RunStatus::TEnd).unwrap();
    f.close().unwrap();

    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(string_attr(&file, "status"), "t_end");
    let time: Vec<f64> = file.dataset("transient/time").unwrap().read_raw().unwrap();
    assert_eq!(time, [1.0, 2.0, 3.0]);
    let steps: Vec<f64> = file
        .dataset("transient/steps/time")
        .unwrap()
        .read_raw()
        .unwrap();
    // The 60 steps past t = 2 were dropped on resume, from the `step`
    // dimension too.
    assert_eq!(steps.len(), 21);
    let step = file.dataset("transient/steps/step").unwrap();
    assert_eq!(step.shape(), [21]);
    let residual = file.dataset("transient/steps/residual").unwrap();
    assert!(is_attached(&residual, &step, 0).unwrap());
    assert_eq!(*steps.last().unwrap(), 2.5);
    assert!(steps.windows(2).all(|w| w[1] > w[0]));
    std::fs::remove_file(&path).unwrap();
}

/// The lengths of `time` and of the steps' `time` in a file this process's
/// writer holds (HDF5 shares the open file: what the writer has handed to
/// HDF5, not what is queued in it).
fn in_file(path: &Path) -> (usize, usize) {
    let reader = hdf5::File::open(path).unwrap();
    let length = |name: &str| reader.dataset(name).unwrap().shape()[0];
    (length("transient/time"), length("transient/steps/time"))
}

#[test]
fn blocks_reach_the_file_at_the_interval_and_at_each_status() {
    // A long interval: nothing in the file until the status changes, then
    // all of it, in order.
    let path = temp_path("block");
    let mut f = write_every(&path, 4, 3, Duration::from_secs(3600));
    assert_eq!(f.snapshots(), 4, "queued snapshots count as recorded");
    assert_eq!(in_file(&path), (0, 0));
    f.set_status(&RunStatus::Interrupted).unwrap();
    assert_eq!(in_file(&path), (4, 12));
    f.append_snapshot(&state(5.0).fields()).unwrap();
    assert_eq!(in_file(&path), (4, 12));
    f.close().unwrap();
    let file = hdf5::File::open(&path).unwrap();
    let time: Vec<f64> = file.dataset("transient/time").unwrap().read_raw().unwrap();
    assert_eq!(time, [1.0, 2.0, 3.0, 4.0, 5.0]);
    let v = file
        .dataset("transient/v")
        .unwrap()
        .read_2d::<f64>()
        .unwrap();
    for (k, t) in time.iter().enumerate() {
        assert_eq!(v.row(k).to_vec(), state(*t).v, "snapshot {k}");
    }
    let steps: Vec<f64> = file
        .dataset("transient/steps/time")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(steps.len(), 12);
    assert!(steps.windows(2).all(|w| w[1] > w[0]));
    drop(file);
    std::fs::remove_file(&path).unwrap();

    // No interval: each snapshot in the file as it comes, with the step
    // rows before it.
    let path = temp_path("every");
    let mut f = write_every(&path, 2, 3, Duration::ZERO);
    assert_eq!(in_file(&path), (2, 6));
    f.push_step(state(2.5).step()).unwrap();
    assert_eq!(in_file(&path), (2, 6));
    f.append_snapshot(&state(3.0).fields()).unwrap();
    assert_eq!(in_file(&path), (3, 7));
    drop(f);
    std::fs::remove_file(&path).unwrap();

    // A short interval: a block once it has passed.
    let path = temp_path("due");
    let mut f = write_every(&path, 2, 1, Duration::from_millis(50));
    std::thread::sleep(Duration::from_millis(60));
    f.append_snapshot(&state(3.0).fields()).unwrap();
    assert_eq!(in_file(&path), (3, 2));
    drop(f);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn unequal_series_are_cut_to_the_complete_snapshots() {
    let path = temp_path("cut");
    write(&path, 3, 1).close().unwrap();
    // As if killed between the appends of `v` and `time`: `v` has a 4th row.
    {
        let file = hdf5::File::open_rw(&path).unwrap();
        file.dataset("transient/v").unwrap().resize([4, N]).unwrap();
    }
    let (f, last) = TransientFile::resume(&path, SCENARIO, &heights()).unwrap();
    assert_eq!((f.snapshots(), last.unwrap().time_s), (3, 3.0));
    drop(f);
    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(file.dataset("transient/v").unwrap().shape(), [3, N]);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_run_killed_before_its_first_snapshot_resumes_from_rest() {
    let path = temp_path("empty");
    drop(TransientFile::create(&path, SCENARIO, &heights(), false).unwrap());
    let (f, last) = TransientFile::resume(&path, SCENARIO, &heights()).unwrap();
    assert_eq!((f.snapshots(), last), (0, None));
    drop(f);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn refusals_are_clear() {
    // Existing file without force.
    let path = temp_path("refuse");
    write(&path, 1, 1).close().unwrap();
    let e = TransientFile::create(&path, SCENARIO, &heights(), false).unwrap_err();
    assert!(matches!(e, OutputError::Exists(_)), "{e}");
    // Another scenario.
    let other = r#"{"name": "test", "transient": {"t_end_s": 20}}"#;
    let e = TransientFile::resume(&path, other, &heights()).unwrap_err();
    assert!(matches!(e, ResumeError::ScenarioMismatch { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("transient.t_end_s: 10 in the file, 20 in the scenario"),
        "{e}"
    );
    // Another grid.
    let e = TransientFile::resume(&path, SCENARIO, &heights()[..4]).unwrap_err();
    assert!(matches!(e, ResumeError::NotTransient { .. }), "{e}");
    std::fs::remove_file(&path).unwrap();

    // Missing, random bytes, and a foreign HDF5 file.
    let e = TransientFile::resume(&path, SCENARIO, &heights()).unwrap_err();
    assert!(matches!(e, ResumeError::Missing(_)), "{e}");
    std::fs::write(&path, b"\x89HDF\r\n\x1a\n but then random bytes").unwrap();
    let e = TransientFile::resume(&path, SCENARIO, &heights()).unwrap_err();
    assert!(matches!(e, ResumeError::Unreadable { .. }), "{e}");
    assert!(e.to_string().contains("not a readable HDF5 file"), "{e}");
    std::fs::remove_file(&path).unwrap();
    {
        let file = hdf5::File::create(&path).unwrap();
        file.new_dataset::<f64>().shape([3]).create("data").unwrap();
    }
    let e = TransientFile::resume(&path, SCENARIO, &heights()).unwrap_err();
    assert!(matches!(e, ResumeError::NotTransient { .. }), "{e}");
    assert!(e.to_string().contains("rodflow run"), "{e}");
    std::fs::remove_file(&path).unwrap();
}

/// Every object of the file at `path` under `group` with its attributes'
/// names, its shape and, for numbers, its values (bit patterns, so that
/// NaN compares equal to NaN): what a reader sees, listed.
fn contents(file: &hdf5::Group, prefix: &str, out: &mut Vec<String>) {
    let mut attrs = file.attr_names().unwrap();
    attrs.sort();
    out.push(format!("{prefix}/ attributes {attrs:?}"));
    let mut names = file.member_names().unwrap();
    names.sort();
    for name in names {
        let path = format!("{prefix}/{name}");
        if let Ok(group) = file.group(&name) {
            contents(&group, &path, out);
            continue;
        }
        let ds = file.dataset(&name).unwrap();
        let mut attrs = ds.attr_names().unwrap();
        attrs.sort();
        let values = if ds.dtype().unwrap().is::<f64>() {
            let v: Vec<u64> = ds
                .read_raw::<f64>()
                .unwrap()
                .iter()
                .map(|x| x.to_bits())
                .collect();
            format!("{v:?}")
        } else {
            String::from("(not f64)")
        };
        out.push(format!(
            "{path} {:?} attributes {attrs:?} values {values}",
            ds.shape()
        ));
    }
}

fn listing(path: &Path) -> Vec<String> {
    let file = hdf5::File::open(path).unwrap();
    let mut out = Vec::new();
    contents(&file, "", &mut out);
    out
}

#[test]
fn a_file_made_in_the_background_reads_as_one_made_at_once() {
    // A zero interval writes every snapshot as it comes: the first block
    // then waits for the layout; with the default one, the status does.
    for interval in [Duration::ZERO, WRITE_INTERVAL] {
        let (at_once, behind) = (temp_path("at-once"), temp_path("behind"));
        for (path, behind) in [(&behind, true), (&at_once, false)] {
            let mut f = if behind {
                TransientFile::create_in_background(
                    path,
                    SCENARIO,
                    &heights(),
                    Fields::default(),
                    false,
                )
            } else {
                TransientFile::create(path, SCENARIO, &heights(), false)
            }
            .unwrap();
            // Right away: for the one made behind, while its layout may
            // still be in the making.
            f.set_write_interval(interval);
            for k in 0..3 {
                f.push_step(state(k as f64 + 0.5).step()).unwrap();
                f.append_snapshot(&state((k + 1) as f64).fields()).unwrap();
            }
            f.set_status(&RunStatus::Steady).unwrap();
            f.close().unwrap();
        }
        let (a, b) = (listing(&at_once), listing(&behind));
        // The three snapshots and step records are in it.
        assert!(
            a.iter().any(|l| l.starts_with("/transient/time [3]")),
            "{a:#?}"
        );
        assert!(
            a.iter().any(|l| l.starts_with("/transient/steps/time [3]")),
            "{a:#?}"
        );
        assert_eq!(a, b, "interval {interval:?}");
        for path in [at_once, behind] {
            std::fs::remove_file(path).unwrap();
        }
    }
}

/// The hidden files beside `path` (staging names start with a dot).
fn hidden_beside(path: &Path) -> Vec<String> {
    std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with('.'))
        .collect()
}

#[test]
fn a_file_that_cannot_be_published_fails_its_first_write_and_leaves_nothing() {
    // The final name is a directory that is not empty: with `force` the
    // checks pass, and only the rename that publishes the layout fails.
    let dir = std::env::temp_dir().join(format!("rodflow-io-unpublished-{}", std::process::id()));
    let path = dir.join("out.h5");
    std::fs::create_dir_all(path.join("inside")).unwrap();
    let e = TransientFile::create(&path, SCENARIO, &heights(), true).unwrap_err();
    assert!(matches!(e, OutputError::Io { .. }), "{e}");
    assert!(e.to_string().contains("out.h5"), "{e}");
    assert_eq!(hidden_beside(&path), Vec::<String>::new());

    let mut f =
        TransientFile::create_in_background(&path, SCENARIO, &heights(), Fields::default(), true)
            .unwrap();
    // Queued, not written: the interval has not passed.
    f.append_snapshot(&state(1.0).fields()).unwrap();
    let e = f.set_status(&RunStatus::Steady).unwrap_err();
    assert!(matches!(e, OutputError::Io { .. }), "{e}");
    assert!(e.to_string().contains("out.h5"), "{e}");
    // Every later write says why, and nothing is left beside the name.
    let again = f.close().unwrap_err();
    assert!(again.to_string().contains("could not be made"), "{again}");
    assert_eq!(hidden_beside(&path), Vec::<String>::new());
    assert!(path.join("inside").is_dir(), "the directory is untouched");
    std::fs::remove_dir_all(dir).unwrap();
}
