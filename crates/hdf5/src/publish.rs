//! A result file made under another name beside its final one and then
//! given it, so that nothing half-made ever stands under the final name:
//! the staging name, the checks of the final name before, and the
//! publishing itself. Steady and fit files are filled whole under their
//! staging name ([`write_atomically`]); a transient file only gets its
//! empty layout there, and grows after.

use crate::in_use::refuse_if_in_use;
use crate::OutputError;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A hidden name beside `path` for a file being made: in the same
/// directory (so that a rename keeps it on the same file system), short
/// (so that any valid `path` leaves room for it), unique to this process
/// and call.
fn staging_path(path: &Path) -> PathBuf {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(
        "{STAGING_PREFIX}{}-{k}{STAGING_SUFFIX}",
        std::process::id()
    ))
}

/// How a staging name begins and ends.
const STAGING_PREFIX: &str = ".rodflow-";
const STAGING_SUFFIX: &str = ".creating";

/// `message` (HDF5's, which names the file it wrote) with every staging
/// name of this process replaced by the file name of `path`, the file it
/// was becoming: the user hears of the file they named.
pub(crate) fn unstaged(message: &str, path: &Path) -> String {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return message.to_owned();
    };
    let mine = format!("{STAGING_PREFIX}{}-", std::process::id());
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(start) = rest.find(&mine) {
        let after = &rest[start + mine.len()..];
        let digits = after.bytes().take_while(u8::is_ascii_digit).count();
        match after[digits..].strip_prefix(STAGING_SUFFIX) {
            Some(tail) if digits > 0 => {
                out.push_str(&rest[..start]);
                out.push_str(name);
                rest = tail;
            }
            _ => {
                out.push_str(&rest[..start + mine.len()]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// A new, empty file at a [`staging_path`] of `path`, for HDF5 to create
/// over. Made here first so that a directory that takes no new file is
/// reported with the final name and the system's reason, not inside
/// HDF5's message about a hidden name the user never gave.
pub(crate) fn claim_staging(path: &Path) -> Result<PathBuf, OutputError> {
    let staging = staging_path(path);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&staging)
        .map_err(|source| OutputError::Io {
            path: path.to_owned(),
            source,
        })?;
    Ok(staging)
}

/// Create `path` through a file at its [`staging_path`] filled by `fill`;
/// publish it only if `fill` succeeded, else remove it.
pub(crate) fn write_atomically(
    path: &Path,
    force: bool,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), OutputError> {
    check_destination(path, force)?;
    let hdf5_error = |source| OutputError::Hdf5 {
        path: path.to_owned(),
        source,
    };
    let staging = claim_staging(path)?;
    let filled = hdf5::File::create(&staging).and_then(|file| {
        fill(&file)?;
        file.close()
    });
    let published = filled
        .map_err(hdf5_error)
        .and_then(|()| publish(&staging, path, force));
    if published.is_err() {
        // Best effort: the staging file is ours and incomplete.
        let _ = std::fs::remove_file(&staging);
    }
    published
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_names_the_file_a_staging_file_becomes() {
        let path = Path::new("/data/run.h5");
        let staging = staging_path(path);
        let message = format!(
            "write failed, filename = '{}', errno = 27; again '{}'",
            staging.display(),
            staging.display()
        );
        assert_eq!(
            unstaged(&message, path),
            "write failed, filename = '/data/run.h5', errno = 27; again '/data/run.h5'"
        );
        // Text that only looks like a staging name is left as it is.
        let other = format!(
            "{STAGING_PREFIX}{}-x{STAGING_SUFFIX} and .rodflow-",
            std::process::id()
        );
        assert_eq!(unstaged(&other, path), other);
    }
}
