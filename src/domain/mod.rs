//! The decomposition: the split of the key range over ranks, migration and
//! halos. The curve keys and the compact groups it orders particles by are
//! in `crate::space`, which the neighbour search uses too.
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
