//! consph: distributed-memory astrophysical SPH with large, resolution-scaled
//! neighbour numbers and a partition of unity tracked at every step.
//!
//! The module tree follows `DESIGN.md` §1; dependencies point downward only:
//! MPI, `domain` knows nothing of physics.
#![warn(missing_docs)]

pub mod comm;
pub mod domain;
pub mod hydro;
pub mod kernel;
pub mod math;
pub mod neighbours;
pub mod particles;
pub mod units;
