//! The time history of a transient run: the `/transient` group, written
//! while the run goes (layout: `docs/output.md`).
//!
//! A steady file appears only when complete; a transient file is created
//! under its final name and grows instead. Every snapshot is appended to
//! extendable datasets (one chunk per snapshot) and the file is flushed, so
//! a run that is killed leaves a readable file holding every snapshot so far
//! (the root `status` then still says `running`), from which
//! [`TransientFile::resume`] continues. Per-step diagnostics are buffered and
//! appended every [`STEP_BATCH`] steps and at every snapshot, which keeps the
//! I/O per step negligible.
//!
//! The writer knows nothing of the solver: the caller hands it node fields
//! and step data in the plain structs of this module.

use crate::attributes::{
    annotate, dataset_with_units, number_attr, root_attributes, row_major_matrices, string_attr,
    theta_nan_note, write_boundary_layer, Quantity, BOUNDARY_LAYER_ATTRIBUTES, SINGLE_POINT,
    VELOCITY_LONG_NAME,
};
use crate::steady::{write_steady_group, SteadyProfiles};
use crate::OutputError;
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Extent, Group, Hyperslab, Location, Selection, SimpleExtents, SliceOrIndex};
use model::measures::{BoundaryLayer, ProfileMeasures};
use ndarray::{ArrayViewD, IxDyn};
use orientation::{invariants, Invariants, SymTensor};
use std::path::{Path, PathBuf};

/// Step records are appended to the file in batches of this many (and at
/// every snapshot).
pub const STEP_BATCH: usize = 50;

/// Rows per chunk of the per-step datasets (a few KiB per chunk).
const STEP_CHUNK: usize = 512;

/// Name of the group holding the time history.
pub const TRANSIENT_GROUP: &str = "transient";

/// Name of the subgroup of [`TRANSIENT_GROUP`] holding the per-step records.
pub const STEPS_GROUP: &str = "steps";

/// Root attributes describing how a run ended, removed when it is resumed.
const ENDING_ATTRIBUTES: [&str; 9] = [
    "diagnosis",
    "error",
    "steps",
    "jacobian_evaluations",
    "factorisations",
    "wall_time_s",
    BOUNDARY_LAYER_ATTRIBUTES[0],
    BOUNDARY_LAYER_ATTRIBUTES[1],
    BOUNDARY_LAYER_ATTRIBUTES[2],
];

/// The root `status` attribute of a transient file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// The run is going on, or was killed.
    Running,
    /// The run reached a steady state (`/steady` is then written too).
    Steady,
    /// The run reached `t_end` without becoming steady.
    TEnd,
    /// The run was stopped by a signal (or the user's request).
    Interrupted,
    /// No steady flow exists; the message (root attribute `diagnosis`) says
    /// where and why.
    Diagnosis(String),
    /// The run failed (integrator or I/O); the message is the root attribute
    /// `error`.
    Failed(String),
}

impl RunStatus {
    /// The value of the `status` attribute.
    pub fn name(&self) -> &'static str {
        match self {
            RunStatus::Running => "running",
            RunStatus::Steady => "steady",
            RunStatus::TEnd => "t_end",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Diagnosis(_) => "diagnosis",
            RunStatus::Failed(_) => "failed",
        }
    }

    /// The attribute holding the status's message, and the message.
    fn message(&self) -> Option<(&'static str, &str)> {
        match self {
            RunStatus::Diagnosis(m) => Some(("diagnosis", m)),
            RunStatus::Failed(m) => Some(("error", m)),
            _ => None,
        }
    }

    /// Whether a run with this status is over for good (a resume would have
    /// nothing to do).
    fn is_final(name: &str) -> bool {
        matches!(name, "steady" | "t_end" | "diagnosis")
    }
}

/// The node fields of one snapshot, borrowed from the solver's state.
#[derive(Clone, Copy, Debug)]
pub struct SnapshotFields<'a> {
    /// Time (s).
    pub time_s: f64,
    /// Velocity at the nodes (m/s).
    pub velocity_m_s: &'a [f64],
    /// Pressure at the nodes (Pa).
    pub pressure_pa: &'a [f64],
    /// Orientation tensor at the nodes.
    pub orientation: &'a [SymTensor],
}

/// The last snapshot of a file, read back to resume from.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredSnapshot {
    /// Time (s).
    pub time_s: f64,
    /// Velocity at the nodes (m/s).
    pub velocity_m_s: Vec<f64>,
    /// Pressure at the nodes (Pa).
    pub pressure_pa: Vec<f64>,
    /// Orientation tensor at the nodes.
    pub orientation: Vec<SymTensor>,
}

/// One accepted step, as recorded in `/transient/steps`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Time at the end of the step (s).
    pub time_s: f64,
    /// Size of the next step (s).
    pub step_size_s: f64,
    /// Scaled time derivative (dimensionless; the run is steady when it
    /// falls below `transient.steady_tolerance`).
    pub residual: f64,
    /// Velocity of the free surface (m/s).
    pub surface_velocity_m_s: f64,
    /// Measures of the orientation profile.
    pub orientation: ProfileMeasures,
}

/// Work counters of a run, written as root attributes when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStatistics {
    /// Accepted steps.
    pub steps: u64,
    /// Jacobian evaluations.
    pub jacobian_evaluations: u64,
    /// Factorisations of the iteration matrix.
    pub factorisations: u64,
    /// Wall time (s).
    pub wall_time_s: f64,
}

/// Why a file cannot be resumed.
#[derive(Debug)]
pub enum ResumeError {
    /// The file does not exist.
    Missing(PathBuf),
    /// HDF5 cannot open the file read-write (not HDF5, damaged, locked by
    /// a running process, or not writable).
    Unreadable {
        /// The file.
        path: PathBuf,
        /// The library's reason.
        source: hdf5::Error,
    },
    /// An HDF5 file, but not one written by `rodflow run`.
    NotTransient {
        /// The file.
        path: PathBuf,
        /// What is missing or does not fit.
        reason: String,
    },
    /// The file was written for another scenario.
    ScenarioMismatch {
        /// The file.
        path: PathBuf,
        /// The first difference found, by dotted path.
        difference: String,
    },
    /// The run in the file is over (`steady`, `t_end` or `diagnosis`).
    Finished {
        /// The file.
        path: PathBuf,
        /// Its status.
        status: String,
    },
    /// Preparing the file for appending failed.
    Output(OutputError),
}

impl std::fmt::Display for ResumeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ResumeError::Missing(p) => {
                write!(f, "cannot resume {}: no such file", p.display())
            }
            ResumeError::Unreadable { path, source } => write!(
                f,
                "cannot resume {}: not a readable HDF5 file, or in use by another \
                 process ({source})",
                path.display()
            ),
            ResumeError::NotTransient { path, reason } => write!(
                f,
                "cannot resume {}: not a time history written by `rodflow run` ({reason})",
                path.display()
            ),
            ResumeError::ScenarioMismatch { path, difference } => write!(
                f,
                "cannot resume {}: it was written for a different scenario ({difference}); \
                 resume only with the scenario that started the run",
                path.display()
            ),
            ResumeError::Finished { path, status } => write!(
                f,
                "cannot resume {}: its run is over (status {status}); nothing to continue",
                path.display()
            ),
            ResumeError::Output(e) => write!(f, "cannot resume: {e}"),
        }
    }
}

impl std::error::Error for ResumeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ResumeError::Unreadable { source, .. } => Some(source),
            ResumeError::Output(e) => Some(e),
            _ => None,
        }
    }
}

/// A node series `[T, n, tail...]` of `/transient`, and how a snapshot gives
/// its row.
struct NodeSeries {
    quantity: Quantity<'static>,
    tail: &'static [usize],
    row: fn(&SnapshotFields, &[Invariants]) -> Vec<f64>,
    /// Which field the series shows: absent fields have no series.
    field: Field,
}

/// The node fields of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Field {
    Velocity,
    Orientation,
}

/// Which node fields a run has: a scene with the orientation off has no
/// orientation series (`A`, `theta`, `nematic_order`, `ordering`), a
/// homogeneous scene (a single point) no velocity and pressure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    /// `v` and `p` are recorded.
    pub velocity: bool,
    /// `A` and its invariants are recorded.
    pub orientation: bool,
}

impl Default for Fields {
    fn default() -> Self {
        Self {
            velocity: true,
            orientation: true,
        }
    }
}

impl Fields {
    fn has(self, field: Field) -> bool {
        match field {
            Field::Velocity => self.velocity,
            Field::Orientation => self.orientation,
        }
    }

    /// The node series this run records.
    fn series(self) -> impl Iterator<Item = &'static NodeSeries> {
        NODE_SERIES.iter().filter(move |s| self.has(s.field))
    }
}

const TIME: Quantity<'static> = Quantity {
    name: "time",
    units: "s",
    long_name: "time since the start from rest",
    coordinates: "time",
};

/// Coordinates of the node series: time and node height.
const TIME_Y: &str = "time y";

const NODE_SERIES: [NodeSeries; 6] = [
    NodeSeries {
        quantity: Quantity {
            name: "v",
            units: "m/s",
            long_name: VELOCITY_LONG_NAME,
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |s, _| s.velocity_m_s.to_vec(),
        field: Field::Velocity,
    },
    NodeSeries {
        quantity: Quantity {
            name: "p",
            units: "Pa",
            long_name: "pressure",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |s, _| s.pressure_pa.to_vec(),
        field: Field::Velocity,
    },
    NodeSeries {
        quantity: Quantity {
            name: "A",
            units: "1",
            long_name: "orientation tensor",
            coordinates: TIME_Y,
        },
        tail: &[3, 3],
        row: |s, _| row_major_matrices(s.orientation),
        field: Field::Orientation,
    },
    NodeSeries {
        quantity: Quantity {
            name: "theta",
            units: "degree",
            long_name: "angle of the principal direction a_3 to the incline",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.theta.to_degrees()).collect(),
        field: Field::Orientation,
    },
    NodeSeries {
        quantity: Quantity {
            name: "nematic_order",
            units: "1",
            long_name: "nematic order a_3 (largest eigenvalue of A)",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.nematic_order).collect(),
        field: Field::Orientation,
    },
    NodeSeries {
        quantity: Quantity {
            name: "ordering",
            units: "1",
            long_name: "ordering zeta",
            coordinates: TIME_Y,
        },
        tail: &[],
        row: |_, inv| inv.iter().map(|i| i.ordering).collect(),
        field: Field::Orientation,
    },
];

/// A column of `/transient/steps` and how a record gives its value.
struct StepColumn {
    quantity: Quantity<'static>,
    value: fn(&StepRecord) -> f64,
}

const STEP_COLUMNS: [StepColumn; 7] = [
    StepColumn {
        quantity: Quantity {
            name: "time",
            units: "s",
            long_name: "time at the end of the step",
            coordinates: "time",
        },
        value: |r| r.time_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "step_size",
            units: "s",
            long_name: "size of the next step",
            coordinates: "time",
        },
        value: |r| r.step_size_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "residual",
            units: "1",
            long_name: "scaled time derivative (steady below transient.steady_tolerance)",
            coordinates: "time",
        },
        value: |r| r.residual,
    },
    StepColumn {
        quantity: Quantity {
            name: "surface_velocity",
            units: "m/s",
            long_name: "velocity of the free surface",
            coordinates: "time",
        },
        value: |r| r.surface_velocity_m_s,
    },
    StepColumn {
        quantity: Quantity {
            name: "boundary_layer_thickness",
            units: "m",
            long_name:
                "largest height where a_3 differs from its free-surface value by more than 1%",
            coordinates: "time",
        },
        value: |r| r.orientation.boundary_layer_thickness_m,
    },
    StepColumn {
        quantity: Quantity {
            name: "theta_max_height",
            units: "m",
            long_name: "height of the largest theta",
            coordinates: "time",
        },
        value: |r| r.orientation.theta_max_height_m,
    },
    StepColumn {
        quantity: Quantity {
            name: "theta_max",
            units: "degree",
            long_name: "largest theta over the nodes where it is defined",
            coordinates: "time",
        },
        value: |r| r.orientation.theta_max_deg,
    },
];

/// Disk space kept allocated past the end of the HDF5 data for the writes
/// that end a run (status, statistics, the last step records, `/steady`
/// of a small grid), on top of two snapshots' worth; see
/// [`TransientFile`].
pub const END_RESERVE_BYTES: u64 = 64 * 1024;

/// An open transient result file, positioned to append.
///
/// # Faults
///
/// A write that fails half-way (a file-size limit, a full disk) can leave
/// HDF5's superblock pointing past the end of the file, which no reader can
/// open. The writer therefore keeps the file's disk space allocated ahead
/// of its data: after every flush it extends the file with zeros to two
/// snapshots plus [`END_RESERVE_BYTES`] past the data's end (HDF5 ignores
/// bytes past its end of allocation), so every write lands in space that
/// is already there. When that extension fails, the writer stops growing:
/// [`TransientFile::append_snapshot`] returns [`OutputError::NoSpace`], the
/// file keeps every snapshot flushed before, and the small final writes
/// (status, statistics) still fit in the reserve.
#[derive(Debug)]
pub struct TransientFile {
    file: hdf5::File,
    fields: Fields,
    path: PathBuf,
    nodes: usize,
    snapshots: usize,
    steps_written: usize,
    pending: Vec<StepRecord>,
    /// Why the file cannot grow any more, once a reservation failed.
    full: Option<String>,
}

impl TransientFile {
    /// Create `path` with the root attributes (`status = running`) and the
    /// empty `/transient` layout for the node heights `heights_m`. An
    /// existing file is an error unless `force`.
    pub fn create(
        path: &Path,
        scenario_json: &str,
        heights_m: &[f64],
        force: bool,
    ) -> Result<TransientFile, OutputError> {
        Self::create_with(path, scenario_json, heights_m, Fields::default(), force)
    }

    /// [`TransientFile::create`] for a run with the node fields `fields`; a
    /// single point (`heights_m = [0]`) for a homogeneous scene, without velocity.
    pub fn create_with(
        path: &Path,
        scenario_json: &str,
        heights_m: &[f64],
        fields: Fields,
        force: bool,
    ) -> Result<TransientFile, OutputError> {
        let single_point = heights_m.len() == 1 && !fields.velocity && fields.orientation;
        if heights_m.len() < 2 && !single_point {
            return Err(OutputError::Shape(format!(
                "{} heights, need at least 2 (or one point with only the orientation)",
                heights_m.len()
            )));
        }
        if !force && path.exists() {
            return Err(OutputError::Exists(path.to_owned()));
        }
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            return Err(OutputError::NoDirectory(dir.to_owned()));
        }
        let hdf5_error = |source| OutputError::Hdf5 {
            path: path.to_owned(),
            source,
        };
        // Without force, create_excl fails if the file appeared meanwhile.
        let file = if force {
            hdf5::File::create(path)
        } else {
            hdf5::File::create_excl(path)
        }
        .map_err(|e| {
            if !force && path.exists() {
                OutputError::Exists(path.to_owned())
            } else {
                hdf5_error(e)
            }
        })?;
        create_layout(&file, scenario_json, heights_m, fields)
            .and_then(|()| file.flush())
            .map_err(hdf5_error)?;
        let mut created = TransientFile {
            file,
            fields,
            path: path.to_owned(),
            nodes: heights_m.len(),
            snapshots: 0,
            steps_written: 0,
            pending: Vec::new(),
            full: None,
        };
        if let Err(e) = created.reserve() {
            // Not even room for the layout and one snapshot: leave nothing.
            drop(created);
            let _ = std::fs::remove_file(path);
            return Err(match e {
                OutputError::NoSpace { path, source } => OutputError::Io { path, source },
                other => other,
            });
        }
        Ok(created)
    }

    /// Reopen a file written by [`TransientFile::create`] to continue its
    /// run: check that it holds the time history of `scenario_json` on the
    /// node heights `heights_m`, drop anything past its last complete
    /// snapshot (a killed run may leave the datasets of its last append
    /// unequal in length, and step records past that snapshot), set the
    /// status back to `running` and return the last snapshot (`None` if the
    /// run was killed before its first one: start from rest).
    pub fn resume(
        path: &Path,
        scenario_json: &str,
        heights_m: &[f64],
    ) -> Result<(TransientFile, Option<StoredSnapshot>), ResumeError> {
        Self::resume_with(path, scenario_json, heights_m, Fields::default())
    }

    /// [`TransientFile::resume`] for a run with the node fields `fields`
    /// (absent fields come back as empty arrays).
    pub fn resume_with(
        path: &Path,
        scenario_json: &str,
        heights_m: &[f64],
        fields: Fields,
    ) -> Result<(TransientFile, Option<StoredSnapshot>), ResumeError> {
        if !path.exists() {
            return Err(ResumeError::Missing(path.to_owned()));
        }
        let file = hdf5::File::open_rw(path).map_err(|source| ResumeError::Unreadable {
            path: path.to_owned(),
            source,
        })?;
        let not_transient = |reason: String| ResumeError::NotTransient {
            path: path.to_owned(),
            reason,
        };
        let stored_scenario = read_string_attr(&file, "scenario")
            .ok_or_else(|| not_transient("no root attribute `scenario`".into()))?;
        let group = file
            .group(TRANSIENT_GROUP)
            .map_err(|_| not_transient(format!("no group /{TRANSIENT_GROUP}")))?;
        if stored_scenario != scenario_json {
            return Err(ResumeError::ScenarioMismatch {
                path: path.to_owned(),
                difference: first_difference(&stored_scenario, scenario_json),
            });
        }
        let status = read_string_attr(&file, "status")
            .ok_or_else(|| not_transient("no root attribute `status`".into()))?;
        if RunStatus::is_final(&status) {
            return Err(ResumeError::Finished {
                path: path.to_owned(),
                status,
            });
        }
        let layout = Layout::read(&group, heights_m, fields).map_err(not_transient)?;
        let last = layout
            .last_snapshot(&group, fields)
            .map_err(not_transient)?;

        let mut transient = TransientFile {
            file,
            fields,
            path: path.to_owned(),
            nodes: heights_m.len(),
            snapshots: layout.snapshots,
            steps_written: 0,
            pending: Vec::new(),
            full: None,
        };
        let t_last = last.as_ref().map_or(f64::NEG_INFINITY, |s| s.time_s);
        transient
            .truncate(&group, layout.snapshots, t_last)
            .and_then(|()| transient.set_status(&RunStatus::Running))
            .map_err(ResumeError::Output)?;
        Ok((transient, last))
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Snapshots in the file.
    pub fn snapshots(&self) -> usize {
        self.snapshots
    }

    /// Append a snapshot (and the buffered step records) and flush the file.
    pub fn append_snapshot(&mut self, s: &SnapshotFields) -> Result<(), OutputError> {
        self.check_room()?;
        let n = self.nodes;
        let f = self.fields;
        for (name, len, present) in [
            ("velocity", s.velocity_m_s.len(), f.velocity),
            ("pressure", s.pressure_pa.len(), f.velocity),
            ("orientation", s.orientation.len(), f.orientation),
        ] {
            if len != if present { n } else { 0 } {
                return Err(OutputError::Shape(format!(
                    "snapshot {name} has {len} entries, expected {n}"
                )));
            }
        }
        let inv: Vec<Invariants> = s.orientation.iter().map(invariants).collect();
        let k = self.snapshots;
        let result = (|| {
            let group = self.file.group(TRANSIENT_GROUP)?;
            for series in f.series() {
                let ds = group.dataset(series.quantity.name)?;
                let tail: Vec<usize> = std::iter::once(n)
                    .chain(series.tail.iter().copied())
                    .collect();
                append_rows(&ds, k, &(series.row)(s, &inv), &tail)?;
            }
            // `time` last: a reader (and resume) takes the shortest series as
            // the number of complete snapshots.
            append_rows(&group.dataset(TIME.name)?, k, &[s.time_s], &[])?;
            Ok(())
        })();
        result.map_err(|e| self.hdf5_error(e))?;
        self.snapshots += 1;
        self.write_pending()?;
        self.flush()
    }

    /// Record a step; the records reach the file every [`STEP_BATCH`] steps,
    /// with every snapshot and when the status changes.
    pub fn push_step(&mut self, record: StepRecord) -> Result<(), OutputError> {
        self.pending.push(record);
        if self.pending.len() >= STEP_BATCH {
            self.write_pending()?;
            self.flush()?;
        }
        Ok(())
    }

    /// Set the root `status` (and the `diagnosis` or `error` message
    /// attribute that goes with it, removing a stale one); writes the
    /// buffered step records and flushes.
    pub fn set_status(&mut self, status: &RunStatus) -> Result<(), OutputError> {
        self.write_pending()?;
        let result = (|| {
            set_string_attr(&self.file, "status", status.name())?;
            for name in ["diagnosis", "error"] {
                remove_attr(&self.file, name)?;
            }
            if let Some((name, message)) = status.message() {
                set_string_attr(&self.file, name, message)?;
            }
            Ok(())
        })();
        result.map_err(|e| self.hdf5_error(e))?;
        self.flush()
    }

    /// Write the run statistics as root attributes (replacing those of an
    /// earlier session).
    pub fn write_statistics(&mut self, stats: &RunStatistics) -> Result<(), OutputError> {
        let result = (|| {
            for (name, value) in [
                ("steps", stats.steps),
                ("jacobian_evaluations", stats.jacobian_evaluations),
                ("factorisations", stats.factorisations),
            ] {
                remove_attr(&self.file, name)?;
                number_attr(&self.file, name, value)?;
            }
            remove_attr(&self.file, "wall_time_s")?;
            number_attr(&self.file, "wall_time_s", stats.wall_time_s)
        })();
        result.map_err(|e| self.hdf5_error(e))?;
        self.flush()
    }

    /// Write the root attributes of the final state's boundary layer
    /// ([`write_boundary_layer`]).
    pub fn write_resolution(&mut self, layer: &BoundaryLayer) -> Result<(), OutputError> {
        let written = write_boundary_layer(&self.file, layer);
        written.map_err(|e| self.hdf5_error(e))?;
        self.flush()
    }

    /// Write `/steady` (the steady solver's result) beside `/transient`.
    pub fn write_steady(&mut self, profiles: &SteadyProfiles) -> Result<(), OutputError> {
        self.check_room()?;
        if self.file.link_exists("steady") {
            let unlinked = self.file.unlink("steady");
            unlinked.map_err(|e| self.hdf5_error(e))?;
        }
        write_steady_group(&self.file, profiles)?;
        self.flush()
    }

    /// Write the buffered step records, flush and close the file.
    pub fn close(mut self) -> Result<(), OutputError> {
        self.write_pending()?;
        self.flush()
    }

    /// Flush, then keep the disk space reserved ahead of the data (see
    /// [`TransientFile`]).
    fn flush(&mut self) -> Result<(), OutputError> {
        self.file.flush().map_err(|e| self.hdf5_error(e))?;
        if self.full.is_none() {
            self.reserve()?;
        }
        Ok(())
    }

    /// An error if the file can no longer grow.
    fn check_room(&self) -> Result<(), OutputError> {
        match &self.full {
            Some(reason) => Err(OutputError::NoSpace {
                path: self.path.clone(),
                source: std::io::Error::other(reason.clone()),
            }),
            None => Ok(()),
        }
    }

    /// Extend the file with zeros to two snapshots plus
    /// [`END_RESERVE_BYTES`] past the end of HDF5's data; on failure mark
    /// the file full.
    fn reserve(&mut self) -> Result<(), OutputError> {
        use std::os::unix::fs::FileExt;
        // 16 numbers per node and snapshot (v, p, A, θ, a_3, ζ and slack for
        // chunk-index nodes), twice.
        let snapshot = 2 * 16 * 8 * self.nodes as u64;
        let want = self.file.size() + snapshot + END_RESERVE_BYTES;
        let extended = (|| {
            let physical = std::fs::metadata(&self.path)?.len();
            if physical >= want {
                return Ok(());
            }
            let f = std::fs::OpenOptions::new().write(true).open(&self.path)?;
            let zeros = vec![0u8; 64 * 1024];
            let mut at = physical;
            while at < want {
                let len = (want - at).min(zeros.len() as u64) as usize;
                f.write_all_at(&zeros[..len], at)?;
                at += len as u64;
            }
            Ok(())
        })();
        extended.map_err(|source: std::io::Error| {
            self.full = Some(source.to_string());
            OutputError::NoSpace {
                path: self.path.clone(),
                source,
            }
        })
    }

    fn hdf5_error(&self, source: hdf5::Error) -> OutputError {
        OutputError::Hdf5 {
            path: self.path.clone(),
            source,
        }
    }

    /// Append the buffered step records (without flushing). A full file
    /// takes at most one batch more, from its end reserve.
    fn write_pending(&mut self) -> Result<(), OutputError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        if self.full.is_some() && self.pending.len() > STEP_BATCH {
            self.pending.clear();
            return self.check_room();
        }
        let k = self.steps_written;
        let result = (|| {
            let steps = self.file.group(TRANSIENT_GROUP)?.group(STEPS_GROUP)?;
            for column in &STEP_COLUMNS {
                let values: Vec<f64> = self.pending.iter().map(column.value).collect();
                append_rows(&steps.dataset(column.quantity.name)?, k, &values, &[])?;
            }
            Ok(())
        })();
        result.map_err(|e| self.hdf5_error(e))?;
        self.steps_written += self.pending.len();
        self.pending.clear();
        Ok(())
    }

    /// Cut the snapshot series to `snapshots` rows and the step records to
    /// those at or before `t_last`; remove the attributes and the `/steady`
    /// group of an earlier ending.
    fn truncate(
        &mut self,
        group: &Group,
        snapshots: usize,
        t_last: f64,
    ) -> Result<(), OutputError> {
        let result = (|| {
            for name in
                std::iter::once(TIME.name).chain(self.fields.series().map(|s| s.quantity.name))
            {
                let ds = group.dataset(name)?;
                let mut shape = ds.shape();
                shape[0] = snapshots;
                ds.resize(shape)?;
            }
            let steps = group.group(STEPS_GROUP)?;
            let times: Vec<f64> = steps.dataset("time")?.read_raw()?;
            let complete = STEP_COLUMNS
                .iter()
                .map(|c| steps.dataset(c.quantity.name).map(|d| d.shape()[0]))
                .collect::<hdf5::Result<Vec<usize>>>()?
                .into_iter()
                .min()
                .unwrap_or(0);
            let kept = times[..complete.min(times.len())]
                .iter()
                .take_while(|&&t| t <= t_last)
                .count();
            for column in &STEP_COLUMNS {
                steps.dataset(column.quantity.name)?.resize([kept])?;
            }
            self.steps_written = kept;
            for name in ENDING_ATTRIBUTES {
                remove_attr(&self.file, name)?;
            }
            if self.file.link_exists("steady") {
                self.file.unlink("steady")?;
            }
            Ok(())
        })();
        result.map_err(|e| self.hdf5_error(e))
    }
}

impl Drop for TransientFile {
    fn drop(&mut self) {
        // Best effort for a writer dropped without close (e.g. on an error
        // path): keep the buffered step records.
        if self.write_pending().is_ok() {
            let _ = self.file.flush();
        }
    }
}

/// The root attributes and the empty `/transient` group.
fn create_layout(
    file: &hdf5::File,
    scenario_json: &str,
    heights_m: &[f64],
    fields: Fields,
) -> hdf5::Result<()> {
    root_attributes(file, scenario_json, RunStatus::Running.name())?;
    let n = heights_m.len();
    let h = heights_m[n - 1];
    let group = file.create_group(TRANSIENT_GROUP)?;
    let node = |name, units, long_name| Quantity {
        name,
        units,
        long_name,
        coordinates: "y",
    };
    if n == 1 {
        string_attr(&group, "coordinates", SINGLE_POINT)?;
        dataset_with_units(&group, &node("y", "m", SINGLE_POINT), heights_m, &[n])?;
    } else {
        number_attr(&group, "height_m", h)?;
        dataset_with_units(
            &group,
            &node("y", "m", "height above the bed"),
            heights_m,
            &[n],
        )?;
        let y_bar: Vec<f64> = heights_m.iter().map(|y| y / h).collect();
        dataset_with_units(
            &group,
            &node("y_bar", "1", "height over layer height, y/h"),
            &y_bar,
            &[n],
        )?;
    }
    extendable(&group, &TIME, &[], 1)?;
    for series in fields.series() {
        let tail: Vec<usize> = std::iter::once(n)
            .chain(series.tail.iter().copied())
            .collect();
        let ds = extendable(&group, &series.quantity, &tail, 1)?;
        if series.quantity.name == "theta" {
            string_attr(&ds, "comment", &theta_nan_note())?;
        }
    }
    let steps = group.create_group(STEPS_GROUP)?;
    for column in &STEP_COLUMNS {
        extendable(&steps, &column.quantity, &[], STEP_CHUNK)?;
    }
    Ok(())
}

/// An empty `f64` dataset `[0.., tail...]`, chunked by `chunk_rows` rows,
/// with its CF-style attributes.
fn extendable(
    group: &Group,
    quantity: &Quantity,
    tail: &[usize],
    chunk_rows: usize,
) -> hdf5::Result<Dataset> {
    let extents: Vec<Extent> = std::iter::once(Extent::resizable(0))
        .chain(tail.iter().map(|&d| Extent::fixed(d)))
        .collect();
    let chunk: Vec<usize> = std::iter::once(chunk_rows)
        .chain(tail.iter().copied())
        .collect();
    let dataset = group
        .new_dataset::<f64>()
        .chunk(chunk)
        .shape(SimpleExtents::from_vec(extents))
        .create(quantity.name)?;
    annotate(&dataset, quantity)?;
    Ok(dataset)
}

/// Write `data` (row-major, `rows × prod(tail)` values) as rows `start..`
/// of `ds`, growing it to `start + rows` rows.
fn append_rows(ds: &Dataset, start: usize, data: &[f64], tail: &[usize]) -> hdf5::Result<()> {
    let per_row: usize = tail.iter().product();
    let rows = data.len() / per_row.max(1);
    let shape: Vec<usize> = std::iter::once(rows).chain(tail.iter().copied()).collect();
    let mut full = shape.clone();
    full[0] = start + rows;
    ds.resize(full)?;
    let view = ArrayViewD::from_shape(IxDyn(&shape), data)
        .map_err(|e| hdf5::Error::from(format!("row shape: {e}")))?;
    ds.write_slice(view, rows_selection(start, rows, tail.len()))
}

/// Rows `start..start + rows` of a dataset with `tail_dims` further dimensions.
fn rows_selection(start: usize, rows: usize, tail_dims: usize) -> Selection {
    let slices: Vec<SliceOrIndex> = std::iter::once(SliceOrIndex::from(start..start + rows))
        .chain((0..tail_dims).map(|_| SliceOrIndex::from(..)))
        .collect();
    Selection::from(Hyperslab::from(slices))
}

/// Row `k` of `ds` as a flat vector.
fn read_row(ds: &Dataset, k: usize) -> hdf5::Result<Vec<f64>> {
    let tail_dims = ds.ndim().saturating_sub(1);
    let row = ds.read_slice::<f64, _, IxDyn>(rows_selection(k, 1, tail_dims))?;
    Ok(row.iter().copied().collect())
}

/// What a file's `/transient` holds, checked against the expected grid.
struct Layout {
    /// Complete snapshots: the shortest of the snapshot series.
    snapshots: usize,
}

impl Layout {
    fn read(group: &Group, heights_m: &[f64], fields: Fields) -> Result<Layout, String> {
        let n = heights_m.len();
        let dataset = |g: &Group, name: &str| {
            g.dataset(name)
                .map_err(|_| format!("no dataset {}/{name}", g.name()))
        };
        let y: Vec<f64> = dataset(group, "y")?
            .read_raw()
            .map_err(|e| format!("cannot read {}/y: {e}", group.name()))?;
        let h = heights_m[n - 1];
        if y.len() != n
            || y.iter()
                .zip(heights_m)
                .any(|(a, b)| (a - b).abs() > 1e-9 * h)
        {
            return Err(format!(
                "its {} node heights are not the scenario's {n}",
                y.len()
            ));
        }
        let mut snapshots = usize::MAX;
        let series = std::iter::once((TIME.name, &[][..]))
            .chain(fields.series().map(|s| (s.quantity.name, s.tail)));
        for (name, tail) in series {
            let shape = dataset(group, name)?.shape();
            let expected: Vec<usize> = if name == TIME.name {
                vec![]
            } else {
                std::iter::once(n).chain(tail.iter().copied()).collect()
            };
            if shape.is_empty() || shape[1..] != expected[..] {
                return Err(format!(
                    "{}/{name} has shape {shape:?}, expected [T] + {expected:?}",
                    group.name()
                ));
            }
            snapshots = snapshots.min(shape[0]);
        }
        let steps = group
            .group(STEPS_GROUP)
            .map_err(|_| format!("no group {}/{STEPS_GROUP}", group.name()))?;
        for column in &STEP_COLUMNS {
            let shape = dataset(&steps, column.quantity.name)?.shape();
            if shape.len() != 1 {
                return Err(format!(
                    "{}/{} has shape {shape:?}, expected [steps]",
                    steps.name(),
                    column.quantity.name
                ));
            }
        }
        Ok(Layout { snapshots })
    }

    /// The last complete snapshot, checked for finite values.
    fn last_snapshot(
        &self,
        group: &Group,
        fields: Fields,
    ) -> Result<Option<StoredSnapshot>, String> {
        let Some(k) = self.snapshots.checked_sub(1) else {
            return Ok(None);
        };
        let row = |name: &str| {
            group
                .dataset(name)
                .and_then(|ds| read_row(&ds, k))
                .map_err(|e| format!("cannot read snapshot {k} of {}/{name}: {e}", group.name()))
        };
        let time_s = row(TIME.name)?[0];
        let optional = |present: bool, name: &str| if present { row(name) } else { Ok(Vec::new()) };
        let velocity_m_s = optional(fields.velocity, "v")?;
        let pressure_pa = optional(fields.velocity, "p")?;
        let matrices = optional(fields.orientation, "A")?;
        let orientation: Vec<SymTensor> = matrices
            .chunks_exact(9)
            .map(|m| SymTensor::from_matrix(&nalgebra::Matrix3::from_row_slice(m)))
            .collect();
        let finite = |values: &[f64]| values.iter().all(|x| x.is_finite());
        if !(time_s.is_finite() && finite(&velocity_m_s) && finite(&matrices)) {
            return Err(format!(
                "its last snapshot (number {k}, t = {time_s} s) has non-finite values"
            ));
        }
        Ok(Some(StoredSnapshot {
            time_s,
            velocity_m_s,
            pressure_pa,
            orientation,
        }))
    }
}

/// A string attribute of `location`, if it exists and is a string.
fn read_string_attr(location: &Location, name: &str) -> Option<String> {
    let attr = location.attr(name).ok()?;
    attr.read_scalar::<VarLenUnicode>()
        .ok()
        .map(|v| v.as_str().to_owned())
}

/// Write a string attribute, replacing an existing one.
fn set_string_attr(location: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    remove_attr(location, name)?;
    string_attr(location, name, value)
}

/// Delete an attribute if it exists.
fn remove_attr(location: &Location, name: &str) -> hdf5::Result<()> {
    if location.attr_names()?.iter().any(|a| a == name) {
        location.delete_attr(name)?;
    }
    Ok(())
}

/// The first difference between two scenario JSON texts, by dotted path, as
/// `field: <in the file> in the file, <given> in the scenario`.
fn first_difference(stored: &str, given: &str) -> String {
    match (
        serde_json::from_str::<serde_json::Value>(stored),
        serde_json::from_str::<serde_json::Value>(given),
    ) {
        (Ok(a), Ok(b)) => match value_difference(&a, &b, String::new()) {
            Some((path, x, y)) => {
                let path = if path.is_empty() {
                    ".".to_owned()
                } else {
                    path
                };
                format!("{path}: {x} in the file, {y} in the scenario")
            }
            // Same values, different text: another rodflow version's spelling.
            None => "same values, but spelled differently, as by another rodflow version".into(),
        },
        _ => "the file's `scenario` attribute is not JSON".into(),
    }
}

fn value_difference(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: String,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    let join = |key: &str| {
        if path.is_empty() {
            key.to_owned()
        } else {
            format!("{path}.{key}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(u), Some(w)) => value_difference(u, w, join(k)),
                (u, w) => Some((join(k), shown(u), shown(w))),
            })
        }
        _ if a == b => None,
        _ => Some((path, a.to_string(), b.to_string())),
    }
}

fn shown(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".to_owned(), |v| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_named_by_path() {
        let a = r#"{"transient": {"t_end_s": 10, "rtol": 1e-6}, "name": "x"}"#;
        let b = r#"{"transient": {"t_end_s": 20, "rtol": 1e-6}, "name": "x"}"#;
        assert_eq!(
            first_difference(a, b),
            "transient.t_end_s: 10 in the file, 20 in the scenario"
        );
        let c = r#"{"transient": {"t_end_s": 10, "rtol": 1e-6}}"#;
        assert_eq!(
            first_difference(a, c),
            "name: \"x\" in the file, absent in the scenario"
        );
        assert!(first_difference("nonsense", a).contains("not JSON"));
    }
}
