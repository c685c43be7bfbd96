//! Making a transient file: its empty layout under a staging name, its
//! first disk space, then its final name. A run makes it on a thread of its
//! own while it integrates ([`TransientFile::create_in_background`]): the
//! layout (its datasets with their attributes and dimension scales) cost
//! a run of the paper case at 200 cells a sixth of its integration's wall
//! time, and nothing the run does needs it before its first block.

use super::disk::{allocate, room_for};
use super::file::{growing_file, Creation, TransientFile};
use super::layout::create_layout;
use super::records::Fields;
use crate::publish::{check_destination, claim_staging, publish};
use crate::OutputError;
use std::path::{Path, PathBuf};

/// What the creation needs, owned, to run on a thread of its own.
struct Job {
    file: hdf5::File,
    path: PathBuf,
    staging: PathBuf,
    scenario_json: String,
    heights_m: Vec<f64>,
    fields: Fields,
    force: bool,
}

impl Job {
    /// Make the layout, flush it, allocate the first disk space, then give
    /// the file its final name; the length allocated.
    fn run(self) -> Result<u64, OutputError> {
        let hdf5_error = |source| OutputError::Hdf5 {
            path: self.path.clone(),
            source,
        };
        create_layout(
            &self.file,
            &self.scenario_json,
            &self.heights_m,
            self.fields,
        )
        .and_then(|()| self.file.flush())
        .map_err(hdf5_error)?;
        // Not even room for the layout and one snapshot: an error of the
        // file, not of a run that filled it.
        let want = self.file.size() + room_for(self.heights_m.len(), 0, 0);
        let reserved = allocate(&self.file, want).map_err(|source| OutputError::Io {
            path: self.path.clone(),
            source,
        })?;
        publish(&self.staging, &self.path, self.force)?;
        Ok(reserved)
    }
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
        let mut file = Self::create_in_background(path, scenario_json, heights_m, fields, force)?;
        file.created()?;
        Ok(file)
    }

    /// [`TransientFile::create_with`], with the layout made and the file
    /// published on a thread of its own while the caller goes on. The
    /// checks of the destination and the staging file itself are made
    /// before it returns (a missing directory, an existing file without
    /// `force`, a directory that cannot be written to are errors here);
    /// an error of the layout comes back from the first call after the
    /// creation has ended (a queued step or snapshot does not wait for it,
    /// every write and [`History::ready`](super::History::ready) do).
    ///
    /// Until then the file stands under its staging name only, as it did
    /// while [`TransientFile::create_with`] made it: a run killed
    /// meanwhile leaves no file under the final name, and with `force` the
    /// old file stays there. Snapshots and step records are queued as
    /// ever; the first block written waits for the creation.
    pub fn create_in_background(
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
        check_destination(path, force)?;
        // The layout is made under a staging name beside `path`, with its
        // first disk space, and only then given the final name: a run
        // killed while it creates its file leaves no unreadable file there,
        // and with `force` the old file stays until the new one is whole.
        let staging = claim_staging(path)?;
        let file = growing_file().create(&staging).map_err(|source| {
            let _ = std::fs::remove_file(&staging);
            OutputError::Hdf5 {
                path: path.to_owned(),
                source,
            }
        })?;
        let mut created = TransientFile::writing(file, path, fields, heights_m.len(), 0);
        let job = |file: hdf5::File| Job {
            file,
            path: path.to_owned(),
            staging: staging.clone(),
            scenario_json: scenario_json.to_owned(),
            heights_m: heights_m.to_vec(),
            fields,
            force,
        };
        let on_its_own = job(created.file.clone());
        let spawned = std::thread::Builder::new()
            .name("rodflow-create".into())
            .spawn(move || on_its_own.run());
        let Ok(thread) = spawned else {
            // No thread to be had: make it here and now.
            let made = job(created.file.clone()).run();
            created.finish_creation(made, &staging)?;
            return Ok(created);
        };
        created.creating = Some(Creation { thread, staging });
        Ok(created)
    }

    /// Wait for the file's creation, if it is under way; its error, once
    /// and after, if it failed (the staging file is then removed).
    pub(super) fn created(&mut self) -> Result<(), OutputError> {
        if let Some(creation) = self.creating.take() {
            let made = creation.thread.join().unwrap_or_else(|_| {
                Err(OutputError::Io {
                    path: self.path.clone(),
                    source: std::io::Error::other("the thread making the file panicked"),
                })
            });
            self.finish_creation(made, &creation.staging)?;
        }
        match &self.unmade {
            Some(reason) => Err(OutputError::Io {
                path: self.path.clone(),
                source: std::io::Error::other(reason.clone()),
            }),
            None => Ok(()),
        }
    }

    /// [`TransientFile::created`] once the creation has ended, without
    /// waiting for it: how a run learns at its next step, not its end,
    /// that its file could not be made.
    pub(super) fn created_if_done(&mut self) -> Result<(), OutputError> {
        let done = self
            .creating
            .as_ref()
            .is_none_or(|c| c.thread.is_finished());
        if done {
            self.created()
        } else {
            Ok(())
        }
    }

    /// Take the creation's outcome: the reserve it allocated, or its error
    /// (kept for every later write, the staging file removed).
    fn finish_creation(
        &mut self,
        made: Result<u64, OutputError>,
        staging: &Path,
    ) -> Result<(), OutputError> {
        match made {
            Ok(reserved) => {
                self.reserved = reserved;
                Ok(())
            }
            Err(e) => {
                self.unmade = Some(format!("the file could not be made: {e}"));
                self.queued.clear();
                self.pending.clear();
                let _ = std::fs::remove_file(staging);
                Err(e)
            }
        }
    }
}
