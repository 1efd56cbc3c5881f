//! One writer per run folder (docs/runs.md, "Checkpoints and resume").
//!
//! Across processes: an exclusive advisory lock on `DIR/lock`, which the kernel releases
//! however the holder ends. Within one process (a notebook re-running
//! `run = Run.open(dir)` while the old handle lives): the newest handle wins and older
//! ones refuse to write, instead of the second open failing on the process's own lock.

use super::RunError;
use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Folders this process holds: the locked file (none where the file system has no
/// locks) and the epoch of the newest handle.
type Held = HashMap<PathBuf, (Option<File>, u64)>;
static HELD: Mutex<Option<Held>> = Mutex::new(None);
/// Epochs are never reused, so a superseded handle stays superseded after the folder is
/// released and claimed again.
static NEXT_EPOCH: AtomicU64 = AtomicU64::new(0);

fn held() -> MutexGuard<'static, Option<Held>> {
    HELD.lock().unwrap_or_else(|e| e.into_inner())
}

/// A handle's claim on its run folder.
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
    epoch: u64,
}

impl FolderLock {
    /// Claims `dir` (which exists) for a new handle: refused when another process holds
    /// it; supersedes an older handle of this process.
    pub fn acquire(dir: &Path) -> Result<FolderLock, RunError> {
        let path = dir.canonicalize().map_err(super::io_err(dir))?;
        let mut held = held();
        let held = held.get_or_insert_with(HashMap::new);
        let epoch = NEXT_EPOCH.fetch_add(1, Ordering::Relaxed);
        if let Some((_, newest)) = held.get_mut(&path) {
            *newest = epoch;
            return Ok(FolderLock { path, epoch });
        }
        let p = path.join("lock");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&p)
            .map_err(|e| RunError::BadRunFolder {
                path: dir.to_owned(),
                reason: format!(
                    "cannot be claimed for writing: cannot open its lock file {} ({e}); a \
                     run folder must be writable to run or resume it (is it read-only?)",
                    p.display()
                ),
            })?;
        let file = match file.try_lock() {
            Ok(()) => Some(file),
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(RunError::BadRunFolder {
                    path: dir.to_owned(),
                    reason: "is in use by another modevo process (it holds the folder's lock \
                             file): wait for it to end or stop it first"
                        .into(),
                })
            }
            Err(std::fs::TryLockError::Error(_)) => None,
        };
        held.insert(path.clone(), (file, epoch));
        Ok(FolderLock { path, epoch })
    }

    /// Whether this is still the newest handle on its folder; an error naming the folder
    /// when a later `Run::open` in this process superseded it.
    pub fn check(&self) -> Result<(), RunError> {
        let held = held();
        match held.as_ref().and_then(|h| h.get(&self.path)) {
            Some((_, epoch)) if *epoch == self.epoch => Ok(()),
            _ => Err(RunError::BadRunFolder {
                path: self.path.clone(),
                reason: "was opened again in this process: this older handle no longer \
                         writes to it (use the newer one)"
                    .into(),
            }),
        }
    }
}

impl Drop for FolderLock {
    /// The newest handle releases the folder (closing the locked file); older ones hold
    /// nothing.
    fn drop(&mut self) {
        let mut held = held();
        if let Some(h) = held.as_mut() {
            if h.get(&self.path).is_some_and(|(_, e)| *e == self.epoch) {
                h.remove(&self.path);
            }
        }
    }
}
