//! Atomic file writes: write under a temporary name beside the target, then
//! rename, so that a reader (or a crash) never sees a half-written file and
//! an old file is replaced only by a complete new one.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The temporary name under which `target` is written.
pub fn atomic_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.partial"))
}

/// Moves the finished temporary file onto `target`, after `fsync`, so
/// that the old file is replaced only by one whose bytes are on the disk (a
/// file system that reports a full disk only when the data is written out,
/// as NFS or a delayed allocation can, fails here instead of leaving a
/// short file). The folder is synced after the rename, where it can be.
pub fn commit_atomic(target: &Path) -> Result<()> {
    let tmp = atomic_path(target);
    let fail = |e: std::io::Error| {
        let _ = std::fs::remove_file(&tmp);
        Error::io("write", target)(e)
    };
    std::fs::File::open(&tmp)
        .and_then(|f| f.sync_all())
        .map_err(fail)?;
    std::fs::rename(&tmp, target).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot move {} to {}: {e}", tmp.display(), target.display())
    })?;
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
    }
    Ok(())
}

/// Removes the temporary file after a failed write.
pub fn discard_atomic(target: &Path) {
    let _ = std::fs::remove_file(atomic_path(target));
}
