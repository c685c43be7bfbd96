//! The growing transient file, once made (`create`): appended to in blocks
//! of snapshots and step records, each block flushed, with its disk space
//! reserved ahead of the data so that a failed write cannot leave it
//! unreadable.
//!
//! A block is written once [`TransientFile::set_write_interval`]'s wall time
//! has passed since the last one (by default [`WRITE_INTERVAL`]), once it
//! holds [`BLOCK_BYTES`], and whenever the status changes or the file
//! closes. Each flush writes a dozen pieces of HDF5 metadata, so writing
//! every snapshot as it comes cost a short run twice its integration; a
//! killed run loses at most the interval's snapshots.

use super::disk::{allocate, end_of_data, room_for, trim};
use super::history::History;
use super::layout::{
    append_rows, recorded_series, remove_attr, resize_steps, set_string_attr, STEPS_GROUP,
    STEP_COLUMNS, TIME, TRANSIENT_GROUP,
};
use super::layout::{check_snapshot, statistics_attributes};
use super::records::{Fields, RunStatistics, RunStatus, SnapshotFields, StepRecord};
use crate::attributes::{
    read_admissibility, write_admissibility, write_attributes, write_boundary_layer,
};
use crate::in_use::read_back;
use crate::steady::{write_steady_group, SteadyProfiles};
use crate::OutputError;
use model::admissibility::Admissibility;
use model::measures::BoundaryLayer;
use orientation::{invariants, Invariants};
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The wall time between two blocks' writes, unless
/// [`TransientFile::set_write_interval`] says otherwise: what a run killed
/// without warning (SIGKILL, a power cut) can lose of its history.
pub const WRITE_INTERVAL: Duration = Duration::from_secs(1);

/// A block is written once its snapshots hold this many bytes of node
/// values, whatever the interval: it bounds the memory a queue takes and
/// the disk space reserved for it.
pub const BLOCK_BYTES: usize = 16 << 20;

/// The step records a full file still takes, from its end reserve.
const STEPS_WHEN_FULL: usize = 50;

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
/// of its data: before a block is written, the file is allocated to hold
/// its snapshots and step records, two snapshots more and
/// [`END_RESERVE_BYTES`](super::END_RESERVE_BYTES) past the data's end
/// (HDF5 ignores bytes past its end of allocation), so every write lands
/// in space that is already there. Without room for the whole block, its snapshots go one at a
/// time, each with its own allocation, as many as fit. Once an allocation
/// fails the writer stops growing: the write returns
/// [`OutputError::NoSpace`], the file keeps every snapshot written before,
/// and the small final writes (status, statistics, at most 50 step
/// records) still fit in the reserve.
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
    /// Snapshots not yet written, as the rows of their series.
    pub(super) queued: Vec<QueuedSnapshot>,
    /// The wall time between two blocks' writes.
    pub(super) interval: Duration,
    /// When the last block was written.
    pub(super) last_write: Instant,
    /// The file's length known to be allocated (bytes): the reserve.
    pub(super) reserved: u64,
    /// The root `status` last written.
    pub(super) status: &'static str,
    /// The datasets appended to, opened once (opening a dataset by name
    /// and closing it again cost more than the append itself).
    pub(super) open: Option<OpenDatasets>,
    /// Why the file cannot grow any more, once a reservation failed.
    pub(super) full: Option<String>,
    /// The creation of the file's layout, while it is under way on a
    /// thread of its own ([`TransientFile::create_in_background`]).
    pub(super) creating: Option<Creation>,
    /// Why the file could not be made, once its creation failed.
    pub(super) unmade: Option<String>,
}

impl TransientFile {
    /// The writer of the open `file` at `path`, on `nodes` nodes, that
    /// holds `snapshots` snapshots: status `running`, nothing queued, the
    /// default write interval.
    pub(super) fn writing(
        file: hdf5::File,
        path: &Path,
        fields: Fields,
        nodes: usize,
        snapshots: usize,
    ) -> TransientFile {
        TransientFile {
            file,
            fields,
            path: path.to_owned(),
            nodes,
            snapshots,
            steps_written: 0,
            pending: Vec::new(),
            queued: Vec::new(),
            interval: WRITE_INTERVAL,
            last_write: Instant::now(),
            reserved: 0,
            status: RunStatus::Running.name(),
            open: None,
            full: None,
            creating: None,
            unmade: None,
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Snapshots recorded: those in the file and those queued for the
    /// next block.
    pub fn snapshots(&self) -> usize {
        self.snapshots + self.queued.len()
    }

    /// Write a block at most every `interval` of wall time (zero: every
    /// snapshot as it comes, and the step records with it).
    pub fn set_write_interval(&mut self, interval: Duration) {
        self.interval = interval;
    }

    /// Queue a snapshot; the queue reaches the file as one block once the
    /// write interval has passed (see the module's documentation).
    pub fn append_snapshot(&mut self, s: &SnapshotFields) -> Result<(), OutputError> {
        self.check_room()?;
        self.created_if_done()?;
        let n = self.nodes;
        let f = self.fields;
        check_snapshot(s, f, n)?;
        let inv: Vec<Invariants> = s.orientation.iter().map(invariants).collect();
        let rows = recorded_series(f)
            .map(|series| (series.row)(s, &inv))
            .collect();
        let snapshot = QueuedSnapshot {
            time_s: s.time_s,
            rows,
        };
        self.queued.push(snapshot);
        self.write_if_due()
    }

    /// Record a step; the records reach the file with the next block (with
    /// the next snapshot if the write interval is zero).
    pub fn push_step(&mut self, record: StepRecord) -> Result<(), OutputError> {
        self.created_if_done()?;
        if self.full.is_some() {
            // A full file keeps the steps its end reserve holds.
            if self.pending.len() < STEPS_WHEN_FULL {
                self.pending.push(record);
            }
            return Ok(());
        }
        self.pending.push(record);
        if self.interval.is_zero() {
            return Ok(());
        }
        self.write_if_due()
    }

    /// Set the root `status` (and the `diagnosis` or `error` message
    /// attribute that goes with it, removing a stale one), after the queued
    /// block, and flush.
    pub fn set_status(&mut self, status: &RunStatus) -> Result<(), OutputError> {
        self.write_queued()?;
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
        self.write_queued()?;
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
        self.write_queued()?;
        let written = write_boundary_layer(&self.file, layer);
        written.map_err(|e| self.hdf5_error(e))?;
        self.flush()
    }

    /// Write `/steady` (the steady solver's result) beside `/transient`.
    pub fn write_steady(&mut self, profiles: &SteadyProfiles) -> Result<(), OutputError> {
        self.write_queued()?;
        self.check_room()?;
        if self.file.link_exists("steady") {
            let unlinked = self.file.unlink("steady");
            unlinked.map_err(|e| self.hdf5_error(e))?;
        }
        write_steady_group(&self.file, &self.path, profiles)?;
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
        self.write_queued()?;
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
        if self.creating.is_some() || self.unmade.is_some() {
            // A file being made holds none.
            return None;
        }
        let group = self.file.group(TRANSIENT_GROUP).ok()?;
        read_admissibility(&group)
    }

    /// Write the queued block, flush and close the file, cut it to its
    /// data, then read it back ([`read_back`]): its status and snapshot
    /// count must be those written.
    pub fn close(mut self) -> Result<(), OutputError> {
        self.write_block()?;
        let (path, status, snapshots) = (self.path.clone(), self.status, self.snapshots);
        let end = end_of_data(&self.file);
        drop(self);
        // The space reserved ahead and not used; a file that cannot be cut
        // is still whole, only longer.
        if let Some(end) = end {
            let _ = trim(&path, end);
        }
        read_back(&path, status, TRANSIENT_GROUP, TIME.name, snapshots)
    }

    /// Write the block if the interval has passed or the queue is full.
    fn write_if_due(&mut self) -> Result<(), OutputError> {
        let snapshot_bytes = self
            .queued
            .first()
            .map_or(0, |q| q.rows.iter().map(|r| 8 * r.len()).sum::<usize>());
        let queued_bytes = snapshot_bytes * self.queued.len();
        if self.last_write.elapsed() >= self.interval || queued_bytes >= BLOCK_BYTES {
            self.write_block()?;
        }
        Ok(())
    }

    /// The queued block, if there is one, in a flush of its own: the end
    /// writes (status, statistics, `/steady`) that follow it go in the
    /// next, so that a file killed in between never says the run is over
    /// without its last snapshots. Every end write starts here, so here it
    /// waits for the file's creation, queue or not.
    fn write_queued(&mut self) -> Result<(), OutputError> {
        self.created()?;
        if self.queued.is_empty() && self.pending.is_empty() {
            return Ok(());
        }
        self.write_block()
    }

    /// Write the queued snapshots and step records as one block, and
    /// flush; without room for the whole block, [`Self::write_what_fits`].
    fn write_block(&mut self) -> Result<(), OutputError> {
        self.created()?;
        self.last_write = Instant::now();
        let queued = std::mem::take(&mut self.queued);
        if self.full.is_none() && self.reserve(queued.len(), self.pending.len()).is_err() {
            return self.write_what_fits(&queued);
        }
        if !queued.is_empty() {
            self.write_snapshots(&queued)?;
        }
        self.write_pending()?;
        self.flush()
    }

    /// The snapshots of `queued` one at a time, each once its own space is
    /// allocated, then the step records if they fit; at the first
    /// allocation that fails, [`OutputError::NoSpace`], with at most
    /// [`STEPS_WHEN_FULL`] step records kept for the end reserve.
    fn write_what_fits(&mut self, queued: &[QueuedSnapshot]) -> Result<(), OutputError> {
        self.full = None;
        let outcome = (|| {
            for q in queued {
                self.reserve(1, 0)?;
                self.write_snapshots(std::slice::from_ref(q))?;
                self.file.flush().map_err(|e| self.hdf5_error(e))?;
            }
            self.reserve(0, self.pending.len())?;
            self.write_pending()?;
            self.flush()
        })();
        if outcome.is_err() {
            self.pending.truncate(STEPS_WHEN_FULL);
        }
        outcome
    }

    /// Append `queued`'s rows to their series, flush, then their times.
    fn write_snapshots(&mut self, queued: &[QueuedSnapshot]) -> Result<(), OutputError> {
        let n = self.nodes;
        let k = self.snapshots;
        let fields = self.fields;
        let result = self.opened().and_then(|open| {
            for (i, (series, ds)) in recorded_series(fields).zip(&open.series).enumerate() {
                let tail: Vec<usize> = std::iter::once(n)
                    .chain(series.tail.iter().copied())
                    .collect();
                let mut rows = Vec::with_capacity(queued.len() * queued[0].rows[i].len());
                for q in queued {
                    rows.extend_from_slice(&q.rows[i]);
                }
                append_rows(ds, k, &rows, &tail)?;
            }
            Ok(())
        });
        result.map_err(|e| self.hdf5_error(e))?;
        // Two flushes, so that `time` (which a reader and resume take as the
        // number of complete snapshots) grows only once the fields' rows are
        // in the file. HDF5 writes a flush's metadata in no promised order:
        // a run killed inside one can leave a field's new extent without the
        // index of its new chunks (the rows then read as zeros). The fields
        // may show such rows past the times; `time` itself cannot, since
        // its chunk holds many rows and is indexed from the first snapshot
        // on, so new times change only its extent, after its data.
        self.file.flush().map_err(|e| self.hdf5_error(e))?;
        let times: Vec<f64> = queued.iter().map(|q| q.time_s).collect();
        let result = self
            .opened()
            .and_then(|open| append_rows(&open.time, k, &times, &[]));
        result.map_err(|e| self.hdf5_error(e))?;
        self.snapshots += queued.len();
        Ok(())
    }

    /// Flush, then keep the disk space reserved ahead of the data (see
    /// [`TransientFile`]).
    fn flush(&mut self) -> Result<(), OutputError> {
        self.file.flush().map_err(|e| self.hdf5_error(e))?;
        if self.full.is_none() {
            self.reserve(0, 0)?;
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

    /// Allocate the file's disk space, if it is shorter, to the end of
    /// HDF5's data plus `snapshots` snapshots and `steps` step records, two
    /// snapshots more and [`END_RESERVE_BYTES`](super::END_RESERVE_BYTES)
    /// ([`room_for`], [`allocate`]); on failure mark the file full.
    fn reserve(&mut self, snapshots: usize, steps: usize) -> Result<(), OutputError> {
        let want = self.file.size() + room_for(self.nodes, snapshots, steps);
        if want <= self.reserved {
            return Ok(());
        }
        match allocate(&self.file, want) {
            Ok(at) => {
                self.reserved = at;
                Ok(())
            }
            Err(source) => {
                self.full = Some(source.to_string());
                Err(OutputError::NoSpace {
                    path: self.path.clone(),
                    source,
                })
            }
        }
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

    /// Append the buffered step records (without flushing).
    fn write_pending(&mut self) -> Result<(), OutputError> {
        if self.pending.is_empty() {
            return Ok(());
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

/// A file's creation under way: the thread that makes its layout and
/// publishes it, with the reserve it allocated.
#[derive(Debug)]
pub(super) struct Creation {
    pub(super) thread: JoinHandle<Result<u64, OutputError>>,
    /// The staging name, removed if the creation fails.
    pub(super) staging: PathBuf,
}

/// A snapshot waiting for its block: its time and the rows of its series.
#[derive(Debug)]
pub(super) struct QueuedSnapshot {
    /// The snapshot's time (s).
    time_s: f64,
    /// Its row of each series of [`recorded_series`], in that order.
    rows: Vec<Vec<f64>>,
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
        // path): keep the queued block.
        let _ = self.write_block();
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
    fn ready(&mut self) -> Result<(), OutputError> {
        self.created()
    }
}
