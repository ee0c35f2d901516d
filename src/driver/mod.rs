//! The driver: the one place that knows the order of a step.
//!
//! `run` makes the choices of the plan once — kernel × boundary — and hands
//! over to a monomorphised [`Simulation`]: one [`State`], and the step as
//! the [`stages::Sequence`] of the plan's stages. No per-pair code branches
//! on a choice.
//!
//! * `state.rs`: [`State`] (what a run changes) and [`Ctx`] (what it reads);
//! * `stages/`: one file per stage of a step, behind [`stages::Stage`];
//! * `simulation.rs`: the run loop — initial state, blocks, steps;
//! * `blocks.rs`: where a block of steps begins, synchronisation;
//! * `report.rs`: diagnostics rows, snapshots, the finiteness check;
//!   `summary.rs`: what a finished run reports;
//! * `schedule.rs`: where the run loop is, when checkpoints are due;
//! * `checkpointing.rs`, `restart.rs`: checkpoints and the restart;
//! * `setup.rs`, `initial_conditions.rs`, `ic_checks.rs`: the initial
//!   particles; `relax.rs`: their relaxation into a glass or a star;
//! * `dispatch.rs`: the one `match` from the plan's enums to a
//!   monomorphised simulation; `bars.rs`: progress bars;
//!   `density_marks.rs`: the peak densities that trigger snapshots;
//!   `output.rs`: the diagnostics row's columns; `malloc.rs`: the C
//!   allocator's threshold for blocks of their own.

mod bars;
mod blocks;
mod checkpointing;
mod density_marks;
mod dispatch;
mod ic_checks;
mod initial_conditions;
mod malloc;
mod output;
mod relax;
mod report;
mod restart;
mod schedule;
mod setup;
mod simulation;
pub mod stages;
mod state;
mod summary;

pub use dispatch::run;
pub use initial_conditions::write_initial_conditions;
pub use output::Work;
pub use relax::{relaxation_plan, star_relaxation_plan, RELAX_STEPS};
pub use restart::{restart_plan, RestartArgs};
pub use setup::initial_particles;
pub use simulation::Simulation;
pub use stages::{global_bounding, pipeline};
pub use state::{Computed, CorrectionState, Ctx, InitialState, Scratch, State, Traffic};
pub use summary::RunSummary;

use std::path::PathBuf;

/// Options of `consph run` that are not part of the scene.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Print stage timings and statistics (rank 0).
    pub verbose: bool,
}
