//! Where the run loop is on its schedule: the position saved in a
//! checkpoint ([`Progress`]) and when the next checkpoint is due
//! ([`Saving`]).

use super::density_marks::DensityMarks;
use crate::io::OutputParams;
use std::time::{Duration, Instant};

/// Where the run loop is: saved in a checkpoint, with the particles.
pub struct Progress {
    /// The index of the next snapshot.
    pub snapshot: usize,
    /// The peak densities still watched.
    pub marks: DensityMarks,
    /// The current block has steps left.
    pub in_block: bool,
    /// Where the current block must end: the next output, or the end.
    pub stop: f64,
}

/// When checkpoints are due.
pub struct Saving {
    /// Every this many steps.
    pub every_steps: Option<u64>,
    /// Every this much wall time.
    pub every: Option<Duration>,
    /// When the last was written (or the run began).
    pub last: Instant,
}

impl Saving {
    /// The policy of `[output]`, its clock started now.
    pub fn of(output: &OutputParams) -> Saving {
        Saving {
            every_steps: output.checkpoint_every_steps,
            every: output
                .checkpoint_every_minutes
                .map(|m| Duration::from_secs_f64(60.0 * m)),
            last: Instant::now(),
        }
    }
}
