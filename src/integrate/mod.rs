//! Time integration: kick–drift–kick leapfrog with hierarchical
//! (power-of-two block) time steps, or one global step for checks.
//!
//! Without forces a scene with `time.end > 0` drifts its particles
//! ballistically, x ← x + v dt, and recomputes densities and the partition
//! of unity at every step: the decomposition's migration, rebalancing and
//! halos then see moving particles.
//!
//! * `bins`: the power-of-two bins of a block, and the ticks of a step;
//! * `leapfrog`: one particle's kicks, drift, prediction and cut step, on
//!   the block's [`Clock`];
//! * `limiter`: the time-step limiter's bounds, settled across ranks;
//! * `params`: `[time]`.

pub mod bins;
pub mod leapfrog;
pub mod limiter;
mod params;

pub use leapfrog::Clock;
pub use params::{Stepping, TimeParams};
