//! Checkpoint files: the states of one or more named GA runs, each with the digest of the
//! setup that produced it, written atomically ([`write_file`]: an exclusive temporary file
//! with an unpredictable name in the same directory, then a rename; FIFOs and character
//! devices are written in place, never replaced).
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunCheckpoint {
    /// Digest of the setup (see the module docs).
    pub digest: String,
    /// The GA state.
    pub state: GaState,
}

/// A checkpoint file's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckpointFile {
    /// Always [`CHECKPOINT_FORMAT`].
    #[schemars(schema_with = "checkpoint_format")]
    pub format: String,
    /// Runs by name.
    pub runs: BTreeMap<String, RunCheckpoint>,
}

fn checkpoint_format(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({ "type": "string", "const": CHECKPOINT_FORMAT })
}

/// The JSON Schema of a serialised `ChaCha8Rng` (rand_chacha's abstract stream state:
/// key, stream number and position in 32-bit words), for the `rng` fields of the states.
pub(crate) fn rng_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "description": "The ChaCha8 generator mid-stream: its 32-byte seed, stream number and word position.",
        "type": "object",
        "properties": {
            "seed": {
                "type": "array",
                "items": { "type": "integer", "minimum": 0, "maximum": 255 },
                "minItems": 32,
                "maxItems": 32
            },
            "stream": { "type": "integer", "minimum": 0 },
            "word_pos": { "type": "integer", "minimum": 0 }
        },
        "required": ["seed", "stream", "word_pos"],
        "additionalProperties": false
    })
}

/// The JSON Schema (draft 2020-12) of checkpoint files, generated from [`CheckpointFile`].
pub fn checkpoint_schema() -> serde_json::Value {
    let mut s = schemars::schema_for!(CheckpointFile);
    s.insert(
        "title".into(),
        format!("sfc-tune GA checkpoint ({CHECKPOINT_FORMAT})").into(),
    );
    s.to_value()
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
    /// Reads and parses a checkpoint file strictly: a syntax error or a repeated key names
    /// its field (`sfc_json`), unknown fields are refused, and so is another format tag.
    /// A path that is not a regular file (a FIFO, a device) is refused before it is opened.
    pub fn load(path: &Path) -> Result<CheckpointFile, GaError> {
        let text = sfc_json::read_document(path).map_err(|e| GaError::Checkpoint {
            path: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses the text of a checkpoint file as [`CheckpointFile::load`] does; `source` names
    /// it in errors.
    pub fn parse(text: &str, source: &str) -> Result<CheckpointFile, GaError> {
        let fail = |message: String| GaError::Checkpoint {
            path: source.to_string(),
            message,
        };
        let value =
            sfc_json::parse(text).map_err(|e| fail(format!("not a checkpoint file: {e}")))?;
        match value.get("format") {
            Some(serde_json::Value::String(f)) if f == CHECKPOINT_FORMAT => {}
            other => {
                return Err(fail(format!(
                    "format: is {}, expected {CHECKPOINT_FORMAT:?}",
                    other.map_or("missing".to_string(), |f| f.to_string())
                )))
            }
        }
        serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            let message = e.into_inner().to_string();
            let field = sfc_json::serde_field(&path, &message);
            if field.is_empty() {
                fail(message)
            } else {
                fail(format!("{field}: {message}"))
            }
        })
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

    /// Writes the file atomically ([`write_atomic`]): to a temporary file in the same
    /// directory, synced, then renamed over `path`.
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

/// What [`write_file`] does with a target that exists as a regular file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Replace it (rename the new file over it).
    Replace,
    /// Leave it and fail with [`std::io::ErrorKind::AlreadyExists`] (checked atomically: the
    /// new file is linked into place only if the name is free).
    Refuse,
}

/// Writes `bytes` to `path` atomically: into a temporary file created exclusively, with an
/// unpredictable name, in `path`'s directory (the `tempfile` crate: a symlink planted there
/// is never followed), synced, then renamed to `path`. The temporary file is removed on
/// every error path.
///
/// A target that exists and is not a regular file is never renamed over: a FIFO or a
/// character device is written in place (like standard output), a directory or any other
/// kind of file is refused ([`std::io::ErrorKind::InvalidInput`]). A symlink at `path` is
/// classified by what it points to; replacing it replaces the link, not its target. A
/// regular file is replaced or refused as `existing` says.
pub fn write_file(path: &Path, bytes: &[u8], existing: Existing) -> std::io::Result<()> {
    use std::io::{Error, ErrorKind};
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {
            if existing == Existing::Refuse {
                return Err(Error::new(
                    ErrorKind::AlreadyExists,
                    "the file exists and is not replaced",
                ));
            }
        }
        Ok(m) if m.is_dir() => {
            return Err(Error::new(
                ErrorKind::InvalidInput,
                "is a directory, not a file",
            ))
        }
        Ok(m) if is_stream(&m) => {
            let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.write_all(bytes)?;
            return f.flush();
        }
        Ok(_) => {
            return Err(Error::new(
                ErrorKind::InvalidInput,
                "exists and is neither a regular file, a FIFO nor a character device; it is not replaced",
            ))
        }
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // What std::fs::write gives a new file (less the umask); tempfile's default is 0600.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(&dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    match existing {
        Existing::Replace => tmp.persist(path).map(|_| ()),
        Existing::Refuse => tmp.persist_noclobber(path).map(|_| ()),
    }
    .map_err(|e| e.error)
}

/// Whether `m` is that of a FIFO or a character device (written in place, never replaced).
fn is_stream(m: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        t.is_fifo() || t.is_char_device()
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        false
    }
}

/// Writes `bytes` to `path` atomically, replacing a regular file there
/// ([`write_file`] with [`Existing::Replace`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_file(path, bytes, Existing::Replace)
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
    fn existing_files_are_refused_or_replaced_and_directories_never() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.txt");
        write_file(&p, b"one", Existing::Refuse).unwrap();
        let e = write_file(&p, b"two", Existing::Refuse).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "one");
        write_file(&p, b"two", Existing::Replace).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let e = write_file(dir.path(), b"x", Existing::Replace).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(dir.path().is_dir());
        // No temporary is left behind, on success or on failure.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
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
