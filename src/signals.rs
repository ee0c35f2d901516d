//! SIGTERM and SIGINT as a request to stop: the handler only raises a
//! flag, and the run loop, at the end of the step, writes a checkpoint and
//! returns (`driver/checkpointing.rs`). A second signal, while the first is
//! being answered, ends the process at once, as an impatient user expects.
//!
//! Batch systems send SIGTERM before they kill a job; `mpirun` (MPICH's
//! Hydra) forwards SIGINT and SIGTERM to every rank.

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

const SIGINT: i32 = 2;
const SIGTERM: i32 = 15;

extern "C" {
    /// C's `signal(2)`; the previous handler is returned and ignored.
    fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
    /// `_exit(2)`: async-signal-safe, unlike `exit`.
    fn _exit(status: i32) -> !;
}

/// Only async-signal-safe work: an atomic swap, or `_exit`.
extern "C" fn on_signal(signum: i32) {
    if RECEIVED.swap(signum, Ordering::SeqCst) != 0 {
        // SAFETY: `_exit` is async-signal-safe and never returns.
        unsafe { _exit(128 + signum) }
    }
}

/// Installs the handler for SIGINT and SIGTERM (once, at the start of a
/// run).
pub fn catch_stop_signals() {
    // SAFETY: `on_signal` touches only an atomic and `_exit`, which is
    // what a signal handler may do.
    unsafe {
        signal(SIGINT, on_signal);
        signal(SIGTERM, on_signal);
    }
}

/// The number of the stop signal received on this process (0: none), for
/// the ranks to agree on.
pub fn signal_number() -> u64 {
    RECEIVED.load(Ordering::SeqCst) as u64
}

/// The name of signal `n` (as agreed over the ranks).
pub fn signal_name(n: u64) -> &'static str {
    match n as i32 {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}
