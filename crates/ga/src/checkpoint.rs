//! Checkpoint files: the states of one or more named GA runs, each with the digest of the
//! setup that produced it, written atomically (temp file in the same directory + rename).
//!
//! A file (`"format": "sfc-tune/checkpoint@1"`) maps a run name (e.g. `"sfc"`, `"pd"`) to
//! `{ "digest": ..., "state": GaState }`. The digest is chosen by the caller and must cover
//! everything that shapes the search except the termination budget (so a finished run can be
//! extended with more generations); resuming with a different digest is refused.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::executor::CheckpointSink;
use crate::step::GaState;
use crate::GaError;

/// Format tag of checkpoint files.
pub const CHECKPOINT_FORMAT: &str = "sfc-tune/checkpoint@1";

/// One run's checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunCheckpoint {
    /// Digest of the setup (see the module docs).
    pub digest: String,
    /// The GA state.
    pub state: GaState,
}

/// A checkpoint file's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointFile {
    /// Always [`CHECKPOINT_FORMAT`].
    pub format: String,
    /// Runs by name.
    pub runs: BTreeMap<String, RunCheckpoint>,
}

impl Default for CheckpointFile {
    fn default() -> Self {
        CheckpointFile {
            format: CHECKPOINT_FORMAT.to_string(),
            runs: BTreeMap::new(),
        }
    }
}

impl CheckpointFile {
    /// Reads and parses a checkpoint file.
    pub fn load(path: &Path) -> Result<CheckpointFile, GaError> {
        let text = std::fs::read_to_string(path).map_err(|e| GaError::Checkpoint {
            path: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        let file: CheckpointFile =
            serde_json::from_str(&text).map_err(|e| GaError::Checkpoint {
                path: path.display().to_string(),
                message: format!("not a checkpoint file: {e}"),
            })?;
        if file.format != CHECKPOINT_FORMAT {
            return Err(GaError::Checkpoint {
                path: path.display().to_string(),
                message: format!(
                    "format is {:?}, expected {CHECKPOINT_FORMAT:?}",
                    file.format
                ),
            });
        }
        Ok(file)
    }

    /// The state of run `name` if present, after checking its digest; `Ok(None)` if the file
    /// has no such run. `path` is only used in messages.
    pub fn state_for(
        &self,
        name: &str,
        digest: &str,
        path: &Path,
    ) -> Result<Option<GaState>, GaError> {
        match self.runs.get(name) {
            None => Ok(None),
            Some(r) if r.digest == digest => Ok(Some(r.state.clone())),
            Some(r) => Err(GaError::Checkpoint {
                path: path.display().to_string(),
                message: format!(
                    "run {name:?} was checkpointed with a different setup (digest {} here, {} in the file): \
                     the scenario, the tuning document, the controller kind, the seed or the GA settings differ",
                    short(digest),
                    short(&r.digest)
                ),
            }),
        }
    }

    /// Writes the file atomically: to a temporary file in the same directory, flushed and
    /// synced, then renamed over `path`.
    pub fn write_atomic(&self, path: &Path) -> Result<(), GaError> {
        let text = serde_json::to_string(self).map_err(|e| GaError::Checkpoint {
            path: path.display().to_string(),
            message: format!("cannot serialise: {e}"),
        })?;
        write_atomic(path, text.as_bytes()).map_err(|e| GaError::Checkpoint {
            path: path.display().to_string(),
            message: format!("cannot write: {e}"),
        })
    }
}

/// Writes `bytes` to `path` atomically (temp file in the same directory + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "checkpoint".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The first 12 characters of a digest (characters, not bytes: a digest read from a file may
/// hold anything).
fn short(d: &str) -> &str {
    match d.char_indices().nth(12) {
        Some((i, _)) => &d[..i],
        None => d,
    }
}

/// Lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// A [`CheckpointSink`] that stores run `name` into a checkpoint file, keeping the other
/// runs already in it (so one file can hold the SFC and the PD run of one invocation).
pub struct FileCheckpoint {
    path: PathBuf,
    name: String,
    digest: String,
    file: CheckpointFile,
}

impl FileCheckpoint {
    /// A sink for run `name` with setup `digest`; `others` holds the runs to keep in the file.
    pub fn new(path: &Path, name: &str, digest: &str, others: CheckpointFile) -> FileCheckpoint {
        FileCheckpoint {
            path: path.to_path_buf(),
            name: name.to_string(),
            digest: digest.to_string(),
            file: others,
        }
    }
}

impl CheckpointSink for FileCheckpoint {
    fn save(&mut self, state: &GaState) -> Result<(), GaError> {
        self.file.runs.insert(
            self.name.clone(),
            RunCheckpoint {
                digest: self.digest.clone(),
                state: state.clone(),
            },
        );
        self.file.write_atomic(&self.path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc() {
        // FIPS 180-2 appendix B.1.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn short_digests_cut_at_a_character_boundary() {
        assert_eq!(short("0123456789abcdef"), "0123456789ab");
        assert_eq!(short("ééééééééééééé"), "éééééééééééé");
        assert_eq!(short("é"), "é");
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
