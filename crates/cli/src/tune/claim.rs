//! What `sfc-tune tune` claims before it works: the `--out` directory and the checkpoint
//! file (locked for the whole run, [`super::lock`]), and the refusal to write over the
//! outputs of another run unless `--force`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::lock::{self, Lock};
use super::Args;

/// What a run works with: its checkpoint file (`--checkpoint`, else the `--resume` file) and
/// interval (`--checkpoint-every`, else the tuning document's), the worker pool and its
/// thread count, and the locks of [`claim_outputs`] (held while this lives).
pub(super) struct Claimed {
    pub(super) ck_path: Option<PathBuf>,
    pub(super) ck_every: u64,
    pub(super) pool: rayon::ThreadPool,
    pub(super) threads: usize,
    pub(super) locks: Vec<Lock>,
}

/// [`Claimed`] for the run of `args` on `tuning` resuming the file `resumed`: the checkpoint
/// settings, then the pool, then the claim (in that order: the first error is reported).
pub(super) fn claim_run(
    args: &Args,
    tuning: &sfc_docs::tuning::LoadedTuning,
    resumed: Option<&Path>,
) -> Result<Claimed> {
    let ck_path = args
        .checkpoint
        .clone()
        .or_else(|| resumed.map(Path::to_path_buf));
    let ck_every = args.checkpoint_every.unwrap_or(tuning.doc.checkpoint_every);
    let (pool, threads) = crate::common::worker_pool(args.threads)?;
    let locks = claim_outputs(args, ck_path.as_deref(), resumed)?;
    Ok(Claimed {
        ck_path,
        ck_every,
        pool,
        threads,
        locks,
    })
}

/// Creates `--out` and takes the locks of it and of the checkpoint file `ck` (held while the
/// returned locks live); refuses a `ck` that exists and is not the `resumed` file, unless
/// `--force`.
pub(super) fn claim_outputs(
    args: &Args,
    ck: Option<&Path>,
    resumed: Option<&Path>,
) -> Result<Vec<Lock>> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let locks = take_locks(&args.out, ck)?;
    if let Some(ck) = ck {
        if resumed != Some(ck) && !args.force && std::fs::symlink_metadata(ck).is_ok() {
            bail!(
                "--checkpoint {}: exists; give --resume {} to continue it, or --force to \
                 replace it",
                ck.display(),
                ck.display()
            );
        }
    }
    Ok(locks)
}

/// The locks of `--out` and of the checkpoint file, in that order.
fn take_locks(out: &Path, checkpoint: Option<&Path>) -> Result<Vec<Lock>> {
    let mut locks = vec![Lock::acquire(
        &out.join(".sfc-tune.lock"),
        &format!("--out {}", out.display()),
    )?];
    if let Some(ck) = checkpoint {
        locks.push(Lock::acquire(
            &lock::checkpoint_lock_path(ck),
            &format!("--checkpoint {}", ck.display()),
        )?);
    }
    Ok(locks)
}

/// Refuses to write a run's outputs `files` (the first one its controller definition) into
/// `out` over those of another run: files there whose controller definition does not carry
/// the run's `digest` (`provenance.run_digest`).
pub(super) fn check_other_run(out: &Path, files: &[PathBuf], digest: &str) -> Result<()> {
    let Some(present) = files.iter().find(|f| std::fs::symlink_metadata(f).is_ok()) else {
        return Ok(());
    };
    let found = sfc_json::read_document(&files[0])
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["provenance"]["run_digest"].as_str().map(String::from));
    match found {
        Some(d) if d == digest => Ok(()),
        Some(d) => bail!(
            "--out {}: {} holds the outputs of another run (run digest {}, this run {}); give \
             --force to replace them or choose another --out",
            out.display(),
            files[0].display(),
            d.chars().take(12).collect::<String>(),
            &digest[..12]
        ),
        None => bail!(
            "--out {}: {} exists and is not an output of this run; give --force to replace it \
             or choose another --out",
            out.display(),
            present.display()
        ),
    }
}
