//! Time integration. Until forces exist (the hydrodynamics issue) a scene
//! with `time.end > 0` drifts its particles ballistically, x ← x + v dt, and
//! recomputes densities and the partition of unity at every step: the
//! decomposition's migration, rebalancing and halos then see moving
//! particles.

mod params;

pub use params::TimeParams;
