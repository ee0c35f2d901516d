//! Hydrodynamics: the density estimate with the smoothing-length solve, and
//! the partition-of-unity pass. Pair functions here are pure: positions, H
//! and weights in, sums out; no MPI, no allocation in the inner loops.
//! `neighbour_number` holds `[sph.neighbours]`, the n that sets H.

pub mod correction;
pub mod density;
pub mod force;
pub mod neighbour_number;
pub mod params;
pub mod partition_of_unity;
pub mod switches;
