//! Output held by another process: refused before it is touched.
//!
//! HDF5 (1.10 and later) takes an `flock` on every file it opens: shared
//! for a reader (h5py, xarray, a viewer), exclusive for a writer. But
//! `H5Fcreate` truncates an existing file *before* it tries the lock, so a
//! second `rodflow run --force` on a running run's output would wreck that
//! file and only then fail with HDF5's "unable to lock file". rodflow
//! therefore asks for the same lock itself first, without writing, and
//! refuses with [`OutputError::InUse`] when another process holds it.

use crate::OutputError;
use std::fs::{File, TryLockError};
use std::path::Path;

/// `Err(OutputError::InUse)` if another process holds `path` open through
/// HDF5 (or any `flock`); `Ok` if it is free or does not exist.
///
/// The probe opens the file read-only and releases its lock at once, so
/// it changes nothing. Where the file system has no locks, nothing can be
/// learnt and the probe says free: HDF5 itself then does not lock either.
pub fn refuse_if_in_use(path: &Path) -> Result<(), OutputError> {
    let Ok(file) = File::open(path) else {
        // Missing, or not readable: the writer reports what it meets.
        return Ok(());
    };
    match file.try_lock() {
        Ok(()) => Ok(()),
        Err(TryLockError::WouldBlock) => Err(OutputError::InUse(path.to_owned())),
        Err(TryLockError::Error(_)) => Ok(()),
    }
}

/// Open the finished file `path` read-only and check that its root
/// `status` is `status` and that `/group/dataset` has `rows` entries along
/// its first dimension: a result is reported only for a file that reads
/// back as written.
pub fn read_back(
    path: &Path,
    status: &str,
    group: &str,
    dataset: &str,
    rows: usize,
) -> Result<(), OutputError> {
    let failed = |reason: String| OutputError::ReadBack {
        path: path.to_owned(),
        reason,
    };
    let file = hdf5::File::open(path).map_err(|e| failed(format!("cannot open it: {e}")))?;
    let stored: String = file
        .attr("status")
        .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>())
        .map(|s| s.as_str().to_owned())
        .map_err(|e| failed(format!("no root attribute `status`: {e}")))?;
    if stored != status {
        return Err(failed(format!("status is `{stored}`, not `{status}`")));
    }
    let found = file
        .group(group)
        .and_then(|g| g.dataset(dataset))
        .map(|d| d.shape().first().copied().unwrap_or(0))
        .map_err(|e| failed(format!("no dataset /{group}/{dataset}: {e}")))?;
    if found != rows {
        return Err(failed(format!(
            "/{group}/{dataset} has {found} rows, {rows} were written"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_locked_by_another_open_file_is_in_use_and_untouched() {
        let dir = std::env::temp_dir().join(format!("rodflow-in-use-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("held.h5");
        std::fs::write(&path, b"contents").unwrap();
        // A second open file description holds a shared lock, as a reader
        // such as h5py does.
        let reader = File::open(&path).unwrap();
        reader.lock_shared().unwrap();
        let refused = refuse_if_in_use(&path);
        assert!(matches!(refused, Err(OutputError::InUse(ref p)) if p == &path));
        assert_eq!(std::fs::read(&path).unwrap(), b"contents");
        reader.unlock().unwrap();
        assert!(refuse_if_in_use(&path).is_ok());
        assert!(refuse_if_in_use(&dir.join("missing.h5")).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
