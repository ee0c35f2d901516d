//! The decomposition: space-filling-curve order, the split of the key range
//! over ranks, migration, halos, and the compact particle groups.
//!
//! Particles are kept sorted by their Hilbert key over the global box (ties
//! broken by ID, so the order is canonical). Each rank owns one contiguous
//! key range ([`KeySplit`]), cut so that the measured work is balanced
//! ([`balanced_split`]); particles whose key leaves the range move
//! ([`migrate`]); remote particles within reach are copied in as ghosts
//! ([`Halo`]). Consecutive particles lie close in space, and the leaves of
//! the implied octree are the compact groups that share one neighbour
//! query.

mod halo;
mod migrate;
mod params;
mod split;

pub use halo::Halo;
pub use migrate::{migrate, Migration};
pub use params::DomainParams;
pub use split::{balanced_split, KeySplit};
