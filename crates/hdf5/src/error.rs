//! Why a result file was not written.

use std::path::PathBuf;

/// Why a result file was not written.
#[derive(Debug)]
pub enum OutputError {
    /// The output file exists and `force` was not given.
    Exists(PathBuf),
    /// Another process holds the output file open (a running rodflow, or a
    /// reader such as h5py): it was left untouched.
    InUse(PathBuf),
    /// The file was written but does not read back as written (another
    /// writer, or a damaged file system): the result is not trustworthy.
    ReadBack {
        /// The file.
        path: PathBuf,
        /// What did not read back.
        reason: String,
    },
    /// The directory the output should go to does not exist.
    NoDirectory(PathBuf),
    /// The profiles have inconsistent lengths (a caller bug).
    Shape(String),
    /// The HDF5 library failed.
    Hdf5 {
        /// The file being written.
        path: PathBuf,
        /// The library's error.
        source: hdf5::Error,
    },
    /// A growing (transient) file could not reserve the disk space for its
    /// next append: a file-size limit (`ulimit -f`) or a full disk. The file
    /// holds everything flushed before.
    NoSpace {
        /// The file being written.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Moving the finished file into place failed.
    Io {
        /// The file being written.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutputError::Exists(p) => write!(
                f,
                "output file {} exists; use --force to overwrite it",
                p.display()
            ),
            OutputError::InUse(p) => write!(
                f,
                "output file {} is in use by another process (a running rodflow, or a \
                 reader such as h5py or a notebook); it was left untouched — close it \
                 there, or write elsewhere with -o",
                p.display()
            ),
            OutputError::ReadBack { path, reason } => write!(
                f,
                "output file {} does not read back as written ({reason}); do not trust it",
                path.display()
            ),
            OutputError::NoDirectory(p) if p.exists() => {
                write!(f, "output directory {} is not a directory", p.display())
            }
            OutputError::NoDirectory(p) => {
                write!(f, "output directory {} does not exist", p.display())
            }
            OutputError::Shape(what) => write!(f, "inconsistent result arrays: {what}"),
            OutputError::Hdf5 { path, source } => {
                let message = crate::publish::unstaged(&source.to_string(), path);
                write!(f, "cannot write HDF5 file {}: {message}", path.display())
            }
            OutputError::Io { path, source } => {
                write!(f, "cannot write output file {}: {source}", path.display())
            }
            OutputError::NoSpace { path, source } => write!(
                f,
                "cannot grow output file {}: {source} (a file-size limit or a full disk); \
                 it holds the snapshots written before",
                path.display()
            ),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::Hdf5 { source, .. } => Some(source),
            OutputError::Io { source, .. } => Some(source),
            OutputError::NoSpace { source, .. } => Some(source),
            _ => None,
        }
    }
}
