//! Advisory locks of `sfc-tune tune` on its `--out` directory and its checkpoint file, so that
//! a second tune on the same outputs exits 2 naming the holder instead of racing the first.
//!
//! A lock is an exclusive `flock` (the `fs4` crate) on a small lock file, `DIR/.sfc-tune.lock`
//! for `--out DIR` and `FILE.lock` for `--checkpoint FILE` (the checkpoint itself is replaced
//! by renames, so it cannot carry the lock). The holder writes `pid N` into the file and
//! removes it when it ends; a lock file left by a killed run holds no lock (the kernel
//! releases it with the process) and is taken over.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// A held lock; released (and its file removed) on drop.
pub(super) struct Lock {
    path: PathBuf,
    _file: File,
}

impl Lock {
    /// Takes the lock of `what` (e.g. `--out sfc-tune-out`) through the lock file `path`,
    /// without waiting: held by another process, it is an error naming that process.
    pub(super) fn acquire(path: &Path, what: &str) -> Result<Lock> {
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .with_context(|| format!("{what}: cannot open the lock file {}", path.display()))?;
            match <File as fs4::FileExt>::try_lock(&file) {
                Ok(()) => {}
                Err(fs4::TryLockError::WouldBlock) => {
                    let holder = std::fs::read_to_string(path).unwrap_or_default();
                    let holder = holder.trim();
                    bail!(
                        "{what}: in use by another sfc-tune tune ({}; lock file {}): wait for it \
                         to end or choose another path",
                        if holder.is_empty() {
                            "process unknown"
                        } else {
                            holder
                        },
                        path.display()
                    );
                }
                Err(fs4::TryLockError::Error(e)) => {
                    return Err(e)
                        .with_context(|| format!("{what}: cannot lock {}", path.display()))
                }
            }
            // The previous holder removes the file when it ends: if it did so between our
            // open and our lock, we hold a lock on a file nobody else can see; start again.
            if !same_file(&file, path) {
                continue;
            }
            // The holder's pid is information for the second tune's message only: a full
            // device that refuses it does not stop the run (the lock is held either way).
            let _ = file
                .set_len(0)
                .and_then(|()| write!(file, "pid {}", std::process::id()))
                .and_then(|()| file.flush());
            return Ok(Lock {
                path: path.to_path_buf(),
                _file: file,
            });
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Remove while still holding the lock; closing the file then releases it.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether `path` still names the open `file`.
fn same_file(file: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        path.exists()
    }
}

/// The lock file of the checkpoint `path`: `FILE.lock` beside it.
pub(super) fn checkpoint_lock_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    path.with_file_name(name)
}
