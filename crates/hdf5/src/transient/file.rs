//! The growing transient file: created under its final name with an empty
//! layout, then appended to snapshot by snapshot and flushed each time, with
//! its disk space reserved ahead of the data so that a failed write cannot
//! leave it unreadable.
//!
//! Per-step records are buffered and appended every [`STEP_BATCH`] steps and
//! at every snapshot, which keeps the I/O per step negligible.

use super::history::History;
use super::layout::{
    append_rows, create_layout, recorded_series, remove_attr, resize_steps, set_string_attr,
    STEPS_GROUP, STEP_COLUMNS, TIME, TRANSIENT_GROUP,
};
use super::layout::{check_snapshot, statistics_attributes};
use super::records::{Fields, RunStatistics, RunStatus, SnapshotFields, StepRecord};
use crate::attributes::{
    read_admissibility, write_admissibility, write_attributes, write_boundary_layer,
};
use crate::in_use::{read_back, refuse_if_in_use};
use crate::steady::{write_steady_group, SteadyProfiles};
use crate::OutputError;
use model::admissibility::Admissibility;
use model::measures::BoundaryLayer;
use orientation::{invariants, Invariants};
use std::path::{Path, PathBuf};

/// Step records are appended to the file in batches of this many (and at
/// every snapshot).
pub const STEP_BATCH: usize = 50;

/// Disk space kept allocated past the end of the HDF5 data for the writes
/// that end a run (status, statistics, the last step records, `/steady`
/// of a small grid), on top of two snapshots' worth; see
/// [`TransientFile`].
pub const END_RESERVE_BYTES: u64 = 64 * 1024;

/// The file options of a growing file: no raw-data chunk cache, so that
/// every append's data reaches the file inside its `H5Dwrite`, before the
/// flush that writes the metadata pointing at it. With a cache, the data
/// of an open dataset would wait for that same flush, in an order HDF5
/// does not promise, and a run killed during the flush could leave a
/// snapshot row that is allocated but unwritten (its time 0). Each append
/// writes whole chunks (one snapshot per chunk), so the cache saves
/// nothing.
pub(super) fn growing_file() -> hdf5::FileBuilder {
    let mut builder = hdf5::File::with_options();
    builder.with_fapl(|fapl| fapl.chunk_cache(0, 0, 1.0));
    builder
}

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
    /// The open HDF5 file.
    pub(super) file: hdf5::File,
    /// The node fields the run records.
    pub(super) fields: Fields,
    /// Where the file is, for errors and the disk-space reservation.
    pub(super) path: PathBuf,
    /// Nodes per snapshot.
    pub(super) nodes: usize,
    /// Snapshots in the file.
    pub(super) snapshots: usize,
    /// Step records in the file.
    pub(super) steps_written: usize,
    /// Step records not yet written.
    pub(super) pending: Vec<StepRecord>,
    /// The root `status` last written.
    pub(super) status: &'static str,
    /// The datasets appended to, opened once (opening a dataset by name
    /// and closing it again cost more than the append itself).
    pub(super) open: Option<OpenDatasets>,
    /// Why the file cannot grow any more, once a reservation failed.
    pub(super) full: Option<String>,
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
        // HDF5 truncates before it locks: never create over a file in use.
        if force {
            refuse_if_in_use(path)?;
        }
        // Without force, create_excl fails if the file appeared meanwhile.
        let file = if force {
            growing_file().create(path)
        } else {
            growing_file().create_excl(path)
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
            status: RunStatus::Running.name(),
            open: None,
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
        check_snapshot(s, f, n)?;
        let inv: Vec<Invariants> = s.orientation.iter().map(invariants).collect();
        let k = self.snapshots;
        let result = self.opened().and_then(|open| {
            for (series, ds) in recorded_series(f).zip(&open.series) {
                let tail: Vec<usize> = std::iter::once(n)
                    .chain(series.tail.iter().copied())
                    .collect();
                append_rows(ds, k, &(series.row)(s, &inv), &tail)?;
            }
            Ok(())
        });
        result.map_err(|e| self.hdf5_error(e))?;
        // Two flushes, so that `time` (which a reader and resume take as the
        // number of complete snapshots) grows only once the fields' rows are
        // in the file. HDF5 writes a flush's metadata in no promised order:
        // a run killed inside one can leave a field's new extent without the
        // index of its new chunk (the row then reads as zeros). The fields
        // may show such a row past the times; `time` itself cannot, since
        // its chunk holds many rows and is indexed from the first snapshot
        // on, so a new time changes only its extent, after its data. (The
        // disk-space reservation, for both writes, follows the second.)
        self.file.flush().map_err(|e| self.hdf5_error(e))?;
        let result = self
            .opened()
            .and_then(|open| append_rows(&open.time, k, &[s.time_s], &[]));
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
            self.status = status.name();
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
            let attributes = statistics_attributes(stats);
            for (name, _) in &attributes {
                remove_attr(&self.file, name)?;
            }
            write_attributes(&self.file, &attributes)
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

    /// Write the worst values of the admissibility check over the run's
    /// snapshots (attributes of `/transient`, docs/output.md), replacing
    /// earlier ones.
    pub fn write_admissibility(
        &mut self,
        worst: &Admissibility,
        tolerance: f64,
    ) -> Result<(), OutputError> {
        let result = self
            .file
            .group(TRANSIENT_GROUP)
            .and_then(|g| write_admissibility(&g, worst, tolerance));
        result.map_err(|e| self.hdf5_error(e))?;
        self.flush()
    }

    /// The worst values written by an earlier session of this run
    /// ([`TransientFile::write_admissibility`]), if any.
    pub fn stored_admissibility(&self) -> Option<Admissibility> {
        let group = self.file.group(TRANSIENT_GROUP).ok()?;
        read_admissibility(&group)
    }

    /// Write the buffered step records, flush and close the file, then
    /// read it back ([`read_back`]): its status and snapshot count must be
    /// those written.
    pub fn close(mut self) -> Result<(), OutputError> {
        self.write_pending()?;
        self.flush()?;
        let (path, status, snapshots) = (self.path.clone(), self.status, self.snapshots);
        drop(self);
        read_back(&path, status, TRANSIENT_GROUP, TIME.name, snapshots)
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

    /// The datasets appended to, opened on first use.
    fn opened(&mut self) -> hdf5::Result<&OpenDatasets> {
        if self.open.is_none() {
            let group = self.file.group(TRANSIENT_GROUP)?;
            let steps = group.group(STEPS_GROUP)?;
            self.open = Some(OpenDatasets {
                series: recorded_series(self.fields)
                    .map(|series| group.dataset(series.quantity.name))
                    .collect::<hdf5::Result<_>>()?,
                time: group.dataset(TIME.name)?,
                step_columns: STEP_COLUMNS
                    .iter()
                    .map(|column| steps.dataset(column.quantity.name))
                    .collect::<hdf5::Result<_>>()?,
                steps,
            });
        }
        Ok(self.open.as_ref().expect("just opened"))
    }

    /// `source` as the error of writing this file.
    pub(super) fn hdf5_error(&self, source: hdf5::Error) -> OutputError {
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
        let pending = std::mem::take(&mut self.pending);
        let result = self.opened().and_then(|open| {
            for (column, ds) in STEP_COLUMNS.iter().zip(&open.step_columns) {
                let values: Vec<f64> = pending.iter().map(column.value).collect();
                append_rows(ds, k, &values, &[])?;
            }
            resize_steps(&open.steps, k + pending.len())
        });
        self.pending = pending;
        result.map_err(|e| self.hdf5_error(e))?;
        self.steps_written += self.pending.len();
        self.pending.clear();
        Ok(())
    }
}

/// The datasets of `/transient` a run appends to.
#[derive(Debug)]
pub(super) struct OpenDatasets {
    /// The node series of [`recorded_series`], in its order.
    series: Vec<hdf5::Dataset>,
    /// The snapshot times.
    time: hdf5::Dataset,
    /// `/transient/steps`.
    steps: hdf5::Group,
    /// The step columns, in the order of [`STEP_COLUMNS`].
    step_columns: Vec<hdf5::Dataset>,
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

impl History for TransientFile {
    fn append_snapshot(&mut self, s: &SnapshotFields) -> Result<(), OutputError> {
        TransientFile::append_snapshot(self, s)
    }
    fn push_step(&mut self, record: StepRecord) -> Result<(), OutputError> {
        TransientFile::push_step(self, record)
    }
    fn set_status(&mut self, status: &RunStatus) -> Result<(), OutputError> {
        TransientFile::set_status(self, status)
    }
    fn write_statistics(&mut self, stats: &RunStatistics) -> Result<(), OutputError> {
        TransientFile::write_statistics(self, stats)
    }
    fn write_resolution(&mut self, layer: &BoundaryLayer) -> Result<(), OutputError> {
        TransientFile::write_resolution(self, layer)
    }
    fn write_steady(&mut self, profiles: &SteadyProfiles) -> Result<(), OutputError> {
        TransientFile::write_steady(self, profiles)
    }
    fn write_admissibility(
        &mut self,
        worst: &Admissibility,
        tolerance: f64,
    ) -> Result<(), OutputError> {
        TransientFile::write_admissibility(self, worst, tolerance)
    }
    fn stored_admissibility(&self) -> Option<Admissibility> {
        TransientFile::stored_admissibility(self)
    }
    fn path(&self) -> Option<&Path> {
        Some(TransientFile::path(self))
    }
}
