//! The growing file on disk: its disk space allocated ahead of the data.

use super::layout::{STEP_CHUNK, STEP_COLUMNS};
use std::io;
use std::path::Path;

/// Disk space kept allocated past the end of the HDF5 data for the writes
/// that end a run (status and error strings, statistics, the last step
/// records with the first chunks of their datasets), on top of two
/// snapshots' worth (which hold `/steady`); see
/// [`super::TransientFile`].
pub const END_RESERVE_BYTES: u64 = 128 * 1024;

/// Bytes a snapshot may add to the file beyond its numbers: the index
/// entries of its chunks (one per node series, and the times'), and their
/// share of the index nodes. About 600 were measured on one node.
const SNAPSHOT_INDEX_BYTES: u64 = 2048;

/// Bytes a new chunk of a step column may add: its 512 rows (4 KiB) and an
/// index node.
const STEP_CHUNK_BYTES: u64 = 8 * 1024;

/// The disk space to keep allocated past the end of a file's data on
/// `nodes` nodes for `snapshots` snapshots and `steps` step records about
/// to be written, two snapshots more and [`END_RESERVE_BYTES`] (bytes).
///
/// A snapshot: 16 numbers per node (v, p, A, θ, a_3, ζ and slack) and its
/// chunks' index entries. A step record: its columns, twice, with a new
/// chunk of every column per `STEP_CHUNK` records and one more for the
/// chunk a record may open.
pub(super) fn room_for(nodes: usize, snapshots: usize, steps: usize) -> u64 {
    let snapshot = 16 * 8 * nodes as u64 + SNAPSHOT_INDEX_BYTES;
    let columns = STEP_COLUMNS.len() as u64;
    let step_chunks = (steps / STEP_CHUNK) as u64 + u64::from(steps > 0);
    (snapshots as u64 + 2) * snapshot
        + steps as u64 * 2 * 8 * columns
        + step_chunks * columns * STEP_CHUNK_BYTES
        + END_RESERVE_BYTES
}

/// Allocate the disk space of the open `file` up to `want` bytes if it is
/// shorter, through its own descriptor (whatever name the file has now);
/// the file's allocated length.
///
/// `posix_fallocate` takes the space, or fails on a full disk or past a
/// file-size limit, without writing it: the bytes read as zeros, past
/// HDF5's end of allocation, until data lands there ([`trim`] cuts what
/// is left when the file closes).
pub(super) fn allocate(file: &hdf5::File, want: u64) -> io::Result<u64> {
    let fd = descriptor(file)?;
    // SAFETY: `fd` is the open descriptor HDF5 holds for `file`, which
    // outlives this call; `st` is written by fstat before it is read.
    let physical = unsafe {
        let mut st: libc::stat = std::mem::zeroed();
        if libc::fstat(fd, &mut st) != 0 {
            return Err(io::Error::last_os_error());
        }
        st.st_size as u64
    };
    if physical >= want {
        return Ok(physical);
    }
    let (at, len) = (physical as libc::off_t, (want - physical) as libc::off_t);
    // SAFETY: a plain system call on the descriptor above.
    match unsafe { libc::posix_fallocate(fd, at, len) } {
        0 => Ok(want),
        errno => Err(io::Error::from_raw_os_error(errno)),
    }
}

extern "C" {
    // HDF5 >= 1.10.2; hdf5-sys does not bind it.
    fn H5Fget_eoa(file_id: hdf5_sys::h5i::hid_t, eoa: *mut u64) -> hdf5_sys::h5::herr_t;
}

/// The end of HDF5's allocation in `file` (bytes): where its data ends,
/// whatever space lies allocated past it.
pub(super) fn end_of_data(file: &hdf5::File) -> Option<u64> {
    let mut eoa = 0u64;
    // SAFETY: HDF5 writes one address into `eoa`.
    let status = hdf5::sync::sync(|| unsafe { H5Fget_eoa(file.id(), &mut eoa) });
    (status >= 0).then_some(eoa)
}

/// Cut the closed file at `path` to `length` bytes if it is longer: the
/// space [`allocate`] kept ahead of data that never came.
pub(super) fn trim(path: &Path, length: u64) -> io::Result<()> {
    let f = std::fs::OpenOptions::new().write(true).open(path)?;
    if f.metadata()?.len() > length {
        f.set_len(length)?;
    }
    Ok(())
}

/// The POSIX descriptor of a file opened with HDF5's default (sec2)
/// driver.
fn descriptor(file: &hdf5::File) -> io::Result<libc::c_int> {
    use hdf5_sys::h5f::H5Fget_vfd_handle;
    use hdf5_sys::h5p::H5P_DEFAULT;
    let mut handle: *mut std::ffi::c_void = std::ptr::null_mut();
    // SAFETY: HDF5 writes a pointer to the driver's handle, for the sec2
    // driver its `int` descriptor, valid while the file is open.
    let status =
        hdf5::sync::sync(|| unsafe { H5Fget_vfd_handle(file.id(), H5P_DEFAULT, &mut handle) });
    if status < 0 || handle.is_null() {
        return Err(io::Error::other("HDF5 gave no file descriptor"));
    }
    Ok(unsafe { *(handle as *const libc::c_int) })
}
