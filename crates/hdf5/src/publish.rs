//! A result file made under another name beside its final one and then
//! given it, so that nothing half-made ever stands under the final name:
//! the checks of the final name before, and the publishing itself. Steady
//! and fit files are filled whole under their temporary name; a transient
//! file only gets its empty layout there, and grows after.

use crate::in_use::refuse_if_in_use;
use crate::OutputError;
use std::io;
use std::path::Path;

/// Whether a file may be made for `path`: no file there unless `force`,
/// its directory present, and with `force` no other process holding the
/// file there (HDF5 truncates before it locks, and a rename would pull the
/// file from under its reader).
pub(crate) fn check_destination(path: &Path, force: bool) -> Result<(), OutputError> {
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
    if force {
        refuse_if_in_use(path)?;
    }
    Ok(())
}

/// Give the file made at `made` its final name `path`: replacing an
/// existing file with `force` (unless another process holds it now),
/// else only if there is none.
///
/// Without `force` the name is claimed atomically: by a hard link, which
/// fails on an existing name; where the file system has none, by creating
/// `path` exclusively and renaming over that placeholder (a kill in
/// between leaves it empty, never replaces another file).
pub(crate) fn publish(made: &Path, path: &Path, force: bool) -> Result<(), OutputError> {
    let io = |source| OutputError::Io {
        path: path.to_owned(),
        source,
    };
    if force {
        // Again, just before it is replaced: a reader (or a second run)
        // may have opened it since `check_destination`.
        refuse_if_in_use(path)?;
        return std::fs::rename(made, path).map_err(io);
    }
    let exists = || OutputError::Exists(path.to_owned());
    match std::fs::hard_link(made, path) {
        Ok(()) => return std::fs::remove_file(made).map_err(io),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => return Err(exists()),
        Err(_) => {}
    }
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(_) => std::fs::rename(made, path).map_err(io),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Err(exists()),
        Err(e) => Err(io(e)),
    }
}
