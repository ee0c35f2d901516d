//! Neighbour search: a kiddo k-d tree over the particles (periodic images
//! through the boundaries of `crate::space`),
//! and candidate sets shared by compact groups of particles (docs/design.md §3:
//! one query per group, then dense loops over the shared candidates).

mod candidates;
mod scatter;
mod tree;

#[cfg(test)]
mod tests;

pub use candidates::Candidates;
pub use scatter::ScatterTree;
pub use tree::{NeighbourTree, Segment};
