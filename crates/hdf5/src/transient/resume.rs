//! Resuming a killed or interrupted run: reopen its file, check that it is
//! the time history of the same scenario on the same grid, cut it back to
//! its last complete snapshot and hand that snapshot back to start from.
//!
//! A refusal is a [`ResumeError`] that says why, down to the first field in
//! which the scenarios differ.

use super::file::{growing_file, TransientFile};
use super::layout::{
    read_string_attr, recorded_series, remove_attr, resize_steps, Layout, STEPS_GROUP,
    STEP_COLUMNS, TIME, TRANSIENT_GROUP,
};
use super::records::{Fields, RunStatus, StoredSnapshot};
use crate::attributes::BOUNDARY_LAYER_ATTRIBUTES;
use crate::in_use::refuse_if_in_use;
use crate::OutputError;
use hdf5::Group;
use std::path::{Path, PathBuf};

/// Root attributes describing how a run ended, removed when it is resumed.
const ENDING_ATTRIBUTES: [&str; 10] = [
    "diagnosis",
    "error",
    "steps",
    "jacobian_evaluations",
    "factorisations",
    "settled",
    "wall_time_s",
    BOUNDARY_LAYER_ATTRIBUTES[0],
    BOUNDARY_LAYER_ATTRIBUTES[1],
    BOUNDARY_LAYER_ATTRIBUTES[2],
];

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

impl TransientFile {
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
        refuse_if_in_use(path).map_err(ResumeError::Output)?;
        let file = growing_file()
            .open_rw(path)
            .map_err(|source| ResumeError::Unreadable {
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

        let mut transient =
            TransientFile::writing(file, path, fields, heights_m.len(), layout.snapshots);
        let t_last = last.as_ref().map_or(f64::NEG_INFINITY, |s| s.time_s);
        transient
            .truncate(&group, layout.snapshots, t_last)
            .and_then(|()| transient.set_status(&RunStatus::Running))
            .map_err(ResumeError::Output)?;
        Ok((transient, last))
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
            for name in std::iter::once(TIME.name)
                .chain(recorded_series(self.fields).map(|s| s.quantity.name))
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
            resize_steps(&steps, kept)?;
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

/// The first difference between `a` and `b` below `path`, as the path and
/// the two values; object keys are walked in sorted order, so the answer
/// does not depend on the texts' key order.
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

/// A value as JSON text, or `absent`.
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
