//! Bad input (issue 16): every one is refused with one `error:` line that
//! names the file (and line and column in a TOML file), the key or the
//! particle IDs and what would be accepted, a non-zero exit, no panic, no
//! hang and no half-written output.
//!
//! Every run has a deadline (`support::TIMEOUT`). `CONSPH_TEST_BINARY=PATH`
//! runs the tests against another build (e.g. the main branch's binary, to
//! see them fail there). The MPI tests launch `mpirun -n 2`; the full-disk
//! and read-only tests mount a tmpfs (root; see `output.rs`).

#[path = "common/mod.rs"]
mod common;
#[path = "bad_input/flow_refusals.rs"]
mod flow_refusals;
#[path = "bad_input/ic_file.rs"]
mod ic_file;
#[path = "bad_input/ic_refusals.rs"]
mod ic_refusals;
#[path = "bad_input/output.rs"]
mod output;
#[path = "bad_input/ranks.rs"]
mod ranks;
#[path = "bad_input/scene_refusals.rs"]
mod scene_refusals;
#[path = "bad_input/sink_refusals.rs"]
mod sink_refusals;
#[path = "bad_input/support.rs"]
mod support;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh scratch folder (removed first if it exists).
pub fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "consph-bad-{}-{name}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
