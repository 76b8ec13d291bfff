//! The output set of one `sfc-tune tune`: every file the invocation writes into `--out`
//! (controller definitions, history CSVs and SVGs, the `front/` directory of a
//! multi-objective run), staged in a fresh temporary directory
//! and then put in place together, so that a failure (a full device mid-way) leaves either
//! the previous complete set or the new complete set, and the error says which.
//!
//! Staging: each file is written into `OUT/.sfc-tune-new-XXXXXX/` (created exclusively with
//! an unpredictable name, on the same file system as its targets) and synced; a write that
//! fails there replaces nothing. Commit: for each file, the previous one (if any) is moved
//! aside into the staging directory, then the new one is renamed into place; renames need
//! no data blocks, and if one fails every move made so far is undone. The staging directory
//! (with the replaced files) is removed at the end and on every error path; one left by a
//! killed tune is removed by the next tune on the same `--out` (which holds its lock). A target that
//! exists and is not a regular file (a FIFO, a character device) is written in place, as
//! the other writers do.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};

/// The name prefix of staging directories.
const PREFIX: &str = ".sfc-tune-new-";

/// The staged files of one invocation (see the module documentation).
pub(super) struct OutputSet {
    out: PathBuf,
    staging: tempfile::TempDir,
    names: Vec<String>,
}

impl OutputSet {
    /// Starts an empty set for the output directory `out` (which exists, and whose lock
    /// the caller holds). Staging directories left there by a killed tune are removed.
    pub(super) fn new(out: &Path) -> Result<OutputSet> {
        if let Ok(entries) = std::fs::read_dir(out) {
            for e in entries.flatten() {
                let stale = e.file_name().to_string_lossy().starts_with(PREFIX)
                    && e.file_type().is_ok_and(|t| t.is_dir());
                if stale {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let staging = tempfile::Builder::new()
            .prefix(PREFIX)
            .tempdir_in(out)
            .map_err(|e| {
                anyhow!(
                    "--out {}: cannot create a staging directory there: {e}; nothing was \
                     written",
                    out.display()
                )
            })?;
        Ok(OutputSet {
            out: out.to_path_buf(),
            staging,
            names: Vec::new(),
        })
    }

    /// What a failure leaves in `--out`, for messages.
    fn previous(&self) -> String {
        let present = self
            .names
            .iter()
            .any(|n| std::fs::symlink_metadata(self.out.join(n)).is_ok());
        if present {
            format!(
                "nothing was replaced: {} still holds the previous complete set of outputs",
                self.out.display()
            )
        } else {
            format!(
                "nothing was replaced: {} holds none of this run's outputs",
                self.out.display()
            )
        }
    }

    /// Stages the file `name` with `bytes`.
    pub(super) fn stage(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let path = self.staging.path().join(name);
        let written = std::fs::File::create_new(&path).and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        });
        self.names.push(name.to_string());
        written.map_err(|e| {
            anyhow!(
                "cannot write {}: {e}; {}",
                self.out.join(name).display(),
                self.previous()
            )
        })
    }

    /// Stages the file `name` inside the directory `dir` of the set (`dir` is replaced as a
    /// whole at the commit, like a file; [`OutputSet::keep_from_previous`] carries files of
    /// the previous directory over).
    pub(super) fn stage_in(&mut self, dir: &str, name: &str, bytes: &[u8]) -> Result<()> {
        self.add_dir(dir)?;
        let path = self.staging.path().join(dir).join(name);
        let written = std::fs::File::create_new(&path).and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        });
        written.map_err(|e| {
            anyhow!(
                "cannot write {}: {e}; {}",
                self.out.join(dir).join(name).display(),
                self.previous()
            )
        })
    }

    fn add_dir(&mut self, dir: &str) -> Result<()> {
        if self.names.iter().any(|n| n == dir) {
            return Ok(());
        }
        let path = self.staging.path().join(dir);
        self.names.push(dir.to_string());
        std::fs::create_dir(&path).map_err(|e| {
            anyhow!(
                "cannot write {}: {e}; {}",
                self.out.join(dir).display(),
                self.previous()
            )
        })
    }

    /// Copies the regular files of the existing `OUT/dir` for which `keep(name)` holds into
    /// the staged `dir` (which then replaces it), e.g. the other controller kind's members.
    pub(super) fn keep_from_previous(
        &mut self,
        dir: &str,
        keep: impl Fn(&str) -> bool,
    ) -> Result<()> {
        let Ok(entries) = std::fs::read_dir(self.out.join(dir)) else {
            return Ok(());
        };
        self.add_dir(dir)?;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if keep(&name) && e.file_type().is_ok_and(|t| t.is_file()) {
                let bytes = std::fs::read(e.path())?;
                self.stage_in(dir, &name, &bytes)?;
            }
        }
        Ok(())
    }

    /// Puts every staged file in place (see the module documentation).
    pub(super) fn commit(self) -> Result<()> {
        let aside = self.staging.path().join(".previous");
        std::fs::create_dir(&aside).map_err(|e| {
            anyhow!(
                "--out {}: cannot prepare the replacement: {e}; {}",
                self.out.display(),
                self.previous()
            )
        })?;
        // (name, whether a previous file was moved aside, whether the new one is in place)
        let mut done: Vec<(&str, bool, bool)> = Vec::new();
        let mut failure = None;
        for name in &self.names {
            let target = self.out.join(name);
            let staged = self.staging.path().join(name);
            match std::fs::metadata(&target) {
                // A FIFO or a device: written in place, never renamed over (a directory of
                // the set is moved aside and replaced like a file).
                Ok(m) if !m.is_file() && !m.is_dir() => {
                    let bytes = std::fs::read(&staged)?;
                    if let Err(e) = ga::checkpoint::write_file(
                        &target,
                        &bytes,
                        ga::checkpoint::Existing::Replace,
                    ) {
                        failure = Some(anyhow!("cannot write {}: {e}", target.display()));
                        break;
                    }
                    continue;
                }
                _ => {}
            }
            let had = std::fs::symlink_metadata(&target).is_ok();
            if had {
                if let Err(e) = std::fs::rename(&target, aside.join(name)) {
                    failure = Some(anyhow!("cannot move {} aside: {e}", target.display()));
                    break;
                }
            }
            done.push((name, had, false));
            if let Err(e) = std::fs::rename(&staged, &target) {
                failure = Some(anyhow!("cannot rename into {}: {e}", target.display()));
                break;
            }
            done.last_mut().unwrap().2 = true;
        }
        let Some(failure) = failure else {
            return Ok(());
        };
        // Undo, last move first.
        let mut undone = true;
        for (name, had, placed) in done.into_iter().rev() {
            let target = self.out.join(name);
            if placed {
                undone &= std::fs::rename(&target, self.staging.path().join(name)).is_ok();
            }
            if had {
                undone &= std::fs::rename(aside.join(name), &target).is_ok();
            }
        }
        if undone {
            Err(failure.context(format!(
                "--out {}: the previous outputs were put back: {} holds the previous complete set",
                self.out.display(),
                self.out.display()
            )))
        } else {
            // Keep what could not be put back.
            let kept = self.staging.keep();
            Err(failure.context(format!(
                "--out {}: the replacement failed half-way and could not be undone: the \
                 previous files are in {}",
                self.out.display(),
                kept.join(".previous").display()
            )))
        }
    }
}
