//! [`FolderLock`]: one flockform command at a time writes an output folder.
//!
//! `run`, `render` and `compare` (and anything else that writes a folder of
//! results, such as a sweep) take the lock before they change anything in
//! the folder. The lock is an advisory `flock` on [`LOCK_FILE`] inside the
//! folder: the operating system releases it when the process ends, however
//! it ends (a kill -9 leaves no stale lock), and the file names who holds
//! it (process id and command line), so a second command refused the
//! folder can say who is writing it.

use super::FolderError;
use std::fs::File;
use std::path::{Path, PathBuf};

/// The lock file inside a locked folder (removed when the lock is
/// released).
pub const LOCK_FILE: &str = ".flockform.lock";

/// Most bytes of the holder's command line kept in the lock file.
const MAX_HOLDER_BYTES: usize = 400;

/// A held lock on an output folder; released (and its file removed) when
/// dropped.
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
    // Held open: the lock lives as long as this descriptor.
    _file: File,
}

impl FolderLock {
    /// Locks the folder `dir` (which must exist) for this process, or
    /// refuses with [`FolderError::Bad`] naming the holder when another
    /// process holds it. Never waits.
    pub fn acquire(dir: &Path) -> Result<FolderLock, FolderError> {
        let path = dir.join(LOCK_FILE);
        let io = |what: &str, source| FolderError::Io {
            what: format!("{what} {}", path.display()),
            source,
        };
        // A holder that releases between our open and our lock has removed
        // the file we opened: try again on the new one (a few times).
        for _ in 0..8 {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| match e.kind() {
                    std::io::ErrorKind::PermissionDenied
                    | std::io::ErrorKind::ReadOnlyFilesystem => FolderError::Bad(format!(
                        "{}: cannot write in the folder: {e}\n  hint: give --out a folder you can write",
                        dir.display()
                    )),
                    _ => io("creating the lock file", e),
                })?;
            if !try_lock(&file).map_err(|e| io("locking", e))? {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                let holder = holder.trim();
                let who = if holder.is_empty() {
                    "another flockform process".to_string()
                } else {
                    holder.to_string()
                };
                return Err(FolderError::Bad(format!(
                    "{}: another flockform command is writing this folder ({who})\n  hint: wait for it to finish, or give --out another folder",
                    dir.display()
                )));
            }
            if !same_file(&file, &path) {
                continue;
            }
            write_holder(&file).map_err(|e| io("writing", e))?;
            return Ok(FolderLock { path, _file: file });
        }
        Err(FolderError::Bad(format!(
            "{}: the folder's lock keeps changing hands\n  hint: wait for the other flockform commands writing it to finish, or give --out another folder",
            dir.display()
        )))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still locked, so a process that opened it before
        // sees it is gone (`same_file`) and opens a new one.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Who holds the lock: `pid N: the command line`.
fn write_holder(mut file: &File) -> std::io::Result<()> {
    use std::io::Write;
    let mut args: String = std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ");
    if args.len() > MAX_HOLDER_BYTES {
        let mut cut = MAX_HOLDER_BYTES;
        while !args.is_char_boundary(cut) {
            cut -= 1;
        }
        args.truncate(cut);
        args.push('…');
    }
    file.set_len(0)?;
    file.write_all(format!("pid {}: {args}\n", std::process::id()).as_bytes())?;
    file.flush()
}

#[cfg(unix)]
fn try_lock(file: &File) -> std::io::Result<bool> {
    use rustix::fs::{FlockOperation, flock};
    match flock(file, FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(true),
        Err(e) if e == rustix::io::Errno::WOULDBLOCK => Ok(false),
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(unix))]
fn try_lock(_file: &File) -> std::io::Result<bool> {
    // No advisory locks here: the folder is not protected against a
    // second process.
    Ok(true)
}

/// Whether `path` still names the open `file` (not removed and re-created
/// by a holder releasing the lock).
#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_a_folder_is_refused_naming_the_holder_and_freed_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let lock = FolderLock::acquire(dir.path()).unwrap();
        let held = std::fs::read_to_string(lock.path()).unwrap();
        assert!(
            held.starts_with(&format!("pid {}:", std::process::id())),
            "{held}"
        );
        let err = FolderLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("another flockform command is writing this folder")
                && err.contains(&format!("pid {}", std::process::id()))
                && err.contains("hint"),
            "{err}"
        );
        drop(lock);
        assert!(!dir.path().join(LOCK_FILE).exists(), "the file goes");
        let again = FolderLock::acquire(dir.path()).unwrap();
        drop(again);
    }
}
