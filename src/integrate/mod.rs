//! Time integration: kick–drift–kick leapfrog with hierarchical
//! (power-of-two block) time steps, or one global step for checks.
//!
//! Without forces a scene with `time.end > 0` drifts its particles
//! ballistically, x ← x + v dt, and recomputes densities and the partition
//! of unity at every step: the decomposition's migration, rebalancing and
//! halos then see moving particles.

pub mod bins;
pub mod limiter;
mod params;

pub use params::{Stepping, TimeParams};
