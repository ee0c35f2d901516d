//! Atomic file writes: write under a temporary name beside the target, then
//! rename, so that a reader (or a crash) never sees a half-written file and
//! an old file is replaced only by a complete new one.

use std::path::{Path, PathBuf};

/// The temporary name under which `target` is written.
pub fn atomic_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.partial"))
}

/// Moves the finished temporary file onto `target`.
pub fn commit_atomic(target: &Path) -> Result<(), String> {
    let tmp = atomic_path(target);
    std::fs::rename(&tmp, target).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot move {} to {}: {e}", tmp.display(), target.display())
    })
}

/// Removes the temporary file after a failed write.
pub fn discard_atomic(target: &Path) {
    let _ = std::fs::remove_file(atomic_path(target));
}
