//! Space-filling-curve order and compact particle groups.
//!
//! Particles are kept sorted by their Morton key over the global box (ties
//! broken by ID, so the order is canonical). Consecutive particles then lie
//! close in space, and the leaves of the implied octree are the compact
//! groups that share one neighbour query. The decomposition issue adds the
//! split of the key range over ranks here.

mod groups;
mod keys;

pub use groups::{build_groups, Group};
pub use keys::{morton_key, sort_order, KEY_BITS};
